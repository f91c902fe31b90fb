//! The safe FMI 2.0 Co-Simulation instance: one owner of the calling-sequence state machine,
//! the argument checks, the log filter and the FMU-state snapshots, generic over any
//! [`FmuModel`]. The C exports are thin guards around these methods, and tests drive them
//! directly, without FFI.
//!
//! Every method returns the [`Status`] to hand back to the environment. Any `fmi2Error` puts
//! the instance into the error state (FMI 2.0 section 2.1.3): from there only getters (for
//! debugging), the FMU-state functions, `fmi2Reset` and `fmi2FreeInstance` remain; restore a
//! saved FMU state or reset to continue. Arrays are checked completely before any value is
//! applied, so a rejected call changes nothing.

use std::collections::HashMap;
use std::fmt;
use std::path::PathBuf;

use crate::abi::{
    fmi2CoSimulation, fmi2DoStepStatus, fmi2LastSuccessfulTime, fmi2StatusKind, fmi2Terminated,
    fmi2Type, Status,
};
use crate::model::{
    BaseType, Causality, FmuModel, Initial, InstantiateContext, LogSink, ModelError, ModelInfo,
    Registration, ValueReference, Variability, Variable, VariableKind, LOG_FMI_CALLS,
    LOG_STATUS_ERROR, LOG_STATUS_WARNING,
};

/// Where the instance's messages go: the environment's logger callback, wrapped by the
/// export layer (or a test double).
pub trait EnvironmentLogger {
    /// Passes one message on.
    fn log(&self, instance_name: &str, status: Status, category: &str, message: &str);
}

/// The states of the FMI 2.0 Co-Simulation calling sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    InitializationMode,
    /// Ready for `fmi2DoStep`.
    StepComplete,
    /// The last `fmi2DoStep` returned `fmi2Discard`.
    StepFailed,
    /// After `fmi2Terminate`.
    Terminated,
    /// After an `fmi2Error`.
    Error,
}

impl Phase {
    fn to_byte(self) -> u8 {
        match self {
            Phase::Instantiated => 0,
            Phase::InitializationMode => 1,
            Phase::StepComplete => 2,
            Phase::StepFailed => 3,
            Phase::Terminated => 4,
            Phase::Error => 5,
        }
    }

    fn from_byte(byte: u8) -> Option<Phase> {
        Some(match byte {
            0 => Phase::Instantiated,
            1 => Phase::InitializationMode,
            2 => Phase::StepComplete,
            3 => Phase::StepFailed,
            4 => Phase::Terminated,
            5 => Phase::Error,
            _ => return None,
        })
    }
}

impl fmt::Display for Phase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Phase::Instantiated => "instantiated",
            Phase::InitializationMode => "initialization mode",
            Phase::StepComplete => "step complete",
            Phase::StepFailed => "step failed",
            Phase::Terminated => "terminated",
            Phase::Error => "error",
        })
    }
}

/// The log filter: which declared categories are enabled, and where messages go. Errors are
/// always passed on, so a rejected call is never silent.
struct Log {
    environment: Option<Box<dyn EnvironmentLogger>>,
    instance_name: String,
    enabled: HashMap<String, bool>,
}

impl LogSink for Log {
    fn log(&mut self, status: Status, category: &str, message: &str) {
        if status >= Status::Error || self.is_enabled(category) {
            if let Some(environment) = &self.environment {
                environment.log(&self.instance_name, status, category, message);
            }
        }
    }

    fn is_enabled(&self, category: &str) -> bool {
        self.environment.is_some() && self.enabled.get(category).copied().unwrap_or(false)
    }
}

/// The arguments of `fmi2Instantiate`, already converted to Rust types.
#[derive(Debug, Clone)]
pub struct InstantiateRequest<'a> {
    /// `instanceName`; must not be empty.
    pub instance_name: &'a str,
    /// `fmuType`; must be `fmi2CoSimulation`.
    pub fmu_type: fmi2Type,
    /// `fmuGUID`; must equal the table's GUID.
    pub guid: &'a str,
    /// The resources directory parsed from `fmuResourceLocation`.
    pub resources: Option<PathBuf>,
    /// `loggingOn`.
    pub logging_on: bool,
}

