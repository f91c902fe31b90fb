//! Extended state observer (paper Eq. 31-36, errata applied), one linear third-order observer
//! per inertial axis `x`, `y`, `ψ`.
//!
//! Per axis, with measured pose `y`, known acceleration `a` (what the model in use explains:
//! `J(ψ) M⁻¹ (τ - D(ν̂))`) and the unknown remainder `d`:
//!
//! ```text
//! ż₁ = z₂ + β₁ (y - z₁),   ż₂ = z₃ + a + β₂ (y - z₁),   ż₃ = β₃ (y - z₁)
//! ```
//!
//! with `(β₁, β₂, β₃) = (3ω, 3ω², ω³)`: the error polynomial is `λ³ + β₁λ² + β₂λ + β₃ =
//! (λ + ω)³` (Eq. 35 corrected). `z₃` estimates `d`, the acceleration the model misses; the
//! disturbance force is `F = M J(ψ)ᵀ z₃` (`F_dis = MΓ + D(ν)ν` of the errata, since
//! `Γ = z₃ - M⁻¹D(ν̂)` when the model in use is the still-water one).
//!
//! Discretisation: exact for the observer itself, so it is stable for every `ω·T` (explicit
//! Euler would need `ω·T < 2`). Over one sample the known acceleration is held (zero-order
//! hold) and the measurement is interpolated linearly between two samples (first-order hold),
//! which keeps the estimate unbiased on a ramp. The matrices come from one 6×6 matrix
//! exponential (Van Loan).
//!
//! Settling: for a step of the disturbance the estimate follows `ω³/(s+ω)³`; it stays within
//! 5 % after `ω·t = 6.30`, i.e. 2.1 s at the default ω = 3 rad/s (measured in the tests).

use nalgebra::{Matrix3, Matrix6, Vector3};
use serde::{Deserialize, Serialize};

/// The per-axis update `z_k = Φ z_{k-1} + g_a a_{k-1} + g_0 y_{k-1} + g_1 y_k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EsoDiscretisation {
    phi: Matrix3<f64>,
    gain_acceleration: Vector3<f64>,
    gain_previous: Vector3<f64>,
    gain_current: Vector3<f64>,
}

impl EsoDiscretisation {
    /// Observer of bandwidth `omega` (rad/s) sampled at `sample_time` (s); both positive.
    pub fn new(omega: f64, sample_time: f64) -> Self {
        let gains = Vector3::new(3.0 * omega, 3.0 * omega * omega, omega.powi(3));
        // Augmented state [z₁, z₂, z₃, a, y, ẏ]: ż = (A - LC) z + G a + L y, ẏ' = 0.
        let mut m = Matrix6::zeros();
        for i in 0..3 {
            m[(i, 0)] = -gains[i];
            m[(i, 4)] = gains[i];
        }
        m[(0, 1)] = 1.0;
        m[(1, 2)] = 1.0;
        m[(1, 3)] = 1.0;
        m[(4, 5)] = 1.0;
        let e = (m * sample_time).exp();
        let phi = e.fixed_view::<3, 3>(0, 0).into_owned();
        let gain_acceleration = e.fixed_view::<3, 1>(0, 3).into_owned();
        let gain_hold = e.fixed_view::<3, 1>(0, 4).into_owned();
        let gain_current = e.fixed_view::<3, 1>(0, 5).into_owned() / sample_time;
        Self {
            phi,
            gain_acceleration,
            gain_previous: gain_hold - gain_current,
            gain_current,
        }
    }

    /// The per-sample error transition `Φ = exp((A - LC) T)`.
    pub fn transition(&self) -> &Matrix3<f64> {
        &self.phi
    }
}

/// Observer state of the three axes, kept across samples (and in FMU snapshots).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Eso {
    /// `[z₁, z₂, z₃]` per axis (x, y, ψ): pose, its rate, unknown acceleration.
    axes: [Vector3<f64>; 3],
    /// Measurement of the previous sample (for the first-order hold).
    last_measurement: Vector3<f64>,
    /// Known acceleration held since the previous sample.
    known_acceleration: Vector3<f64>,
    started: bool,
}

