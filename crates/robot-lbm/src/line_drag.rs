//! The robot's slender parts (legs, propeller housings) as line elements with a Morison-type
//! drag law instead of immersed-boundary markers.
//!
//! A part a cell or two across cannot be resolved by the diffuse interface: the 4-point
//! kernel carries fluid about 1.2 Δx beyond the markers, so the legs (30 mm) and housings
//! (60 mm) were several times too thick on every affordable grid and the robot's damping fell
//! linearly with Δx. Each element `i` (centre `x_i`, unit axis `t_i`, diameter `d`, length `l`)
//! instead feels
//!
//! ```text
//! F_i = ½ ρ C_d(Re_n) d l |w_n| w_n  +  ½ ρ C_x A_x |w_a| w_a,     w = u(x_i) - U(x_i)
//! ```
//!
//! with `w_n` the part of the relative velocity `w` normal to `t_i`, `w_a` the axial part,
//! `u` the fluid velocity interpolated with the immersed boundary's kernel
//! ([`lbm::PointForces`]) and `U` the body's. `C_d` is the cross-flow drag of a circular
//! cylinder, `C_d∞ = 1 + 10 Re_n^(-2/3)` (White 1991, *Viscous Fluid Flow*, Eq. 3-225, for
//! 1 < Re < 2·10⁵; the robot's parts see Re_n = |w_n| d / ν ≈ 10³-10⁴), times the finite
//! cylinder's factor for a part with two free ends (the housings); `C_x A_x` is the end-on drag
//! of such a part (both from *Aeronautical Engineer's Data Book*, Fig. 5.13b; see
//! [`end_on_drag`]). The legs, joined to the dome and to a housing, are long cylinders with no
//! end drag. The reaction `-F_i` is spread into the fluid with the same kernel, so the parts
//! make wakes and the dome feels them. No added mass of the parts' own (`C_m ρ π d²/4 l`, 1.2 kg
//! for the eight parts in cross-flow): it is small beside the dome's added mass in the lattice
//! ([`crate::rigid_body`]).
//!
//! # The fluid the element slows itself
//!
//! The sampled velocity is not the undisturbed one: the spread force has already slowed the
//! fluid crossing the kernel. A parcel crossing the kernel at the sampled speed `w_I` loses
//! `f / (ρ w_I)` times the kernel's integral up to it; interpolated with the same kernel that
//! is `w - w_I = (3/16) f' / (ρ w_I Δx)` for a force `f' = ½ ρ C_d d w²` per unit length (half
//! the kernel's streamwise integral, and Peskin's kernel's `Σ_j φ(r - j)² = 3/8` across), i.e.
//! `s w² = w_I (w - w_I)` with `s = 3 C_d d / (32 Δx)` — the actuator disc's momentum balance
//! `f' = 2 ρ b w_I (w - w_I)` on the kernel's width `b = 8/3 Δx`. The force uses its root
//! `w = w_I (1 - √(1 - 4s)) / (2s)` ([`undisturbed_ratio`]). Measured on a rod of the legs'
//! 30 mm in the towing tunnel at 0.2 m/s (`examples/tunnel_bodies.rs`), the drag over its law
//! in the undisturbed stream is 1.038 / 1.046 / 1.058 / 1.077 at Δx = 0.05 / 0.035 / 0.025 /
//! 0.0175 m (with the former TRT collision 1.024 / 1.023 / 1.017 / 0.971, and with the linear
//! estimate `w = w_I / (1 - s)` there 1.017 / 1.008 / 0.984 / 0.896); without a correction
//! 0.923 / 0.839 / 0.774 at 0.05 / 0.025 / 0.0175 m.
//!
//! # In the free body's implicit step
//!
//! About the present relative velocity the drag is linear (Picard): `F_i = D_i (u_i - B_i q)`
//! with `D_i = c_n (I - t tᵀ) + c_a t tᵀ`, `c_n = ½ ρ C_d d l |w_n| (w/w_I)²` and
//! `c_a = ½ ρ C_x A_x |w_a|`, `B_i` the map from the body velocity `q` to the element's. Its
//! generalised load `A - K q` adds to the immersed boundary's in the implicit solve, which stays
//! stable at any drag.

use lbm::{Fluid, PointForces, Real};
use nalgebra::{Matrix3, Vector3};

