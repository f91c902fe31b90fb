//! The controller model behind the FMU trait: table/implementation consistency, sampling at
//! multiples of `sample_time` whatever the communication step, a closed loop with the plant,
//! FMU state bytes, refused parameters, and the committed resource file.

use std::path::PathBuf;

use aquafmu_controller::model::{ControllerModel, DAMPING_TABLE_FILE};
use aquafmu_controller::variables::{model_info, vr};
use fmi2::{BaseType, FmuModel, InstantiateContext, RecordingLog};
use nalgebra::Vector2;
use robot::damping::DampingTable;
use robot::surrogate::{Plant, PlantConfig};

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn controller() -> ControllerModel {
    ControllerModel::instantiate(&InstantiateContext {
        instance_name: "controller".into(),
        resources: Some(crate_dir().join("resources")),
        logging_on: false,
    })
    .unwrap()
}

fn set_measurement(c: &mut ControllerModel, values: [f64; 6]) {
    for (i, v) in values.iter().enumerate() {
        c.set_real(vr::X_MEAS + i as u32, *v).unwrap();
    }
}

fn command(c: &ControllerModel) -> [f64; 3] {
    [vr::TAU_X, vr::TAU_Y, vr::TAU_N].map(|r| c.get_real(r).unwrap())
}

/// The IB-LBM characterisation's table (`results/characterize/damping_table.json`), of which
/// `resources/` holds a copy.
fn characterised_table_text() -> String {
    std::fs::read_to_string(crate_dir().join("../results/characterize/damping_table.json")).unwrap()
}

/// The table of `resources/`.
fn committed_table() -> DampingTable {
    let text =
        std::fs::read_to_string(crate_dir().join("resources").join(DAMPING_TABLE_FILE)).unwrap();
    DampingTable::from_json(&text).unwrap()
}

#[test]
fn committed_damping_table_is_the_characterised_one() {
    let committed =
        std::fs::read_to_string(crate_dir().join("resources").join(DAMPING_TABLE_FILE)).unwrap();
    assert!(
        committed == characterised_table_text(),
        "resources/{DAMPING_TABLE_FILE} is stale: copy results/characterize/damping_table.json"
    );
    assert!(
        DampingTable::from_json(&committed)
            .unwrap()
            .grid_study
            .len()
            >= 3
    );
}

#[test]
fn every_variable_is_implemented_and_starts_at_its_start_value() {
    let info = model_info();
    info.validate().unwrap();
    let c = controller();
    info.check_start_values(&c).unwrap();
    assert!(info
        .variables
        .iter()
        .all(|v| matches!(v.base_type(), BaseType::Real | BaseType::Integer)));
    assert_eq!(c.get_integer(vr::QP_STATUS).unwrap(), -1);
    // The table's still-water surge coefficients before the first sample.
    let (a, b) = committed_table().surge_at(0.0);
    assert_eq!(c.get_real(vr::DAMPING_A).unwrap(), a);
    assert_eq!(c.get_real(vr::DAMPING_B).unwrap(), b);
}

/// Commands after running to `until` with communication step `h`, constant inputs (robot at
/// rest 0.5 m from an external reference at the origin).
fn commands_with_step(h: f64, until: f64) -> Vec<(f64, [f64; 3])> {
    let mut c = controller();
    let mut log = RecordingLog::default();
    c.set_integer(vr::TRAJECTORY, 0).unwrap();
    set_measurement(&mut c, [0.5, -0.2, 0.0, 0.0, 0.0, 0.0]);
    c.exit_initialization_mode(&mut log).unwrap();
    let steps = (until / h).round() as usize;
    (0..steps)
        .map(|k| {
            c.do_step(k as f64 * h, h, &mut log).unwrap();
            ((k + 1) as f64 * h, command(&c))
        })
        .collect()
}

#[test]
fn samples_fall_on_multiples_of_the_sample_time_whatever_the_step() {
    let reference = commands_with_step(0.1, 1.2);
    // 0.1 s steps: one sample per step, each command differs from the previous one.
    assert!(reference.windows(2).all(|w| w[0].1 != w[1].1));
    // 0.025 s steps: the command changes only in steps that start on a sample (t0 = 0.1 k),
    // and equals the 0.1 s run at every common point.
    let fine = commands_with_step(0.025, 1.2);
    for (k, w) in fine.windows(2).enumerate() {
        let step_start = (k + 1) as f64 * 0.025;
        let on_sample = ((step_start / 0.1).round() * 0.1 - step_start).abs() < 1e-9;
        assert_eq!(w[0].1 != w[1].1, on_sample, "step starting at {step_start}");
    }
    for (t, tau) in &reference {
        let same = fine.iter().find(|(tf, _)| (tf - t).abs() < 1e-9).unwrap();
        assert_eq!(same.1, *tau, "t = {t}");
    }
    // 0.3 s steps (three samples per step, inputs held): the same commands at 0.3 s multiples.
    let coarse = commands_with_step(0.3, 1.2);
    for (t, tau) in &coarse {
        let same = reference
            .iter()
            .find(|(tr, _)| (tr - t).abs() < 1e-9)
            .unwrap();
        assert_eq!(same.1, *tau, "t = {t}");
    }
}

