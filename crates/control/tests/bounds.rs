//! Acceptance: the command and its increment stay within Eq. 29-30 at every sample, whatever
//! the references and states (random jumps included), in every mode, and are never NaN.

use control::{Controller, ControllerConfig, Measurement, Mode, ReferenceSource, RobotParams};
use nalgebra::Vector3;
use proptest::prelude::*;
use robot::damping::DampingTable;

fn sample() -> impl Strategy<Value = (Vector3<f64>, Vector3<f64>, Vector3<f64>)> {
    let pose =
        (-5.0..5.0f64, -5.0..5.0f64, -3.2..3.2f64).prop_map(|(x, y, p)| Vector3::new(x, y, p));
    let velocity =
        (-0.5..0.5f64, -0.5..0.5f64, -1.0..1.0f64).prop_map(|(u, v, r)| Vector3::new(u, v, r));
    (pose.clone(), velocity, pose)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn command_and_increment_stay_within_bounds(
        mode in 0..4i32,
        thrust_max in 0.3..3.0f64,
        samples in proptest::collection::vec(sample(), 12),
    ) {
        let config = ControllerConfig::default();
        let params = RobotParams { thrust_max, ..RobotParams::default() };
        let mut controller = Controller::new(
            config,
            params,
            DampingTable::paper(),
            Mode::from_code(mode).unwrap(),
            ReferenceSource::External,
        )
        .unwrap();
        let limit = Vector3::new(1.0, 1.0, params.yaw_scale()) * config.increment_max;
        let mut previous = Vector3::zeros();
        for (k, (eta, nu, reference)) in samples.iter().enumerate() {
            let out = controller.step(k as f64 * config.sample_time, &Measurement { eta: *eta, nu: *nu }, reference);
            prop_assert!(out.tau.iter().all(|v| v.is_finite()));
            prop_assert!(params.is_deliverable(&out.tau), "tau {} norm {} > {}", out.tau, params.thrust_norm(&out.tau), params.thrust_bound());
            let increment = out.tau - previous;
            for i in 0..3 {
                prop_assert!(increment[i].abs() <= limit[i], "increment {increment} at sample {k}");
            }
            previous = out.tau;
        }
    }
}

#[test]
fn non_finite_measurements_keep_a_finite_bounded_command() {
    let params = RobotParams::default();
    let mut controller = Controller::new(
        ControllerConfig::default(),
        params,
        DampingTable::paper(),
        Mode::AmpcEso,
        ReferenceSource::External,
    )
    .unwrap();
    let at_rest = Measurement {
        eta: Vector3::zeros(),
        nu: Vector3::zeros(),
    };
    let out = controller.step(0.0, &at_rest, &Vector3::new(1.0, 0.0, 0.0));
    assert_eq!(out.qp_status.code(), 0);
    let broken = Measurement {
        eta: Vector3::new(f64::NAN, 0.0, 0.0),
        nu: Vector3::zeros(),
    };
    let after = controller.step(0.1, &broken, &Vector3::new(1.0, 0.0, 0.0));
    assert_eq!(after.qp_status.code(), 5);
    assert!(after.tau.iter().all(|v| v.is_finite()) && params.is_deliverable(&after.tau));
    // It follows the rest of the previous plan: the command keeps moving towards +X.
    assert!(after.tau.x > out.tau.x, "{} then {}", out.tau, after.tau);
}
