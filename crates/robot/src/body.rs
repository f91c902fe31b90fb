//! The robot's rigid-body constants and planar kinematics.
//!
//! Frames: the inertial frame has axes X, Y in the horizontal plane; the body frame has its
//! x axis forward (surge) and y axis to the side (sway), both right-handed about the vertical
//! axis, the heading `ψ` measured from X towards Y. The body-to-inertial rotation is
//! `R(ψ) = [[cos ψ, -sin ψ], [sin ψ, cos ψ]]`, so `η̇ = J(ψ) ν` with `J = diag(R(ψ), 1)`.
//! The heading is not wrapped: it is continuous, which keeps its derivative equal to `r`.

use nalgebra::{Matrix3, Vector3};

/// Outer radius of the (roughly hemispherical) shell, m (paper Sec. 2).
pub const SHELL_RADIUS: f64 = 0.15;

/// Total mass of the robot, kg (paper Sec. 2).
pub const MASS: f64 = 6.7;

/// Yaw moment of inertia for a given mass: `I_z = 0.4 · m · r²`, kg·m².
///
/// The paper gives none; this is the solid-sphere value for the shell radius (0.0603 kg·m² at
/// 6.7 kg). It scales with the mass parameter so that changing the mass keeps the shape.
pub fn yaw_inertia(mass: f64) -> f64 {
    0.4 * mass * SHELL_RADIUS * SHELL_RADIUS
}

/// The planar rotation `J(ψ)` from body-frame velocity to the pose derivative.
pub fn kinematics(psi: f64) -> Matrix3<f64> {
    let (s, c) = psi.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// A horizontal vector given in the inertial frame, expressed in the body frame: `R(ψ)ᵀ w`.
///
/// The third component (yaw) is passed through unchanged.
pub fn inertial_to_body(psi: f64, w: Vector3<f64>) -> Vector3<f64> {
    kinematics(psi).transpose() * w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_inertia_is_the_solid_sphere_value() {
        // 0.4 · 6.7 · 0.15² = 0.0603 kg·m².
        assert!((yaw_inertia(MASS) - 0.0603).abs() < 1e-12);
    }

    #[test]
    fn kinematics_rotates_surge_into_the_heading() {
        let psi = 30f64.to_radians();
        let eta_dot = kinematics(psi) * Vector3::new(0.2, 0.0, 0.1);
        assert!((eta_dot.x - 0.2 * psi.cos()).abs() < 1e-15);
        assert!((eta_dot.y - 0.2 * psi.sin()).abs() < 1e-15);
        assert_eq!(eta_dot.z, 0.1);
        // Sway at heading 90° points along -X.
        let sway = kinematics(std::f64::consts::FRAC_PI_2) * Vector3::new(0.0, 1.0, 0.0);
        assert!((sway.x + 1.0).abs() < 1e-15 && sway.y.abs() < 1e-15);
    }

    #[test]
    fn inertial_to_body_inverts_the_kinematics() {
        let psi = -2.1;
        let w = Vector3::new(0.3, -0.2, 0.0);
        let back = kinematics(psi) * inertial_to_body(psi, w);
        assert!((back - w).norm() < 1e-15);
    }
}
