//! The run-time state accessors used by the IB-LBM plant: snapshot/restore of the populations
//! and a time-varying velocity boundary (the water current).

use lbm::{Boundary, Collision, Fluid, FluidConfig, LbmError, PhysicalParams, Units};

fn plug_channel(inlet: [f64; 3]) -> Fluid<f64> {
    let units = Units::new(PhysicalParams {
        viscosity: 5e-3,
        density: 1000.0,
        dx: 0.01,
        max_velocity: 0.2,
        max_lattice_velocity: 0.1,
    })
    .unwrap();
    Fluid::new(FluidConfig {
        size: [24, 4, 4],
        units,
        collision: Collision::TRT,
        faces: [
            Boundary::Velocity(inlet),
            Boundary::Velocity(inlet),
            Boundary::Periodic,
            Boundary::Periodic,
            Boundary::Periodic,
            Boundary::Periodic,
        ],
        body_force: [0.0; 3],
        mach_limit: 0.5,
    })
    .unwrap()
}

#[test]
fn restored_state_continues_bit_identically() {
    let mut a = plug_channel([0.05, 0.0, 0.0]);
    a.initialise(|_| [0.0; 3]);
    for _ in 0..20 {
        a.step().unwrap();
    }
    let snapshot = a.populations().to_vec();
    let steps = a.steps();
    for _ in 0..15 {
        a.step().unwrap();
    }
    let mut b = plug_channel([0.05, 0.0, 0.0]);
    b.restore(&snapshot, steps).unwrap();
    for _ in 0..15 {
        b.step().unwrap();
    }
    assert_eq!(a.steps(), b.steps());
    assert!(a.populations() == b.populations());
    assert!(matches!(
        b.restore(&snapshot[1..], 0),
        Err(LbmError::InvalidParameter(_))
    ));
}

#[test]
fn a_changed_inlet_velocity_drives_the_plug_flow_to_the_new_value() {
    let mut fluid = plug_channel([0.0; 3]);
    fluid.initialise(|_| [0.0; 3]);
    for target in [0.08, 0.03] {
        // in at one end, out at the other: the mass in the channel is conserved exactly
        fluid.set_wall_velocity(0, [target, 0.0, 0.0]).unwrap();
        fluid.set_wall_velocity(1, [target, 0.0, 0.0]).unwrap();
        // the closed channel sloshes acoustically; ~6 viscous times L²/ν damp that out
        for _ in 0..4000 {
            fluid.step().unwrap();
        }
        let u = fluid.moments([12, 2, 2]).velocity[0];
        assert!(
            (u - target).abs() < 0.01 * target,
            "plug velocity {u} for inlet {target}"
        );
    }
}

#[test]
fn wall_velocity_refuses_other_faces_and_supersonic_values() {
    let mut fluid = plug_channel([0.01, 0.0, 0.0]);
    assert!(fluid.set_wall_velocity(2, [0.01, 0.0, 0.0]).is_err());
    assert!(fluid.set_wall_velocity(7, [0.01, 0.0, 0.0]).is_err());
    // 1 m/s is lattice 0.5, Mach 0.87 > 0.5
    assert!(fluid.set_wall_velocity(0, [1.0, 0.0, 0.0]).is_err());
    assert_eq!(
        fluid.config().faces[0],
        Boundary::Velocity([0.01, 0.0, 0.0])
    );
}
