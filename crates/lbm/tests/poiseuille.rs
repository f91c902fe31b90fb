//! Body-force-driven Poiseuille flow between half-way bounce-back walls: the profile converges
//! at second order in Δx (BGK at fixed τ, diffusive scaling) and is exact for TRT with Λ = 3/16.

use lbm::{Boundary, Collision, Fluid, FluidConfig, PhysicalParams, Real, Units};

const HEIGHT: f64 = 1.0; // m
const NU: f64 = 0.1; // m²/s
const U_MAX: f64 = 1.0; // m/s, centre-line velocity of the analytic profile

/// Relative L2 error of the steady profile with `cells` across the channel.
fn profile_error<R: Real>(cells: usize, collision: Collision, tau: f64) -> f64 {
    let dx = HEIGHT / cells as f64;
    // diffusive scaling: fixed tau, u_lat ∝ dx
    let dt = (tau - 0.5) / 3.0 * dx * dx / NU;
    let units = Units::new(PhysicalParams {
        viscosity: NU,
        density: 1000.0,
        dx,
        max_velocity: U_MAX,
        max_lattice_velocity: U_MAX * dt / dx,
    })
    .unwrap();
    let accel = 8.0 * NU * U_MAX / (HEIGHT * HEIGHT);
    let mut fluid = Fluid::<R>::new(FluidConfig {
        size: [12, cells, 1],
        units,
        collision,
        faces: [
            Boundary::Periodic,
            Boundary::Periodic,
            Boundary::NoSlip,
            Boundary::NoSlip,
            Boundary::Periodic,
            Boundary::Periodic,
        ],
        body_force: [1000.0 * accel, 0.0, 0.0],
        mach_limit: 0.5,
    })
    .unwrap();
    let steps = (3.0 * HEIGHT * HEIGHT / NU / units.dt).ceil() as usize;
    for _ in 0..steps {
        fluid.step().unwrap();
    }
    let (mut num, mut den) = (0.0, 0.0);
    for j in 0..cells {
        let y = (j as f64 + 0.5) * dx; // wall half a cell below node 0
        let exact = accel / (2.0 * NU) * y * (HEIGHT - y);
        for x in [0, 5, 11] {
            let u = fluid.moments([x, j, 0]).velocity;
            assert!(u[1].abs() < 1e-6 && u[2].abs() < 1e-6);
            num += (u[0] - exact).powi(2);
            den += exact * exact;
        }
    }
    (num / den).sqrt()
}

#[test]
fn bgk_converges_at_second_order() {
    let e: Vec<f64> = [8, 16, 32].iter().map(|&n| profile_error::<f64>(n, Collision::BGK, 0.9)).collect();
    let orders: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    for p in &orders {
        assert!((1.9..2.1).contains(p), "errors {e:?}, observed orders {orders:?}");
    }
    assert!(e[2] < 2e-3, "error at 32 cells {}", e[2]);
}

#[test]
fn trt_with_magic_three_sixteenths_is_exact_and_f32_is_close() {
    let e64 = profile_error::<f64>(10, Collision::TRT, 0.9);
    assert!(e64 < 1e-9, "TRT f64 error {e64}");
    let e32 = profile_error::<f32>(10, Collision::TRT, 0.9);
    assert!(e32 < 2e-4, "TRT f32 error {e32}");
}

#[test]
fn smagorinsky_reduces_to_laminar_viscosity_at_low_strain_rates() {
    // The subgrid viscosity is (C_s Δx)² |S|: it vanishes as Δx → 0 at fixed flow; at 16 cells
    // with C_s = 0.1 it stays a small correction that slows the flow.
    let laminar = profile_error::<f64>(16, Collision::BGK, 0.9);
    let les = profile_error::<f64>(16, Collision::bgk_les(0.1), 0.9);
    assert!(les > laminar && les < 0.05, "laminar {laminar}, les {les}");
}
