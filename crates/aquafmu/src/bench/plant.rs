//! `aquafmu bench plant [--dx DX]`: real-time factor of the IB-LBM plant (Δx = 0.05 m by
//! default) and the share of its time spent in the immersed boundary.
//!
//! The experiments' open water (the 3 m × 3 m × 2 m lattice window that travels with the
//! robot: 60 × 60 × 40 cells at Δx = 0.05 m), the robot under a 2 N surge command in a
//! (0.1, 0.1) m/s current, stepped with the controller's 0.1 s communication step after a 1 s
//! warm-up. The real-time factor is simulated seconds per wall second (the total, the median
//! over the communication steps, which neighbours on the shared machine disturb less, and
//! the fastest step, which approaches the idle machine's figure when they leave a core free
//! now and then). The phases are timed inside the real
//! plant step ([`LbmPlant::advance_observed`] announces them, this clock times them): the
//! immersed boundary — the gather (what the step reads from the lattice, in two concurrent
//! halves: the fluid at the markers' kernel supports, gathered once and interpolated at the
//! markers, `lbm::ImmersedBoundary::gather`, the body's linear response and enclosed-fluid
//! sum, beside the line elements' sample and the ambient shell), the coupling (the implicit
//! body solve) and the direct forcing (`lbm::ImmersedBoundary::force`, the line elements'
//! spreading) — the lattice step, and the rest (body update,
//! bookkeeping, measurement), each also in µs per lattice step.
//! Targets on 2 idle cores: RTF ≥ 5 at Δx = 0.05 m; RTF ≥ 1 with an IB share ≤ 15 % at
//! Δx = 0.025 m (the grid a converged characterisation needs); the machine may be shared,
//! so the load average is reported.

use std::time::{Duration, Instant};

use nalgebra::{Vector2, Vector3};
use robot_lbm::numerical_body::LATTICE_SPEED;
use robot_lbm::plant::{LbmPlant, LbmPlantConfig};
use robot_lbm::rigid_body::Phase;
use serde::Serialize;

/// The experiments' lattice spacing, m.
pub const DEFAULT_DX: f64 = 0.05;
const STEP: f64 = 0.1;
const WARM_UP_STEPS: usize = 10;
const TIMED_STEPS: usize = 30;

#[derive(Serialize)]
struct Report {
    dx: f64,
    cells: usize,
    /// Simulated over wall seconds, all timed steps.
    realtime_factor: f64,
    /// Simulated over wall seconds of the median communication step.
    realtime_factor_median: f64,
    /// Simulated over wall seconds of the fastest communication step.
    realtime_factor_best: f64,
    /// Simulated seconds per CPU second of all the process's threads: what one busy core
    /// achieves, nearly independent of neighbours (with one thread the idle machine's RTF; with
    /// two, the idle 2-core RTF lies between this and twice it, the pool's idle spinning
    /// counted as work).
    realtime_factor_per_cpu: Option<f64>,
    /// Share of the wall time in the immersed boundary (gather, coupling and forcing).
    ib_share: f64,
    /// Its gather part (`lbm::ImmersedBoundary::gather`, the linear response, the enclosed and
    /// ambient sums, the line elements' sample).
    gather_share: f64,
    /// Its coupling part (the body solve).
    coupling_share: f64,
    /// Its forcing part (`lbm::ImmersedBoundary::force`).
    forcing_share: f64,
    /// Share of the wall time in the lattice step.
    fluid_share: f64,
    lattice_dt_s: f64,
    max_speed_m_s: f64,
    lattice_speed: f64,
    lattice_steps: u64,
    simulated_s: f64,
    wall_s: f64,
    /// Lattice updates per second of the whole plant step.
    mlups: f64,
    /// Lattice updates per second of the lattice step alone.
    fluid_mlups: f64,
    ib_us_per_step: f64,
    /// Wall time per lattice step of each phase, µs.
    us_per_step: PhaseTimes,
    markers: usize,
    threads: usize,
    load_average: Option<f64>,
    /// CRC-32 of the plant's state at the end (its scalars and every cell's populations,
    /// [`state_hash`]): equal between two builds when a change to the plant is bit-identical.
    state_hash: String,
}

/// Wall time per lattice step of each [`Phase`], µs.
#[derive(Serialize)]
struct PhaseTimes {
    gather: f64,
    coupling: f64,
    forcing: f64,
    fluid: f64,
    body: f64,
}

/// Accumulates wall time per [`Phase`] from the plant's phase announcements.
#[derive(Default)]
struct PhaseClock {
    current: Option<(Phase, Instant)>,
    gather: Duration,
    coupling: Duration,
    forcing: Duration,
    fluid: Duration,
    body: Duration,
}

impl PhaseClock {
    fn enter(&mut self, next: Option<Phase>) {
        let now = Instant::now();
        if let Some((phase, since)) = self.current {
            *match phase {
                Phase::Gather => &mut self.gather,
                Phase::Coupling => &mut self.coupling,
                Phase::Forcing => &mut self.forcing,
                Phase::Fluid => &mut self.fluid,
                Phase::Body => &mut self.body,
            } += now - since;
        }
        self.current = next.map(|p| (p, now));
    }

    /// The accumulated times per step of `steps` lattice steps, µs.
    fn per_step(&self, steps: u64) -> PhaseTimes {
        let us = |d: Duration| 1e6 * d.as_secs_f64() / steps as f64;
        PhaseTimes {
            gather: us(self.gather),
            coupling: us(self.coupling),
            forcing: us(self.forcing),
            fluid: us(self.fluid),
            body: us(self.body),
        }
    }
}

