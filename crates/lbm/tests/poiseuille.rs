//! Body-force-driven Poiseuille flow between half-way bounce-back walls: the profile converges
//! at second order in Δx (BGK at fixed τ, diffusive scaling) and is exact for TRT with Λ = 3/16.

use lbm::cases::{poiseuille_error, CHANNEL_FACES};
use lbm::{Collision, Fluid, FluidConfig, PhysicalParams, Units};

/// Steps to the unresolved channel's steady state.
const STEPS: usize = 300_000;

#[test]
fn bgk_converges_at_second_order() {
    let e: Vec<f64> = [8, 16, 32]
        .iter()
        .map(|&n| poiseuille_error::<f64>(n, Collision::BGK).unwrap())
        .collect();
    let orders: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    for p in &orders {
        assert!(
            (1.9..2.1).contains(p),
            "errors {e:?}, observed orders {orders:?}"
        );
    }
    assert!(e[2] < 2e-3, "error at 32 cells {}", e[2]);
}

#[test]
fn trt_with_magic_three_sixteenths_is_exact_and_f32_is_close() {
    let e64 = poiseuille_error::<f64>(10, Collision::TRT).unwrap();
    assert!(e64 < 1e-9, "TRT f64 error {e64}");
    let e32 = poiseuille_error::<f32>(10, Collision::TRT).unwrap();
    assert!(e32 < 2e-4, "TRT f32 error {e32}");
}

#[test]
fn smagorinsky_leaves_a_resolved_laminar_flow_alone() {
    // At τ = 0.9 the wall's strain gives (C_s Δx)² |S| far below ν: the grid resolves the flow
    // and the viscosity stays the molecular one (the sum added it and slowed the flow).
    let laminar = poiseuille_error::<f64>(16, Collision::BGK).unwrap();
    let les = poiseuille_error::<f64>(16, Collision::bgk_les(0.1)).unwrap();
    assert!(
        (les - laminar).abs() < 1e-12,
        "laminar {laminar}, les {les}"
    );
}

/// Channel flow at a vanishing molecular viscosity (τ − 1/2 = 3e-6, water's regime): the
/// Smagorinsky stress alone carries the body force, `(C_s Δx)² (du/ds)² = g s` at a distance
/// `s` from the centre line, so `u = (2/3) √g / (C_s Δx) (H^{3/2} − s^{3/2})`, half-width `H`.
/// Measured: L2 error 0.38 % at 16 cells (the cell at the wall 1.6 % slow).
#[test]
fn smagorinsky_alone_carries_the_stress_of_an_unresolved_channel() {
    let (cells, c_s, u_centre) = (16, 0.16, 0.1);
    let half = cells as f64 / 2.0;
    // lattice units: Δx = Δt = 1
    let g = (1.5 * c_s * u_centre / half.powf(1.5)).powi(2);
    let units = Units::new(PhysicalParams {
        viscosity: 1e-6,
        density: 1.0,
        dx: 1.0,
        max_velocity: 0.1,
        max_lattice_velocity: 0.1,
    })
    .unwrap();
    let mut fluid = Fluid::<f64>::new(FluidConfig {
        size: [4, cells, 1],
        units,
        collision: Collision::bgk_les(c_s),
        faces: CHANNEL_FACES,
        body_force: [g, 0.0, 0.0],
        mach_limit: 0.5,
    })
    .unwrap();
    for _ in 0..STEPS {
        fluid.step().unwrap();
    }
    let (mut num, mut den) = (0.0, 0.0);
    for j in 0..cells {
        let s = (j as f64 + 0.5 - half).abs(); // the walls are half a cell beyond the end nodes
        let exact = 2.0 / 3.0 * g.sqrt() / c_s * (half.powf(1.5) - s.powf(1.5));
        num += (fluid.moments([1, j, 0]).velocity[0] - exact).powi(2);
        den += exact * exact;
    }
    let error = (num / den).sqrt();
    assert!(
        error < 0.01,
        "L2 error {error} against the Smagorinsky profile"
    );
}