#[test]
fn closed_loop_with_the_plant_follows_the_line_against_a_cross_current() {
    let mut c = controller();
    let mut log = RecordingLog::default();
    c.set_integer(vr::MODE, 3).unwrap();
    c.set_integer(vr::TRAJECTORY, 2).unwrap();
    c.exit_initialization_mode(&mut log).unwrap();
    // the plant FMU's surrogate: the same table
    let config = PlantConfig {
        damping: committed_table(),
        ..PlantConfig::default()
    };
    let mut plant = Plant::new(config, 0.0).unwrap();
    plant.set_current(Vector2::new(0.0, 0.2));
    let mut worst: f64 = 0.0;
    for k in 0..500 {
        let t = k as f64 * 0.1;
        let m = plant.state().measurement;
        set_measurement(&mut c, [m.eta.x, m.eta.y, m.eta.z, m.nu.x, m.nu.y, m.nu.z]);
        c.do_step(t, 0.1, &mut log).unwrap();
        assert_eq!(c.get_integer(vr::QP_STATUS).unwrap(), 0, "t = {t}");
        let tau = command(&c);
        plant.set_command(tau.into());
        plant.advance(0.1).unwrap();
        let reference = control::Trajectory::Line.sample(t + 0.1).eta;
        // The reference output belongs to the communication point the step ended at.
        assert_eq!(c.get_real(vr::X_REF).unwrap(), reference.x);
        if t >= 10.0 {
            worst = worst.max((plant.state().eta - reference).xy().norm());
        }
    }
    assert!(worst < 0.01, "worst error after 10 s: {worst} m");
    // The adapted current and the observed push along +Y.
    let current = Vector2::new(
        c.get_real(vr::CURRENT_EST_X).unwrap(),
        c.get_real(vr::CURRENT_EST_Y).unwrap(),
    );
    assert!(
        (current - Vector2::new(0.0, 0.2)).norm() < 0.01,
        "{current}"
    );
    assert!(c.get_real(vr::DIST_Y).unwrap() > 0.5);
}

#[test]
fn saved_state_continues_bit_identically() {
    let mut c = controller();
    let mut log = RecordingLog::default();
    c.set_integer(vr::TRAJECTORY, 1).unwrap();
    c.exit_initialization_mode(&mut log).unwrap();
    let drive = |c: &mut ControllerModel, log: &mut RecordingLog, k: usize| {
        let t = k as f64 * 0.1;
        set_measurement(c, [-3.0 + 0.01 * t, -3.0 + 0.002 * t, 0.0, 0.05, 0.0, 0.0]);
        c.do_step(t, 0.1, log).unwrap();
        command(c)
    };
    for k in 0..30 {
        drive(&mut c, &mut log, k);
    }
    let bytes = c.save_state().unwrap();
    let first: Vec<_> = (30..50).map(|k| drive(&mut c, &mut log, k)).collect();
    let mut other = controller();
    other.load_state(&bytes).unwrap();
    let second: Vec<_> = (30..50).map(|k| drive(&mut other, &mut log, k)).collect();
    assert_eq!(first, second);
    assert!(other.load_state(b"{}").is_err());
}

#[test]
fn inconsistent_horizons_are_refused_at_initialisation() {
    let mut c = controller();
    c.set_integer(vr::HORIZON_P, 4).unwrap();
    c.set_integer(vr::HORIZON_C, 5).unwrap();
    let err = c
        .exit_initialization_mode(&mut RecordingLog::default())
        .unwrap_err();
    assert!(err.to_string().contains("horizon_c"), "{err}");
}

/// Every output of the controller, as `(value reference, value)`.
fn outputs(c: &ControllerModel) -> Vec<(u32, f64)> {
    (vr::TAU_X..=vr::CURRENT_EST_Y)
        .map(|r| (r, c.get_real(r).unwrap()))
        .collect()
}

