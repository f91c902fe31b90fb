//! What a model implements: its static variable table ([`ModelInfo`]) and the safe
//! [`FmuModel`] trait, plus the [`FmuDefinition`] factory that an FMU crate registers.
//!
//! A model never sees an illegal call: the instance layer ([`crate::instance`]) checks the
//! calling sequence, value references, base types, causality/variability rules, finiteness and
//! `min`/`max` of every value before the model is called. A model only answers for value
//! references that its table declares with the matching base type.

use std::collections::HashMap;
use std::fmt;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::abi::Status;

/// An FMI value reference (`fmi2ValueReference`), unique per base type within one FMU.
pub type ValueReference = u32;

/// `causality` of a variable (FMI 2.0 section 2.2.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    /// Independent parameter, set by the environment before initialisation.
    Parameter,
    /// Parameter computed by the FMU from other parameters during initialisation.
    CalculatedParameter,
    /// Value provided from the outside.
    Input,
    /// Value the FMU provides to the outside.
    Output,
    /// Internal value, visible for inspection only.
    #[default]
    Local,
    /// The independent variable (time); at most one.
    Independent,
}

/// `variability` of a variable (FMI 2.0 section 2.2.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialisation.
    Fixed,
    /// May change at communication points (between `fmi2DoStep` calls).
    Tunable,
    /// Changes only at discrete instants.
    Discrete,
    /// May change continuously.
    #[default]
    Continuous,
}

/// `initial` of a variable: how its start value is to be interpreted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    /// The start value is used as the initial value.
    Exact,
    /// The start value is a guess that initialisation may change.
    Approx,
    /// The value is computed during initialisation; no start value.
    Calculated,
}

impl Causality {
    /// The XML spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

impl Variability {
    /// The XML spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

impl Initial {
    /// The XML spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// The `initial` values the standard allows for a causality × variability pair (FMI 2.0
/// table in section 2.2.7), the first one being the default. `None` when the pair itself is
/// illegal; an empty slice when the pair is legal but takes no `initial` (inputs, independent).
pub fn allowed_initials(
    causality: Causality,
    variability: Variability,
) -> Option<&'static [Initial]> {
    use Causality as C;
    use Initial::{Approx, Calculated, Exact};
    use Variability as V;
    match (causality, variability) {
        (C::Parameter, V::Fixed | V::Tunable) => Some(&[Exact]),
        (C::CalculatedParameter, V::Fixed | V::Tunable) => Some(&[Calculated, Approx]),
        (C::Input, V::Discrete | V::Continuous) => Some(&[]),
        (C::Output, V::Constant) => Some(&[Exact]),
        (C::Output, V::Discrete | V::Continuous) => Some(&[Calculated, Exact, Approx]),
        (C::Local, V::Constant) => Some(&[Exact]),
        (C::Local, V::Fixed | V::Tunable) => Some(&[Calculated, Approx]),
        (C::Local, V::Discrete | V::Continuous) => Some(&[Calculated, Exact, Approx]),
        (C::Independent, V::Continuous) => Some(&[]),
        _ => None,
    }
}

/// The four FMI base types the C API distinguishes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BaseType {
    /// `fmi2Real` (double).
    Real,
    /// `fmi2Integer` (int); enumerations are accessed as integers too.
    Integer,
    /// `fmi2Boolean` (int, 0 or 1).
    Boolean,
    /// `fmi2String` (const char*).
    String,
}

impl fmt::Display for BaseType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            BaseType::Real => "Real",
            BaseType::Integer => "Integer",
            BaseType::Boolean => "Boolean",
            BaseType::String => "String",
        })
    }
}

/// The type-specific part of a variable.
#[derive(Debug, Clone, PartialEq)]
pub enum VariableKind {
    /// A real number, with an SI unit name (declared in [`ModelInfo::units`]) or none.
    Real {
        /// Unit name, e.g. `"m/s"`; `None` for dimensionless values.
        unit: Option<String>,
        /// Start value.
        start: Option<f64>,
        /// Smallest legal value (checked on every set).
        min: Option<f64>,
        /// Largest legal value (checked on every set).
        max: Option<f64>,
    },
    /// An integer.
    Integer {
        /// Start value.
        start: Option<i32>,
        /// Smallest legal value (checked on every set).
        min: Option<i32>,
        /// Largest legal value (checked on every set).
        max: Option<i32>,
    },
    /// A boolean.
    Boolean {
        /// Start value.
        start: Option<bool>,
    },
    /// A string.
    String {
        /// Start value.
        start: Option<String>,
    },
}

