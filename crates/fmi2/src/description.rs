//! `modelDescription.xml` as serde structs, written from a [`ModelInfo`] and read back by
//! the master (quick-xml both ways, so both sides agree on one schema).
//!
//! Writing follows the standard's element order (CoSimulation, UnitDefinitions,
//! LogCategories, DefaultExperiment, ModelVariables, ModelStructure) and computes
//! `<ModelStructure>`: `Outputs` lists every output, `InitialUnknowns` every output with
//! initial approx/calculated and every calculated parameter, both as sorted 1-based indices.
//! The GUID is an FNV-1a 128-bit hash of the document written with an empty GUID.

use std::collections::HashSet;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::model::{
    BaseType, Causality, Initial, ModelInfo, ModelInfoError, ValueReference, Variability,
    VariableKind,
};

/// Value of `generationTool`.
pub const GENERATION_TOOL: &str = concat!("aquafmu-fmi2 ", env!("CARGO_PKG_VERSION"));

/// The root element `<fmiModelDescription>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "fmiModelDescription")]
pub struct ModelDescription {
    /// `fmiVersion`, must be `"2.0"`.
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    /// `modelName`.
    #[serde(rename = "@modelName")]
    pub model_name: String,
    /// `guid`.
    #[serde(rename = "@guid")]
    pub guid: String,
    /// `description`.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    /// `author`.
    #[serde(rename = "@author", default, skip_serializing_if = "Option::is_none")]
    pub author: Option<String>,
    /// `version`.
    #[serde(rename = "@version", default, skip_serializing_if = "Option::is_none")]
    pub version: Option<String>,
    /// `generationTool`.
    #[serde(
        rename = "@generationTool",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub generation_tool: Option<String>,
    /// `variableNamingConvention` (`flat` or `structured`).
    #[serde(
        rename = "@variableNamingConvention",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variable_naming_convention: Option<String>,
    /// `numberOfEventIndicators`.
    #[serde(
        rename = "@numberOfEventIndicators",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub number_of_event_indicators: Option<u32>,
    /// `<CoSimulation>`; `None` for a Model-Exchange-only FMU.
    #[serde(
        rename = "CoSimulation",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub co_simulation: Option<CoSimulation>,
    /// `<UnitDefinitions>`.
    #[serde(
        rename = "UnitDefinitions",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub unit_definitions: Option<UnitDefinitions>,
    /// `<LogCategories>`.
    #[serde(
        rename = "LogCategories",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub log_categories: Option<LogCategories>,
    /// `<DefaultExperiment>`.
    #[serde(
        rename = "DefaultExperiment",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub default_experiment: Option<DefaultExperiment>,
    /// `<ModelVariables>`.
    #[serde(rename = "ModelVariables")]
    pub model_variables: ModelVariables,
    /// `<ModelStructure>`.
    #[serde(rename = "ModelStructure")]
    pub model_structure: ModelStructure,
}

/// `<CoSimulation>` and its capability flags (absent flags read as `false`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoSimulation {
    /// `modelIdentifier`: the shared library's name without extension.
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    /// `needsExecutionTool`.
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    /// `canHandleVariableCommunicationStepSize`.
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
    /// `canInterpolateInputs`.
    #[serde(rename = "@canInterpolateInputs", default)]
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`.
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    pub max_output_derivative_order: u32,
    /// `canRunAsynchronuously` (sic, the standard's spelling).
    #[serde(rename = "@canRunAsynchronuously", default)]
    pub can_run_asynchronuously: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canNotUseMemoryManagementFunctions`.
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate`.
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
}

/// `<UnitDefinitions>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnitDefinitions {
    /// The units.
    #[serde(rename = "Unit", default)]
    pub units: Vec<UnitDefinition>,
}

/// `<Unit>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnitDefinition {
    /// `name`.
    #[serde(rename = "@name")]
    pub name: String,
    /// `<BaseUnit>`.
    #[serde(rename = "BaseUnit", default, skip_serializing_if = "Option::is_none")]
    pub base_unit: Option<BaseUnitElement>,
}

fn is_zero(value: &i32) -> bool {
    *value == 0
}
fn is_one(value: &f64) -> bool {
    *value == 1.0
}
fn is_zero_f64(value: &f64) -> bool {
    *value == 0.0
}
fn one() -> f64 {
    1.0
}