use crate::geometry::rotate_z_by;
use crate::rigid_body::BodyState;
use crate::Error;

/// One straight piece of a slender part, body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineElement {
    /// Midpoint, m.
    pub centre: [f64; 3],
    /// Unit vector along the part's axis.
    pub axis: [f64; 3],
    /// Diameter, m.
    pub diameter: f64,
    /// Length, m.
    pub length: f64,
    /// Cross-flow drag of the part over that of an infinite cylinder (1 for a leg).
    pub cross_factor: f64,
    /// The element's share of the part's end-on drag area `C_x π d²/4`, m² (0 for a leg).
    pub end_drag_area: f64,
}

/// The cylinder from `ends[0]` to `ends[1]` of radius `r` as line elements at most `spacing`
/// long along the stretch of its axis that is not `covered` (a leg's end inside its housing
/// carries no drag). With both ends free (not `attached`) the cross-flow drag takes the finite
/// cylinder's factor and the ends their end-on drag ([`end_on_drag`]); a part attached at an
/// end (a leg) is a long cylinder without end drag.
pub fn cylinder_elements(
    [a, b]: [[f64; 3]; 2],
    r: f64,
    spacing: f64,
    covered: impl Fn([f64; 3]) -> bool,
    attached: impl Fn([f64; 3]) -> bool,
) -> Vec<LineElement> {
    let axis: [f64; 3] = core::array::from_fn(|k| b[k] - a[k]);
    let len = axis.iter().map(|c| c * c).sum::<f64>().sqrt();
    let n = axis.map(|c| c / len);
    let at = |t: f64| core::array::from_fn(|k| a[k] + t * n[k]);
    const SAMPLES: usize = 1000;
    let exposed: Vec<f64> = (0..SAMPLES)
        .map(|i| (i as f64 + 0.5) / SAMPLES as f64 * len)
        .filter(|&t| !covered(at(t)))
        .collect();
    let (Some(first), Some(last)) = (exposed.first(), exposed.last()) else {
        return Vec::new();
    };
    let half = 0.5 * len / SAMPLES as f64;
    let (t0, t1) = (first - half, last + half);
    let count = ((t1 - t0) / spacing).ceil().max(1.0) as usize;
    let piece = (t1 - t0) / count as f64;
    let (cross_factor, end_area) = if attached(a) || attached(b) {
        (1.0, 0.0)
    } else {
        let (cross, axial) = end_on_drag(len / (2.0 * r));
        (cross, axial * core::f64::consts::PI * r * r)
    };
    (0..count)
        .map(|i| LineElement {
            centre: at(t0 + (i as f64 + 0.5) * piece),
            axis: n,
            diameter: 2.0 * r,
            length: piece,
            cross_factor,
            end_drag_area: end_area / count as f64,
        })
        .collect()
}

/// Drag coefficient of an infinite circular cylinder in cross-flow at Reynolds number `re`
/// (White 1991, Eq. 3-225; `re` below 1 counts as 1).
pub fn cylinder_drag(re: f64) -> f64 {
    1.0 + 10.0 * re.max(1.0).powf(-2.0 / 3.0)
}

/// A circular cylinder with two free ends of length over diameter `aspect`: its cross-flow drag
/// over the infinite cylinder's, and its end-on drag coefficient on the end disc
/// (*Aeronautical Engineer's Data Book*, Fig. 5.13b, Re ≈ 10⁵: cross-flow C_d 0.63, 0.68,
/// 0.74, 0.82, 0.98 at l/d = 1, 2, 5, 10, 40 against 1.20 for l/d → ∞; end-on 0.91, 0.85,
/// 0.87, 0.99 at l/d = 1, 2, 4, 7); linear between the tabulated ratios, the end values beyond.
pub fn end_on_drag(aspect: f64) -> (f64, f64) {
    const CROSS: [(f64, f64); 5] = [
        (1.0, 0.63),
        (2.0, 0.68),
        (5.0, 0.74),
        (10.0, 0.82),
        (40.0, 0.98),
    ];
    const END_ON: [(f64, f64); 4] = [(1.0, 0.91), (2.0, 0.85), (4.0, 0.87), (7.0, 0.99)];
    let table = |rows: &[(f64, f64)]| {
        let x = aspect.clamp(rows[0].0, rows[rows.len() - 1].0);
        rows.windows(2)
            .find(|w| x <= w[1].0)
            .map_or(rows[rows.len() - 1].1, |w| {
                w[0].1 + (w[1].1 - w[0].1) * (x - w[0].0) / (w[1].0 - w[0].0)
            })
    };
    (table(&CROSS) / 1.20, table(&END_ON))
}

