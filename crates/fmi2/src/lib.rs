//! The one FMI 2.0 Co-Simulation layer of aquafmu, shared by both FMUs and the master.
//!
//! ```text
//! FMU crate (plant-fmu, controller-fmu): impl FmuDefinition + FmuModel, export_fmu!(..)
//!        │
//! fmi2_export: the 34 extern "C" fmi2* functions (guards: panics, pointers, slices)
//!        │
//! fmi2::instance: state machine, value-reference/type/causality checks, logging, FMU state
//!        │
//! fmi2::model: the safe trait and the variable table ── fmi2::description: modelDescription.xml
//! ```
//!
//! - [`abi`]: the C types with the standard's names (used by the exporter and the master).
//! - [`model`]: [`model::ModelInfo`] (the variable table, the one source of truth),
//!   [`model::FmuModel`] (what a model implements), [`model::FmuDefinition`] (its factory).
//! - [`description`]: modelDescription.xml written from a table and read by the master.
//! - [`instance`]: the safe, FFI-free instance every exported function calls.
//! - [`resource`]: `fmuResourceLocation` URI parsing.

pub mod abi;
pub mod description;
pub mod instance;
pub mod model;
pub mod resource;

pub use abi::Status;
pub use description::{DescriptionError, ModelDescription};
pub use instance::{EnvironmentLogger, Instance, InstantiateRequest, Phase};
pub use model::{
    Capabilities, Causality, DefaultExperiment, FmuDefinition, FmuModel, Initial,
    InstantiateContext, LogCategory, LogSink, ModelError, ModelInfo, ModelInfoError, Registration,
    Unit, ValueReference, Variability, Variable, VariableKind,
};

/// The modelDescription.xml of an FMU definition, generated from its table.
pub fn model_description_xml<D: FmuDefinition>() -> Result<String, ModelInfoError> {
    Ok(ModelDescription::from_model_info(&D::model_info())?.to_xml())
}