/// Relative tolerance for matching communication points and the stop time.
const TIME_TOLERANCE: f64 = 1e-9;
/// First bytes of every serialised FMU state.
const STATE_MAGIC: &[u8; 8] = b"AQFMU2S1";

/// A running FMU instance.
pub struct Instance {
    registration: Registration,
    info: ModelInfo,
    guid: String,
    lookup: HashMap<(BaseType, ValueReference), usize>,
    context: InstantiateContext,
    model: Box<dyn FmuModel>,
    phase: Phase,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    log: Log,
}

/// Whether a getter or a setter is asked for.
#[derive(Clone, Copy)]
enum Access {
    Get,
    Set,
}

impl Instance {
    /// `fmi2Instantiate`: checks the request and creates the model. On failure logs why and
    /// returns `None` (the C layer returns NULL).
    pub fn instantiate(
        registration: Registration,
        request: InstantiateRequest<'_>,
        environment: Option<Box<dyn EnvironmentLogger>>,
    ) -> Option<Instance> {
        let info = (registration.model_info)();
        let instance_name = request.instance_name.to_owned();
        let report = |message: String| {
            if let Some(environment) = &environment {
                environment.log(
                    &instance_name,
                    Status::Error,
                    LOG_STATUS_ERROR,
                    &format!("fmi2Instantiate: {message}"),
                );
            }
        };
        let guid = match info.guid() {
            Ok(guid) => guid,
            Err(error) => {
                report(format!("the FMU's variable table is invalid: {error}"));
                return None;
            }
        };
        if request.instance_name.is_empty() {
            report("instanceName is empty".to_owned());
            return None;
        }
        if request.fmu_type != fmi2CoSimulation {
            report(format!(
                "fmuType {} requested, but {} is a Co-Simulation FMU only",
                request.fmu_type, info.model_identifier
            ));
            return None;
        }
        if request.guid != guid {
            report(format!("GUID {:?} does not match this FMU's GUID {guid:?} (modelDescription.xml from another build?)", request.guid));
            return None;
        }
        let context = InstantiateContext {
            instance_name: instance_name.clone(),
            resources: request.resources,
            logging_on: request.logging_on,
        };
        let model = match (registration.instantiate)(&context) {
            Ok(model) => model,
            Err(error) => {
                report(error.to_string());
                return None;
            }
        };
        let lookup = info
            .variables
            .iter()
            .enumerate()
            .map(|(index, v)| ((v.base_type(), v.value_reference), index))
            .collect();
        let enabled = info
            .all_log_categories()
            .into_iter()
            .map(|c| (c.name, request.logging_on))
            .collect();
        let start_time = info.default_experiment.start_time.unwrap_or(0.0);
        Some(Instance {
            registration,
            guid,
            lookup,
            context,
            model,
            phase: Phase::Instantiated,
            start_time,
            stop_time: None,
            time: start_time,
            log: Log {
                environment,
                instance_name,
                enabled,
            },
            info,
        })
    }

    /// The current state of the calling sequence.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The instance name.
    pub fn instance_name(&self) -> &str {
        &self.context.instance_name
    }

    /// The variable table.
    pub fn info(&self) -> &ModelInfo {
        &self.info
    }

    /// The current communication point in s.
    pub fn time(&self) -> f64 {
        self.time
    }

    fn trace(&mut self, message: impl FnOnce() -> String) {
        if self.log.is_enabled(LOG_FMI_CALLS) {
            let message = message();
            self.log.log(Status::Ok, LOG_FMI_CALLS, &message);
        }
    }

    /// Logs a failure of `function` and returns `status`; an Error enters the error state.
    fn fail(&mut self, function: &str, status: Status, message: impl fmt::Display) -> Status {
        let category = if status == Status::Warning {
            LOG_STATUS_WARNING
        } else {
            LOG_STATUS_ERROR
        };
        self.log
            .log(status, category, &format!("{function}: {message}"));
        if status >= Status::Error {
            self.phase = Phase::Error;
        }
        status
    }

