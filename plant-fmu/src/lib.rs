//! `aquafmu_plant`: the robot plant as an FMI 2.0 Co-Simulation FMU.
//!
//! The model is [`robot::surrogate::Plant`] (3-DOF horizontal rigid body, identified surrogate
//! damping with a uniform current, four propellers in an X arrangement with per-propeller
//! saturation, fixed 1 ms RK4 sub-steps inside any communication step, seeded Gaussian
//! measurement noise; optionally a first-order thrust lag, a camera latency and
//! heading-dependent damping: parameters `thruster_time_constant`, `measurement_delay`,
//! `flow_angle_damping`, 0 by default); see the `robot` crate for the equations. This crate
//! only adds:
//!
//! - [`variables`]: the variable table (`INTERFACE.md` names and value references), the one
//!   source of `modelDescription/aquafmu_plant.xml`;
//! - [`model`]: the [`fmi2::model::FmuModel`] implementation (parameters, inputs, outputs,
//!   `fidelity`, FMU state as self-contained JSON bytes);
//! - [`PlantFmu`]: the registration that the shared export layer turns into the `fmi2*` C
//!   functions of the cdylib.
//!
//! The damping table is read at instantiation from `resources/damping_table.json` inside the
//! unpacked FMU (a copy of `results/characterize/damping_table.json`, the IB-LBM
//! characterisation's; at `fidelity = 1` its grid study sets the lattice's excess drag that the
//! plant gives back).
//!
//! `fidelity = 1` is the IB-LBM plant [`robot_lbm::plant::LbmPlant`] (see [`model`]); the three
//! realism parameters apply to the surrogate only.

pub mod model;
pub mod variables;

use fmi2::{FmuDefinition, FmuModel, InstantiateContext, ModelError, ModelInfo};

/// The plant FMU's registration.
pub struct PlantFmu;

impl FmuDefinition for PlantFmu {
    fn model_info() -> ModelInfo {
        variables::model_info()
    }

    fn instantiate(context: &InstantiateContext) -> Result<Box<dyn FmuModel>, ModelError> {
        Ok(Box::new(model::PlantModel::instantiate(context)?))
    }
}

fmi2_export::export_fmu!(PlantFmu);
