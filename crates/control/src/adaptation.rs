//! Adaptation of the prediction model (AMPC): observed disturbance → equivalent current
//! speed → damping coefficients interpolated from the table → `A_t` (paper Sec. 2.2, 4.2).
//!
//! The mapping, in the body frame:
//! 1. The observer says which damping the robot really feels: `D̂ = D_m(ν̂) - F̂`, where `D_m` is
//!    the damping of the model in use and `F̂` the force the observer finds unexplained by it
//!    (so `D̂` does not depend on which model the observer ran with).
//! 2. Invert the table's damping law for the relative velocity `ν_r` with `D(ν_r) = D̂`:
//!    surge `a(|v_r|)·u_r + b(|v_r|)·u_r|u_r| = D̂_x`, sway `a(|u_r|)·v_r + b(|u_r|)·v_r|v_r| =
//!    D̂_y`. Each is a monotone scalar equation with a closed-form root
//!    ([`invert_damping`]); the coupling through the interpolated coefficients is resolved by
//!    alternating the two (Gauss-Seidel; the coupling gain is below 0.5, so it converges).
//! 3. The equivalent current is `c = J(ψ) (ν̂ - ν_r)` (inertial frame), low-passed with a
//!    time constant (the current is constant or slow; the inversion amplifies noise at small
//!    forces, where the damping law is flat).
//! 4. The model then takes its damping coefficients at the relative cross speeds for `c`
//!    and applies them to the ground velocity ([`crate::model::adapted_damping`]): this adapts
//!    the linearisation `A_t` and the reference input `τ_d` (the paper's `A_t(F_dis)`), while
//!    the current's push itself stays the ESO's compensation. `B_t = [0; M⁻¹]` is unaffected.

use nalgebra::{Vector2, Vector3};
use robot::damping::{damping_force, DampingTable};

use crate::model::kinematics;

/// Largest current speed the adaptation believes, m/s (table data ends at 0.3 m/s).
pub const MAX_CURRENT: f64 = 1.0;

/// The speed `w` with `damping_force(a, b, w) = force` (the law is strictly increasing).
///
/// Where the identified law holds, `b·w|w| + a·w = F` gives the closed form
/// `w = sign(F)·(√(a² + 4b|F|) - a)/(2b)` (or `F/a` for `b = 0`); near zero speed, where
/// `damping_force` departs from it to stay passive, the root is found by bisection on
/// `damping_force` itself. Returns 0 when there is no damping to invert (`a ≤ 0`, `b = 0`).
pub fn invert_damping(a: f64, b: f64, force: f64) -> f64 {
    let closed_form = if b > 0.0 {
        force.signum() * ((a * a + 4.0 * b * force.abs()).sqrt() - a) / (2.0 * b)
    } else if a > 0.0 {
        force / a
    } else {
        return 0.0;
    };
    if (damping_force(a, b, closed_form) - force).abs() <= 1e-12 * (1.0 + force.abs()) {
        return closed_form;
    }
    let (mut low, mut high) = (-closed_form.abs().max(1e-3), closed_form.abs().max(1e-3));
    while damping_force(a, b, high) < force {
        high *= 2.0;
    }
    while damping_force(a, b, low) > force {
        low *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (low + high);
        if mid <= low || mid >= high {
            break;
        }
        if damping_force(a, b, mid) < force {
            low = mid;
        } else {
            high = mid;
        }
    }
    0.5 * (low + high)
}

/// The relative velocity `[u_r, v_r]` at which the table's damping is `damping` (body frame).
///
/// `guess` starts the alternation (the previous estimate); it converges to 1e-12 m/s within a
/// few sweeps for the paper's table.
pub fn relative_velocity_for(
    table: &DampingTable,
    damping: &Vector2<f64>,
    guess: &Vector2<f64>,
) -> Vector2<f64> {
    const SWEEPS: usize = 60;
    let mut nu_r = *guess;
    for _ in 0..SWEEPS {
        let (a, b) = table.surge_at(nu_r.y);
        let u_r = invert_damping(a, b, damping.x);
        let (a, b) = table.sway_at(u_r);
        let v_r = invert_damping(a, b, damping.y);
        let next = Vector2::new(u_r, v_r);
        let change = (next - nu_r).amax();
        nu_r = next;
        if change < 1e-13 {
            break;
        }
    }
    nu_r
}