    fn require_phase(&mut self, function: &str, allowed: &[Phase]) -> Result<(), Status> {
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            let names: Vec<String> = allowed.iter().map(Phase::to_string).collect();
            let message = format!(
                "illegal call sequence: called in state {}, allowed only in: {}",
                self.phase,
                names.join(", ")
            );
            Err(self.fail(function, Status::Error, message))
        }
    }

    /// Reports an error from an export guard (null pointer, bad string, caught panic).
    pub fn reject(&mut self, function: &str, message: impl fmt::Display) -> Status {
        self.fail(function, Status::Error, message)
    }

    /// `fmi2SetDebugLogging`: with no categories, switches all of them; otherwise the listed
    /// ones. Unknown names are ignored with `fmi2Warning`.
    pub fn set_debug_logging(&mut self, logging_on: bool, categories: &[&str]) -> Status {
        if categories.is_empty() {
            self.log
                .enabled
                .values_mut()
                .for_each(|enabled| *enabled = logging_on);
            return Status::Ok;
        }
        let mut unknown = Vec::new();
        for category in categories {
            match self.log.enabled.get_mut(*category) {
                Some(enabled) => *enabled = logging_on,
                None => unknown.push(*category),
            }
        }
        if unknown.is_empty() {
            Status::Ok
        } else {
            let message = format!("unknown log categories ignored: {}", unknown.join(", "));
            self.fail("fmi2SetDebugLogging", Status::Warning, message)
        }
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        const F: &str = "fmi2SetupExperiment";
        self.trace(|| {
            format!("{F}(tolerance={tolerance:?}, startTime={start_time}, stopTime={stop_time:?})")
        });
        if let Err(status) = self.require_phase(F, &[Phase::Instantiated]) {
            return status;
        }
        if !start_time.is_finite()
            || stop_time.is_some_and(|t| !t.is_finite())
            || tolerance.is_some_and(|t| !t.is_finite() || t <= 0.0)
        {
            return self.fail(
                F,
                Status::Error,
                "startTime, stopTime and tolerance must be finite (tolerance > 0)",
            );
        }
        if let Some(stop) = stop_time {
            if stop < start_time {
                return self.fail(
                    F,
                    Status::Error,
                    format!("stopTime {stop} is before startTime {start_time}"),
                );
            }
        }
        if let Err(error) = self
            .model
            .setup_experiment(start_time, stop_time, tolerance)
        {
            return self.fail(F, error.status().max(Status::Error), error);
        }
        self.start_time = start_time;
        self.stop_time = stop_time;
        self.time = start_time;
        Status::Ok
    }

    /// A plain state-machine step: the trace, the phase check (`from`), the model call, and on
    /// success the phase `to`.
    fn transition(
        &mut self,
        function: &str,
        from: &[Phase],
        to: Phase,
        call: impl FnOnce(&mut dyn FmuModel, &mut Log) -> Result<(), ModelError>,
    ) -> Status {
        self.trace(|| format!("{function}()"));
        if let Err(status) = self.require_phase(function, from) {
            return status;
        }
        match call(self.model.as_mut(), &mut self.log) {
            Ok(()) => {
                self.phase = to;
                Status::Ok
            }
            Err(error) => self.fail(function, Status::Error, error),
        }
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Status {
        self.transition(
            "fmi2EnterInitializationMode",
            &[Phase::Instantiated],
            Phase::InitializationMode,
            |model, _| model.enter_initialization_mode(),
        )
    }

    /// `fmi2ExitInitializationMode`: the communication time starts at the start time.
    pub fn exit_initialization_mode(&mut self) -> Status {
        let status = self.transition(
            "fmi2ExitInitializationMode",
            &[Phase::InitializationMode],
            Phase::StepComplete,
            |model, log| model.exit_initialization_mode(log),
        );
        if status == Status::Ok {
            self.time = self.start_time;
        }
        status
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Status {
        self.transition(
            "fmi2Terminate",
            &[Phase::StepComplete, Phase::StepFailed],
            Phase::Terminated,
            |model, _| model.terminate(),
        )
    }

    /// `fmi2Reset`: a fresh model from the factory, back to the instantiated state; the log
    /// settings are kept.
    pub fn reset(&mut self) -> Status {
        const F: &str = "fmi2Reset";
        self.trace(|| format!("{F}()"));
        match (self.registration.instantiate)(&self.context) {
            Ok(model) => {
                self.model = model;
                self.phase = Phase::Instantiated;
                self.start_time = self.info.default_experiment.start_time.unwrap_or(0.0);
                self.stop_time = None;
                self.time = self.start_time;
                Status::Ok
            }
            Err(error) => self.fail(F, Status::Error, error),
        }
    }

    /// `fmi2DoStep`.
    pub fn do_step(
        &mut self,
        current_communication_point: f64,
        communication_step_size: f64,
    ) -> Status {
        const F: &str = "fmi2DoStep";
        let (t, h) = (current_communication_point, communication_step_size);
        self.trace(|| format!("{F}(currentCommunicationPoint={t}, communicationStepSize={h})"));
        if let Err(status) = self.require_phase(F, &[Phase::StepComplete]) {
            return status;
        }
        if !t.is_finite() || !h.is_finite() || h <= 0.0 {
            return self.fail(
                F,
                Status::Error,
                format!("need a finite time and a step size > 0, got t = {t}, h = {h}"),
            );
        }
        let tolerance = TIME_TOLERANCE * self.time.abs().max(h);
        if (t - self.time).abs() > tolerance {
            return self.fail(F, Status::Error, format!("currentCommunicationPoint {t} does not continue from the last communication point {}", self.time));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + TIME_TOLERANCE * stop.abs().max(h) {
                return self.fail(
                    F,
                    Status::Error,
                    format!("step to {} goes beyond stopTime {stop}", t + h),
                );
            }
        }
        if !self
            .info
            .capabilities
            .can_handle_variable_communication_step_size
        {
            if let Some(fixed) = self.info.default_experiment.step_size {
                if (h - fixed).abs() > TIME_TOLERANCE * fixed {
                    return self.fail(
                        F,
                        Status::Error,
                        format!("this FMU needs the fixed step size {fixed}, got {h}"),
                    );
                }
            }
        }
        match self.model.do_step(t, h, &mut self.log) {
            Ok(()) => {
                self.time = t + h;
                Status::Ok
            }
            Err(error @ ModelError::Discard(_)) => {
                self.phase = Phase::StepFailed;
                self.fail(F, Status::Discard, error)
            }
            Err(error) => self.fail(F, Status::Error, error),
        }
    }

    /// `fmi2CancelStep`: there is never a pending asynchronous step to cancel.
    pub fn cancel_step(&mut self) -> Status {
        self.fail(
            "fmi2CancelStep",
            Status::Error,
            "no asynchronous step is pending (canRunAsynchronuously=\"false\")",
        )
    }

    /// `fmi2SetRealInputDerivatives`: not supported (`canInterpolateInputs="false"`).
    pub fn set_real_input_derivatives(&mut self) -> Status {
        self.fail(
            "fmi2SetRealInputDerivatives",
            Status::Error,
            "input derivatives are not supported (canInterpolateInputs=\"false\")",
        )
    }

    /// `fmi2GetRealOutputDerivatives`: not supported (`maxOutputDerivativeOrder="0"`).
    pub fn get_real_output_derivatives(&mut self) -> Status {
        self.fail(
            "fmi2GetRealOutputDerivatives",
            Status::Error,
            "output derivatives are not provided (maxOutputDerivativeOrder=\"0\")",
        )
    }

    /// `fmi2GetDirectionalDerivative`: not supported (`providesDirectionalDerivative="false"`).
    pub fn get_directional_derivative(&mut self) -> Status {
        self.fail(
            "fmi2GetDirectionalDerivative",
            Status::Error,
            "directional derivatives are not provided (providesDirectionalDerivative=\"false\")",
        )
    }

    /// Checks every value reference of a get/set call; on success returns nothing, so the
    /// caller can apply all values knowing none will be rejected by the table.
    fn check_access(
        &mut self,
        function: &str,
        base_type: BaseType,
        vrs: &[ValueReference],
        access: Access,
    ) -> Result<(), Status> {
        let allowed_phases: &[Phase] = match access {
            Access::Get => &[
                Phase::InitializationMode,
                Phase::StepComplete,
                Phase::StepFailed,
                Phase::Terminated,
                Phase::Error,
            ],
            Access::Set => &[
                Phase::Instantiated,
                Phase::InitializationMode,
                Phase::StepComplete,
            ],
        };
        self.require_phase(function, allowed_phases)?;
        for &vr in vrs {
            let Some(&index) = self.lookup.get(&(base_type, vr)) else {
                return Err(self.fail(
                    function,
                    Status::Error,
                    format!("unknown {base_type} value reference {vr}"),
                ));
            };
            let variable = &self.info.variables[index];
            let refusal = match access {
                Access::Get => get_refusal(self.phase, variable),
                Access::Set => set_refusal(self.phase, variable),
            };
            if let Some(reason) = refusal {
                let message = format!(
                    "variable {:?} (value reference {vr}) {reason}",
                    variable.name
                );
                return Err(self.fail(function, Status::Error, message));
            }
        }
        Ok(())
    }

    fn variable(&self, base_type: BaseType, vr: ValueReference) -> &Variable {
        &self.info.variables[self.lookup[&(base_type, vr)]]
    }

    fn check_lengths(&mut self, function: &str, vrs: usize, values: usize) -> Result<(), Status> {
        if vrs == values {
            Ok(())
        } else {
            Err(self.fail(
                function,
                Status::Error,
                format!("{vrs} value references but {values} values"),
            ))
        }
    }

    /// Applies a model error from a getter/setter.
    fn model_failure(&mut self, function: &str, error: ModelError) -> Status {
        self.fail(function, Status::Error, error)
    }

    /// The checks of a get/set call with one value per value reference: lengths, then access.
    fn check_call(
        &mut self,
        function: &str,
        base_type: BaseType,
        vrs: &[ValueReference],
        values: usize,
        access: Access,
    ) -> Result<(), Status> {
        self.check_lengths(function, vrs.len(), values)
            .and_then(|()| self.check_access(function, base_type, vrs, access))
    }

    /// The body of the typed getters: the checks, then one model call per value reference.
    fn get_values<T>(
        &mut self,
        function: &str,
        base_type: BaseType,
        vrs: &[ValueReference],
        values: &mut [T],
        get: impl Fn(&(dyn FmuModel + 'static), ValueReference) -> Result<T, ModelError>,
    ) -> Status {
        if let Err(status) = self.check_call(function, base_type, vrs, values.len(), Access::Get) {
            return status;
        }
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            match get(self.model.as_ref(), *vr) {
                Ok(v) => *value = v,
                Err(error) => return self.model_failure(function, error),
            }
        }
        Status::Ok
    }

    /// The body of the typed setters: the trace, the checks, the `refusal` (a message) of
    /// any value the table forbids, and only then one model call per value reference, so a
    /// refused call applies nothing.
    fn set_values<T: Copy + fmt::Debug>(
        &mut self,
        function: &str,
        base_type: BaseType,
        vrs: &[ValueReference],
        values: &[T],
        refusal: impl Fn(&Variable, ValueReference, T) -> Option<String>,
        set: impl Fn(&mut (dyn FmuModel + 'static), ValueReference, T) -> Result<(), ModelError>,
    ) -> Status {
        self.trace(|| format!("{function}(vr={vrs:?}, value={values:?})"));
        if let Err(status) = self.check_call(function, base_type, vrs, values.len(), Access::Set) {
            return status;
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            if let Some(message) = refusal(self.variable(base_type, vr), vr, value) {
                return self.fail(function, Status::Error, message);
            }
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            if let Err(error) = set(self.model.as_mut(), vr, value) {
                return self.model_failure(function, error);
            }
        }
        Status::Ok
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[ValueReference], values: &mut [f64]) -> Status {
        self.get_values(
            "fmi2GetReal",
            BaseType::Real,
            vrs,
            values,
            FmuModel::get_real,
        )
    }

    /// `fmi2SetReal`: every value must be finite and within the variable's `min`/`max`.
    pub fn set_real(&mut self, vrs: &[ValueReference], values: &[f64]) -> Status {
        self.set_values(
            "fmi2SetReal",
            BaseType::Real,
            vrs,
            values,
            real_refusal,
            FmuModel::set_real,
        )
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[ValueReference], values: &mut [i32]) -> Status {
        self.get_values(
            "fmi2GetInteger",
            BaseType::Integer,
            vrs,
            values,
            FmuModel::get_integer,
        )
    }

    /// `fmi2SetInteger`: every value must be within the variable's `min`/`max`.
    pub fn set_integer(&mut self, vrs: &[ValueReference], values: &[i32]) -> Status {
        self.set_values(
            "fmi2SetInteger",
            BaseType::Integer,
            vrs,
            values,
            integer_refusal,
            FmuModel::set_integer,
        )
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[ValueReference], values: &mut [bool]) -> Status {
        self.get_values(
            "fmi2GetBoolean",
            BaseType::Boolean,
            vrs,
            values,
            FmuModel::get_boolean,
        )
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&mut self, vrs: &[ValueReference], values: &[bool]) -> Status {
        self.set_values(
            "fmi2SetBoolean",
            BaseType::Boolean,
            vrs,
            values,
            no_refusal,
            FmuModel::set_boolean,
        )
    }

    /// `fmi2GetString`: appends one string per value reference to `values` (cleared first).
    pub fn get_string(&mut self, vrs: &[ValueReference], values: &mut Vec<String>) -> Status {
        const F: &str = "fmi2GetString";
        values.clear();
        if let Err(status) = self.check_access(F, BaseType::String, vrs, Access::Get) {
            return status;
        }
        for vr in vrs {
            match self.model.get_string(*vr) {
                Ok(v) => values.push(v),
                Err(error) => {
                    values.clear();
                    return self.model_failure(F, error);
                }
            }
        }
        Status::Ok
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[ValueReference], values: &[&str]) -> Status {
        self.set_values(
            "fmi2SetString",
            BaseType::String,
            vrs,
            values,
            no_refusal,
            FmuModel::set_string,
        )
    }

    /// `fmi2GetStatus` (no asynchronous stepping, so no status to give).
    pub fn get_status(&mut self, kind: fmi2StatusKind) -> Status {
        self.status_query("fmi2GetStatus", kind)
    }

    /// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is the current communication point.
    pub fn get_real_status(&mut self, kind: fmi2StatusKind) -> Result<f64, Status> {
        match kind {
            k if k == fmi2LastSuccessfulTime => Ok(self.time),
            _ => Err(self.status_query("fmi2GetRealStatus", kind)),
        }
    }

    /// `fmi2GetIntegerStatus` (no integer status kinds exist in FMI 2.0).
    pub fn get_integer_status(&mut self, kind: fmi2StatusKind) -> Status {
        self.status_query("fmi2GetIntegerStatus", kind)
    }

    /// `fmi2GetBooleanStatus`: `fmi2Terminated` is true after a discarded step.
    pub fn get_boolean_status(&mut self, kind: fmi2StatusKind) -> Result<bool, Status> {
        match kind {
            k if k == fmi2Terminated => Ok(self.phase == Phase::StepFailed),
            _ => Err(self.status_query("fmi2GetBooleanStatus", kind)),
        }
    }

    /// `fmi2GetStringStatus` (no pending step, so no progress text).
    pub fn get_string_status(&mut self, kind: fmi2StatusKind) -> Status {
        self.status_query("fmi2GetStringStatus", kind)
    }

    /// A status query this FMU cannot answer: `fmi2Discard` for a kind the standard defines,
    /// `fmi2Error` for an integer outside `fmi2StatusKind`.
    fn status_query(&mut self, function: &str, kind: fmi2StatusKind) -> Status {
        if (fmi2DoStepStatus..=fmi2Terminated).contains(&kind) {
            self.log.log(Status::Discard, LOG_STATUS_WARNING, &format!("{function}: status kind {kind} is not available from this FMU (no asynchronous stepping)"));
            Status::Discard
        } else {
            self.fail(
                function,
                Status::Error,
                format!("{kind} is not an fmi2StatusKind"),
            )
        }
    }

    /// Fails with a logged reason unless the FMU declares `canSerializeFMUstate`.
    pub fn require_serialization(&mut self, function: &str) -> Result<(), Status> {
        if self.info.capabilities.can_serialize_fmu_state {
            Ok(())
        } else {
            Err(self.fail(
                function,
                Status::Error,
                "not supported by this FMU (canSerializeFMUstate=\"false\")",
            ))
        }
    }

    fn require_get_and_set(&mut self, function: &str) -> Result<(), Status> {
        if self.info.capabilities.can_get_and_set_fmu_state {
            Ok(())
        } else {
            Err(self.fail(
                function,
                Status::Error,
                "not supported by this FMU (canGetAndSetFMUstate=\"false\")",
            ))
        }
    }

    /// `fmi2GetFMUstate`: the complete state (calling-sequence state, communication point,
    /// stop time, model state) as self-contained bytes, which are also the serialised form.
    pub fn save_state(&mut self, function: &str) -> Result<Vec<u8>, Status> {
        self.require_get_and_set(function)?;
        let model_bytes = self
            .model
            .save_state()
            .map_err(|error| self.fail(function, Status::Error, error))?;
        let mut bytes = Vec::with_capacity(model_bytes.len() + 96);
        bytes.extend_from_slice(STATE_MAGIC);
        bytes.extend_from_slice(&(self.guid.len() as u32).to_le_bytes());
        bytes.extend_from_slice(self.guid.as_bytes());
        bytes.push(self.phase.to_byte());
        bytes.extend_from_slice(&self.start_time.to_le_bytes());
        bytes.extend_from_slice(&self.time.to_le_bytes());
        bytes.push(u8::from(self.stop_time.is_some()));
        bytes.extend_from_slice(&self.stop_time.unwrap_or(0.0).to_le_bytes());
        bytes.extend_from_slice(&(model_bytes.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&model_bytes);
        Ok(bytes)
    }

    /// Checks that `bytes` is a state saved by this FMU (same GUID) without applying it.
    pub fn check_state(&mut self, function: &str, bytes: &[u8]) -> Status {
        match self.parse_state(bytes) {
            Ok(_) => Status::Ok,
            Err(reason) => self.fail(function, Status::Error, reason),
        }
    }

    fn parse_state<'b>(&self, bytes: &'b [u8]) -> Result<SavedState<'b>, String> {
        let mut reader = ByteReader { bytes };
        if reader.take(STATE_MAGIC.len())? != STATE_MAGIC {
            return Err("not an aquafmu FMU state".to_owned());
        }
        let guid_len = u32::from_le_bytes(reader.array()?) as usize;
        if reader.take(guid_len)? != self.guid.as_bytes() {
            return Err("the FMU state was saved by a different FMU (GUID mismatch)".to_owned());
        }
        let phase = Phase::from_byte(reader.take(1)?[0]).ok_or("corrupt FMU state (phase)")?;
        let start_time = f64::from_le_bytes(reader.array()?);
        let time = f64::from_le_bytes(reader.array()?);
        let has_stop = reader.take(1)?[0] == 1;
        let stop = f64::from_le_bytes(reader.array()?);
        let model_len = u64::from_le_bytes(reader.array()?) as usize;
        let model = reader.take(model_len)?;
        if !reader.bytes.is_empty() {
            return Err("corrupt FMU state (trailing bytes)".to_owned());
        }
        Ok(SavedState {
            phase,
            start_time,
            time,
            stop_time: has_stop.then_some(stop),
            model,
        })
    }

    /// `fmi2SetFMUstate`: restores a saved state, including the calling-sequence state (so it
    /// also leaves the error state).
    pub fn load_state(&mut self, function: &str, bytes: &[u8]) -> Status {
        if let Err(status) = self.require_get_and_set(function) {
            return status;
        }
        let saved = match self.parse_state(bytes) {
            Ok(saved) => saved,
            Err(reason) => return self.fail(function, Status::Error, reason),
        };
        if let Err(error) = self.model.load_state(saved.model) {
            return self.fail(function, Status::Error, error);
        }
        self.phase = saved.phase;
        self.start_time = saved.start_time;
        self.time = saved.time;
        self.stop_time = saved.stop_time;
        Status::Ok
    }
}

/// A parsed FMU state.
struct SavedState<'b> {
    phase: Phase,
    start_time: f64,
    time: f64,
    stop_time: Option<f64>,
    model: &'b [u8],
}

/// Reads fields off the front of a byte slice.
struct ByteReader<'b> {
    bytes: &'b [u8],
}

impl<'b> ByteReader<'b> {
    fn take(&mut self, n: usize) -> Result<&'b [u8], String> {
        if n > self.bytes.len() {
            return Err("corrupt FMU state (truncated)".to_owned());
        }
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        Ok(head)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let mut array = [0; N];
        array.copy_from_slice(self.take(N)?);
        Ok(array)
    }
}

