//! [`PlantModel`]: the surrogate [`robot::surrogate::Plant`] behind the [`FmuModel`] trait.
//!
//! Parameters may be set before `fmi2ExitInitializationMode`; every accepted set rebuilds the
//! plant at its initial state (keeping the inputs), so the outputs read during initialisation
//! always belong to the parameters set so far, and an invalid value is refused at the set that
//! brings it. Inputs are held over the following step. `f_hydro_*` and `tau_applied_*` are
//! computed from the state and the inputs at the time they are read (they depend directly on
//! `current_*` and `tau_*`); the `*_meas` outputs are drawn once per communication point.

use fmi2::abi::Status;
use fmi2::model::{FmuModel, InstantiateContext, LogSink, ModelError, ValueReference};
use nalgebra::Vector2;
use robot::body::yaw_inertia;
use robot::damping::DampingTable;
use robot::surrogate::{Plant, PlantConfig, PlantState};
use robot::RobotError;
use serde::{Deserialize, Serialize};

use crate::variables::{vr, DEFAULT_LBM_DX, LOG_PLANT};

/// File name of the damping table in the FMU's `resources/` directory.
pub const DAMPING_TABLE_FILE: &str = "damping_table.json";

/// Tag of the serialised FMU state; bumped whenever [`SavedState`] changes shape.
const STATE_FORMAT: &str = "aquafmu_plant state v1";

/// The parameter values, as set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Parameters {
    config: PlantConfig,
    fidelity: i32,
    seed: i32,
    lbm_dx: f64,
}

/// What `fmi2GetFMUstate` / `fmi2SerializeFMUstate` store: parameters plus the plant's state
/// (pose, velocity, inputs, time, last measurement, noise generator).
#[derive(Serialize, Deserialize)]
struct SavedState {
    format: String,
    parameters: Parameters,
    plant: PlantState,
}

/// The plant FMU's model.
#[derive(Debug)]
pub struct PlantModel {
    parameters: Parameters,
    plant: Plant,
}

fn invalid(value_reference: ValueReference, error: RobotError) -> ModelError {
    ModelError::InvalidValue {
        value_reference,
        reason: error.to_string(),
    }
}

impl PlantModel {
    /// A plant with the start values and the damping table of `resources/`.
    pub fn instantiate(context: &InstantiateContext) -> Result<Self, ModelError> {
        let path = context.resource(DAMPING_TABLE_FILE)?;
        let text = std::fs::read_to_string(&path).map_err(|e| {
            ModelError::Failed(format!(
                "cannot read the damping table {}: {e}",
                path.display()
            ))
        })?;
        let damping = DampingTable::from_json(&text)
            .map_err(|e| ModelError::Failed(format!("{}: {e}", path.display())))?;
        Self::with_damping(damping)
    }

    /// A plant with the start values and the given damping table.
    pub fn with_damping(damping: DampingTable) -> Result<Self, ModelError> {
        let config = PlantConfig {
            damping,
            ..PlantConfig::default()
        };
        let plant = Plant::new(config.clone(), 0.0)
            .map_err(|e| ModelError::Failed(format!("the start values are refused: {e}")))?;
        Ok(Self {
            parameters: Parameters {
                config,
                fidelity: 0,
                seed: 0,
                lbm_dx: DEFAULT_LBM_DX,
            },
            plant,
        })
    }

    /// Rebuilds the plant at its initial state at `start_time` for `parameters`, keeping the
    /// inputs; changes nothing on error.
    fn rebuild(&mut self, parameters: Parameters, start_time: f64) -> Result<(), RobotError> {
        let mut plant = Plant::new(parameters.config.clone(), start_time)?;
        plant.set_command(self.plant.state().command);
        plant.set_current(self.plant.state().current);
        self.parameters = parameters;
        self.plant = plant;
        Ok(())
    }

