//! The robot (and a plain sphere) as a closed Lagrangian surface for the immersed boundary.
//!
//! Body frame: origin at the centre of the shell's sphere (the middle of the flat base of the
//! hemisphere), x forward (surge), y to the left (sway), z up. Centre of gravity and buoyancy
//! are taken at the origin (paper Sec. 2: they almost coincide).
//!
//! The ASR-V robot, simplified (paper Fig. 1-2; the paper gives only the shell radius, the
//! rest is our choice and listed in [`RobotDimensions`]):
//! - a hemispherical shell of radius 0.15 m above a flat circular base at z = 0;
//! - four legs in an X arrangement at leg angles 45°, 135°, 225°, 315° from the surge axis
//!   (the layout of [`crate::allocation`]), straight circular cylinders from the rim of the
//!   base, slanting outwards and down to the propeller housings;
//! - four propeller housings, short closed cylinders centred at the allocation's lever arm
//!   (0.2 m from the vertical axis) with their axes horizontal and perpendicular to their leg
//!   (the direction each propeller pushes).
//!
//! Parts thinner than [`LINE_DIAMETER`] (the legs and housings) are not resolved: they are
//! line elements ([`LineElement`], [`crate::line_drag`]) with a drag law, because the immersed
//! boundary's diffuse interface makes a body one or two cells across several times too thick
//! (the robot's damping then fell linearly with the grid). The surface of the union of the
//! other parts (the dome) is sampled with markers about `spacing` apart (≈ Δx): each part's
//! surface is sampled on its own (Fibonacci points on the dome, rings on discs and cylinders,
//! equal areas within a part), and markers inside another part are dropped, so what remains
//! is the closed outer surface. Enclosed volume and yaw moment of the enclosed volume (needed
//! by the rigid-body coupling's internal-fluid correction) are integrated numerically from the
//! point-membership test on a fine grid.

use core::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use robot::allocation::LEVER_ARM;
use robot::body::SHELL_RADIUS;

use crate::line_drag::{self, LineElement};

/// Parts thinner than this are line elements, not resolved surfaces, m: 2 cells of the
/// plant's operating grid (Δx = 0.05 m), so that the legs (30 mm) and housings (60 mm) are
/// line elements on every grid and the dome (0.3 m across) is resolved on every grid.
pub const LINE_DIAMETER: f64 = 0.1;

/// Dimensions of the simplified robot, m (see the module docs; our choice except the shell).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotDimensions {
    /// Radius of the hemispherical shell (paper: 0.15 m).
    pub shell_radius: f64,
    /// Radius at which the legs leave the base.
    pub leg_root_radius: f64,
    /// Radius of a leg's cylinder.
    pub leg_radius: f64,
    /// Horizontal distance of a propeller housing's centre from the vertical axis (the
    /// allocation's lever arm).
    pub housing_reach: f64,
    /// Height of a housing's centre (negative: below the base).
    pub housing_height: f64,
    /// Radius of a housing's cylinder.
    pub housing_radius: f64,
    /// Length of a housing along the propeller axis.
    pub housing_length: f64,
}

impl Default for RobotDimensions {
    fn default() -> Self {
        Self {
            shell_radius: SHELL_RADIUS,
            leg_root_radius: 0.11,
            leg_radius: 0.015,
            housing_reach: LEVER_ARM,
            housing_height: -0.07,
            housing_radius: 0.03,
            housing_length: 0.08,
        }
    }
}

/// A closed rigid surface sampled by markers, body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// Marker positions relative to the body origin, m.
    pub points: Vec<[f64; 3]>,
    /// Surface area each marker represents, m².
    pub areas: Vec<f64>,
    /// The parts too thin to resolve, as line elements (body frame).
    pub lines: Vec<LineElement>,
    /// Volume enclosed by the markers, m³.
    pub volume: f64,
    /// `∫ (x² + y²) dV` over the enclosed volume, m⁵ (times ρ: the enclosed fluid's yaw inertia).
    pub yaw_moment: f64,
    /// Largest horizontal distance of a marker or line element from the vertical axis, m.
    pub horizontal_extent: f64,
    /// Lowest and highest marker or line-element height, m.
    pub vertical_extent: [f64; 2],
    /// The solid the markers sample (for the signed distance).
    shape: Shape,
    /// Turn of the markers relative to the solid's own frame (see [`Self::rotated`]), rad.
    turn: f64,
}

