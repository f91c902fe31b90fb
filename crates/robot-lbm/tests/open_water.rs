//! The IB-LBM plant in open water at a coarse CI grid (Δx = 0.1 m, the robot 3 cells across,
//! the 3 m window in 30 × 30 × 10 cells): the window travels with a drifting robot, the world
//! pose stays continuous, the state round-trips with the window's position, diagonal and
//! turning currents run without error, and the communication step does not change the run.

use nalgebra::{Vector2, Vector3};
use robot_lbm::plant::{LbmPlant, LbmPlantConfig};

const DX: f64 = 0.1;

fn plant() -> LbmPlant {
    LbmPlant::new(LbmPlantConfig::experiments(DX), 0.0).unwrap()
}

/// `[x, y, ψ, u, v, r]`.
fn pose_velocity(plant: &LbmPlant) -> [f64; 6] {
    let (eta, nu) = (plant.eta(), plant.nu());
    [eta.x, eta.y, eta.z, nu.x, nu.y, nu.z]
}

#[test]
fn the_window_follows_a_robot_drifting_with_the_current() {
    let current = 0.15;
    let mut plant = plant();
    plant.set_current(Vector2::new(current, 0.0)).unwrap();
    let mut x = Vec::new();
    let mut saved = None;
    for k in 0..400 {
        plant.advance(0.1).unwrap();
        x.push(plant.eta().x);
        if k == 299 {
            saved = Some(plant.save_state());
        }
    }
    // 40 s: several metres, far beyond the window's 1.5 m half-width
    assert!(x[399] > 3.0, "x = {} m", x[399]);
    assert!(
        plant.scalars().window_offset[0] > 25,
        "{:?}",
        plant.scalars().window_offset
    );
    // the world pose is continuous across the shifts: no 0.1 s step moves it by more than the
    // drift's 0.015 m plus a margin (a shift is 0.1 m)
    let jumps = x
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    assert!(jumps < 0.03, "largest step {jumps} m");
    // the drift speed approaches the current (time constant of several seconds)
    let speed = (x[399] - x[299]) / 10.0;
    assert!((speed - current).abs() < 0.1 * current, "drift {speed} m/s");
    // the saved state continues bit for bit, the window's position included
    let reference = pose_velocity(&plant);
    let mut restored = self::plant();
    restored.load_state(&saved.unwrap()).unwrap();
    for _ in 0..100 {
        restored.advance(0.1).unwrap();
    }
    assert_eq!(pose_velocity(&restored), reference);
    assert_eq!(
        restored.scalars().window_offset,
        plant.scalars().window_offset
    );
}

#[test]
fn diagonal_and_turning_currents_run_without_error() {
    let mut diagonal = plant();
    diagonal.set_current(Vector2::new(0.2, 0.2)).unwrap();
    let mut turning = plant();
    for k in 0..200 {
        diagonal.advance(0.1).unwrap();
        let angle = core::f64::consts::TAU * k as f64 / 200.0;
        turning
            .set_current(Vector2::new(0.3 * angle.cos(), 0.3 * angle.sin()))
            .unwrap();
        turning.advance(0.1).unwrap();
    }
    let [x, y, ..] = pose_velocity(&diagonal);
    assert!(x > 0.5 && y > 0.5 && (x - y).abs() < 0.2 * x, "({x}, {y})");
    assert!(pose_velocity(&turning).iter().all(|v| v.is_finite()));
}

#[test]
fn the_communication_step_does_not_change_the_run() {
    // every 0.3 s is a communication point of each h; the lattice clock is the same for all
    let run = |h: f64| {
        let mut plant = plant();
        plant.set_command(Vector3::new(1.0, 0.3, 0.0));
        plant.set_current(Vector2::new(0.05, 0.1)).unwrap();
        let mut samples = Vec::new();
        let per_sample = (0.3 / h).round() as usize;
        for _ in 0..4 {
            for _ in 0..per_sample {
                plant.advance(h).unwrap();
            }
            samples.push(pose_velocity(&plant));
        }
        samples
    };
    let reference = run(0.1);
    for h in [0.005, 0.01, 0.03] {
        for (got, want) in run(h).iter().zip(&reference) {
            for (g, w) in got.iter().zip(want) {
                assert!(
                    (g - w).abs() <= 0.01 * w.abs().max(1e-3),
                    "h = {h}: {got:?} vs {want:?}"
                );
            }
        }
    }
}

#[test]
fn a_steady_cross_current_gives_a_steady_sway_force() {
    // The fixed velocity-walled domain showed ±3 N sway force spikes about every 4 s under a
    // 0.1 m/s cross current. Bound: 0.05 N, a sixtieth of those spikes and a fourteenth of the
    // robot's drag at 0.1 m/s (about 0.7 N: 0.91 N gives 0.12 m/s), so a pulse of the old kind
    // cannot hide in it.
    let mut plant = plant();
    plant.set_current(Vector2::new(0.0, 0.1)).unwrap();
    let mut force = Vec::new();
    for k in 0..200 {
        plant.advance(0.1).unwrap();
        if k >= 50 {
            force.push(plant.hydro_force().y);
        }
    }
    let n = force.len() as f64;
    let mean = force.iter().sum::<f64>() / n;
    let std = (force.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!(std < 0.05, "sway force std {std} N (mean {mean} N)");
    assert!(
        (plant.nu().y - 0.1).abs() < 0.02,
        "sway {} m/s",
        plant.nu().y
    );
}

#[test]
fn the_acceptance_cases_run_at_the_ci_grid() {
    // the coarse counterpart of `examples/open_water.rs` (120 s at Δx = 0.05 m) for the two
    // cases the other tests leave out: a current oblique to the lattice at the top of the
    // experiments' range, and the free robot under the 0.91 N thrust of Fig. 11
    let mut oblique = plant();
    let current = Vector2::new(-0.3f64, 0.1);
    oblique.set_current(current).unwrap();
    let mut pushed = plant();
    pushed.set_command(Vector3::new(0.91, 0.0, 0.0));
    let mut start = None;
    for k in 0..300 {
        oblique.advance(0.1).unwrap();
        pushed.advance(0.1).unwrap();
        if k == 199 {
            start = Some((oblique.eta(), pushed.eta()));
        }
    }
    let (o, p) = start.unwrap();
    // over 20-30 s the oblique drift follows the current's direction and speed (measured
    // -0.6 % in speed, 0.001 rad in direction)
    let drift = (oblique.eta() - o) / 10.0;
    let angle = drift.y.atan2(drift.x) - current.y.atan2(current.x);
    let speed = drift.x.hypot(drift.y) / current.norm() - 1.0;
    assert!(angle.abs() < 0.01 && speed.abs() < 0.03, "{drift:?}");
    // the pushed robot runs where the towed drag of this grid balances the thrust: b = 66.63
    // N s²/m² at Δx = 0.1 m (the coarse grid study, `cfd characterize`), 0.1169 m/s; measured
    // 0.1135 (legs and housings as markers, TRT + LES: b 171.2, 0.0729 against 0.0700)
    let surge = (pushed.eta().x - p.x) / 10.0;
    let towed = (0.91f64 / 66.63).sqrt();
    assert!(
        (surge / towed - 1.0).abs() < 0.05,
        "{surge} m/s against {towed}"
    );
}