/// `<BaseUnit>`: SI exponents, factor and offset (zero exponents are omitted).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaseUnitElement {
    /// kg exponent.
    #[serde(rename = "@kg", default, skip_serializing_if = "is_zero")]
    pub kg: i32,
    /// m exponent.
    #[serde(rename = "@m", default, skip_serializing_if = "is_zero")]
    pub m: i32,
    /// s exponent.
    #[serde(rename = "@s", default, skip_serializing_if = "is_zero")]
    pub s: i32,
    /// A exponent.
    #[serde(rename = "@A", default, skip_serializing_if = "is_zero")]
    pub a: i32,
    /// K exponent.
    #[serde(rename = "@K", default, skip_serializing_if = "is_zero")]
    pub k: i32,
    /// mol exponent.
    #[serde(rename = "@mol", default, skip_serializing_if = "is_zero")]
    pub mol: i32,
    /// cd exponent.
    #[serde(rename = "@cd", default, skip_serializing_if = "is_zero")]
    pub cd: i32,
    /// rad exponent.
    #[serde(rename = "@rad", default, skip_serializing_if = "is_zero")]
    pub rad: i32,
    /// factor.
    #[serde(rename = "@factor", default = "one", skip_serializing_if = "is_one")]
    pub factor: f64,
    /// offset.
    #[serde(rename = "@offset", default, skip_serializing_if = "is_zero_f64")]
    pub offset: f64,
}

/// `<LogCategories>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogCategories {
    /// The categories.
    #[serde(rename = "Category", default)]
    pub categories: Vec<Category>,
}

/// `<Category>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Category {
    /// `name`.
    #[serde(rename = "@name")]
    pub name: String,
    /// `description`.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
}

/// `<DefaultExperiment>`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DefaultExperiment {
    /// `startTime` in s.
    #[serde(
        rename = "@startTime",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub start_time: Option<f64>,
    /// `stopTime` in s.
    #[serde(rename = "@stopTime", default, skip_serializing_if = "Option::is_none")]
    pub stop_time: Option<f64>,
    /// `tolerance`.
    #[serde(
        rename = "@tolerance",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub tolerance: Option<f64>,
    /// `stepSize` in s.
    #[serde(rename = "@stepSize", default, skip_serializing_if = "Option::is_none")]
    pub step_size: Option<f64>,
}

/// `<ModelVariables>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelVariables {
    /// The variables; `<ModelStructure>` indices are 1-based positions in this list.
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

/// `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScalarVariable {
    /// `name`.
    #[serde(rename = "@name")]
    pub name: String,
    /// `valueReference`.
    #[serde(rename = "@valueReference")]
    pub value_reference: ValueReference,
    /// `description`.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    /// `causality` (default `local`).
    #[serde(rename = "@causality", default)]
    pub causality: Causality,
    /// `variability` (default `continuous`).
    #[serde(rename = "@variability", default)]
    pub variability: Variability,
    /// `initial` (absent: the standard's default for causality/variability).
    #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Initial>,
    /// The type element (`<Real>`, `<Integer>`, `<Boolean>`, `<String>`, `<Enumeration>`).
    #[serde(rename = "$value")]
    pub kind: ScalarKind,
}

impl ScalarVariable {
    /// The base type the C API uses for this variable (enumerations are integers).
    pub fn base_type(&self) -> BaseType {
        match self.kind {
            ScalarKind::Real(_) => BaseType::Real,
            ScalarKind::Integer(_) | ScalarKind::Enumeration(_) => BaseType::Integer,
            ScalarKind::Boolean(_) => BaseType::Boolean,
            ScalarKind::String(_) => BaseType::String,
        }
    }

    /// `initial` after applying the standard's default.
    pub fn effective_initial(&self) -> Option<Initial> {
        self.initial.or_else(|| {
            crate::model::allowed_initials(self.causality, self.variability)
                .and_then(|a| a.first().copied())
        })
    }
}

/// The type element of a `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ScalarKind {
    /// `<Real>`.
    Real(RealType),
    /// `<Integer>`.
    Integer(IntegerType),
    /// `<Boolean>`.
    Boolean(BooleanType),
    /// `<String>`.
    String(StringType),
    /// `<Enumeration>` (read only; accessed as Integer).
    Enumeration(IntegerType),
}

/// Attributes of `<Real>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RealType {
    /// `unit`.
    #[serde(rename = "@unit", default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// `min`.
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// `max`.
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// `start`.
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
}