/// The analytic solid behind a [`Surface`].
#[derive(Clone, Debug, PartialEq)]
enum Shape {
    Sphere(f64),
    /// Convex parts, each with a ball that contains it.
    Union {
        parts: Vec<Part>,
        balls: Vec<Ball>,
    },
}

/// A ball `(centre, radius)` containing a part. A part's signed distance is at least the
/// distance to its ball, `|p - c| - R`, everywhere: outside, the part lies within R of c;
/// inside, the largest ball about p in the part lies in the containing ball. (The dome's
/// `max(|x| - r, -z)` is at least `|x| - r` term by term.)
type Ball = ([f64; 3], f64);

/// Slack on the bounding-ball test of [`Surface::signed_distance_below`], m: far above the
/// rounding of the distances at the robot's size (1e-17 m), so that the test never skips a
/// part it needs.
const BALL_SLACK: f64 = 1e-9;

impl Surface {
    /// A sphere of `radius` about the origin, markers about `spacing` apart (exact volume).
    pub fn sphere(radius: f64, spacing: f64) -> Self {
        let (points, areas) = sphere_points(radius, spacing, |_| true);
        let volume = 4.0 / 3.0 * PI * radius.powi(3);
        Self::finish(
            (points, areas, Vec::new()),
            volume,
            0.4 * volume * radius * radius,
            Shape::Sphere(radius),
        )
    }

    /// The simplified robot (module docs): markers about `spacing` apart on the parts at
    /// least [`LINE_DIAMETER`] thick, line elements at most `spacing` long for the others.
    pub fn robot(dims: &RobotDimensions, spacing: f64) -> Self {
        let all = parts(dims);
        let (parts, slender): (Vec<Part>, Vec<Part>) =
            all.iter().partition(|p| p.thickness() >= LINE_DIAMETER);
        let lines = slender
            .iter()
            .flat_map(|part| part.line_elements(&all, spacing))
            .collect();
        let mut points = Vec::new();
        let mut areas = Vec::new();
        for (i, part) in parts.iter().enumerate() {
            let (p, a) = part.sample(spacing);
            for (x, area) in p.into_iter().zip(a) {
                let covered = parts
                    .iter()
                    .enumerate()
                    .any(|(j, other)| j != i && other.contains_strictly(x, 1e-9));
                if !covered {
                    points.push(x);
                    areas.push(area);
                }
            }
        }
        let (volume, yaw_moment) = integrate_volume(&parts, dims);
        let balls = parts.iter().map(Part::bounding_ball).collect();
        Self::finish(
            (points, areas, lines),
            volume,
            yaw_moment,
            Shape::Union { parts, balls },
        )
    }