/// The factor `w / w_I = (1 - √(1 - 4s)) / (2s)` from the sampled to the undisturbed relative
/// velocity of an element of drag coefficient `cd` and diameter `d` on a grid of spacing `dx`
/// (module docs; 1 + s + 2s² + … for a thin element). From `s = 1/4` on (the element would
/// halve the speed of the fluid crossing its kernel: a part the grid resolves) it stays 2.
pub fn undisturbed_ratio(cd: f64, d: f64, dx: f64) -> f64 {
    let s = 3.0 * cd * d / (32.0 * dx);
    if s >= 0.25 {
        2.0
    } else if s > 0.0 {
        (1.0 - (1.0 - 4.0 * s).sqrt()) / (2.0 * s)
    } else {
        1.0
    }
}

/// The line elements of one body coupled to a fluid: sampled each lattice step, linearised
/// about the present velocity and spread back.
#[derive(Clone, Debug, Default)]
pub struct LineDrag {
    forces: PointForces,
    /// Element centres relative to the body origin (fluid frame) and the sampled fluid
    /// velocity there.
    arms: Vec<[f64; 3]>,
    sampled: Vec<[f64; 3]>,
    /// `D_i` per element.
    drag: Vec<Matrix3<f64>>,
}

impl LineDrag {
    /// Samples the fluid at the elements of `lines` (body frame) placed at `state` and
    /// linearises their drag about the state's velocity.
    pub fn gather<R: Real>(
        &mut self,
        fluid: &Fluid<R>,
        lines: &[LineElement],
        state: &BodyState,
    ) -> Result<(), Error> {
        let units = *fluid.units();
        let turn = state.heading.sin_cos();
        let c = state.position;
        self.arms.clear();
        self.arms
            .extend(lines.iter().map(|l| rotate_z_by(l.centre, turn)));
        let points: Vec<[f64; 3]> = self
            .arms
            .iter()
            .map(|r| core::array::from_fn(|k| c[k] + r[k]))
            .collect();
        self.sampled.clear();
        self.sampled
            .extend_from_slice(self.forces.sample(fluid, &points)?);
        self.drag.clear();
        for ((line, arm), u) in lines.iter().zip(&self.arms).zip(&self.sampled) {
            let t = Vector3::from(rotate_z_by(line.axis, turn));
            let w = Vector3::from(*u) - Vector3::from(body_velocity(state.velocity, *arm));
            let along = t.dot(&w);
            let normal = (w - t * along).norm();
            let cd = line.cross_factor * cylinder_drag(normal * line.diameter / units.viscosity);
            let gain = undisturbed_ratio(cd, line.diameter, units.dx).powi(2);
            let c_n = 0.5 * units.density * cd * line.diameter * line.length * normal * gain;
            let c_a = 0.5 * units.density * line.end_drag_area * along.abs();
            let tt = t * t.transpose();
            self.drag.push((Matrix3::identity() - tt) * c_n + tt * c_a);
        }
        Ok(())
    }

    /// `(K, A)` of the elements' generalised load `A - K q` on the body (module docs).
    pub fn linear_response(&self) -> (Matrix3<f64>, Vector3<f64>) {
        let mut k = Matrix3::zeros();
        let mut a = Vector3::zeros();
        for ((d, arm), u) in self.drag.iter().zip(&self.arms).zip(&self.sampled) {
            let b = Matrix3::new(1.0, 0.0, -arm[1], 0.0, 1.0, arm[0], 0.0, 0.0, 0.0);
            k += b.transpose() * d * b;
            a += b.transpose() * d * Vector3::from(*u);
        }
        (k, a)
    }

