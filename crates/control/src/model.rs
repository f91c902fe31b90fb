//! The prediction model (paper Eq. 23, corrected per the errata) and its Taylor linearisation
//! about the reference (Eq. 24).
//!
//! State `x = [x, y, ψ, u, v, r]` (pose in the inertial frame, velocity over ground in the
//! body frame), command `τ = [X, Y, N]` (body frame):
//!
//! ```text
//! η̇ = J(ψ) ν,                      J(ψ) = [[cos ψ, -sin ψ, 0], [sin ψ, cos ψ, 0], [0, 0, 1]]
//! M ν̇ = τ - D_c(ν) + J(ψ)ᵀ F_c
//! ```
//!
//! `M = diag(m, m, I_z)` (added mass and Coriolis terms neglected, as in the paper), `F_c` a
//! known extra force in the inertial frame (the ESO's compensation). The damping has the
//! plant's law, surge `a·u + b·u|u|` with `(a, b)` interpolated from the table at the water
//! speed across the surge axis, sway the same, yaw `a·r + b·r|r|`, applied to the ground
//! velocity; `c` (a water current, inertial frame) only selects the coefficients, through the
//! cross speeds of `ν_r = ν - J(ψ)ᵀ [c_x, c_y, 0]` ([`adapted_damping`]). With `c = 0` this is
//! the still-water ("nominal") model; the adaptation sets `c` from the observed disturbance,
//! which adapts `A_t` as the paper's AMPC does (Eq. 24, `A_t(F_dis)`), while the current's push
//! itself is left to the ESO's compensation.

use nalgebra::{Matrix3, Matrix6, Vector2, Vector3, Vector6};
use robot::damping::{damping_force, DampingTable};
use serde::{Deserialize, Serialize};

use crate::params::RobotParams;
use crate::reference::ReferencePoint;

/// `J(ψ)`: body-frame velocity to pose derivative.
pub fn kinematics(psi: f64) -> Matrix3<f64> {
    let (s, c) = psi.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// An angle difference wrapped into `(-π, π]`.
pub fn wrap_angle(angle: f64) -> f64 {
    let wrapped =
        (angle + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if wrapped <= -std::f64::consts::PI {
        wrapped + std::f64::consts::TAU
    } else {
        wrapped
    }
}

/// Relative velocity to the water in the body frame, `ν - J(ψ)ᵀ [c, 0]`.
pub fn relative_velocity(psi: f64, nu: &Vector3<f64>, current: &Vector2<f64>) -> Vector3<f64> {
    nu - kinematics(psi).transpose() * Vector3::new(current.x, current.y, 0.0)
}

/// Damping coefficients `(a, b)` per axis for a relative velocity, as the plant interpolates
/// them: surge at the cross speed `v_r`, sway at `u_r`, yaw fixed.
pub fn coefficients(table: &DampingTable, nu_r: &Vector3<f64>) -> [(f64, f64); 3] {
    [
        table.surge_at(nu_r.y),
        table.sway_at(nu_r.x),
        (table.yaw.a, table.yaw.b),
    ]
}

/// Damping force and moment `D(ν_r)` (body frame) for a relative velocity.
pub fn damping(table: &DampingTable, nu_r: &Vector3<f64>) -> Vector3<f64> {
    let k = coefficients(table, nu_r);
    Vector3::new(
        damping_force(k[0].0, k[0].1, nu_r.x),
        damping_force(k[1].0, k[1].1, nu_r.y),
        damping_force(k[2].0, k[2].1, nu_r.z),
    )
}

/// The model's damping for an assumed current (paper Eq. 24, `A_t(F_dis)`): the coefficients
/// the table gives at the relative cross speeds, applied to the ground velocity `nu`.
///
/// The current only selects the coefficients; its push on the robot is not modelled here but
/// is the ESO's compensation (`ModelInputs::force`), so adaptation and observer complement
/// each other instead of both describing the same force. With no current this is `D(ν)`.
pub fn adapted_damping(
    table: &DampingTable,
    psi: f64,
    nu: &Vector3<f64>,
    current: &Vector2<f64>,
) -> Vector3<f64> {
    let k = coefficients(table, &relative_velocity(psi, nu, current));
    Vector3::new(
        damping_force(k[0].0, k[0].1, nu.x),
        damping_force(k[1].0, k[1].1, nu.y),
        damping_force(k[2].0, k[2].1, nu.z),
    )
}

/// The model's uncertain inputs: the current it assumes and the extra force it adds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ModelInputs {
    /// Water current the model's damping coefficients are chosen for, inertial frame, m/s
    /// (zero: the still-water model); see [`adapted_damping`].
    pub current: Vector2<f64>,
    /// Known extra force `[F_x, F_y]` (inertial frame, N) and moment `N` (N·m), held over the
    /// horizon: the ESO's compensation.
    pub force: Vector3<f64>,
}

/// Eq. 23 for given robot constants, damping table and model inputs.
#[derive(Clone, Copy, Debug)]
pub struct PredictionModel<'a> {
    /// Robot constants.
    pub params: &'a RobotParams,
    /// Damping table.
    pub table: &'a DampingTable,
    /// Current and compensation force.
    pub inputs: ModelInputs,
}