#[test]
fn absurd_measurements_give_finite_outputs_a_warning_and_then_zero_thrust() {
    let params = control::RobotParams::default();
    for absurd in [1e30, -1e30, f64::NAN, f64::INFINITY, 1e8] {
        for channel in 0..6 {
            let mut c = controller();
            let mut log = RecordingLog::default();
            c.set_integer(vr::TRAJECTORY, 1).unwrap();
            set_measurement(&mut c, [-2.5, -3.2, 0.1, 0.0, 0.0, 0.0]);
            c.exit_initialization_mode(&mut log).unwrap();
            c.do_step(0.0, 0.5, &mut log).unwrap();
            let mut values = [-2.5, -3.2, 0.1, 0.0, 0.0, 0.0];
            values[channel] = absurd;
            set_measurement(&mut c, values);
            for k in 0..10 {
                c.do_step(0.5 + 0.1 * f64::from(k), 0.1, &mut log).unwrap();
                for (r, value) in outputs(&c) {
                    assert!(
                        value.is_finite(),
                        "{absurd} on {channel}: output {r} = {value}"
                    );
                }
                let tau = nalgebra::Vector3::from(command(&c));
                assert!(params.is_deliverable(&tau), "{absurd} on {channel}: {tau}");
                assert_eq!(c.get_integer(vr::QP_STATUS).unwrap(), 5);
            }
            // After the last plan's 5 samples the command has stepped down to zero.
            assert_eq!(command(&c), [0.0; 3], "{absurd} on {channel}");
            assert!(
                log.messages
                    .iter()
                    .any(|(_, _, m)| m.contains("implausible") && m.contains("zero thrust")),
                "{:?}",
                log.messages
            );
            // A plausible measurement again: the controller takes over where it was.
            set_measurement(&mut c, [-2.5, -3.2, 0.1, 0.0, 0.0, 0.0]);
            c.do_step(1.5, 0.1, &mut log).unwrap();
            assert_eq!(c.get_integer(vr::QP_STATUS).unwrap(), 0);
        }
    }
}

#[test]
fn a_huge_step_is_refused_at_once_naming_the_limit() {
    let mut c = controller();
    let mut log = RecordingLog::default();
    c.exit_initialization_mode(&mut log).unwrap();
    let err = c.do_step(0.0, 1e6, &mut log).unwrap_err();
    assert!(err.to_string().contains("1000 controller samples"), "{err}");
    // Nothing was run: the first sample is still to come, and a normal step works.
    assert_eq!(c.get_integer(vr::QP_STATUS).unwrap(), -1);
    c.do_step(0.0, 0.1, &mut log).unwrap();
    assert_eq!(c.get_integer(vr::QP_STATUS).unwrap(), 0);
}

/// The outputs' declared input dependencies hold for the external reference and a built-in
/// trajectory: in Initialization Mode, before the first sample and between steps, no output
/// moves with an input it does not declare.
#[test]
fn no_output_moves_with_an_input_it_does_not_declare() {
    let info = model_info();
    for trajectory in [0, 1] {
        let mut c = controller();
        c.set_integer(vr::TRAJECTORY, trajectory).unwrap();
        set_measurement(&mut c, [0.1, -0.2, 0.3, 0.05, 0.0, 0.01]);
        for (input, value) in [
            (vr::X_REF_IN, 0.5),
            (vr::Y_REF_IN, 0.4),
            (vr::PSI_REF_IN, 0.2),
        ] {
            c.set_real(input, value).unwrap();
        }
        c.setup_experiment(0.0, None, None).unwrap();
        info.check_input_dependencies(&mut c).unwrap();
        let mut log = RecordingLog::default();
        c.exit_initialization_mode(&mut log).unwrap();
        for i in 0..4 {
            info.check_input_dependencies(&mut c).unwrap();
            c.do_step(0.1 * i as f64, 0.1, &mut log).unwrap();
        }
        info.check_input_dependencies(&mut c).unwrap();
    }
}

/// Before the first sample the reference in use is the external one as set: `x_ref`
/// without its dependency on `x_ref_in` is caught.
#[test]
fn the_reference_depends_on_the_external_reference_before_the_first_sample() {
    let mut info = model_info();
    let row = info
        .variables
        .iter_mut()
        .find(|v| v.name == "x_ref")
        .unwrap();
    *row = row.clone().depends_on(&[]);
    let mut c = controller();
    c.setup_experiment(0.0, None, None).unwrap();
    c.exit_initialization_mode(&mut RecordingLog::default())
        .unwrap();
    let error = info.check_input_dependencies(&mut c).unwrap_err();
    assert!(error.to_string().starts_with("x_ref changed"), "{error}");
}

/// The modelDescription lists the true dependencies: the reference in use on the external
/// reference's matching component, every other output none.
#[test]
fn the_model_structure_lists_the_true_dependencies() {
    let xml = fmi2::model_description_xml::<aquafmu_controller::ControllerFmu>().unwrap();
    let md = fmi2::ModelDescription::from_xml(&xml).unwrap();
    let outputs = md.outputs_with_dependencies().unwrap();
    assert_eq!(outputs.len(), 14);
    for (output, dependencies) in outputs {
        let expected = match output {
            "x_ref" => vec!["x_ref_in"],
            "y_ref" => vec!["y_ref_in"],
            "psi_ref" => vec!["psi_ref_in"],
            _ => vec![],
        };
        assert_eq!(dependencies, Some(expected), "{output}");
    }
}