impl VariableKind {
    /// The base type of this kind.
    pub fn base_type(&self) -> BaseType {
        match self {
            VariableKind::Real { .. } => BaseType::Real,
            VariableKind::Integer { .. } => BaseType::Integer,
            VariableKind::Boolean { .. } => BaseType::Boolean,
            VariableKind::String { .. } => BaseType::String,
        }
    }

    /// Whether a start value is given.
    pub fn has_start(&self) -> bool {
        match self {
            VariableKind::Real { start, .. } => start.is_some(),
            VariableKind::Integer { start, .. } => start.is_some(),
            VariableKind::Boolean { start } => start.is_some(),
            VariableKind::String { start } => start.is_some(),
        }
    }
}

/// One row of the variable table: becomes one `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Unique name, e.g. `tau_x`.
    pub name: String,
    /// Value reference, unique among variables of the same base type.
    pub value_reference: ValueReference,
    /// One-line meaning, shown in tools and the generated documentation.
    pub description: String,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial`; `None` means the standard's default for the causality/variability pair.
    pub initial: Option<Initial>,
    /// Type, unit, start value, range.
    pub kind: VariableKind,
}

fn unit_option(unit: &str) -> Option<String> {
    (!unit.is_empty()).then(|| unit.to_owned())
}

/// A Real variable's kind with no range; `unit` `""` means dimensionless.
fn real_kind(unit: &str, start: Option<f64>) -> VariableKind {
    VariableKind::Real {
        unit: unit_option(unit),
        start,
        min: None,
        max: None,
    }
}

/// An Integer with no range (set one with [`Variable::with_integer_range`]).
fn integer_kind(start: Option<i32>) -> VariableKind {
    VariableKind::Integer {
        start,
        min: None,
        max: None,
    }
}

impl Variable {
    fn new(
        name: &str,
        value_reference: ValueReference,
        description: &str,
        causality: Causality,
        variability: Variability,
        kind: VariableKind,
    ) -> Self {
        Variable {
            name: name.to_owned(),
            value_reference,
            description: description.to_owned(),
            causality,
            variability,
            initial: None,
            kind,
        }
    }

    /// A continuous Real input with a start value; `unit` `""` means dimensionless.
    pub fn real_input(
        name: &str,
        value_reference: ValueReference,
        description: &str,
        unit: &str,
        start: f64,
    ) -> Self {
        let kind = real_kind(unit, Some(start));
        Self::new(
            name,
            value_reference,
            description,
            Causality::Input,
            Variability::Continuous,
            kind,
        )
    }

    /// A continuous Real output computed by the model (`initial="calculated"`, no start).
    pub fn real_output(
        name: &str,
        value_reference: ValueReference,
        description: &str,
        unit: &str,
    ) -> Self {
        let kind = real_kind(unit, None);
        Self::new(
            name,
            value_reference,
            description,
            Causality::Output,
            Variability::Continuous,
            kind,
        )
    }

    /// A fixed Real parameter (`initial="exact"`); make it tunable with [`Variable::tunable`].
    pub fn real_parameter(
        name: &str,
        value_reference: ValueReference,
        description: &str,
        unit: &str,
        start: f64,
    ) -> Self {
        let kind = real_kind(unit, Some(start));
        Self::new(
            name,
            value_reference,
            description,
            Causality::Parameter,
            Variability::Fixed,
            kind,
        )
    }

    /// A discrete Integer input with a start value.
    pub fn integer_input(
        name: &str,
        value_reference: ValueReference,
        description: &str,
        start: i32,
    ) -> Self {
        let kind = integer_kind(Some(start));
        Self::new(
            name,
            value_reference,
            description,
            Causality::Input,
            Variability::Discrete,
            kind,
        )
    }

    /// A discrete Integer output computed by the model.
    pub fn integer_output(name: &str, value_reference: ValueReference, description: &str) -> Self {
        let kind = integer_kind(None);
        Self::new(
            name,
            value_reference,
            description,
            Causality::Output,
            Variability::Discrete,
            kind,
        )
    }

    /// A fixed Integer parameter.
    pub fn integer_parameter(
        name: &str,
        value_reference: ValueReference,
        description: &str,
        start: i32,
    ) -> Self {
        let kind = integer_kind(Some(start));
        Self::new(
            name,
            value_reference,
            description,
            Causality::Parameter,
            Variability::Fixed,
            kind,
        )
    }

    /// A discrete Boolean output computed by the model.
    pub fn boolean_output(name: &str, value_reference: ValueReference, description: &str) -> Self {
        Self::new(
            name,
            value_reference,
            description,
            Causality::Output,
            Variability::Discrete,
            VariableKind::Boolean { start: None },
        )
    }

    /// A fixed Boolean parameter.
    pub fn boolean_parameter(
        name: &str,
        value_reference: ValueReference,
        description: &str,
        start: bool,
    ) -> Self {
        Self::new(
            name,
            value_reference,
            description,
            Causality::Parameter,
            Variability::Fixed,
            VariableKind::Boolean { start: Some(start) },
        )
    }

    /// A fixed String parameter.
    pub fn string_parameter(
        name: &str,
        value_reference: ValueReference,
        description: &str,
        start: &str,
    ) -> Self {
        let kind = VariableKind::String {
            start: Some(start.to_owned()),
        };
        Self::new(
            name,
            value_reference,
            description,
            Causality::Parameter,
            Variability::Fixed,
            kind,
        )
    }

    /// Makes a parameter tunable: settable between steps, not only before initialisation.
    pub fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }

    /// Sets the variability explicitly (e.g. a discrete Real output).
    pub fn with_variability(mut self, variability: Variability) -> Self {
        self.variability = variability;
        self
    }

    /// Sets `initial` explicitly (e.g. an output with `initial="exact"` and a start value).
    pub fn with_initial(mut self, initial: Initial) -> Self {
        self.initial = Some(initial);
        self
    }

    /// Declares the legal range of a Real variable (either bound may be infinite for none).
    /// Has no effect on other base types.
    pub fn with_real_range(mut self, lower: f64, upper: f64) -> Self {
        if let VariableKind::Real { min, max, .. } = &mut self.kind {
            *min = lower.is_finite().then_some(lower);
            *max = upper.is_finite().then_some(upper);
        }
        self
    }

    /// Declares the legal range of an Integer variable. Has no effect on other base types.
    pub fn with_integer_range(mut self, lower: i32, upper: i32) -> Self {
        if let VariableKind::Integer { min, max, .. } = &mut self.kind {
            *min = Some(lower);
            *max = Some(upper);
        }
        self
    }

    /// Sets a start value of a Real variable (e.g. for an output with `initial="exact"`).
    pub fn with_real_start(mut self, value: f64) -> Self {
        if let VariableKind::Real { start, .. } = &mut self.kind {
            *start = Some(value);
        }
        self
    }

    /// The base type.
    pub fn base_type(&self) -> BaseType {
        self.kind.base_type()
    }

    /// `initial` after applying the standard's default; `None` for inputs and the
    /// independent variable (and for illegal causality/variability pairs).
    pub fn effective_initial(&self) -> Option<Initial> {
        self.initial.or_else(|| {
            allowed_initials(self.causality, self.variability)
                .and_then(|allowed| allowed.first().copied())
        })
    }
}

/// `Err` naming `variable` when its getter failed or `value` is not its declared `start`.
fn check_start<T: PartialEq + fmt::Display>(
    variable: &Variable,
    value: Result<T, ModelError>,
    start: Option<&T>,
) -> Result<(), ModelError> {
    let named = |reason: String| ModelError::Failed(format!("{}: {reason}", variable.name));
    let value = value.map_err(|error| named(error.to_string()))?;
    match start {
        Some(start) if *start != value => {
            Err(named(format!("{value} is not its start value {start}")))
        }
        _ => Ok(()),
    }
}

/// SI base-unit exponents of a unit (the `<BaseUnit>` element).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BaseUnit {
    /// Exponent of kilogram.
    pub kg: i32,
    /// Exponent of metre.
    pub m: i32,
    /// Exponent of second.
    pub s: i32,
    /// Exponent of ampere.
    pub a: i32,
    /// Exponent of kelvin.
    pub k: i32,
    /// Exponent of mole.
    pub mol: i32,
    /// Exponent of candela.
    pub cd: i32,
    /// Exponent of radian.
    pub rad: i32,
}

/// A unit definition: `value_in_SI = factor · value + offset` in the given base units.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    /// Name as used in the variables' `unit` attribute.
    pub name: String,
    /// Base-unit exponents.
    pub base: BaseUnit,
    /// Scale to SI (1 for SI units).
    pub factor: f64,
    /// Offset to SI (0 for SI units).
    pub offset: f64,
}

impl Unit {
    /// The SI units aquafmu uses, by name: `m`, `m/s`, `m/s2`, `rad`, `rad/s`, `rad/s2`, `N`,
    /// `N.m`, `s`, `kg`, `kg.m2`, `1/s`, `N.s/m`, `N.s2/m2`.
    pub fn si(name: &str) -> Option<Unit> {
        let b = |kg, m, s, rad| BaseUnit {
            kg,
            m,
            s,
            rad,
            ..BaseUnit::default()
        };
        let base = match name {
            "m" => b(0, 1, 0, 0),
            "m/s" => b(0, 1, -1, 0),
            "m/s2" => b(0, 1, -2, 0),
            "rad" => b(0, 0, 0, 1),
            "rad/s" => b(0, 0, -1, 1),
            "rad/s2" => b(0, 0, -2, 1),
            "N" => b(1, 1, -2, 0),
            "N.m" => b(1, 2, -2, 0),
            "s" => b(0, 0, 1, 0),
            "kg" => b(1, 0, 0, 0),
            "kg.m2" => b(1, 2, 0, 0),
            "1/s" => b(0, 0, -1, 0),
            "N.s/m" => b(1, 0, -1, 0),
            "N.s2/m2" => b(1, -1, 0, 0),
            _ => return None,
        };
        Some(Unit {
            name: name.to_owned(),
            base,
            factor: 1.0,
            offset: 0.0,
        })
    }

    /// The [`Unit::si`] definitions of every unit the variables use, in first-use order.
    pub fn si_units_of(variables: &[Variable]) -> Result<Vec<Unit>, ModelInfoError> {
        let mut units: Vec<Unit> = Vec::new();
        for variable in variables {
            if let VariableKind::Real {
                unit: Some(name), ..
            } = &variable.kind
            {
                if units.iter().any(|u| &u.name == name) {
                    continue;
                }
                let unit = Unit::si(name).ok_or_else(|| ModelInfoError::UndeclaredUnit {
                    variable: variable.name.clone(),
                    unit: name.clone(),
                })?;
                units.push(unit);
            }
        }
        Ok(units)
    }
}

/// A log category (`<LogCategories><Category>`).
#[derive(Debug, Clone, PartialEq)]
pub struct LogCategory {
    /// Name passed to the logger, e.g. `logEvents`.
    pub name: String,
    /// What is logged under it.
    pub description: String,
}

impl LogCategory {
    /// A category from name and description.
    pub fn new(name: &str, description: &str) -> Self {
        LogCategory {
            name: name.to_owned(),
            description: description.to_owned(),
        }
    }
}

/// Category the instance layer uses for rejected calls and errors; always declared.
pub const LOG_STATUS_ERROR: &str = "logStatusError";
/// Category for warnings; always declared.
pub const LOG_STATUS_WARNING: &str = "logStatusWarning";
/// Category for a trace of every FMI call with its arguments; always declared.
pub const LOG_FMI_CALLS: &str = "logFmiCalls";

/// The categories the instance layer itself logs under; they come first in every FMU.
pub fn framework_log_categories() -> Vec<LogCategory> {
    vec![
        LogCategory::new(
            LOG_STATUS_ERROR,
            "Rejected calls and failures (fmi2Error, fmi2Discard)",
        ),
        LogCategory::new(LOG_STATUS_WARNING, "Warnings (fmi2Warning)"),
        LogCategory::new(LOG_FMI_CALLS, "Every FMI call with its arguments"),
    ]
}

/// `<DefaultExperiment>`; every field optional.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    /// Start time in s.
    pub start_time: Option<f64>,
    /// Stop time in s.
    pub stop_time: Option<f64>,
    /// Relative tolerance.
    pub tolerance: Option<f64>,
    /// Communication step size in s.
    pub step_size: Option<f64>,
}

/// The capability flags that depend on the model; all other flags of `<CoSimulation>` are fixed
/// by the instance layer (no async, no interpolation, no directional derivatives, own memory).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Capabilities {
    /// `canHandleVariableCommunicationStepSize`: `do_step` accepts any `h > 0`.
    pub can_handle_variable_communication_step_size: bool,
    /// `canGetAndSetFMUstate`: `save_state`/`load_state` are implemented.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`: the saved bytes are self-contained (no pointers), so they can be
    /// restored in another process. Requires `can_get_and_set_fmu_state`.
    pub can_serialize_fmu_state: bool,
}

