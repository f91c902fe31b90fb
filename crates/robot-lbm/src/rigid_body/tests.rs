//! Unit tests of the coupled rigid body.

use super::*;
use lbm::fluid::Boundary;
use lbm::{Collision, FluidConfig, PhysicalParams, Units};

/// A closed box of still water, Δx = 0.05 m, TRT + LES.
fn still_box(size: [usize; 3], max_velocity: f64) -> Fluid<f32> {
    let units = Units::new(PhysicalParams {
        viscosity: 1e-6,
        density: 1000.0,
        dx: 0.05,
        max_velocity,
        max_lattice_velocity: 0.1,
    })
    .unwrap();
    let mut fluid = Fluid::new(FluidConfig {
        size,
        units,
        collision: Collision::trt_les(0.16),
        faces: [Boundary::NoSlip; 6],
        body_force: [0.0; 3],
        mach_limit: 0.5,
    })
    .unwrap();
    fluid.initialise(|_| [0.0; 3]);
    fluid
}

fn sphere_body(density_ratio: f64) -> RigidBody {
    let surface = Surface::sphere(0.15, 0.05);
    let mass = density_ratio * 1000.0 * surface.volume;
    RigidBody::new(
        surface,
        Inertia {
            mass,
            yaw_inertia: 0.4 * mass * 0.0225,
        },
    )
    .unwrap()
}

#[test]
fn the_predicted_reaction_is_what_the_solver_returns() {
    let mut fluid = still_box([24, 16, 16], 0.3);
    let mut body = sphere_body(0.82);
    let mut state = BodyState {
        position: [0.6, 0.4, 0.4],
        ..Default::default()
    };
    for _ in 0..30 {
        body.step(&mut fluid, &mut state, [0.5, -0.2, 0.01])
            .unwrap();
    }
    let q = [0.05, 0.02, 0.3];
    let predicted = body.predicted_reaction(&fluid, &state, q).unwrap();
    let held = BodyState {
        velocity: q,
        ..state
    };
    let actual = body.hold(&mut fluid, &held).unwrap();
    for i in 0..3 {
        assert!(
            (predicted[i] - actual[i]).abs() < 1e-6 * actual[i].abs().max(1e-3),
            "{i}: {} vs {}",
            predicted[i],
            actual[i]
        );
    }
}

/// The cached candidate nodes give exactly the full bounding-box sum while the robot
/// moves and turns (the list is rebuilt only after half a cell of motion).
#[test]
fn cached_enclosed_nodes_give_the_full_sum() {
    let mut fluid = still_box([28, 20, 16], 0.3);
    let surface = Surface::robot(&crate::geometry::RobotDimensions::default(), 0.05);
    let mut body = RigidBody::new(
        surface,
        Inertia {
            mass: 6.7,
            yaw_inertia: 0.0603,
        },
    )
    .unwrap();
    let mut state = BodyState {
        position: [0.6, 0.45, 0.4],
        ..Default::default()
    };
    let mut rebuilds = 0;
    for _ in 0..150 {
        let before = body.candidates.pose;
        body.step(&mut fluid, &mut state, [1.5, 0.5, 0.05]).unwrap();
        rebuilds += usize::from(body.candidates.pose != before);
        let cached = sums::enclosed_sum(
            &body.surface,
            &body.ib,
            &fluid,
            &state,
            &body.candidates.nodes,
        );
        assert_eq!(cached, body.enclosed_momentum(&fluid, &state));
    }
    let box_nodes = sums::node_box(&body.surface, 0.05, fluid.size(), &state).count();
    assert!(rebuilds > 2 && rebuilds < 50, "{rebuilds} rebuilds");
    assert!(
        body.candidates.nodes.len() < box_nodes / 2,
        "{} of {box_nodes}",
        body.candidates.nodes.len()
    );
}

/// The same release with the sphere's excess given back (19.6 kg and 0.20 kg·m², what the
/// plant measures at Δx = 0.05 m) at density ratios 0.2, 0.5 and 1 in the closed box: as
/// smooth, and as much faster as the excess says.
#[test]
fn light_bodies_with_the_excess_given_back_accelerate_smoothly() {
    for ratio in [0.2, 0.5, 1.0] {
        let mut speeds = Vec::new();
        for excess in [[0.0; 3], [19.6, 19.6, 0.2]] {
            let mut fluid = still_box([40, 20, 20], 0.5);
            let mut body = sphere_body(ratio);
            body.set_carried_excess(excess);
            let mut state = BodyState {
                position: [0.5, 0.5, 0.5],
                ..Default::default()
            };
            let mut previous = 0.0;
            for i in 0..(2.0 / fluid.units().dt).round() as usize {
                body.step(&mut fluid, &mut state, [0.5, 0.0, 0.0]).unwrap();
                let u = state.velocity[0];
                assert!(
                    i <= 2 || u > 0.99 * previous,
                    "ratio {ratio}, excess {excess:?}: speed fell at step {i}: {previous} -> {u}"
                );
                previous = u;
            }
            speeds.push(previous);
        }
        // `F t / u` falls by the excess (plus the filter's lag, `M_x n Δt / t`): the
        // lattice's added mass is linear, and what is given back is exactly the excess
        let (t, dt) = (2.0, 0.01);
        let [without, with] = [speeds[0], speeds[1]].map(|u| 0.5 * t / u);
        let expected = without - 19.6 * (1.0 - CARRIED_LAG * dt / t);
        assert!(
            (with / expected - 1.0).abs() < 0.03,
            "ratio {ratio}: F t / u {with:.2} kg with the excess given back, {without:.2} \
             without"
        );
    }
}

/// Released from rest under a constant thrust at density ratios below and at one: the
/// speed rises smoothly (no step falls by more than 1 % of the speed — acoustic ripples
/// only; the unstable couplings flip sign from step to step), stays below the no-fluid bound `T t / m`, and the lighter body is the
/// faster one — at the slow (2.9 m/s) and the fast (11.5 m/s) lattice sound speed.
#[test]
fn light_bodies_accelerate_smoothly_under_thrust() {
    for max_velocity in [0.5, 2.0] {
        let mut finals = Vec::new();
        for ratio in [0.5, 0.82, 1.0] {
            let mut fluid = still_box([40, 20, 20], max_velocity);
            let mut body = sphere_body(ratio);
            let mass = body.inertia().mass;
            let thrust = 0.5;
            let mut state = BodyState {
                position: [0.5, 0.5, 0.5],
                ..Default::default()
            };
            let steps = (2.0 / fluid.units().dt).round() as usize;
            let mut previous = 0.0;
            for i in 0..steps {
                body.step(&mut fluid, &mut state, [thrust, 0.0, 0.0])
                    .unwrap();
                let u = state.velocity[0];
                if i > 2 {
                    assert!(
                        u > 0.99 * previous,
                        "ratio {ratio}: speed fell at step {i}: {previous} -> {u}"
                    );
                }
                previous = u;
            }
            let t = fluid.time();
            assert!(previous < thrust * t / mass, "{previous}");
            // the Fibonacci markers are slightly chiral: a few % of sway, a slow spin
            assert!(
                state.velocity[1].abs() < 0.05 * previous,
                "{:?}",
                state.velocity
            );
            finals.push(previous);
        }
        assert!(finals[0] > finals[1] && finals[1] > finals[2], "{finals:?}");
    }
}