/// The current (inertial frame, m/s) that explains the observed damping `damping` of a robot
/// at heading `psi` moving at `nu` over ground (body frame); limited to [`MAX_CURRENT`].
pub fn equivalent_current(
    table: &DampingTable,
    psi: f64,
    nu: &Vector3<f64>,
    damping: &Vector2<f64>,
    guess: &Vector2<f64>,
) -> Vector2<f64> {
    let rotation = kinematics(psi);
    let guess_body = nu.xy() - (rotation.transpose() * Vector3::new(guess.x, guess.y, 0.0)).xy();
    let nu_r = relative_velocity_for(table, damping, &guess_body);
    let current_body = nu.xy() - nu_r;
    let current = (rotation * Vector3::new(current_body.x, current_body.y, 0.0)).xy();
    let speed = current.norm();
    if speed > MAX_CURRENT {
        current * (MAX_CURRENT / speed)
    } else {
        current
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{coefficients, damping, relative_velocity};

    #[test]
    fn invert_damping_inverts_the_law() {
        for (a, b) in [(-0.0307, 28.2862), (7.1857, 15.4976), (2.0, 0.0)] {
            for w in [-0.4, -0.1, -0.001, 0.0005, 0.05, 0.3] {
                let back = invert_damping(a, b, damping_force(a, b, w));
                assert!((back - w).abs() < 1e-12, "a={a} b={b} w={w} back={back}");
            }
        }
    }

    #[test]
    fn a_known_current_is_recovered_with_the_tables_coefficients() {
        let table = DampingTable::paper();
        // rect02's current (0.2, 0.2) m/s; the robot at heading 0.4 rad moving at (0.1, -0.05).
        let current = Vector2::new(0.2, 0.2);
        let psi = 0.4;
        let nu = Vector3::new(0.1, -0.05, 0.0);
        let nu_r = relative_velocity(psi, &nu, &current);
        let felt = damping(&table, &nu_r);
        let estimate = equivalent_current(&table, psi, &nu, &felt.xy(), &Vector2::zeros());
        assert!((estimate - current).norm() < 1e-10, "{estimate}");
        // The coefficients the adapted model uses are the table's interpolation at the true
        // cross speeds: surge at |v_r|, sway at |u_r|.
        let adapted = coefficients(&table, &relative_velocity(psi, &nu, &estimate));
        let (a, b) = table.surge_at(nu_r.y);
        assert!((adapted[0].0 - a).abs() < 1e-9 && (adapted[0].1 - b).abs() < 1e-9);
        let (a, b) = table.sway_at(nu_r.x);
        assert!((adapted[1].0 - a).abs() < 1e-9 && (adapted[1].1 - b).abs() < 1e-9);
        // By hand for the interpolation: |v_r| = 0.2 is 2/3 of the way from Eq. 37 to Eq. 38.
        let robot_at_rest = equivalent_current(
            &table,
            0.0,
            &Vector3::zeros(),
            &damping(&table, &Vector3::new(-0.2, -0.2, 0.0)).xy(),
            &Vector2::zeros(),
        );
        assert!((robot_at_rest - current).norm() < 1e-10);
        let k = coefficients(&table, &Vector3::new(-0.2, -0.2, 0.0));
        let third = 2.0 / 3.0;
        assert!((k[0].0 - (-0.0307 + third * (7.1857 + 0.0307))).abs() < 1e-12);
        assert!((k[0].1 - (28.2862 + third * (15.4976 - 28.2862))).abs() < 1e-12);
    }
}
