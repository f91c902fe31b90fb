//! The surrogate plant: the paper's identified 3-DOF model, integrated with fixed RK4 sub-steps.
//!
//! Equations (paper Eq. 23-24 with the errata; `M_A`, `C_RB`, `C_A` neglected as in the paper):
//!
//! ```text
//! η̇ = J(ψ) ν                                   (kinematics, see `body`)
//! ν_r = ν − R(ψ)ᵀ [c_x, c_y, 0]ᵀ                (velocity relative to the water)
//! M ν̇ = τ_applied + f_hydro(ν_r)               M = diag(m, m, I_z)
//! f_hydro = −[ F(a_u, b_u, u_r), F(a_v, b_v, v_r), F(a_n, b_n, r) ]
//! (a_u, b_u) = table.surge_at(v_r)   (a_v, b_v) = table.sway_at(u_r)   (a_n, b_n) = table.yaw
//! ```
//!
//! `F` is [`damping_force`] (`a·u + b·u|u|`, made passive near zero speed). The surge
//! coefficients are interpolated by the water's speed across the surge axis, `|v_r|`: that is
//! how the paper's Eq. 38 describes a sway disturbance (the surge curve identified under a
//! 0.3 m/s sway current), and the sway axis uses the same table by the body's symmetry. The
//! current `c` is uniform, constant over a step and given in the inertial frame. With `M`
//! constant and no added mass the current enters only through `ν_r`: a robot at rest in a
//! current is accelerated until it drifts with the water (`ν_r → 0`). The Coriolis terms the
//! paper drops are small while the heading is held (`m·r·u`), which is what the experiments do.
//!
//! Sign convention: `f_hydro` is the force **on** the body, body frame (it opposes `ν_r`).
//!
//! Integration: a communication step of any length `h > 0` is split into
//! `n = ⌈h / SUB_STEP⌉` equal RK4 sub-steps of `h/n ≤ SUB_STEP` (so no step is ever assumed to
//! divide evenly, and no sliver of a sub-step is left over). The command and the current are
//! held constant over the step; `τ_applied` follows from the command by
//! [`ThrusterLayout::allocate`].
//!
//! Measurement noise: after construction and after each step, the measured outputs are the true
//! values plus independent Gaussian noise with the configured standard deviations, drawn from a
//! PCG-64 generator seeded with `seed`. Six normals are drawn per measurement in the fixed order
//! `x, y, ψ, u, v, r` whatever the deviations are, so a zero deviation never shifts the sequence
//! of another channel. The generator is part of [`PlantState`]: restoring a snapshot reproduces
//! the noise exactly.

use nalgebra::{Matrix3, SVector, Vector2, Vector3};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::allocation::{Allocation, ThrusterLayout, DEFAULT_THRUST_MAX};
use crate::body::{inertial_to_body, kinematics, yaw_inertia, MASS};
use crate::damping::{damping_force, DampingTable};
use crate::RobotError;

/// Largest internal RK4 sub-step, s. The fastest time constant of the model is the surge
/// `m / (a + 2b|u|)` ≈ 0.4 s at 0.3 m/s under a sway current, so RK4 at 1 ms is exact to far
/// below the measurement noise while a 0.1 s control period costs 100 sub-steps of a 6-state ODE.
pub const SUB_STEP: f64 = 1e-3;

/// Standard deviations of the measurement noise (0 = none).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NoiseStd {
    /// On `x` and `y`, m.
    pub position: f64,
    /// On `ψ`, rad.
    pub heading: f64,
    /// On `u` and `v`, m/s.
    pub velocity: f64,
    /// On `r`, rad/s.
    pub yaw_rate: f64,
}

/// Everything that is fixed during a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantConfig {
    /// Mass, kg (> 0); also the added-mass-free surge and sway inertia.
    pub mass: f64,
    /// Yaw moment of inertia, kg·m² (> 0).
    pub yaw_inertia: f64,
    /// Per-propeller thrust limit, N (≥ 0).
    pub thrust_max: f64,
    /// Initial pose `[x0, y0, ψ0]`, m, m, rad.
    pub initial_pose: Vector3<f64>,
    /// Measurement noise.
    pub noise: NoiseStd,
    /// Seed of the measurement noise.
    pub seed: u64,
    /// Identified damping.
    pub damping: DampingTable,
}

impl Default for PlantConfig {
    /// The paper's robot at the origin, 1.8 N per propeller, no noise, the paper's damping.
    fn default() -> Self {
        Self {
            mass: MASS,
            yaw_inertia: yaw_inertia(MASS),
            thrust_max: DEFAULT_THRUST_MAX,
            initial_pose: Vector3::zeros(),
            noise: NoiseStd::default(),
            seed: 0,
            damping: DampingTable::paper(),
        }
    }
}