/// Why a variable may not be read in `phase` (`None`: it may).
fn get_refusal(phase: Phase, variable: &Variable) -> Option<&'static str> {
    match phase {
        Phase::InitializationMode
            if variable.causality == Causality::Local
                && variable.effective_initial() == Some(Initial::Calculated) =>
        {
            Some("is a calculated local variable and not known during initialisation")
        }
        _ => None,
    }
}

/// Why a variable may not be set in `phase` (`None`: it may), after FMI 2.0 section 4.2.4.
fn set_refusal(phase: Phase, variable: &Variable) -> Option<&'static str> {
    if variable.variability == Variability::Constant {
        return Some("is a constant");
    }
    let input = variable.causality == Causality::Input;
    let initial = variable.effective_initial();
    match phase {
        Phase::Instantiated if !(input || matches!(initial, Some(Initial::Exact | Initial::Approx))) => {
            Some("cannot be set before initialisation (only inputs and variables with initial exact/approx)")
        }
        Phase::InitializationMode if !(input || initial == Some(Initial::Exact)) => Some("cannot be set during initialisation (only inputs and variables with initial exact)"),
        Phase::StepComplete if !(input || (variable.causality == Causality::Parameter && variable.variability == Variability::Tunable)) => {
            Some("cannot be set after initialisation (only inputs and tunable parameters)")
        }
        _ => None,
    }
}