/// Attributes of `<Integer>` (and `<Enumeration>`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct IntegerType {
    /// `min`.
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<i32>,
    /// `max`.
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<i32>,
    /// `start`.
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<i32>,
}

/// Attributes of `<Boolean>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct BooleanType {
    /// `start`.
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<bool>,
}

/// Attributes of `<String>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StringType {
    /// `start`.
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

/// `<ModelStructure>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelStructure {
    /// `<Outputs>`: every output, by 1-based index.
    #[serde(rename = "Outputs", default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Unknowns>,
    /// `<Derivatives>` (Model Exchange; read only).
    #[serde(
        rename = "Derivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivatives: Option<Unknowns>,
    /// `<InitialUnknowns>`.
    #[serde(
        rename = "InitialUnknowns",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub initial_unknowns: Option<Unknowns>,
}

/// A list of `<Unknown>` elements.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Unknowns {
    /// The unknowns.
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

/// `<Unknown index="..">`; without `dependencies` it depends on all knowns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unknown {
    /// 1-based index into `<ModelVariables>`.
    #[serde(rename = "@index")]
    pub index: usize,
    /// Space-separated 1-based indices it depends on.
    #[serde(
        rename = "@dependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies: Option<String>,
}

/// Why a modelDescription could not be read or written.
#[derive(Debug, Clone, PartialEq)]
pub enum DescriptionError {
    /// Not well-formed, or a required attribute/element is missing or malformed (the message
    /// names it, e.g. ``missing field `@guid` ``).
    Xml(String),
    /// Well-formed but violating the standard; names the element or attribute.
    Invalid(String),
    /// The Rust table is inconsistent (only when writing).
    Table(ModelInfoError),
}

impl fmt::Display for DescriptionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DescriptionError::Xml(message) => write!(f, "modelDescription.xml: {message}"),
            DescriptionError::Invalid(message) => {
                write!(f, "modelDescription.xml is invalid: {message}")
            }
            DescriptionError::Table(error) => write!(f, "variable table: {error}"),
        }
    }
}

impl std::error::Error for DescriptionError {}

impl From<ModelInfoError> for DescriptionError {
    fn from(error: ModelInfoError) -> Self {
        DescriptionError::Table(error)
    }
}

/// FNV-1a, 128 bit (offset basis and prime from the FNV specification): deterministic across
/// Rust versions and platforms, unlike `std`'s hasher.
fn fnv1a_128(bytes: &[u8]) -> u128 {
    const OFFSET_BASIS: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013B;
    bytes.iter().fold(OFFSET_BASIS, |hash, &byte| {
        (hash ^ u128::from(byte)).wrapping_mul(PRIME)
    })
}