/// The static description of a model: the one source of truth for its modelDescription.xml,
/// its documentation and the instance layer's checks.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: String,
    /// `modelIdentifier`: the shared library's file name without extension.
    pub model_identifier: String,
    /// One paragraph on what the model is.
    pub description: String,
    /// Model version (`version` attribute).
    pub version: String,
    /// Author (`author` attribute).
    pub author: String,
    /// Unit definitions; every `unit` a Real variable names must be here.
    pub units: Vec<Unit>,
    /// The model's own log categories (the framework's are added in front).
    pub log_categories: Vec<LogCategory>,
    /// Default experiment.
    pub default_experiment: DefaultExperiment,
    /// Capability flags that depend on the model.
    pub capabilities: Capabilities,
    /// The variable table, in the order of `<ModelVariables>` (indices are 1-based there).
    pub variables: Vec<Variable>,
}

impl ModelInfo {
    /// Framework categories followed by the model's own.
    pub fn all_log_categories(&self) -> Vec<LogCategory> {
        let mut all = framework_log_categories();
        all.extend(self.log_categories.iter().cloned());
        all
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Checks a freshly instantiated `model` against this table, as an FMU's tests do: every
    /// variable answers its getter (a Real one with a finite value) and equals its start value
    /// where one is declared. The first disagreement names the variable.
    pub fn check_start_values(&self, model: &dyn FmuModel) -> Result<(), ModelError> {
        for variable in &self.variables {
            let vr = variable.value_reference;
            match &variable.kind {
                VariableKind::Real { start, .. } => {
                    let value = model.get_real(vr).and_then(|value| {
                        if value.is_finite() {
                            Ok(value)
                        } else {
                            Err(ModelError::Failed(format!("{value} is not finite")))
                        }
                    });
                    check_start(variable, value, start.as_ref())?;
                }
                VariableKind::Integer { start, .. } => {
                    check_start(variable, model.get_integer(vr), start.as_ref())?;
                }
                VariableKind::Boolean { start } => {
                    check_start(variable, model.get_boolean(vr), start.as_ref())?;
                }
                VariableKind::String { start } => {
                    check_start(variable, model.get_string(vr), start.as_ref())?;
                }
            }
        }
        Ok(())
    }

    /// The deterministic GUID: a hash of the generated modelDescription.xml (without the GUID),
    /// so it changes whenever anything in the interface changes.
    pub fn guid(&self) -> Result<String, ModelInfoError> {
        Ok(crate::description::ModelDescription::from_model_info(self)?.guid)
    }

    /// Checks everything the standard and fmpy's validator demand of the table: legal
    /// causality/variability/initial, start values present iff required, unique names and
    /// value references, declared units, start within range, a legal identifier, flags that
    /// are consistent.
    pub fn validate(&self) -> Result<(), ModelInfoError> {
        let identifier_ok = !self.model_identifier.is_empty()
            && !self
                .model_identifier
                .starts_with(|c: char| c.is_ascii_digit())
            && self
                .model_identifier
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !identifier_ok {
            return Err(ModelInfoError::BadIdentifier(self.model_identifier.clone()));
        }
        if self.capabilities.can_serialize_fmu_state && !self.capabilities.can_get_and_set_fmu_state
        {
            return Err(ModelInfoError::InconsistentCapabilities);
        }
        let mut names = HashMap::new();
        let mut references = HashMap::new();
        let mut independents = 0;
        for variable in &self.variables {
            let name = variable.name.clone();
            if variable.name.is_empty() {
                return Err(ModelInfoError::EmptyName);
            }
            if names.insert(variable.name.as_str(), ()).is_some() {
                return Err(ModelInfoError::DuplicateName(name));
            }
            if let Some(other) = references.insert(
                (variable.base_type(), variable.value_reference),
                variable.name.as_str(),
            ) {
                return Err(ModelInfoError::DuplicateValueReference {
                    first: other.to_owned(),
                    second: name,
                    value_reference: variable.value_reference,
                });
            }
            let allowed = allowed_initials(variable.causality, variable.variability).ok_or(
                ModelInfoError::IllegalCombination {
                    variable: name.clone(),
                    causality: variable.causality,
                    variability: variable.variability,
                },
            )?;
            if let Some(initial) = variable.initial {
                if !allowed.contains(&initial) {
                    return Err(ModelInfoError::IllegalInitial {
                        variable: name,
                        initial,
                    });
                }
            }
            if variable.causality == Causality::Independent {
                independents += 1;
                if variable.base_type() != BaseType::Real {
                    return Err(ModelInfoError::IllegalCombination {
                        variable: name,
                        causality: variable.causality,
                        variability: variable.variability,
                    });
                }
            }
            let start_required = variable.causality == Causality::Input
                || matches!(
                    variable.effective_initial(),
                    Some(Initial::Exact | Initial::Approx)
                );
            let start_forbidden = variable.causality == Causality::Independent
                || variable.effective_initial() == Some(Initial::Calculated);
            if start_required && !variable.kind.has_start() {
                return Err(ModelInfoError::MissingStart(name));
            }
            if start_forbidden && variable.kind.has_start() {
                return Err(ModelInfoError::ForbiddenStart(name));
            }
            match &variable.kind {
                VariableKind::Real {
                    unit,
                    start,
                    min,
                    max,
                } => {
                    if let Some(unit) = unit {
                        if !self.units.iter().any(|u| &u.name == unit) {
                            return Err(ModelInfoError::UndeclaredUnit {
                                variable: name,
                                unit: unit.clone(),
                            });
                        }
                    }
                    let finite = start.is_none_or(f64::is_finite)
                        && min.is_none_or(f64::is_finite)
                        && max.is_none_or(f64::is_finite);
                    let in_range = start.is_none_or(|s| {
                        min.is_none_or(|lo| s >= lo) && max.is_none_or(|hi| s <= hi)
                    });
                    let ordered = matches!((min, max), (Some(lo), Some(hi)) if lo > hi);
                    if !finite || !in_range || ordered {
                        return Err(ModelInfoError::BadRange(name));
                    }
                }
                VariableKind::Integer { start, min, max } => {
                    let in_range = start.is_none_or(|s| {
                        min.is_none_or(|lo| s >= lo) && max.is_none_or(|hi| s <= hi)
                    });
                    let ordered = matches!((min, max), (Some(lo), Some(hi)) if lo > hi);
                    if !in_range || ordered {
                        return Err(ModelInfoError::BadRange(name));
                    }
                }
                VariableKind::Boolean { .. } | VariableKind::String { .. } => {}
            }
        }
        if independents > 1 {
            return Err(ModelInfoError::SeveralIndependents);
        }
        let mut categories = HashMap::new();
        for category in self.all_log_categories() {
            if category.name.is_empty() || categories.insert(category.name.clone(), ()).is_some() {
                return Err(ModelInfoError::BadLogCategory(category.name));
            }
        }
        Ok(())
    }
}

/// A defect of a [`ModelInfo`] table.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelInfoError {
    /// `modelIdentifier` is not a C identifier.
    BadIdentifier(String),
    /// A variable without a name.
    EmptyName,
    /// Two variables with one name.
    DuplicateName(String),
    /// Two variables of one base type with one value reference.
    DuplicateValueReference {
        /// First variable.
        first: String,
        /// Second variable.
        second: String,
        /// The shared value reference.
        value_reference: ValueReference,
    },
    /// A causality × variability pair the standard forbids.
    IllegalCombination {
        /// Variable name.
        variable: String,
        /// Its causality.
        causality: Causality,
        /// Its variability.
        variability: Variability,
    },
    /// An `initial` not allowed for the causality × variability pair.
    IllegalInitial {
        /// Variable name.
        variable: String,
        /// The offending value.
        initial: Initial,
    },
    /// Start value required (input, or initial exact/approx) but missing.
    MissingStart(String),
    /// Start value given where the standard forbids one (initial calculated, independent).
    ForbiddenStart(String),
    /// A unit name not in `units` (or not a known SI unit).
    UndeclaredUnit {
        /// Variable name.
        variable: String,
        /// Unit name.
        unit: String,
    },
    /// Non-finite bound or start, start out of range, or min > max.
    BadRange(String),
    /// More than one independent variable.
    SeveralIndependents,
    /// Empty or duplicate log category name.
    BadLogCategory(String),
    /// `can_serialize_fmu_state` without `can_get_and_set_fmu_state`.
    InconsistentCapabilities,
}