    fn set_parameter(
        &mut self,
        value_reference: ValueReference,
        value: f64,
    ) -> Result<(), ModelError> {
        let mut p = self.parameters.clone();
        let c = &mut p.config;
        match value_reference {
            vr::MASS => {
                c.mass = value;
                c.yaw_inertia = yaw_inertia(value);
            }
            vr::X0 => c.initial_pose.x = value,
            vr::Y0 => c.initial_pose.y = value,
            vr::PSI0 => c.initial_pose.z = value,
            vr::THRUST_MAX => c.thrust_max = value,
            vr::NOISE_POS_STD => c.noise.position = value,
            vr::NOISE_PSI_STD => c.noise.heading = value,
            vr::NOISE_VEL_STD => c.noise.velocity = value,
            vr::NOISE_RATE_STD => c.noise.yaw_rate = value,
            vr::LBM_DX => {
                // The layer passes only finite values.
                if value <= 0.0 {
                    return Err(invalid(
                        value_reference,
                        RobotError::InvalidParameter {
                            name: "lbm_dx",
                            value,
                            requirement: "finite and > 0",
                        },
                    ));
                }
                p.lbm_dx = value;
            }
            _ => return Err(ModelError::UnknownValueReference(value_reference)),
        }
        let start = self.plant.state().time;
        self.rebuild(p, start)
            .map_err(|e| invalid(value_reference, e))
    }
}

impl FmuModel for PlantModel {
    fn get_real(&self, vr: ValueReference) -> Result<f64, ModelError> {
        let s = self.plant.state();
        let c = &self.parameters.config;
        Ok(match vr {
            vr::TAU_X | vr::TAU_Y | vr::TAU_N => s.command[(vr - vr::TAU_X) as usize],
            vr::CURRENT_X | vr::CURRENT_Y => s.current[(vr - vr::CURRENT_X) as usize],
            vr::X | vr::Y | vr::PSI => s.eta[(vr - vr::X) as usize],
            vr::U | vr::V | vr::R => s.nu[(vr - vr::U) as usize],
            vr::X_MEAS | vr::Y_MEAS | vr::PSI_MEAS => s.measurement.eta[(vr - vr::X_MEAS) as usize],
            vr::U_MEAS | vr::V_MEAS | vr::R_MEAS => s.measurement.nu[(vr - vr::U_MEAS) as usize],
            vr::F_HYDRO_X | vr::F_HYDRO_Y | vr::M_HYDRO_N => {
                self.plant.hydro_force()[(vr - vr::F_HYDRO_X) as usize]
            }
            vr::TAU_APPLIED_X | vr::TAU_APPLIED_Y | vr::TAU_APPLIED_N => {
                self.plant.allocation().delivered[(vr - vr::TAU_APPLIED_X) as usize]
            }
            vr::THRUST_1..=vr::THRUST_4 => {
                self.plant.allocation().thrusts[(vr - vr::THRUST_1) as usize]
            }
            vr::MASS => c.mass,
            vr::YAW_INERTIA => c.yaw_inertia,
            vr::X0 => c.initial_pose.x,
            vr::Y0 => c.initial_pose.y,
            vr::PSI0 => c.initial_pose.z,
            vr::THRUST_MAX => c.thrust_max,
            vr::NOISE_POS_STD => c.noise.position,
            vr::NOISE_PSI_STD => c.noise.heading,
            vr::NOISE_VEL_STD => c.noise.velocity,
            vr::NOISE_RATE_STD => c.noise.yaw_rate,
            vr::LBM_DX => self.parameters.lbm_dx,
            _ => return Err(ModelError::UnknownValueReference(vr)),
        })
    }

    fn set_real(&mut self, vr: ValueReference, value: f64) -> Result<(), ModelError> {
        let s = self.plant.state();
        match vr {
            vr::TAU_X | vr::TAU_Y | vr::TAU_N => {
                let mut command = s.command;
                command[(vr - vr::TAU_X) as usize] = value;
                self.plant.set_command(command);
            }
            vr::CURRENT_X | vr::CURRENT_Y => {
                let mut current: Vector2<f64> = s.current;
                current[(vr - vr::CURRENT_X) as usize] = value;
                self.plant.set_current(current);
            }
            _ => self.set_parameter(vr, value)?,
        }
        Ok(())
    }