impl PlantConfig {
    /// Checks every parameter's range (names as the plant FMU calls them).
    pub fn validate(&self) -> Result<(), RobotError> {
        let positive = "finite and > 0";
        let non_negative = "finite and >= 0";
        let finite = "finite";
        let checks = [
            ("mass", self.mass, self.mass > 0.0, positive),
            (
                "yaw_inertia",
                self.yaw_inertia,
                self.yaw_inertia > 0.0,
                positive,
            ),
            (
                "thrust_max",
                self.thrust_max,
                self.thrust_max >= 0.0,
                non_negative,
            ),
            ("x0", self.initial_pose.x, true, finite),
            ("y0", self.initial_pose.y, true, finite),
            ("psi0", self.initial_pose.z, true, finite),
            (
                "noise_pos_std",
                self.noise.position,
                self.noise.position >= 0.0,
                non_negative,
            ),
            (
                "noise_psi_std",
                self.noise.heading,
                self.noise.heading >= 0.0,
                non_negative,
            ),
            (
                "noise_vel_std",
                self.noise.velocity,
                self.noise.velocity >= 0.0,
                non_negative,
            ),
            (
                "noise_rate_std",
                self.noise.yaw_rate,
                self.noise.yaw_rate >= 0.0,
                non_negative,
            ),
        ];
        for (name, value, ok, requirement) in checks {
            if !(value.is_finite() && ok) {
                return Err(RobotError::InvalidParameter {
                    name,
                    value,
                    requirement,
                });
            }
        }
        self.damping.validate()?;
        Ok(())
    }
}

/// The surrogate hydrodynamic force on the body for a velocity `nu_r = [u_r, v_r, r]` relative
/// to the water, body frame `[N, N, N·m]` (see the module docs).
pub fn surrogate_hydro_force(table: &DampingTable, nu_r: &Vector3<f64>) -> Vector3<f64> {
    let (a_u, b_u) = table.surge_at(nu_r.y);
    let (a_v, b_v) = table.sway_at(nu_r.x);
    -Vector3::new(
        damping_force(a_u, b_u, nu_r.x),
        damping_force(a_v, b_v, nu_r.y),
        damping_force(table.yaw.a, table.yaw.b, nu_r.z),
    )
}

/// One set of measured outputs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// Measured pose `[x, y, ψ]`.
    pub eta: Vector3<f64>,
    /// Measured velocity `[u, v, r]`.
    pub nu: Vector3<f64>,
}

/// Everything that changes during a run: a snapshot of it reproduces the run exactly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// Simulation time, s.
    pub time: f64,
    /// True pose `[x, y, ψ]`, inertial frame.
    pub eta: Vector3<f64>,
    /// True velocity `[u, v, r]`, body frame.
    pub nu: Vector3<f64>,
    /// Commanded `τ = [X, Y, N]`, body frame.
    pub command: Vector3<f64>,
    /// Water current `[c_x, c_y]`, inertial frame.
    pub current: Vector2<f64>,
    /// The measurement taken at `time`.
    pub measurement: Measurement,
    /// The noise generator, positioned after `measurement` was drawn.
    rng: Pcg64,
}

/// The surrogate plant: configuration, propeller layout and state.
#[derive(Clone, Debug)]
pub struct Plant {
    config: PlantConfig,
    layout: ThrusterLayout,
    state: PlantState,
}

/// The ODE state `[x, y, ψ, u, v, r]`.
type OdeState = SVector<f64, 6>;