impl fmt::Display for ModelInfoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelInfoError::BadIdentifier(id) => {
                write!(f, "modelIdentifier {id:?} is not a C identifier")
            }
            ModelInfoError::EmptyName => write!(f, "a variable has an empty name"),
            ModelInfoError::DuplicateName(name) => write!(f, "two variables are named {name:?}"),
            ModelInfoError::DuplicateValueReference {
                first,
                second,
                value_reference,
            } => {
                write!(
                    f,
                    "variables {first:?} and {second:?} share value reference {value_reference}"
                )
            }
            ModelInfoError::IllegalCombination {
                variable,
                causality,
                variability,
            } => {
                write!(
                    f,
                    "variable {variable:?}: causality {} with variability {} is illegal",
                    causality.as_str(),
                    variability.as_str()
                )
            }
            ModelInfoError::IllegalInitial { variable, initial } => write!(
                f,
                "variable {variable:?}: initial {} is illegal here",
                initial.as_str()
            ),
            ModelInfoError::MissingStart(name) => {
                write!(f, "variable {name:?} needs a start value")
            }
            ModelInfoError::ForbiddenStart(name) => write!(
                f,
                "variable {name:?} must not have a start value (initial calculated)"
            ),
            ModelInfoError::UndeclaredUnit { variable, unit } => {
                write!(f, "variable {variable:?} uses undeclared unit {unit:?}")
            }
            ModelInfoError::BadRange(name) => write!(
                f,
                "variable {name:?}: start/min/max not finite or not ordered"
            ),
            ModelInfoError::SeveralIndependents => write!(f, "more than one independent variable"),
            ModelInfoError::BadLogCategory(name) => {
                write!(f, "log category {name:?} is empty or declared twice")
            }
            ModelInfoError::InconsistentCapabilities => {
                write!(f, "canSerializeFMUstate requires canGetAndSetFMUstate")
            }
        }
    }
}