impl PredictionModel<'_> {
    /// `M = diag(m, m, I_z)` as a vector.
    pub fn inertia(&self) -> Vector3<f64> {
        Vector3::new(self.params.mass, self.params.mass, self.params.yaw_inertia)
    }

    /// Damping the model predicts at heading `psi` and ground velocity `nu`, body frame.
    pub fn damping(&self, psi: f64, nu: &Vector3<f64>) -> Vector3<f64> {
        adapted_damping(self.table, psi, nu, &self.inputs.current)
    }

    /// The extra force in the body frame at heading `psi`.
    pub fn extra_force_body(&self, psi: f64) -> Vector3<f64> {
        kinematics(psi).transpose() * self.inputs.force
    }

    /// `ẋ = f(x, τ)`.
    pub fn derivative(&self, x: &Vector6<f64>, tau: &Vector3<f64>) -> Vector6<f64> {
        let psi = x[2];
        let nu = x.fixed_rows::<3>(3).into_owned();
        let eta_dot = kinematics(psi) * nu;
        let force = tau - self.damping(psi, &nu) + self.extra_force_body(psi);
        let nu_dot = force.component_div(&self.inertia());
        Vector6::new(
            eta_dot.x, eta_dot.y, eta_dot.z, nu_dot.x, nu_dot.y, nu_dot.z,
        )
    }

    /// `A_t = ∂f/∂x` at `x` (Eq. 24), by central differences (step 1e-6 in SI units).
    ///
    /// `f` is affine in `τ`, so `A_t` does not depend on it and `B_t = [0; M⁻¹]` is constant:
    /// the adaptation acts on `A_t` (through the current and the interpolated coefficients)
    /// and on the reference input, not on `B_t`. Central differences average the slopes on both
    /// sides of the damping law's kinks (`|u|`, the table's breakpoints).
    pub fn jacobian(&self, x: &Vector6<f64>) -> Matrix6<f64> {
        const STEP: f64 = 1e-6;
        let zero = Vector3::zeros();
        let mut jac = Matrix6::zeros();
        for i in 0..6 {
            let mut plus = *x;
            let mut minus = *x;
            plus[i] += STEP;
            minus[i] -= STEP;
            let column =
                (self.derivative(&plus, &zero) - self.derivative(&minus, &zero)) / (2.0 * STEP);
            jac.set_column(i, &column);
        }
        jac
    }

    /// `B_t = ∂f/∂τ = [0; M⁻¹]`.
    pub fn input_matrix(&self) -> nalgebra::Matrix6x3<f64> {
        let mut b = nalgebra::Matrix6x3::zeros();
        let inertia = self.inertia();
        for i in 0..3 {
            b[(3 + i, i)] = 1.0 / inertia[i];
        }
        b
    }

    /// The reference input `τ_d = M ν̇_d + D(ν_d) - J(ψ_d)ᵀ F_c` that makes the model follow
    /// the reference point exactly.
    pub fn reference_input(&self, point: &ReferencePoint) -> Vector3<f64> {
        let psi = point.eta.z;
        let nu = point.nu();
        point.nu_dot().component_mul(&self.inertia()) + self.damping(psi, &nu)
            - self.extra_force_body(psi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(table: &DampingTable, params: &RobotParams, current: Vector2<f64>) -> Vector6<f64> {
        let m = PredictionModel {
            params,
            table,
            inputs: ModelInputs {
                current,
                force: Vector3::zeros(),
            },
        };
        m.derivative(
            &Vector6::new(0.0, 0.0, 0.0, 0.1, 0.0, 0.0),
            &Vector3::zeros(),
        )
    }

    #[test]
    fn still_water_surge_deceleration_is_eq37_over_the_mass() {
        let table = DampingTable::paper();
        let params = RobotParams::default();
        let xdot = model(&table, &params, Vector2::zeros());
        // Eq. 37 at 0.1 m/s: -0.0307·0.1 + 28.2862·0.01 = 0.279792 N; / 6.7 kg.
        assert!((xdot[3] + 0.279792 / 6.7).abs() < 1e-12);
        assert!((xdot[0] - 0.1).abs() < 1e-15);
    }

    #[test]
    fn the_adapted_damping_takes_the_currents_coefficients_but_not_its_push() {
        let table = DampingTable::paper();
        // Heading 0, 0.1 m/s surge over ground, a 0.2 m/s current along Y.
        let nu = Vector3::new(0.1, 0.0, 0.0);
        let d = adapted_damping(&table, 0.0, &nu, &Vector2::new(0.0, 0.2));
        let (a, b) = table.surge_at(0.2);
        assert!((d.x - (a * 0.1 + b * 0.01)).abs() < 1e-12);
        // The robot does not move sideways over ground, so the model feels no sway damping:
        // the current's push is the observer's to compensate.
        assert_eq!(d.y, 0.0);
        // Without a current it is the still-water damping.
        assert_eq!(
            adapted_damping(&table, 0.0, &nu, &Vector2::zeros()),
            damping(&table, &nu)
        );
    }

    #[test]
    fn a_cross_current_interpolates_the_surge_coefficients() {
        let table = DampingTable::paper();
        let params = RobotParams::default();
        // Current 0.15 m/s along Y at heading 0: v_r = -0.15, u_r = 0.1.
        let xdot = model(&table, &params, Vector2::new(0.0, 0.15));
        let (a, b) = ((-0.0307 + 7.1857) / 2.0, (28.2862 + 15.4976) / 2.0);
        assert!((xdot[3] + (a * 0.1 + b * 0.01) / 6.7).abs() < 1e-12);
    }

    #[test]
    fn jacobian_matches_the_analytic_slopes() {
        let table = DampingTable::paper();
        let params = RobotParams::default();
        let m = PredictionModel {
            params: &params,
            table: &table,
            inputs: ModelInputs::default(),
        };
        let psi = 0.3;
        let x = Vector6::new(1.0, 2.0, psi, 0.2, 0.0, 0.1);
        let a = m.jacobian(&x);
        // Kinematics: ∂ẋ/∂ψ = -sin ψ·u, ∂ẏ/∂ψ = cos ψ·u, ∂ẋ/∂u = cos ψ.
        assert!((a[(0, 2)] + psi.sin() * 0.2).abs() < 1e-8);
        assert!((a[(1, 2)] - psi.cos() * 0.2).abs() < 1e-8);
        assert!((a[(0, 3)] - psi.cos()).abs() < 1e-8);
        // Surge damping slope at v_r = 0: -(a + 2b|u|)/m.
        assert!((a[(3, 3)] + (-0.0307 + 2.0 * 28.2862 * 0.2) / 6.7).abs() < 1e-6);
        // Yaw: -(0.02 + 2·0.01·0.1)/I_z.
        assert!((a[(5, 5)] + 0.022 / params.yaw_inertia).abs() < 1e-6);
    }

    #[test]
    fn wrap_angle_stays_in_the_half_open_interval() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-15);
        assert!((wrap_angle(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }
}