impl Plant {
    /// A plant at rest at the configured pose at `start_time`, with zero command and current,
    /// and its first measurement drawn.
    pub fn new(config: PlantConfig, start_time: f64) -> Result<Self, RobotError> {
        config.validate()?;
        if !start_time.is_finite() {
            return Err(RobotError::InvalidParameter {
                name: "startTime",
                value: start_time,
                requirement: "finite",
            });
        }
        let mut state = PlantState {
            time: start_time,
            eta: config.initial_pose,
            nu: Vector3::zeros(),
            command: Vector3::zeros(),
            current: Vector2::zeros(),
            measurement: Measurement {
                eta: Vector3::zeros(),
                nu: Vector3::zeros(),
            },
            rng: Pcg64::seed_from_u64(config.seed),
        };
        state.measurement = measure(&config.noise, &state.eta, &state.nu, &mut state.rng);
        Ok(Self {
            config,
            layout: ThrusterLayout::default(),
            state,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }

    /// The current state (also the snapshot to hand to [`Plant::restore`]).
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// Replaces the state by a snapshot taken earlier from a plant with the same configuration.
    pub fn restore(&mut self, snapshot: PlantState) {
        self.state = snapshot;
    }

    /// Sets the commanded `τ = [X, Y, N]` (body frame) held during the following steps.
    pub fn set_command(&mut self, command: Vector3<f64>) {
        self.state.command = command;
    }

    /// Sets the uniform water current `[c_x, c_y]` (inertial frame) held during the following steps.
    pub fn set_current(&mut self, current: Vector2<f64>) {
        self.state.current = current;
    }

    /// What the propellers deliver for the present command.
    pub fn allocation(&self) -> Allocation {
        self.layout
            .allocate(&self.state.command, self.config.thrust_max)
    }

    /// Velocity relative to the water, body frame.
    pub fn relative_velocity(&self) -> Vector3<f64> {
        relative_velocity(&self.state.eta, &self.state.nu, &self.state.current)
    }

    /// The hydrodynamic force on the body now, body frame `[N, N, N·m]`.
    pub fn hydro_force(&self) -> Vector3<f64> {
        surrogate_hydro_force(&self.config.damping, &self.relative_velocity())
    }

    /// Advances by `h` seconds (finite, > 0) and takes the next measurement.
    ///
    /// On error the state is left exactly as it was.
    pub fn advance(&mut self, h: f64) -> Result<(), RobotError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(RobotError::InvalidParameter {
                name: "communicationStepSize",
                value: h,
                requirement: "finite and > 0",
            });
        }
        let tau = self.allocation().delivered;
        let inertia = Matrix3::from_diagonal(&Vector3::new(
            self.config.mass,
            self.config.mass,
            self.config.yaw_inertia,
        ));
        let inverse_inertia = inertia
            .try_inverse()
            .expect("a validated configuration has positive inertia");
        let current = self.state.current;
        let table = &self.config.damping;
        let rhs = |s: &OdeState| -> OdeState {
            let eta = s.fixed_rows::<3>(0).into_owned();
            let nu = s.fixed_rows::<3>(3).into_owned();
            let nu_r = relative_velocity(&eta, &nu, &current);
            let eta_dot = kinematics(eta.z) * nu;
            let nu_dot = inverse_inertia * (tau + surrogate_hydro_force(table, &nu_r));
            let mut d = OdeState::zeros();
            d.fixed_rows_mut::<3>(0).copy_from(&eta_dot);
            d.fixed_rows_mut::<3>(3).copy_from(&nu_dot);
            d
        };
        let n = (h / SUB_STEP * (1.0 - 1e-12)).ceil().max(1.0);
        let dt = h / n;
        let mut s = OdeState::zeros();
        s.fixed_rows_mut::<3>(0).copy_from(&self.state.eta);
        s.fixed_rows_mut::<3>(3).copy_from(&self.state.nu);
        for i in 0..n as u64 {
            let k1 = rhs(&s);
            let k2 = rhs(&(s + k1 * (0.5 * dt)));
            let k3 = rhs(&(s + k2 * (0.5 * dt)));
            let k4 = rhs(&(s + k3 * dt));
            s += (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (dt / 6.0);
            if !s.iter().all(|x| x.is_finite()) {
                return Err(RobotError::NonFiniteState {
                    after: (i + 1) as f64 * dt,
                });
            }
        }
        let state = &mut self.state;
        state.eta = s.fixed_rows::<3>(0).into_owned();
        state.nu = s.fixed_rows::<3>(3).into_owned();
        state.time += h;
        state.measurement = measure(&self.config.noise, &state.eta, &state.nu, &mut state.rng);
        Ok(())
    }
}

/// `ν − R(ψ)ᵀ [c_x, c_y, 0]`.
fn relative_velocity(
    eta: &Vector3<f64>,
    nu: &Vector3<f64>,
    current: &Vector2<f64>,
) -> Vector3<f64> {
    nu - inertial_to_body(eta.z, Vector3::new(current.x, current.y, 0.0))
}

/// The true values plus one draw of the measurement noise (order x, y, ψ, u, v, r); the
/// IB-LBM plant draws its noise the same way.
pub(crate) fn measure(
    noise: &NoiseStd,
    eta: &Vector3<f64>,
    nu: &Vector3<f64>,
    rng: &mut Pcg64,
) -> Measurement {
    let z: [f64; 6] = std::array::from_fn(|_| StandardNormal.sample(rng));
    Measurement {
        eta: eta
            + Vector3::new(
                noise.position * z[0],
                noise.position * z[1],
                noise.heading * z[2],
            ),
        nu: nu
            + Vector3::new(
                noise.velocity * z[3],
                noise.velocity * z[4],
                noise.yaw_rate * z[5],
            ),
    }
}

#[cfg(test)]
mod tests;