impl std::error::Error for ModelInfoError {}

/// Why a model call failed; becomes an `fmi2Status` plus one log line.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    /// The model does not know this value reference (a table/implementation mismatch).
    UnknownValueReference(ValueReference),
    /// The value is legal for the table but not for the model (e.g. a non-positive mass).
    InvalidValue {
        /// Value reference.
        value_reference: ValueReference,
        /// Why.
        reason: String,
    },
    /// The step could not be completed, but the instance is intact (→ `fmi2Discard`).
    Discard(String),
    /// Anything else (→ `fmi2Error`): missing resource, corrupt state bytes, solver failure.
    Failed(String),
}

impl ModelError {
    /// The status this error is reported with.
    pub fn status(&self) -> Status {
        match self {
            ModelError::Discard(_) => Status::Discard,
            _ => Status::Error,
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::UnknownValueReference(vr) => {
                write!(f, "the model does not implement value reference {vr}")
            }
            ModelError::InvalidValue {
                value_reference,
                reason,
            } => write!(
                f,
                "invalid value for value reference {value_reference}: {reason}"
            ),
            ModelError::Discard(reason) => write!(f, "step discarded: {reason}"),
            ModelError::Failed(reason) => f.write_str(reason),
        }
    }
}

impl std::error::Error for ModelError {}

