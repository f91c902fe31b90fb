//! Decay of a shear wave in a fully periodic box: exercises the unforced fast path (blocks of
//! cells, periodic row ends) and checks the viscosity `ν = c_s² (τ - 1/2)` it produces.

use lbm::{Boundary, Collision, Fluid, FluidConfig, Real, Units};

/// Measured over theoretical viscosity after `steps` steps of a sine wave u_x(y).
fn viscosity_ratio<R: Real>(tau: f64, steps: usize) -> f64 {
    let n = 32;
    let u_lat = 0.01;
    let units = Units::lattice(tau, u_lat).unwrap();
    let mut fluid = Fluid::<R>::new(FluidConfig {
        size: [n, n, 4],
        units,
        collision: Collision::BGK,
        faces: [Boundary::Periodic; 6],
        body_force: [0.0; 3],
        mach_limit: 0.5,
    })
    .unwrap();
    let k = 2.0 * std::f64::consts::PI / n as f64;
    fluid.initialise(|[_, y, _]| [(k * y as f64).sin(), 0.0, 0.0]);
    let amplitude = |f: &Fluid<R>| -> f64 {
        let mut s = 0.0;
        for y in 0..n {
            for x in 0..n {
                s += f.moments([x, y, 1]).velocity[0] * (k * y as f64).sin();
            }
        }
        2.0 * s / (n * n) as f64
    };
    let a0 = amplitude(&fluid);
    for _ in 0..steps {
        fluid.step().unwrap();
    }
    let a1 = amplitude(&fluid);
    let nu = -(a1 / a0).ln() / (k * k * steps as f64);
    nu / units.lattice_viscosity()
}

#[test]
fn shear_wave_decays_at_the_bgk_viscosity() {
    // τ = 1: the equilibrium start carries no transient, the decay is exact to O(k²)
    let r64 = viscosity_ratio::<f64>(1.0, 300);
    assert!((r64 - 1.0).abs() < 2e-3, "f64: ν ratio {r64}");
    let r32 = viscosity_ratio::<f32>(1.0, 300);
    assert!((r32 - 1.0).abs() < 5e-3, "f32: ν ratio {r32}");
}