    fn finish(
        (points, areas, lines): (Vec<[f64; 3]>, Vec<f64>, Vec<LineElement>),
        volume: f64,
        yaw_moment: f64,
        shape: Shape,
    ) -> Self {
        // a line element's ends, widened by its radius
        let ends: Vec<([f64; 3], f64)> = lines
            .iter()
            .flat_map(|l| {
                let h = l.axis.map(|c| 0.5 * l.length * c);
                let r = 0.5 * l.diameter;
                [(add(l.centre, h), r), (sub(l.centre, h), r)]
            })
            .chain(points.iter().map(|p| (*p, 0.0)))
            .collect();
        let horizontal_extent = ends
            .iter()
            .map(|(p, r)| p[0].hypot(p[1]) + r)
            .fold(0.0, f64::max);
        let vertical_extent = ends
            .iter()
            .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], (p, r)| {
                [lo.min(p[2] - r), hi.max(p[2] + r)]
            });
        Self {
            points,
            areas,
            lines,
            volume,
            yaw_moment,
            horizontal_extent,
            vertical_extent,
            shape,
            turn: 0.0,
        }
    }

    /// Signed distance (negative inside) from `p` (body frame) to the solid, m; exact for the
    /// sphere, a close bound for the union (the minimum of the parts' distances).
    pub fn signed_distance(&self, p: [f64; 3]) -> f64 {
        let p = rotate_z(p, -self.turn);
        match &self.shape {
            Shape::Sphere(r) => norm(p) - r,
            Shape::Union { parts, .. } => parts
                .iter()
                .map(|q| q.signed_distance(p))
                .fold(f64::INFINITY, f64::min),
        }
    }

    /// [`Self::signed_distance`] where that is below `limit` [m], bit for bit; elsewhere some
    /// value ≥ `limit`. Skips the parts whose bounding ball is `limit` or farther away (they
    /// cannot be the nearest below `limit`), so a query near the body costs one or two parts
    /// instead of all nine.
    pub fn signed_distance_below(&self, p: [f64; 3], limit: f64) -> f64 {
        let p = rotate_z(p, -self.turn);
        match &self.shape {
            Shape::Sphere(r) => norm(p) - r,
            Shape::Union { parts, balls } => parts
                .iter()
                .zip(balls)
                .filter(|(_, (centre, radius))| {
                    let reach = radius + limit + BALL_SLACK;
                    let d = sub(p, *centre);
                    reach > 0.0 && dot(d, d) < reach * reach
                })
                .map(|(q, _)| q.signed_distance(p))
                .fold(f64::INFINITY, f64::min),
        }
    }

    /// Volume (m³) and yaw moment `∫ (x² + y²) dV` (m⁵) of the solid grown by `margin` m (all
    /// points less than `margin` outside it): exact for the sphere, a midpoint rule on a grid
    /// of `margin / 12` (at most 5 mm) for the union.
    pub fn dilated(&self, margin: f64) -> (f64, f64) {
        let bounds = |parts: &[Part]| {
            parts.iter().map(Part::bounding_box).fold(
                [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]],
                |[lo, hi], [a, b]| {
                    [
                        core::array::from_fn(|k| lo[k].min(a[k] - margin)),
                        core::array::from_fn(|k| hi[k].max(b[k] + margin)),
                    ]
                },
            )
        };
        match &self.shape {
            Shape::Sphere(r) => {
                let grown = r + margin.max(0.0);
                let volume = 4.0 / 3.0 * PI * grown.powi(3);
                (volume, 0.4 * volume * grown * grown)
            }
            Shape::Union { parts, .. } => {
                let h = (margin / 12.0).clamp(1e-3, 5e-3);
                let [lo, hi] = bounds(parts);
                let n: [usize; 3] = core::array::from_fn(|k| ((hi[k] - lo[k]) / h).ceil() as usize);
                let cell = h * h * h;
                let (mut volume, mut moment) = (0.0, 0.0);
                for i in 0..n[0] {
                    for j in 0..n[1] {
                        for k in 0..n[2] {
                            let p = [i, j, k].map(|c| c as f64 + 0.5);
                            let p: [f64; 3] = core::array::from_fn(|a| lo[a] + p[a] * h);
                            if parts.iter().any(|q| q.signed_distance(p) < margin) {
                                volume += cell;
                                moment += cell * (p[0] * p[0] + p[1] * p[1]);
                            }
                        }
                    }
                }
                (volume, moment)
            }
        }
    }

    /// The same solid with its markers moved `depth` [m] inside the surface along the inward
    /// normal, each keeping its area: the diffuse interface of the immersed boundary makes the
    /// forced body thicker than its markers (by about `lbm::cases::IB_WALL_OFFSET` cells,
    /// measured with three forcing passes), so retracted markers put the hydrodynamic surface
    /// back on the solid's. A part thinner than `2 depth` collapses onto its axis. Volume, yaw moment and the signed
    /// distance stay those of the solid.
    pub fn retracted(&self, depth: f64) -> Self {
        let mut out = self.clone();
        for p in &mut out.points {
            let local = rotate_z(*p, -self.turn);
            let moved = match &self.shape {
                Shape::Sphere(r) => local.map(|c| c * (r - depth).max(0.0) / r),
                Shape::Union { parts, .. } => {
                    let nearest = parts
                        .iter()
                        .min_by(|a, b| {
                            a.signed_distance(local)
                                .abs()
                                .total_cmp(&b.signed_distance(local).abs())
                        })
                        .expect("a union has parts");
                    nearest.retract(local, depth)
                }
            };
            *p = rotate_z(moved, self.turn);
        }
        out
    }

    /// Total surface area, m².
    pub fn area(&self) -> f64 {
        self.areas.iter().sum()
    }

    /// The same surface turned by `angle` (rad) about the vertical axis (a deflection angle).
    pub fn rotated(&self, angle: f64) -> Self {
        let mut out = self.clone();
        for p in &mut out.points {
            *p = rotate_z(*p, angle);
        }
        for l in &mut out.lines {
            l.centre = rotate_z(l.centre, angle);
            l.axis = rotate_z(l.axis, angle);
        }
        out.turn += angle;
        out
    }

    /// Writes the marker positions in a frame where the body origin is at `centre` with
    /// heading `psi` into `out` (its allocation reused).
    pub fn place_into(&self, centre: [f64; 3], psi: f64, out: &mut Vec<[f64; 3]>) {
        let turn = psi.sin_cos();
        out.clear();
        out.extend(self.points.iter().map(|p| {
            let r = rotate_z_by(*p, turn);
            [centre[0] + r[0], centre[1] + r[1], centre[2] + r[2]]
        }));
    }
}