/// Where a model sends log messages; the instance filters by the categories the environment
/// enabled through `fmi2SetDebugLogging`.
pub trait LogSink {
    /// Logs `message` under `category` (one of the declared categories) with `status`.
    fn log(&mut self, status: Status, category: &str, message: &str);

    /// Whether a message in `category` would be passed on (to skip formatting costly messages).
    fn is_enabled(&self, category: &str) -> bool;
}

/// A [`LogSink`] that keeps every message, every category enabled: for driving a model
/// directly, without an instance (the FMU crates' model tests).
#[derive(Debug, Default)]
pub struct RecordingLog {
    /// The messages so far as (status, category, message), oldest first.
    pub messages: Vec<(Status, String, String)>,
}

impl LogSink for RecordingLog {
    fn log(&mut self, status: Status, category: &str, message: &str) {
        self.messages
            .push((status, category.to_owned(), message.to_owned()));
    }

    fn is_enabled(&self, _category: &str) -> bool {
        true
    }
}

/// What a model is told when it is created.
#[derive(Debug, Clone, PartialEq)]
pub struct InstantiateContext {
    /// The instance name the environment gave.
    pub instance_name: String,
    /// The unpacked FMU's `resources/` directory, if it could be determined.
    pub resources: Option<PathBuf>,
    /// Whether the environment asked for debug logging at instantiation.
    pub logging_on: bool,
}