/// Runs `aquafmu bench plant`.
/// The CRC-32 of the plant's state at the end, to check that a change of the code leaves the
/// results bit for bit: the scalars (time, body, measurements) and every cell's populations as
/// the next step reads them, not the array's slots that hold none (a layout change or the
/// window's shift may leave other values there).
fn state_hash(plant: &LbmPlant) -> u32 {
    let mut hasher = crc32fast::Hasher::new();
    hasher.update(&serde_json::to_vec(plant.scalars()).expect("the scalars always serialise"));
    let fluid = plant.fluid();
    let [nx, ny, nz] = fluid.config().size;
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                for value in fluid.pulled([x, y, z]) {
                    hasher.update(&value.to_le_bytes());
                }
            }
        }
    }
    hasher.finalize()
}

pub fn run(json: bool, dx: f64) -> anyhow::Result<()> {
    let config = LbmPlantConfig::experiments(dx);
    let cells: usize = config.cells().iter().product();
    let max_speed = config.max_speed;
    let mut plant = LbmPlant::new(config, 0.0)?;
    plant.set_command(Vector3::new(2.0, 0.0, 0.0));
    plant.set_current(Vector2::new(0.1, 0.1))?;
    for _ in 0..WARM_UP_STEPS {
        plant.advance(STEP)?;
    }
    let steps_before = plant.scalars().lattice_steps;
    let mut clock = PhaseClock::default();
    let mut step_walls = Vec::with_capacity(TIMED_STEPS);
    let cpu_start = super::process_cpu_seconds();
    let start = Instant::now();
    for _ in 0..TIMED_STEPS {
        let t0 = Instant::now();
        plant.advance_observed(STEP, &mut |phase| clock.enter(Some(phase)))?;
        clock.enter(None);
        step_walls.push(t0.elapsed().as_secs_f64());
    }
    let wall = start.elapsed().as_secs_f64();
    let cpu = cpu_start
        .zip(super::process_cpu_seconds())
        .map(|(a, b)| b - a);
    step_walls.sort_by(f64::total_cmp);
    let median_step = step_walls[step_walls.len() / 2];
    let lattice_steps = plant.scalars().lattice_steps - steps_before;
    let simulated = TIMED_STEPS as f64 * STEP;
    let (gather, coupling, forcing) = (
        clock.gather.as_secs_f64(),
        clock.coupling.as_secs_f64(),
        clock.forcing.as_secs_f64(),
    );
    let ib = gather + coupling + forcing;
    let fluid = clock.fluid.as_secs_f64();
    let updates = cells as f64 * lattice_steps as f64;

    let report = Report {
        dx,
        cells,
        realtime_factor: simulated / wall,
        realtime_factor_median: STEP / median_step,
        realtime_factor_best: STEP / step_walls[0],
        realtime_factor_per_cpu: cpu.map(|c| simulated / c),
        ib_share: ib / wall,
        gather_share: gather / wall,
        coupling_share: coupling / wall,
        forcing_share: forcing / wall,
        fluid_share: fluid / wall,
        lattice_dt_s: plant.dt(),
        max_speed_m_s: max_speed,
        lattice_speed: LATTICE_SPEED,
        lattice_steps,
        simulated_s: simulated,
        wall_s: wall,
        mlups: updates / wall / 1e6,
        fluid_mlups: updates / fluid / 1e6,
        ib_us_per_step: 1e6 * ib / lattice_steps as f64,
        us_per_step: clock.per_step(lattice_steps),
        markers: plant.body().markers().len(),
        threads: rayon::current_num_threads(),
        load_average: super::load_average(),
        state_hash: format!("{:08x}", state_hash(&plant)),
    };
    if json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "IB-LBM plant, dx = {} m, {} cells, {} markers, lattice dt = {:.4} s (U = {} m/s at u_lat = {}), {} threads",
            report.dx,
            report.cells,
            report.markers,
            report.lattice_dt_s,
            report.max_speed_m_s,
            report.lattice_speed,
            report.threads
        );
        println!(
            "real-time factor {:.3} (median step {:.3}, fastest step {:.3}; {} s simulated in {:.1} s wall, {} lattice steps)",
            report.realtime_factor,
            report.realtime_factor_median,
            report.realtime_factor_best,
            report.simulated_s,
            report.wall_s,
            report.lattice_steps
        );
        println!(
            "immersed boundary {:.1} % ({:.0} us per step: gather {:.1} %, coupling {:.1} %, forcing {:.1} %), lattice step {:.1} % ({:.1} MLUPS alone, {:.1} MLUPS for the plant)",
            100.0 * report.ib_share,
            report.ib_us_per_step,
            100.0 * report.gather_share,
            100.0 * report.coupling_share,
            100.0 * report.forcing_share,
            100.0 * report.fluid_share,
            report.fluid_mlups,
            report.mlups
        );
        if let Some(per_cpu) = report.realtime_factor_per_cpu {
            println!("simulated seconds per CPU second (all threads) {per_cpu:.3}");
        }
        let t = &report.us_per_step;
        println!(
            "per lattice step (us): gather {:.0}, coupling {:.0}, forcing {:.0}, lattice {:.0}, body and bookkeeping {:.0}",
            t.gather, t.coupling, t.forcing, t.fluid, t.body
        );
        if let Some(load) = report.load_average {
            println!("load average {load:.2} (targets on 2 idle cores: RTF >= 5 at dx 0.05 m; RTF >= 1, IB <= 15 % at dx 0.025 m)");
        }
        println!("state hash {}", report.state_hash);
    }
    Ok(())
}