/// `p` turned by `angle` about the z axis.
pub fn rotate_z(p: [f64; 3], angle: f64) -> [f64; 3] {
    rotate_z_by(p, angle.sin_cos())
}

/// `p` turned about the z axis by the angle whose `(sin, cos)` is given (one `sin_cos` for
/// many points).
pub fn rotate_z_by(p: [f64; 3], (s, c): (f64, f64)) -> [f64; 3] {
    [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]
}

/// One convex primitive of the robot.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Part {
    /// Upper half ball of radius `r` about the origin (z ≥ 0).
    Dome { r: f64 },
    /// Solid cylinder from `a` to `b` of radius `r`.
    Cylinder { a: [f64; 3], b: [f64; 3], r: f64 },
}

fn parts(d: &RobotDimensions) -> Vec<Part> {
    let mut parts = vec![Part::Dome { r: d.shell_radius }];
    for i in 0..4 {
        let theta = FRAC_PI_4 + i as f64 * FRAC_PI_2;
        let (s, c) = theta.sin_cos();
        let root = [d.leg_root_radius * c, d.leg_root_radius * s, 0.0];
        let centre = [d.housing_reach * c, d.housing_reach * s, d.housing_height];
        parts.push(Part::Cylinder {
            a: root,
            b: centre,
            r: d.leg_radius,
        });
        let axis = [-s, c, 0.0]; // the propeller's thrust direction, perpendicular to the leg
        let h = 0.5 * d.housing_length;
        parts.push(Part::Cylinder {
            a: [centre[0] - h * axis[0], centre[1] - h * axis[1], centre[2]],
            b: [centre[0] + h * axis[0], centre[1] + h * axis[1], centre[2]],
            r: d.housing_radius,
        });
    }
    parts
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Two unit vectors completing the unit vector `n` to an orthonormal basis.
fn basis(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let helper = if n[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let e1 = {
        let c = [
            helper[1] * n[2] - helper[2] * n[1],
            helper[2] * n[0] - helper[0] * n[2],
            helper[0] * n[1] - helper[1] * n[0],
        ];
        let l = norm(c);
        [c[0] / l, c[1] / l, c[2] / l]
    };
    let e2 = [
        n[1] * e1[2] - n[2] * e1[1],
        n[2] * e1[0] - n[0] * e1[2],
        n[0] * e1[1] - n[1] * e1[0],
    ];
    (e1, e2)
}

impl Part {
    /// The part's smallest dimension across, m: the dome's height, a cylinder's diameter.
    fn thickness(&self) -> f64 {
        match *self {
            Part::Dome { r } => r,
            Part::Cylinder { r, .. } => 2.0 * r,
        }
    }

    /// A cylinder as line elements at most `spacing` long ([`line_drag::cylinder_elements`]):
    /// covered where it lies inside another part of `all`, attached at an end inside or on
    /// another part; the dome is never a line.
    fn line_elements(&self, all: &[Part], spacing: f64) -> Vec<LineElement> {
        let Part::Cylinder { a, b, r } = *self else {
            return Vec::new();
        };
        let others = || all.iter().filter(|p| *p != self);
        line_drag::cylinder_elements(
            [a, b],
            r,
            spacing,
            |x| others().any(|p| p.contains_strictly(x, 0.0)),
            |end| others().any(|p| p.signed_distance(end) <= 1e-9),
        )
    }

    fn signed_distance(&self, x: [f64; 3]) -> f64 {
        match *self {
            Part::Dome { r } => (norm(x) - r).max(-x[2]),
            Part::Cylinder { a, b, r } => {
                let axis = sub(b, a);
                let len = norm(axis);
                let t = dot(sub(x, a), axis) / len;
                let radial = norm(sub(sub(x, a), axis.map(|c| c * t / len)));
                let d = [radial - r, (t - 0.5 * len).abs() - 0.5 * len];
                d[0].max(0.0).hypot(d[1].max(0.0)) + d[0].max(d[1]).min(0.0)
            }
        }
    }

    /// A point of the part's surface moved `depth` inside: onto the surface of the part eroded
    /// by `depth` (a radius that would turn negative becomes zero, a length too).
    fn retract(&self, x: [f64; 3], depth: f64) -> [f64; 3] {
        const ON: f64 = 1e-9;
        match *self {
            Part::Dome { r } => {
                let shrunk = (r - depth).max(0.0);
                // the eroded dome: ball of radius r - depth above the plane z = depth
                let z_base = depth.min(shrunk);
                let rim = (shrunk * shrunk - z_base * z_base).max(0.0).sqrt();
                if x[2] <= ON {
                    [x[0] * rim / r, x[1] * rim / r, z_base]
                } else {
                    let mut p = x.map(|c| c * shrunk / r);
                    if p[2] < z_base {
                        let rho = p[0].hypot(p[1]);
                        let scale = if rho > 0.0 { rim / rho } else { 0.0 };
                        p = [p[0] * scale, p[1] * scale, z_base];
                    }
                    p
                }
            }
            Part::Cylinder { a, b, r } => {
                let axis = sub(b, a);
                let len = norm(axis);
                let n = axis.map(|c| c / len);
                let t = dot(sub(x, a), n);
                let radial = sub(sub(x, a), n.map(|c| c * t));
                let rho = norm(radial);
                let shrunk = (r - depth).max(0.0);
                let inset = depth.min(0.5 * len);
                let lateral = (rho - r).abs() <= ON && t > ON && t < len - ON;
                let (t_new, rho_new) = if lateral {
                    (t.clamp(inset, len - inset), shrunk)
                } else if t <= ON {
                    (inset, rho * shrunk / r)
                } else {
                    (len - inset, rho * shrunk / r)
                };
                let scale = if rho > 0.0 { rho_new / rho } else { 0.0 };
                core::array::from_fn(|k| a[k] + t_new * n[k] + scale * radial[k])
            }
        }
    }

    /// A ball that contains the part (see [`Ball`]).
    fn bounding_ball(&self) -> Ball {
        match *self {
            Part::Dome { r } => ([0.0; 3], r),
            Part::Cylinder { a, b, r } => {
                let centre = core::array::from_fn(|k| 0.5 * (a[k] + b[k]));
                (centre, (0.5 * norm(sub(b, a))).hypot(r))
            }
        }
    }

    /// Corners `[min, max]` of a box that contains the part.
    fn bounding_box(&self) -> [[f64; 3]; 2] {
        match *self {
            Part::Dome { r } => [[-r, -r, 0.0], [r, r, r]],
            Part::Cylinder { a, b, r } => [
                core::array::from_fn(|k| a[k].min(b[k]) - r),
                core::array::from_fn(|k| a[k].max(b[k]) + r),
            ],
        }
    }

    /// Whether `x` lies inside the part by more than `margin`.
    fn contains_strictly(&self, x: [f64; 3], margin: f64) -> bool {
        match *self {
            Part::Dome { r } => x[2] > margin && norm(x) < r - margin,
            Part::Cylinder { a, b, r } => {
                let axis = sub(b, a);
                let len = norm(axis);
                let t = dot(sub(x, a), axis) / len;
                let foot = sub(sub(x, a), axis.map(|c| c * t / len));
                t > margin && t < len - margin && norm(foot) < r - margin
            }
        }
    }

    /// Markers on the part's surface about `s` apart, with their areas.
    fn sample(&self, s: f64) -> (Vec<[f64; 3]>, Vec<f64>) {
        match *self {
            Part::Dome { r } => {
                let (mut p, mut a) = sphere_points(r, s, |z| z > 0.0);
                let (dp, da) = disc_points([0.0; 3], [0.0, 0.0, 1.0], r, s);
                p.extend(dp);
                a.extend(da);
                (p, a)
            }
            Part::Cylinder { a, b, r } => {
                let axis = sub(b, a);
                let len = norm(axis);
                let n = axis.map(|c| c / len);
                let (e1, e2) = basis(n);
                let rings = ((len / s).ceil() as usize).max(1);
                let per_ring = ((2.0 * PI * r / s).ceil() as usize).max(6);
                let area = 2.0 * PI * r * len / (rings * per_ring) as f64;
                let mut points = Vec::new();
                for i in 0..rings {
                    let t = (i as f64 + 0.5) / rings as f64 * len;
                    for j in 0..per_ring {
                        // stagger alternate rings to spread the markers evenly
                        let phi = 2.0 * PI * (j as f64 + 0.5 * (i % 2) as f64) / per_ring as f64;
                        let (sp, cp) = phi.sin_cos();
                        points.push(core::array::from_fn(|k| {
                            a[k] + t * n[k] + r * (cp * e1[k] + sp * e2[k])
                        }));
                    }
                }
                let mut areas = vec![area; points.len()];
                for (centre, normal) in [(a, n.map(|c| -c)), (b, n)] {
                    let (dp, da) = disc_points(centre, normal, r, s);
                    points.extend(dp);
                    areas.extend(da);
                }
                (points, areas)
            }
        }
    }
}

/// Fibonacci points on a sphere of radius `r` (one per `s²`), keeping those whose height
/// passes `keep`; each carries the full sphere's area over the full count.
fn sphere_points(r: f64, s: f64, keep: impl Fn(f64) -> bool) -> (Vec<[f64; 3]>, Vec<f64>) {
    let area = 4.0 * PI * r * r;
    let n = ((area / (s * s)).ceil() as usize).max(12);
    let golden = PI * (3.0 - 5f64.sqrt());
    let points: Vec<[f64; 3]> = (0..n)
        .map(|k| {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
            let rho = (1.0 - z * z).sqrt();
            let phi = golden * k as f64;
            [r * rho * phi.cos(), r * rho * phi.sin(), r * z]
        })
        .filter(|p| keep(p[2]))
        .collect();
    let areas = vec![area / n as f64; points.len()];
    (points, areas)
}

/// A disc of radius `r` about `centre` facing `normal`: concentric rings about `s` apart.
fn disc_points(centre: [f64; 3], normal: [f64; 3], r: f64, s: f64) -> (Vec<[f64; 3]>, Vec<f64>) {
    let (e1, e2) = basis(normal);
    let rings = ((r / s).round() as usize).max(1);
    let width = r / rings as f64;
    let mut points = Vec::new();
    let mut areas = Vec::new();
    for i in 0..rings {
        let rho = (i as f64 + 0.5) * width;
        let count = ((2.0 * PI * rho / s).ceil() as usize).max(if i == 0 { 3 } else { 6 });
        let ring_area = PI * ((rho + 0.5 * width).powi(2) - (rho - 0.5 * width).powi(2));
        for j in 0..count {
            let phi = 2.0 * PI * (j as f64 + 0.5 * (i % 2) as f64) / count as f64;
            let (sp, cp) = phi.sin_cos();
            points.push(core::array::from_fn(|k| {
                centre[k] + rho * (cp * e1[k] + sp * e2[k])
            }));
            areas.push(ring_area / count as f64);
        }
    }
    (points, areas)
}

/// Volume and `∫ (x² + y²) dV` of the union of the parts, midpoint rule on a 2.5 mm grid.
fn integrate_volume(parts: &[Part], d: &RobotDimensions) -> (f64, f64) {
    let h = 0.0025;
    let reach = d.housing_reach + 0.5 * d.housing_length + d.housing_radius;
    let extent = reach.max(d.shell_radius);
    let z_lo = d.housing_height - d.housing_radius;
    let n_xy = (2.0 * extent / h).ceil() as usize;
    let n_z = ((d.shell_radius - z_lo) / h).ceil() as usize;
    let boxes: Vec<[[f64; 3]; 2]> = parts.iter().map(Part::bounding_box).collect();
    let (mut volume, mut moment) = (0.0, 0.0);
    let mut column: Vec<&Part> = Vec::with_capacity(parts.len());
    for i in 0..n_xy {
        let x = -extent + (i as f64 + 0.5) * h;
        for j in 0..n_xy {
            let y = -extent + (j as f64 + 0.5) * h;
            // only the parts whose box the vertical line through (x, y) crosses
            column.clear();
            column.extend(parts.iter().zip(&boxes).filter_map(|(p, [lo, hi])| {
                (lo[0] <= x && x <= hi[0] && lo[1] <= y && y <= hi[1]).then_some(p)
            }));
            if column.is_empty() {
                continue;
            }
            for k in 0..n_z {
                let z = z_lo + (k as f64 + 0.5) * h;
                if column.iter().any(|p| p.contains_strictly([x, y, z], 0.0)) {
                    volume += h * h * h;
                    moment += h * h * h * (x * x + y * y);
                }
            }
        }
    }
    (volume, moment)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_surface_has_the_exact_area_radius_and_marker_density() {
        let s = Surface::sphere(0.15, 0.025);
        assert!((s.area() - 4.0 * PI * 0.0225).abs() < 1e-12);
        for p in &s.points {
            assert!((norm(*p) - 0.15).abs() < 1e-12);
        }
        // about one marker per spacing²
        let per = s.area() / s.points.len() as f64;
        assert!((per / 0.025f64.powi(2) - 1.0).abs() < 0.01, "{per}");
        assert!((s.yaw_moment - 0.4 * s.volume * 0.0225).abs() < 1e-15);
    }

    /// The markers close the dome (the parts thinner than `LINE_DIAMETER` are line elements,
    /// `line_drag`'s tests): half ball's volume and area, no marker inside, and the extents
    /// reach the housings' outer corners.
    #[test]
    fn robot_markers_close_the_dome_and_the_extents_reach_the_housings() {
        let d = RobotDimensions::default();
        let s = Surface::robot(&d, 0.01);
        let half_ball = 2.0 / 3.0 * PI * d.shell_radius.powi(3);
        assert!((s.volume / half_ball - 1.0).abs() < 0.005, "{}", s.volume);
        let dome = 3.0 * PI * d.shell_radius.powi(2);
        assert!((s.area() / dome - 1.0).abs() < 0.005, "{}", s.area());
        for p in &s.points {
            assert!(!Part::Dome { r: d.shell_radius }.contains_strictly(*p, 1e-6));
        }
        let reach = (d.housing_reach + d.housing_radius).hypot(0.5 * d.housing_length);
        assert!(
            (s.horizontal_extent - reach).abs() < 0.005,
            "{}",
            s.horizontal_extent
        );
        assert!((s.vertical_extent[0] + 0.1).abs() < 1e-3);
        assert!((s.vertical_extent[1] - 0.15).abs() < 1e-3);
    }

    /// The bounded distance is the exact one, bit for bit, below its limit and at least the
    /// limit elsewhere, on a grid through and around the (turned) robot.
    #[test]
    fn the_bounded_distance_is_exact_below_its_limit() {
        let s = Surface::robot(&RobotDimensions::default(), 0.05).rotated(0.3);
        let mut exact = 0;
        for limit in [0.025, 0.05] {
            for i in -15..=15 {
                for j in -15..=15 {
                    for k in -7..=9 {
                        let p = [i, j, k].map(|n| f64::from(n) * 0.0173);
                        let (d, bounded) =
                            (s.signed_distance(p), s.signed_distance_below(p, limit));
                        if d < limit {
                            assert_eq!(bounded.to_bits(), d.to_bits(), "{p:?}");
                            exact += 1;
                        } else {
                            assert!(bounded >= limit, "{p:?}: {bounded} below {limit}");
                        }
                    }
                }
            }
        }
        assert!(exact > 1000, "{exact}");
    }

    /// Retracted markers sit `depth` inside the solid (all of them at least that far, nine in
    /// ten exactly: the rest are on the dome's rim), keep their areas and the solid's volume.
    #[test]
    fn retracted_markers_sit_the_depth_inside_the_solid() {
        let sphere = Surface::sphere(0.15, 0.02).retracted(0.01);
        for p in &sphere.points {
            assert!((norm(*p) - 0.14).abs() < 1e-12);
        }
        let d = RobotDimensions::default();
        let nominal = Surface::robot(&d, 0.01).rotated(0.4);
        let depth = 0.005;
        let s = nominal.retracted(depth);
        assert_eq!(s.areas, nominal.areas);
        assert_eq!(s.volume, nominal.volume);
        let exact = s
            .points
            .iter()
            .map(|p| s.signed_distance(*p))
            .inspect(|&sd| assert!(sd <= -depth + 1e-9, "{sd}"))
            .filter(|sd| (sd + depth).abs() < 1e-9)
            .count();
        assert!(
            exact * 10 > 9 * s.points.len(),
            "{exact} of {}",
            s.points.len()
        );
    }

    #[test]
    fn the_x_layout_is_mirror_symmetric_about_the_surge_axis() {
        let s = Surface::robot(&RobotDimensions::default(), 0.02);
        let (mut fx, mut fy) = (0.0, 0.0);
        for (p, a) in s.points.iter().zip(&s.areas) {
            fx += p[0] * a;
            fy += p[1] * a;
        }
        assert!(fx.abs() < 1e-3 * s.area() && fy.abs() < 1e-3 * s.area());
        // the signed distance agrees with the markers (on the surface) and the membership test
        for p in s.points.iter().step_by(7) {
            assert!(s.signed_distance(*p).abs() < 1e-9, "{p:?}");
        }
        assert!((s.signed_distance([0.0, 0.0, 0.1]) + 0.05).abs() < 1e-12);
        assert!((s.signed_distance([0.0, 0.0, 0.2]) - 0.05).abs() < 1e-12);
        let turned = s.rotated(FRAC_PI_2);
        let p = turned.points[0];
        assert!((p[0] + s.points[0][1]).abs() < 1e-15 && (p[1] - s.points[0][0]).abs() < 1e-15);
        assert!(turned.signed_distance(p).abs() < 1e-9);
    }
}