impl InstantiateContext {
    /// The path of a file in `resources/`, or a [`ModelError::Failed`] naming it.
    pub fn resource(&self, file_name: &str) -> Result<PathBuf, ModelError> {
        match &self.resources {
            Some(dir) => Ok(dir.join(file_name)),
            None => Err(ModelError::Failed(format!(
                "resource {file_name:?} needed but the resources directory is unknown"
            ))),
        }
    }

    /// The text of a file in `resources/`, or a [`ModelError::Failed`] naming the file.
    pub fn read_resource(&self, file_name: &str) -> Result<String, ModelError> {
        let path = self.resource(file_name)?;
        std::fs::read_to_string(&path)
            .map_err(|e| ModelError::Failed(format!("cannot read {}: {e}", path.display())))
    }
}

/// A running model. Every call is legal by the time it arrives (see the module docs); the
/// getters and setters receive only value references of the matching base type that the
/// table declares. A setter either applies the value or returns an error without changing
/// anything.
pub trait FmuModel: Send {
    /// Value of a Real variable.
    fn get_real(&self, vr: ValueReference) -> Result<f64, ModelError>;
    /// Sets a Real variable (finite, within the table's range).
    fn set_real(&mut self, vr: ValueReference, value: f64) -> Result<(), ModelError>;

