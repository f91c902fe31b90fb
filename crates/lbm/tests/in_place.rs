//! The in-place (AA-pattern) lattice: exact conservation through both step parities and the
//! boundary links, and a divergence that names its cell and stops the lattice.

use lbm::{Boundary, Collision, Divergence, Fluid, FluidConfig, LbmError, PhysicalParams, Units};

fn closed_box(faces: [Boundary; 6]) -> Fluid<f64> {
    let units = Units::new(PhysicalParams {
        viscosity: 1e-3,
        density: 1000.0,
        dx: 0.01,
        max_velocity: 0.1,
        max_lattice_velocity: 0.1,
    })
    .unwrap();
    Fluid::new(FluidConfig {
        size: [13, 9, 6],
        units,
        collision: Collision::trt_les(0.15),
        faces,
        body_force: [0.0; 3],
        mach_limit: 0.5,
    })
    .unwrap()
}

#[test]
fn mass_is_conserved_through_odd_and_even_steps_with_walls_periodic_faces_and_solids() {
    let mut fluid = closed_box([
        Boundary::NoSlip,
        Boundary::FreeSlip,
        Boundary::Periodic,
        Boundary::Periodic,
        Boundary::NoSlip,
        Boundary::NoSlip,
    ]);
    fluid.set_solid(|[x, y, z]| (5..8).contains(&x) && y < 3 && z < 4);
    fluid.initialise(|[x, y, z]| {
        let s = (x as f64 * 0.7 + y as f64 * 1.3 + z as f64).sin();
        [0.05 * s, 0.03 * s, -0.02 * s]
    });
    let initial = fluid.lattice_mass();
    let cells = (13 * 9 * 6 - 3 * 3 * 4) as f64;
    assert!((initial - cells).abs() < 1e-9 * cells, "mass {initial}");
    for step in 1..=9 {
        fluid.step().unwrap();
        let mass = fluid.lattice_mass();
        assert!(
            (mass - initial).abs() < 1e-11 * cells,
            "step {step}: mass {mass} vs {initial}"
        );
    }
}

#[test]
fn a_divergence_names_its_cell_and_stops_the_lattice_until_reinitialised() {
    let mut fluid = closed_box([Boundary::NoSlip; 6]);
    // lattice speed 0.4 (Mach 0.69 > 0.5) in a 3³ block about (6, 4, 2): its centre keeps
    // that speed after streaming
    let block = |[x, y, z]: [usize; 3]| {
        (5..=7).contains(&x) && (3..=5).contains(&y) && (1..=3).contains(&z)
    };
    fluid.initialise(|cell| {
        if block(cell) {
            [0.4, 0.0, 0.0]
        } else {
            [0.0; 3]
        }
    });
    let err = fluid.step().unwrap_err();
    let LbmError::Diverged {
        step, cell, reason, ..
    } = err.clone()
    else {
        panic!("expected a divergence, got {err}");
    };
    assert_eq!(step, 1);
    assert!(block(cell), "cell {cell:?}");
    assert!(
        matches!(reason, Divergence::MachAboveLimit { .. }),
        "{reason:?}"
    );
    assert_eq!(
        fluid.step().unwrap_err(),
        err,
        "a diverged lattice refuses to step"
    );
    assert_eq!(
        fluid.fields().unwrap_err(),
        err,
        "nor does it hand out its fields"
    );
    fluid.initialise(|_| [0.0; 3]);
    fluid.step().unwrap();
    assert!(fluid.fields().is_ok());
}
