//! The hydrodynamic thickness of the immersed boundary: Poiseuille flow between two planes of
//! markers extrapolates to zero velocity `IB_WALL_OFFSET` cells inside the channel, the value
//! by which the validation cases retract their markers.

use lbm::cases::IB_WALL_OFFSET;
use lbm::{Boundary, Collision, Fluid, FluidConfig, ImmersedBoundary, Markers, Units};

/// Zeros of the least-squares parabola through the channel's core, relative to the planes.
fn wall_offset(tau: f64, mdf: usize) -> (f64, f64) {
    let u_lat = 0.01;
    let units = Units::lattice(tau, u_lat).unwrap();
    let (nx, ny, nz) = (2usize, 32usize, 2usize);
    let (y0, y1) = (4.3, 24.3);
    let mut fluid = Fluid::<f64>::new(FluidConfig {
        size: [nx, ny, nz],
        units,
        collision: Collision::BGK,
        faces: [Boundary::Periodic; 6],
        body_force: [1000.0 * 1e-4, 0.0, 0.0],
        mach_limit: 0.5,
    })
    .unwrap();
    let mut planes = Markers::default();
    for y in [y0, y1] {
        for i in 0..nx {
            for k in 0..nz {
                planes.positions.push([i as f64 + 0.25, y, k as f64 + 0.25]);
                planes.velocities.push([0.0; 3]);
                planes.areas.push(1.0);
            }
        }
    }
    let mut ib = ImmersedBoundary::new(mdf, 2.0).unwrap();
    let steps = (4.0 * (y1 - y0) * (y1 - y0) / units.lattice_viscosity()) as usize;
    for _ in 0..steps {
        ib.apply(&mut fluid, &planes, [0.0; 3]).unwrap();
        fluid.step().unwrap();
    }
    // fit u = c0 + c1 y + c2 y² away from the kernel's reach (2 cells)
    let mut m = [[0.0f64; 4]; 3];
    for j in 0..ny {
        let y = j as f64;
        if y > y0 + 2.5 && y < y1 - 2.5 {
            let u = fluid.moments([0, j, 0]).velocity[0];
            let v = [1.0, y, y * y];
            for r in 0..3 {
                for c in 0..3 {
                    m[r][c] += v[r] * v[c];
                }
                m[r][3] += v[r] * u;
            }
        }
    }
    for i in 0..3 {
        let p = m[i][i];
        for c in 0..4 {
            m[i][c] /= p;
        }
        for r in 0..3 {
            if r != i {
                let q = m[r][i];
                for c in 0..4 {
                    m[r][c] -= q * m[i][c];
                }
            }
        }
    }
    let (c0, c1, c2) = (m[0][3], m[1][3], m[2][3]);
    let disc = (c1 * c1 - 4.0 * c2 * c0).sqrt();
    let (a, b) = ((-c1 + disc) / (2.0 * c2), (-c1 - disc) / (2.0 * c2));
    (a.min(b) - y0, y1 - a.max(b))
}

#[test]
fn marker_planes_act_as_walls_offset_into_the_fluid() {
    for (tau, mdf) in [(0.65, 3), (0.6, 1)] {
        let (lower, upper) = wall_offset(tau, mdf);
        for off in [lower, upper] {
            assert!(
                (off - IB_WALL_OFFSET).abs() < 0.04,
                "tau {tau}, {mdf} passes: offset {off:.3}"
            );
        }
    }
}