    fn get_integer(&self, vr: ValueReference) -> Result<i32, ModelError> {
        match vr {
            vr::FIDELITY => Ok(self.parameters.fidelity),
            vr::SEED => Ok(self.parameters.seed),
            _ => Err(ModelError::UnknownValueReference(vr)),
        }
    }

    fn set_integer(&mut self, vr: ValueReference, value: i32) -> Result<(), ModelError> {
        let mut p = self.parameters.clone();
        match vr {
            vr::FIDELITY => p.fidelity = value,
            vr::SEED => {
                p.seed = value;
                // Every i32 maps to its own u64 seed (negative seeds included).
                p.config.seed = u64::from(value as u32);
            }
            _ => return Err(ModelError::UnknownValueReference(vr)),
        }
        let start = self.plant.state().time;
        self.rebuild(p, start).map_err(|e| invalid(vr, e))
    }

    fn setup_experiment(
        &mut self,
        start_time: f64,
        _stop_time: Option<f64>,
        _tolerance: Option<f64>,
    ) -> Result<(), ModelError> {
        self.rebuild(self.parameters.clone(), start_time)
            .map_err(|e| ModelError::Failed(e.to_string()))
    }

    fn exit_initialization_mode(&mut self, log: &mut dyn LogSink) -> Result<(), ModelError> {
        if self.parameters.fidelity != 0 {
            return Err(ModelError::Failed(format!(
                "fidelity = {} (IB-LBM) is not available in this version of aquafmu_plant: \
                 the IB-LBM plant arrives with issue 4; set fidelity = 0 (surrogate)",
                self.parameters.fidelity
            )));
        }
        if log.is_enabled(LOG_PLANT) {
            let c = &self.parameters.config;
            log.log(
                Status::Ok,
                LOG_PLANT,
                &format!(
                    "surrogate plant: mass {} kg, yaw inertia {} kg.m2, thrust_max {} N, \
                     noise (pos {} m, psi {} rad, vel {} m/s, rate {} rad/s), seed {}, damping: {}",
                    c.mass,
                    c.yaw_inertia,
                    c.thrust_max,
                    c.noise.position,
                    c.noise.heading,
                    c.noise.velocity,
                    c.noise.yaw_rate,
                    self.parameters.seed,
                    c.damping.source
                ),
            );
        }
        Ok(())
    }

    fn do_step(&mut self, _time: f64, step: f64, _log: &mut dyn LogSink) -> Result<(), ModelError> {
        self.plant.advance(step).map_err(|e| match e {
            RobotError::NonFiniteState { .. } => ModelError::Discard(e.to_string()),
            _ => ModelError::Failed(e.to_string()),
        })
    }

    fn save_state(&self) -> Result<Vec<u8>, ModelError> {
        let saved = SavedState {
            format: STATE_FORMAT.to_owned(),
            parameters: self.parameters.clone(),
            plant: self.plant.state().clone(),
        };
        serde_json::to_vec(&saved)
            .map_err(|e| ModelError::Failed(format!("cannot save the state: {e}")))
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let saved: SavedState = serde_json::from_slice(bytes)
            .map_err(|e| ModelError::Failed(format!("not an aquafmu_plant state: {e}")))?;
        if saved.format != STATE_FORMAT {
            return Err(ModelError::Failed(format!(
                "state format {:?} is not {STATE_FORMAT:?}",
                saved.format
            )));
        }
        let mut plant = Plant::new(saved.parameters.config.clone(), saved.plant.time)
            .map_err(|e| ModelError::Failed(format!("the saved parameters are refused: {e}")))?;
        plant.restore(saved.plant);
        self.parameters = saved.parameters;
        self.plant = plant;
        Ok(())
    }
}