    /// Value of an Integer variable.
    fn get_integer(&self, vr: ValueReference) -> Result<i32, ModelError> {
        Err(ModelError::UnknownValueReference(vr))
    }
    /// Sets an Integer variable (within the table's range).
    fn set_integer(&mut self, vr: ValueReference, value: i32) -> Result<(), ModelError> {
        let _ = value;
        Err(ModelError::UnknownValueReference(vr))
    }
    /// Value of a Boolean variable.
    fn get_boolean(&self, vr: ValueReference) -> Result<bool, ModelError> {
        Err(ModelError::UnknownValueReference(vr))
    }
    /// Sets a Boolean variable.
    fn set_boolean(&mut self, vr: ValueReference, value: bool) -> Result<(), ModelError> {
        let _ = value;
        Err(ModelError::UnknownValueReference(vr))
    }
    /// Value of a String variable.
    fn get_string(&self, vr: ValueReference) -> Result<String, ModelError> {
        Err(ModelError::UnknownValueReference(vr))
    }
    /// Sets a String variable.
    fn set_string(&mut self, vr: ValueReference, value: &str) -> Result<(), ModelError> {
        let _ = value;
        Err(ModelError::UnknownValueReference(vr))
    }

    /// `fmi2SetupExperiment`: start time, optional stop time and tolerance.
    fn setup_experiment(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), ModelError> {
        let _ = (start_time, stop_time, tolerance);
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    fn enter_initialization_mode(&mut self) -> Result<(), ModelError> {
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: parameters are final; compute the initial state and outputs.
    fn exit_initialization_mode(&mut self, log: &mut dyn LogSink) -> Result<(), ModelError> {
        let _ = log;
        Ok(())
    }

    /// `fmi2DoStep`: advance from `time` by `step` (> 0, already checked against the expected
    /// communication point and the stop time).
    fn do_step(&mut self, time: f64, step: f64, log: &mut dyn LogSink) -> Result<(), ModelError>;

    /// `fmi2Terminate`.
    fn terminate(&mut self) -> Result<(), ModelError> {
        Ok(())
    }

    /// The complete model state as self-contained bytes (no pointers): parameters, inputs,
    /// internal state, random generator state. Needed when the table claims
    /// `can_get_and_set_fmu_state`.
    fn save_state(&self) -> Result<Vec<u8>, ModelError> {
        Err(ModelError::Failed(
            "this model cannot save its state".to_owned(),
        ))
    }

    /// Restores a state produced by [`FmuModel::save_state`] of the same model.
    fn load_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let _ = bytes;
        Err(ModelError::Failed(
            "this model cannot restore a state".to_owned(),
        ))
    }
}

/// An FMU: its table and its factory. Implemented by a unit struct in the FMU crate and
/// registered with `fmi2_export::export_fmu!`.
pub trait FmuDefinition: 'static {
    /// The variable table and metadata.
    fn model_info() -> ModelInfo;
    /// A fresh model with the table's start values (called by `fmi2Instantiate` and
    /// `fmi2Reset`).
    fn instantiate(context: &InstantiateContext) -> Result<Box<dyn FmuModel>, ModelError>;
}

/// The two functions of an [`FmuDefinition`] as plain function pointers, so the non-generic
/// export layer can hold them.
#[derive(Clone, Copy)]
pub struct Registration {
    /// [`FmuDefinition::model_info`].
    pub model_info: fn() -> ModelInfo,
    /// [`FmuDefinition::instantiate`].
    pub instantiate: fn(&InstantiateContext) -> Result<Box<dyn FmuModel>, ModelError>,
}

impl Registration {
    /// The registration of `D`.
    pub fn of<D: FmuDefinition>() -> Self {
        Registration {
            model_info: D::model_info,
            instantiate: D::instantiate,
        }
    }
}

impl fmt::Debug for Registration {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Registration").finish_non_exhaustive()
    }
}