fn guid_from_hash(hash: u128) -> String {
    let hex = format!("{hash:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

impl ModelDescription {
    /// The description of a (validated) variable table, with its GUID.
    pub fn from_model_info(info: &ModelInfo) -> Result<Self, ModelInfoError> {
        info.validate()?;
        let model_variables = ModelVariables {
            variables: info
                .variables
                .iter()
                .map(|v| ScalarVariable {
                    name: v.name.clone(),
                    value_reference: v.value_reference,
                    description: (!v.description.is_empty()).then(|| v.description.clone()),
                    causality: v.causality,
                    variability: v.variability,
                    initial: v.effective_initial().filter(|_| {
                        v.causality != Causality::Input && v.causality != Causality::Independent
                    }),
                    kind: match &v.kind {
                        VariableKind::Real {
                            unit,
                            start,
                            min,
                            max,
                        } => ScalarKind::Real(RealType {
                            unit: unit.clone(),
                            min: *min,
                            max: *max,
                            start: *start,
                        }),
                        VariableKind::Integer { start, min, max } => {
                            ScalarKind::Integer(IntegerType {
                                min: *min,
                                max: *max,
                                start: *start,
                            })
                        }
                        VariableKind::Boolean { start } => {
                            ScalarKind::Boolean(BooleanType { start: *start })
                        }
                        VariableKind::String { start } => ScalarKind::String(StringType {
                            start: start.clone(),
                        }),
                    },
                })
                .collect(),
        };
        let model_structure = model_structure(&model_variables.variables);
        let experiment = info.default_experiment;
        let has_experiment = experiment.start_time.is_some()
            || experiment.stop_time.is_some()
            || experiment.tolerance.is_some()
            || experiment.step_size.is_some();
        let mut description = ModelDescription {
            fmi_version: "2.0".to_owned(),
            model_name: info.model_name.clone(),
            guid: String::new(),
            description: (!info.description.is_empty()).then(|| info.description.clone()),
            author: (!info.author.is_empty()).then(|| info.author.clone()),
            version: (!info.version.is_empty()).then(|| info.version.clone()),
            generation_tool: Some(GENERATION_TOOL.to_owned()),
            variable_naming_convention: Some("flat".to_owned()),
            number_of_event_indicators: Some(0),
            co_simulation: Some(CoSimulation {
                model_identifier: info.model_identifier.clone(),
                needs_execution_tool: false,
                can_handle_variable_communication_step_size: info
                    .capabilities
                    .can_handle_variable_communication_step_size,
                can_interpolate_inputs: false,
                max_output_derivative_order: 0,
                can_run_asynchronuously: false,
                can_be_instantiated_only_once_per_process: false,
                can_not_use_memory_management_functions: true,
                can_get_and_set_fmu_state: info.capabilities.can_get_and_set_fmu_state,
                can_serialize_fmu_state: info.capabilities.can_serialize_fmu_state,
                provides_directional_derivative: false,
            }),
            unit_definitions: (!info.units.is_empty()).then(|| UnitDefinitions {
                units: info
                    .units
                    .iter()
                    .map(|u| UnitDefinition {
                        name: u.name.clone(),
                        base_unit: Some(BaseUnitElement {
                            kg: u.base.kg,
                            m: u.base.m,
                            s: u.base.s,
                            a: u.base.a,
                            k: u.base.k,
                            mol: u.base.mol,
                            cd: u.base.cd,
                            rad: u.base.rad,
                            factor: u.factor,
                            offset: u.offset,
                        }),
                    })
                    .collect(),
            }),
            log_categories: Some(LogCategories {
                categories: info
                    .all_log_categories()
                    .into_iter()
                    .map(|c| Category {
                        name: c.name,
                        description: (!c.description.is_empty()).then_some(c.description),
                    })
                    .collect(),
            }),
            default_experiment: has_experiment.then_some(DefaultExperiment {
                start_time: experiment.start_time,
                stop_time: experiment.stop_time,
                tolerance: experiment.tolerance,
                step_size: experiment.step_size,
            }),
            model_variables,
            model_structure,
        };
        let unguided = description.write_xml();
        description.guid = guid_from_hash(fnv1a_128(unguided.as_bytes()));
        Ok(description)
    }

    /// The XML document (UTF-8, two-space indentation).
    pub fn to_xml(&self) -> String {
        self.write_xml()
    }

    fn write_xml(&self) -> String {
        let mut body = String::new();
        let mut serializer =
            quick_xml::se::Serializer::with_root(&mut body, Some("fmiModelDescription"))
                .expect("the root tag is a valid XML name");
        serializer.indent(' ', 2);
        // Serialising these plain structs into a String cannot fail: all names are valid XML
        // names and no field is a map or a non-string key.
        self.serialize(serializer)
            .expect("model description serialises");
        format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n")
    }

    /// Parses and checks a modelDescription.xml (what the master does with an unpacked FMU).
    pub fn from_xml(xml: &str) -> Result<Self, DescriptionError> {
        let description: ModelDescription =
            quick_xml::de::from_str(xml).map_err(|e| DescriptionError::Xml(e.to_string()))?;
        description.check()?;
        Ok(description)
    }

    /// The standard's rules an importer relies on: version 2.0, a non-empty GUID, unique
    /// names, value references unique per base type, legal causality/variability/initial,
    /// and a `<ModelStructure>` that lists exactly the outputs and initial unknowns.
    pub fn check(&self) -> Result<(), DescriptionError> {
        let invalid = |message: String| Err(DescriptionError::Invalid(message));
        if self.fmi_version != "2.0" {
            return invalid(format!(
                "fmiVersion is {:?}, expected \"2.0\"",
                self.fmi_version
            ));
        }
        if self.guid.is_empty() {
            return invalid("guid is empty".to_owned());
        }
        if let Some(cs) = &self.co_simulation {
            if cs.model_identifier.is_empty() {
                return invalid("CoSimulation/@modelIdentifier is empty".to_owned());
            }
        }
        let mut names = HashSet::new();
        let mut references = HashSet::new();
        for (position, variable) in self.model_variables.variables.iter().enumerate() {
            let at = format!("ScalarVariable #{} ({:?})", position + 1, variable.name);
            if !names.insert(variable.name.as_str()) {
                return invalid(format!("{at}: duplicate name"));
            }
            if !references.insert((variable.base_type(), variable.value_reference)) {
                return invalid(format!(
                    "{at}: valueReference {} already used by another {} variable",
                    variable.value_reference,
                    variable.base_type()
                ));
            }
            let Some(allowed) =
                crate::model::allowed_initials(variable.causality, variable.variability)
            else {
                return invalid(format!(
                    "{at}: causality {} with variability {} is illegal",
                    variable.causality.as_str(),
                    variable.variability.as_str()
                ));
            };
            if let Some(initial) = variable.initial {
                if !allowed.contains(&initial) {
                    return invalid(format!(
                        "{at}: initial {} is illegal here",
                        initial.as_str()
                    ));
                }
            }
        }
        let expected = model_structure(&self.model_variables.variables);
        let indices = |u: &Option<Unknowns>| {
            u.as_ref()
                .map(|u| u.unknowns.iter().map(|k| k.index).collect::<Vec<_>>())
                .unwrap_or_default()
        };
        if indices(&self.model_structure.outputs) != indices(&expected.outputs) {
            return invalid(
                "ModelStructure/Outputs does not list exactly the outputs in order".to_owned(),
            );
        }
        let mut initial_unknowns = indices(&self.model_structure.initial_unknowns);
        initial_unknowns.sort_unstable();
        if initial_unknowns != indices(&expected.initial_unknowns) {
            return invalid("ModelStructure/InitialUnknowns does not list exactly the outputs with initial approx/calculated and the calculated parameters".to_owned());
        }
        Ok(())
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.model_variables
            .variables
            .iter()
            .find(|v| v.name == name)
    }

    /// `CoSimulation/@modelIdentifier`, or an error naming the missing element.
    pub fn co_simulation_identifier(&self) -> Result<&str, DescriptionError> {
        self.co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.as_str())
            .ok_or_else(|| {
                DescriptionError::Invalid(
                    "no <CoSimulation> element: not a Co-Simulation FMU".to_owned(),
                )
            })
    }
}

/// `<ModelStructure>` of a variable list: Outputs = every output; InitialUnknowns = outputs
/// with initial approx/calculated plus calculated parameters; both in ascending index order.
fn model_structure(variables: &[ScalarVariable]) -> ModelStructure {
    let unknowns = |keep: &dyn Fn(&ScalarVariable) -> bool| {
        let unknowns: Vec<Unknown> = variables
            .iter()
            .enumerate()
            .filter(|(_, v)| keep(v))
            .map(|(i, _)| Unknown {
                index: i + 1,
                dependencies: None,
            })
            .collect();
        (!unknowns.is_empty()).then_some(Unknowns { unknowns })
    };
    ModelStructure {
        outputs: unknowns(&|v| v.causality == Causality::Output),
        derivatives: None,
        initial_unknowns: unknowns(&|v| {
            (v.causality == Causality::Output
                && matches!(
                    v.effective_initial(),
                    Some(Initial::Approx | Initial::Calculated)
                ))
                || v.causality == Causality::CalculatedParameter
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{
        Capabilities, DefaultExperiment as Experiment, LogCategory, Unit, Variable,
    };

    fn table() -> ModelInfo {
        let variables = vec![
            Variable::real_parameter("mass", 1, "body mass", "kg", 6.7)
                .with_real_range(0.0, f64::INFINITY),
            Variable::real_input("force", 2, "applied force", "N", 0.0),
            Variable::real_output("speed", 3, "speed", "m/s"),
            Variable::real_output("distance", 4, "distance with exact start", "m")
                .with_initial(Initial::Exact)
                .with_real_start(0.5),
            Variable {
                causality: Causality::CalculatedParameter,
                kind: VariableKind::Real {
                    unit: Some("s".to_owned()),
                    start: None,
                    min: None,
                    max: None,
                },
                ..Variable::real_parameter("time_constant", 5, "derived", "s", 0.0)
            },
            Variable::integer_parameter("seed", 1, "noise seed", 7),
            Variable::boolean_output("saturated", 1, "a propeller is at its limit"),
            Variable::string_parameter("label", 1, "free text with <xml> & \"quotes\"", "a&b"),
        ];
        ModelInfo {
            model_name: "Test model".to_owned(),
            model_identifier: "test_model".to_owned(),
            description: "A model for tests".to_owned(),
            version: "1.0".to_owned(),
            author: "aquafmu".to_owned(),
            units: Unit::si_units_of(&variables).unwrap(),
            log_categories: vec![LogCategory::new("logEvents", "Events")],
            default_experiment: Experiment {
                start_time: Some(0.0),
                stop_time: Some(10.0),
                tolerance: None,
                step_size: Some(0.01),
            },
            capabilities: Capabilities {
                can_handle_variable_communication_step_size: true,
                can_get_and_set_fmu_state: true,
                can_serialize_fmu_state: true,
            },
            variables,
        }
    }

    #[test]
    fn written_description_reads_back_identically() {
        let description = ModelDescription::from_model_info(&table()).unwrap();
        let xml = description.to_xml();
        let read = ModelDescription::from_xml(&xml).unwrap();
        assert_eq!(read, description);
        assert_eq!(
            read.variable("mass").unwrap().kind,
            ScalarKind::Real(RealType {
                unit: Some("kg".into()),
                min: Some(0.0),
                max: None,
                start: Some(6.7)
            })
        );
        assert_eq!(
            read.variable("label").unwrap().kind,
            ScalarKind::String(StringType {
                start: Some("a&b".into())
            })
        );
    }

    proptest::proptest! {
        #[test]
        fn any_start_value_survives_write_and_read(real in proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO, integer: i32, flag: bool, text in "[ -~\u{e9}\u{3c0}]{0,20}") {
            let mut info = table();
            info.variables[0] = Variable::real_parameter("mass", 1, "body mass", "kg", real);
            info.variables[5] = Variable::integer_parameter("seed", 1, "noise seed", integer);
            info.variables[6] = Variable::boolean_parameter("saturated", 1, "flag", flag);
            info.variables[7] = Variable::string_parameter("label", 1, "text", &text);
            let description = ModelDescription::from_model_info(&info).unwrap();
            let read = ModelDescription::from_xml(&description.to_xml()).unwrap();
            let ScalarKind::Real(mass) = &read.variable("mass").unwrap().kind else { panic!("mass is Real") };
            proptest::prop_assert_eq!(mass.start.map(f64::to_bits), Some(real.to_bits()));
            proptest::prop_assert_eq!(read, description);
        }
    }

    #[test]
    fn elements_come_in_the_standards_order() {
        let xml = ModelDescription::from_model_info(&table())
            .unwrap()
            .to_xml();
        let order = [
            "<CoSimulation",
            "<UnitDefinitions",
            "<LogCategories",
            "<DefaultExperiment",
            "<ModelVariables",
            "<ModelStructure",
        ];
        let positions: Vec<usize> = order
            .iter()
            .map(|tag| xml.find(tag).unwrap_or_else(|| panic!("{tag} missing")))
            .collect();
        assert!(positions.windows(2).all(|w| w[0] < w[1]), "{xml}");
        assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription"));
        assert!(xml.contains("canNotUseMemoryManagementFunctions=\"true\""));
        assert!(xml.contains("<Unit name=\"N\">"));
        assert!(
            xml.contains("<BaseUnit kg=\"1\" m=\"1\" s=\"-2\"/>"),
            "{xml}"
        );
    }

    #[test]
    fn model_structure_lists_outputs_and_initial_unknowns() {
        let description = ModelDescription::from_model_info(&table()).unwrap();
        let indices = |u: &Option<Unknowns>| {
            u.as_ref()
                .unwrap()
                .unknowns
                .iter()
                .map(|k| k.index)
                .collect::<Vec<_>>()
        };
        // outputs: speed (3), distance (4), saturated (7)
        assert_eq!(indices(&description.model_structure.outputs), vec![3, 4, 7]);
        // initial unknowns: speed (calculated), calculated parameter time_constant (5), saturated
        // (calculated); not distance (exact)
        assert_eq!(
            indices(&description.model_structure.initial_unknowns),
            vec![3, 5, 7]
        );
    }

    #[test]
    fn guid_is_deterministic_and_tracks_the_interface() {
        let first = table().guid().unwrap();
        assert_eq!(first, table().guid().unwrap());
        assert_eq!(first.len(), 38);
        assert!(first.starts_with('{') && first.ends_with('}'));
        let mut changed = table();
        changed.variables[1].value_reference = 20;
        assert_ne!(changed.guid().unwrap(), first);
    }

    #[test]
    fn fnv_matches_the_published_test_vector() {
        // FNV-1a 128 of "" is the offset basis; of "a" from the FNV reference tables.
        assert_eq!(fnv1a_128(b""), 0x6c62272e07bb014262b821756295c58d);
        assert_eq!(fnv1a_128(b"a"), 0xd228cb696f1a8caf78912b704e4a8964);
    }

    #[test]
    fn reading_names_the_missing_attribute() {
        let xml = ModelDescription::from_model_info(&table())
            .unwrap()
            .to_xml();
        let without_guid = xml.replacen(" guid=\"", " nothing=\"", 1);
        let error = ModelDescription::from_xml(&without_guid).unwrap_err();
        assert!(error.to_string().contains("guid"), "{error}");
        let bad_vr = xml.replacen("valueReference=\"1\"", "valueReference=\"one\"", 1);
        assert!(matches!(
            ModelDescription::from_xml(&bad_vr),
            Err(DescriptionError::Xml(_))
        ));
        let wrong_version = xml.replacen("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"", 1);
        assert!(ModelDescription::from_xml(&wrong_version)
            .unwrap_err()
            .to_string()
            .contains("fmiVersion"));
    }

    #[test]
    fn reading_rejects_a_wrong_model_structure() {
        let mut description = ModelDescription::from_model_info(&table()).unwrap();
        description
            .model_structure
            .outputs
            .as_mut()
            .unwrap()
            .unknowns
            .pop();
        let error = ModelDescription::from_xml(&description.to_xml()).unwrap_err();
        assert!(error.to_string().contains("Outputs"), "{error}");
    }

    #[test]
    fn reading_accepts_defaults_and_foreign_elements() {
        let xml = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{x}">
  <CoSimulation modelIdentifier="m"><SourceFiles><File name="a.c"/></SourceFiles></CoSimulation>
  <TypeDefinitions><SimpleType name="T"><Real/></SimpleType></TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="a" valueReference="0"><Real/></ScalarVariable>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="3" dependencies=""/></Outputs><InitialUnknowns><Unknown index="3"/></InitialUnknowns></ModelStructure>
</fmiModelDescription>"#;
        let description = ModelDescription::from_xml(xml).unwrap();
        let a = description.variable("a").unwrap();
        assert_eq!(
            (a.causality, a.variability, a.effective_initial()),
            (
                Causality::Local,
                Variability::Continuous,
                Some(Initial::Calculated)
            )
        );
        assert_eq!(
            description.variable("k").unwrap().kind,
            ScalarKind::Integer(IntegerType {
                start: Some(3),
                ..Default::default()
            })
        );
        assert_eq!(description.co_simulation_identifier().unwrap(), "m");
        assert!(!description.co_simulation.unwrap().can_get_and_set_fmu_state);
    }

    #[test]
    fn illegal_tables_are_refused() {
        let mut info = table();
        info.variables[1].causality = Causality::Parameter;
        info.variables[1].variability = Variability::Continuous;
        assert!(matches!(
            ModelDescription::from_model_info(&info),
            Err(ModelInfoError::IllegalCombination { .. })
        ));

        let mut info = table();
        info.variables[2] = info.variables[2].clone().with_real_start(1.0);
        assert_eq!(
            ModelDescription::from_model_info(&info),
            Err(ModelInfoError::ForbiddenStart("speed".into()))
        );

        let mut info = table();
        info.variables[5].value_reference = 1;
        assert!(
            info.validate().is_ok(),
            "value references are unique per base type only"
        );
        info.variables[1].value_reference = 1;
        assert!(matches!(
            info.validate(),
            Err(ModelInfoError::DuplicateValueReference { .. })
        ));

        let mut info = table();
        info.units.clear();
        assert!(matches!(
            info.validate(),
            Err(ModelInfoError::UndeclaredUnit { .. })
        ));

        let mut info = table();
        info.variables[0] = info.variables[0].clone().with_real_range(7.0, 8.0);
        assert_eq!(
            info.validate(),
            Err(ModelInfoError::BadRange("mass".into()))
        );
    }
}
