//! `aquafmu_controller`: the current-resisting MPC as an FMI 2.0 Co-Simulation FMU.
//!
//! The controller is [`control::Controller`] (prediction model with the identified damping,
//! Clarabel QP over the control horizon, ESO, adaptation, reference trajectories); see the
//! `control` crate for the equations and the defaults. This crate only adds:
//!
//! - [`variables`]: the variable table (`INTERFACE.md` names and value references), the one
//!   source of `modelDescription/aquafmu_controller.xml`;
//! - [`model`]: the [`fmi2::model::FmuModel`] implementation: parameters, sampling at
//!   multiples of `sample_time` whatever the communication step, FMU state as self-contained
//!   JSON bytes (observer, fallback plan, last command, adapted current);
//! - [`ControllerFmu`]: the registration that the shared export layer turns into the `fmi2*`
//!   C functions of the cdylib.
//!
//! Timing: `fmi2DoStep(t, h)` runs every sample `t₀ + k·T` in `[t, t + h)` with the inputs set
//! at `t`, and its outputs are the command of the last of them, to be held from there on. A
//! Gauss-Seidel master that steps the controller before the plant thus applies the command of
//! the measurement at `t` over `[t, t + T]` (no extra delay); a Jacobi master adds one step.
//!
//! The damping table is read at instantiation from `resources/damping_table.json` inside the
//! unpacked FMU (a copy of `results/characterize/damping_table.json`, the plant's table).

pub mod model;
pub mod variables;

use fmi2::{FmuDefinition, FmuModel, InstantiateContext, ModelError, ModelInfo};

/// The controller FMU's registration.
pub struct ControllerFmu;

impl FmuDefinition for ControllerFmu {
    fn model_info() -> ModelInfo {
        variables::model_info()
    }

    fn instantiate(context: &InstantiateContext) -> Result<Box<dyn FmuModel>, ModelError> {
        Ok(Box::new(model::ControllerModel::instantiate(context)?))
    }
}

fmi2_export::export_fmu!(ControllerFmu);