impl Eso {
    /// Whether the observer has seen its first measurement.
    pub fn is_started(&self) -> bool {
        self.started
    }

    /// Starts at pose `y` with pose rate `rate` and no disturbance.
    pub fn start(&mut self, y: Vector3<f64>, rate: Vector3<f64>) {
        for i in 0..3 {
            self.axes[i] = Vector3::new(y[i], rate[i], 0.0);
        }
        self.last_measurement = y;
        self.known_acceleration = Vector3::zeros();
        self.started = true;
    }

    /// Advances one sample to the new measurement `y` (inertial pose; the heading must be
    /// continuous with the previous one, see [`Eso::unwrap_heading`]).
    pub fn update(&mut self, d: &EsoDiscretisation, y: Vector3<f64>) {
        for i in 0..3 {
            self.axes[i] = d.phi * self.axes[i]
                + d.gain_acceleration * self.known_acceleration[i]
                + d.gain_previous * self.last_measurement[i]
                + d.gain_current * y[i];
        }
        self.last_measurement = y;
    }

    /// The measured heading moved to within π of the estimate (measurements may wrap).
    pub fn unwrap_heading(&self, psi: f64) -> f64 {
        let estimate = self.axes[2].x;
        estimate + crate::model::wrap_angle(psi - estimate)
    }

    /// Sets the acceleration the model explains, held until the next update (inertial frame).
    pub fn set_known_acceleration(&mut self, a: Vector3<f64>) {
        self.known_acceleration = a;
    }

    /// Estimated pose.
    pub fn pose(&self) -> Vector3<f64> {
        Vector3::new(self.axes[0].x, self.axes[1].x, self.axes[2].x)
    }

    /// Estimated pose rate `η̇` (inertial).
    pub fn pose_rate(&self) -> Vector3<f64> {
        Vector3::new(self.axes[0].y, self.axes[1].y, self.axes[2].y)
    }

    /// Estimated unknown acceleration `z₃` (inertial).
    pub fn unknown_acceleration(&self) -> Vector3<f64> {
        Vector3::new(self.axes[0].z, self.axes[1].z, self.axes[2].z)
    }

    /// Adds `delta` to the unknown-acceleration estimate: used when the model in use changes
    /// by `-delta`, so that model plus estimate stay what they were.
    pub fn shift_unknown_acceleration(&mut self, delta: Vector3<f64>) {
        for i in 0..3 {
            self.axes[i].z += delta[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_dynamics_are_a_triple_pole_at_minus_omega() {
        let (omega, t) = (3.0, 0.1);
        let d = EsoDiscretisation::new(omega, t);
        // exp((A-LC)T) has the triple eigenvalue e^{-ωT}: trace = 3 e^{-ωT}, det = e^{-3ωT}.
        let phi = d.transition();
        assert!((phi.trace() - 3.0 * (-omega * t).exp()).abs() < 1e-12);
        assert!((phi.determinant() - (-3.0 * omega * t).exp()).abs() < 1e-12);
        // Stable also far beyond the explicit-Euler limit ωT < 2.
        let fast = EsoDiscretisation::new(50.0, 0.1);
        assert!(fast.transition().determinant().abs() < 1.0);
        assert!((fast.transition().trace() - 3.0 * (-5.0f64).exp()).abs() < 1e-9);
    }

    #[test]
    fn ramp_measurement_is_tracked_without_bias() {
        let d = EsoDiscretisation::new(3.0, 0.1);
        let mut eso = Eso::default();
        eso.start(Vector3::zeros(), Vector3::zeros());
        for k in 1..=300 {
            let t = k as f64 * 0.1;
            eso.update(&d, Vector3::new(0.2 * t, -0.1 * t, 0.0));
        }
        assert!((eso.pose().x - 6.0).abs() < 1e-9);
        assert!((eso.pose_rate() - Vector3::new(0.2, -0.1, 0.0)).norm() < 1e-9);
        assert!(eso.unknown_acceleration().norm() < 1e-9);
    }
}
