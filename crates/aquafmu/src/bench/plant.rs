//! `aquafmu bench plant`: real-time factor of the IB-LBM plant at Δx = 0.05 m.
//!
//! The experiments' domain (5 m square plus 0.5 m margins, 1 m deep: 120 × 120 × 20 cells),
//! the robot under a 2 N surge command in a (0.1, 0.1) m/s current, stepped with the
//! controller's 0.1 s communication step after a 1 s warm-up. The real-time factor is
//! simulated seconds per wall second; the immersed-boundary share is one minus the ratio of
//! the bare lattice's step time (same configuration, no body) to the plant's step time.
//! Target: RTF ≥ 1 on 2 cores (the machine is shared: the load average is reported).

use std::time::Instant;

use lbm::Fluid;
use nalgebra::{Vector2, Vector3};
use robot::lbm_plant::{LbmPlant, LbmPlantConfig};
use serde::Serialize;

const DX: f64 = 0.05;
const STEP: f64 = 0.1;

#[derive(Serialize)]
struct Report {
    dx: f64,
    cells: usize,
    realtime_factor: f64,
    ib_share: f64,
    lattice_dt_s: f64,
    simulated_s: f64,
    wall_s: f64,
    mlups: f64,
    markers: usize,
    threads: usize,
    load_average: Option<f64>,
}

/// Runs `aquafmu bench plant`.
pub fn run(json: bool) -> anyhow::Result<()> {
    let config = LbmPlantConfig::experiments(DX);
    let cells: usize = config.cells().iter().product();
    let mut plant = LbmPlant::new(config, 0.0)?;
    plant.set_command(Vector3::new(2.0, 0.0, 0.0));
    plant.set_current(Vector2::new(0.1, 0.1))?;
    for _ in 0..10 {
        plant.advance(STEP)?;
    }
    let simulated = 3.0;
    let steps_before = plant.scalars().lattice_steps;
    let start = Instant::now();
    for _ in 0..(simulated / STEP).round() as usize {
        plant.advance(STEP)?;
    }
    let wall = start.elapsed().as_secs_f64();
    let lattice_steps = plant.scalars().lattice_steps - steps_before;
    let plant_step = wall / lattice_steps as f64;

    let mut bare = Fluid::<f32>::new(plant.fluid().config().clone())?;
    bare.initialise(|_| [0.1, 0.1, 0.0]);
    bare.step()?;
    let start = Instant::now();
    let bare_steps = lattice_steps.min(100);
    for _ in 0..bare_steps {
        bare.step()?;
    }
    let bare_step = start.elapsed().as_secs_f64() / bare_steps as f64;

    let report = Report {
        dx: DX,
        cells,
        realtime_factor: simulated / wall,
        ib_share: (1.0 - bare_step / plant_step).max(0.0),
        lattice_dt_s: plant.dt(),
        simulated_s: simulated,
        wall_s: wall,
        mlups: cells as f64 / plant_step / 1e6,
        markers: plant.body().markers().len(),
        threads: rayon::current_num_threads(),
        load_average: super::load_average(),
    };
    if json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "IB-LBM plant, dx = {} m, {} cells, {} markers, lattice dt = {:.4} s, {} threads",
            report.dx, report.cells, report.markers, report.lattice_dt_s, report.threads
        );
        println!(
            "real-time factor {:.3} ({} s simulated in {:.1} s wall, {:.1} MLUPS), immersed-boundary share {:.1} %",
            report.realtime_factor,
            report.simulated_s,
            report.wall_s,
            report.mlups,
            100.0 * report.ib_share
        );
        if let Some(load) = report.load_average {
            println!("load average {load:.2} (target RTF >= 1 on 2 idle cores)");
        }
    }
    Ok(())
}