    /// Spreads the reactions of the elements' drag with the body moving at `q` into the fluid
    /// and returns their generalised load `[F_x, F_y, N]` on the body.
    pub fn spread<R: Real>(
        &mut self,
        fluid: &mut Fluid<R>,
        q: [f64; 3],
    ) -> Result<[f64; 3], Error> {
        let mut load = [0.0; 3];
        let reactions: Vec<[f64; 3]> = self
            .drag
            .iter()
            .zip(&self.arms)
            .zip(&self.sampled)
            .map(|((d, arm), u)| {
                let w = Vector3::from(*u) - Vector3::from(body_velocity(q, *arm));
                let f = d * w;
                load[0] += f[0];
                load[1] += f[1];
                load[2] += arm[0] * f[1] - arm[1] * f[0];
                [-f[0], -f[1], -f[2]]
            })
            .collect();
        self.forces.spread(fluid, &reactions)?;
        Ok(load)
    }
}

/// Velocity of the body point at `arm` from the origin for `q = [V_x, V_y, r]`.
fn body_velocity(q: [f64; 3], arm: [f64; 3]) -> [f64; 3] {
    [q[0] - q[2] * arm[1], q[1] + q[2] * arm[0], 0.0]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{RobotDimensions, Surface};

    /// The robot's legs and housings as line elements: the legs' stretch outside the housings
    /// without end drag, the housings whole with the short cylinder's factors, elements at most
    /// the spacing long, turned with the surface.
    #[test]
    fn the_robot_has_its_legs_and_housings_as_line_elements() {
        let d = RobotDimensions::default();
        let spacing = 0.02;
        let s = Surface::robot(&d, spacing);
        let (legs, housings): (Vec<_>, Vec<_>) = s
            .lines
            .iter()
            .partition(|l| (l.diameter - 2.0 * d.leg_radius).abs() < 1e-12);
        let leg = (d.housing_reach - d.leg_root_radius).hypot(d.housing_height);
        let total = |v: &[&LineElement]| v.iter().map(|l| l.length).sum::<f64>();
        assert!((total(&legs) - 4.0 * (leg - d.housing_radius)).abs() < 4e-3 * leg);
        assert!(legs
            .iter()
            .all(|l| l.cross_factor == 1.0 && l.end_drag_area == 0.0));
        assert!((total(&housings) - 4.0 * d.housing_length).abs() < 1e-12);
        let (cross, end_on) = end_on_drag(d.housing_length / (2.0 * d.housing_radius));
        let end_area: f64 = housings.iter().map(|l| l.end_drag_area).sum();
        let disc = core::f64::consts::PI * d.housing_radius.powi(2);
        assert!((end_area - 4.0 * end_on * disc).abs() < 1e-12, "{end_area}");
        assert!(housings
            .iter()
            .all(|l| l.cross_factor == cross && l.axis[2] == 0.0));
        assert!(s.lines.iter().all(|l| l.length <= spacing + 1e-12));
        let turned = s.rotated(0.5);
        let (l, t) = (s.lines[3], turned.lines[3]);
        assert!((t.centre[2] - l.centre[2]).abs() < 1e-15);
        assert!((t.axis[0] - (0.5f64.cos() * l.axis[0] - 0.5f64.sin() * l.axis[1])).abs() < 1e-15);
    }

    #[test]
    fn the_tables_and_the_correlation_give_the_published_values() {
        assert!((cylinder_drag(1e3) - 1.1).abs() < 1e-12);
        assert!((cylinder_drag(1e4) - 1.0215).abs() < 1e-4);
        let (cross, end) = end_on_drag(1.0);
        assert!((cross * 1.2 - 0.63).abs() < 1e-12 && (end - 0.91).abs() < 1e-12);
        // the housings' 80 mm / 60 mm
        let (cross, end) = end_on_drag(4.0 / 3.0);
        assert!((cross * 1.2 - (0.63 + 0.05 / 3.0)).abs() < 1e-12, "{cross}");
        assert!((end - (0.91 - 0.02)).abs() < 1e-12, "{end}");
        assert_eq!(end_on_drag(100.0), (0.98 / 1.2, 0.99));
        // s = 0.06: the root of s w² = w_I (w - w_I)
        let ratio = undisturbed_ratio(1.0, 0.032, 0.05);
        assert!(
            (0.06 * ratio * ratio - (ratio - 1.0)).abs() < 1e-12,
            "{ratio}"
        );
        assert!((undisturbed_ratio(1.0, 1e-9, 0.05) - 1.0).abs() < 1e-6);
        assert_eq!(undisturbed_ratio(1.0, 1.0, 0.05), 2.0);
        assert_eq!(undisturbed_ratio(0.0, 0.03, 0.05), 1.0);
    }
}