/// Why the table refuses a Real value: not finite, or outside the variable's `min`/`max`.
fn real_refusal(variable: &Variable, vr: ValueReference, value: f64) -> Option<String> {
    let VariableKind::Real { min, max, .. } = &variable.kind else {
        return None;
    };
    let reason = if !value.is_finite() {
        format!("is not finite ({value})")
    } else if min.is_some_and(|lo| value < lo) || max.is_some_and(|hi| value > hi) {
        format!(
            "{value} is outside [{}, {}]",
            min.unwrap_or(f64::NEG_INFINITY),
            max.unwrap_or(f64::INFINITY)
        )
    } else {
        return None;
    };
    Some(format!(
        "value for {:?} (value reference {vr}) {reason}",
        variable.name
    ))
}

/// Why the table refuses an Integer value: outside the variable's `min`/`max`.
fn integer_refusal(variable: &Variable, vr: ValueReference, value: i32) -> Option<String> {
    let VariableKind::Integer { min, max, .. } = &variable.kind else {
        return None;
    };
    (min.is_some_and(|lo| value < lo) || max.is_some_and(|hi| value > hi)).then(|| {
        format!(
            "value {value} for {:?} (value reference {vr}) is outside [{}, {}]",
            variable.name,
            min.unwrap_or(i32::MIN),
            max.unwrap_or(i32::MAX)
        )
    })
}

/// Boolean and String values have no range: the table refuses none.
fn no_refusal<T>(_: &Variable, _: ValueReference, _: T) -> Option<String> {
    None
}

#[cfg(test)]
mod tests;
