//! Immersed boundary (paper Eq. 18-22): direct forcing on Lagrangian markers.
//!
//! A body is a set of markers `X_k` [m] with velocities `U_k` [m/s] and surface areas `A_k`
//! [m²]; the caller moves them between steps, so bodies can move and deform. Before each fluid
//! step [`ImmersedBoundary::apply`]:
//! 1. interpolates the unforced velocity `u* = (Σ c f + F/2)/ρ` (F: body force and any force
//!    already in the field) to each marker with Peskin's 4-point kernel (Eq. 19, 21, 22);
//! 2. sets the marker force density `F_k = α ρ (U_k - u(X_k)) / Δt` (Eq. 18; α = 2 makes the
//!    forced velocity of Eq. 16 hit `U_k` for an isolated marker);
//! 3. spreads it to the lattice, `f(x) = Σ_k F_k D(x - X_k) ΔV_k` with `ΔV_k = A_k Δx` (Eq. 20),
//!    corrects the node velocities by `f / 2ρ`, and repeats steps 1-3 `iterations - 1` more
//!    times on the corrected velocity (multi-direct forcing, Wang et al. 2008);
//! 4. adds the total `f` to the fluid's force field and returns the force and torque the fluid
//!    exerts on the body, `-Σ_k F_k ΔV_k` and `-Σ_k (X_k - X_c) × F_k ΔV_k`, in N and N·m.
//!
//! The returned load is the immersed-boundary reaction only: for an accelerating rigid body
//! add the inertia of the fluid enclosed by the markers, `ρ V dU_c/dt` (and its angular
//! counterpart), as the internal-mass correction of Uhlmann (2005) / Feng & Michaelides.

use crate::fluid::{Boundary, Fluid};
use crate::{LbmError, Real};

/// Peskin's 4-point kernel `d(r)` (Eq. 22); `Σ_j d(r - j) = 1` for every r.
pub fn peskin4(r: f64) -> f64 {
    let a = r.abs();
    if a <= 1.0 {
        0.125 * (3.0 - 2.0 * a + (1.0 + 4.0 * a - 4.0 * a * a).sqrt())
    } else if a <= 2.0 {
        0.125 * (5.0 - 2.0 * a - (-7.0 + 12.0 * a - 4.0 * a * a).max(0.0).sqrt())
    } else {
        0.0
    }
}

/// Lagrangian markers of one body (SI).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Markers {
    /// Positions [m].
    pub positions: Vec<[f64; 3]>,
    /// Desired velocities [m/s] (the body's velocity at the marker).
    pub velocities: Vec<[f64; 3]>,
    /// Surface area each marker represents [m²].
    pub areas: Vec<f64>,
}

impl Markers {
    /// Markers on a sphere of `radius` [m] about `centre`, about one per `spacing²` of surface
    /// (Fibonacci lattice: equal areas), at rest.
    pub fn sphere(centre: [f64; 3], radius: f64, spacing: f64) -> Self {
        let area = 4.0 * core::f64::consts::PI * radius * radius;
        let n = ((area / (spacing * spacing)).ceil() as usize).max(4);
        let golden = core::f64::consts::PI * (3.0 - 5f64.sqrt());
        let positions = (0..n)
            .map(|k| {
                let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let phi = golden * k as f64;
                [
                    centre[0] + radius * r * phi.cos(),
                    centre[1] + radius * r * phi.sin(),
                    centre[2] + radius * z,
                ]
            })
            .collect();
        Self {
            positions,
            velocities: vec![[0.0; 3]; n],
            areas: vec![area / n as f64; n],
        }
    }

    /// Markers on a circular cylinder with its axis along z through `(centre[0], centre[1])`,
    /// one ring per z layer `z_k = centre[2] + k · layer`, `k = 0..layers`, about `spacing`
    /// apart along the circumference, at rest.
    pub fn cylinder_z(
        centre: [f64; 3],
        radius: f64,
        spacing: f64,
        layer: f64,
        layers: usize,
    ) -> Self {
        let per_ring = ((2.0 * core::f64::consts::PI * radius / spacing).ceil() as usize).max(4);
        let area = 2.0 * core::f64::consts::PI * radius * layer / per_ring as f64;
        let mut m = Self::default();
        for k in 0..layers {
            for j in 0..per_ring {
                let phi = 2.0 * core::f64::consts::PI * j as f64 / per_ring as f64;
                m.positions.push([
                    centre[0] + radius * phi.cos(),
                    centre[1] + radius * phi.sin(),
                    centre[2] + k as f64 * layer,
                ]);
                m.velocities.push([0.0; 3]);
                m.areas.push(area);
            }
        }
        m
    }

    /// Number of markers.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no markers.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Sets every marker's velocity to that of a rigid body moving with `velocity` [m/s] and
    /// rotating with `omega` [rad/s] about `centre`.
    pub fn set_rigid_velocity(&mut self, centre: [f64; 3], velocity: [f64; 3], omega: [f64; 3]) {
        for (x, u) in self.positions.iter().zip(self.velocities.iter_mut()) {
            let r = [x[0] - centre[0], x[1] - centre[1], x[2] - centre[2]];
            *u = [
                velocity[0] + omega[1] * r[2] - omega[2] * r[1],
                velocity[1] + omega[2] * r[0] - omega[0] * r[2],
                velocity[2] + omega[0] * r[1] - omega[1] * r[0],
            ];
        }
    }

    fn validate(&self) -> Result<(), LbmError> {
        if self.velocities.len() != self.positions.len() || self.areas.len() != self.positions.len()
        {
            return Err(LbmError::InvalidParameter(format!(
                "markers: {} positions, {} velocities, {} areas",
                self.positions.len(),
                self.velocities.len(),
                self.areas.len()
            )));
        }
        if let Some(k) = (0..self.len()).find(|&k| {
            !(self.areas[k] >= 0.0)
                || self.positions[k]
                    .iter()
                    .chain(&self.velocities[k])
                    .any(|v| !v.is_finite())
        }) {
            return Err(LbmError::InvalidParameter(format!(
                "marker {k} has a non-finite value or negative area"
            )));
        }
        Ok(())
    }
}

/// Force and torque the fluid exerts on a body.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Load {
    /// Force [N].
    pub force: [f64; 3],
    /// Torque about the given centre [N·m].
    pub torque: [f64; 3],
}

/// Marks a cell with no node in [`ImmersedBoundary`]'s slot map.
const NO_SLOT: usize = usize::MAX;

/// One Eulerian node in the support of the markers.
#[derive(Debug, Clone, Copy)]
struct Node {
    cell: [usize; 3],
    rho: f64,
    velocity: [f64; 3],
    force: [f64; 3],
}

/// The direct-forcing immersed boundary; holds scratch space reused from step to step.
#[derive(Debug, Clone)]
pub struct ImmersedBoundary {
    iterations: usize,
    gain: f64,
    /// Node slot of each lattice cell (`NO_SLOT` outside the supports): a dense map, reset
    /// after each use through the node list, instead of hashing every stencil entry.
    slots: Vec<usize>,
    nodes: Vec<Node>,
    /// Per marker: 64 (node slot, weight) pairs.
    stencil: Vec<(usize, f64)>,
    marker_force: Vec<[f64; 3]>,
}

impl ImmersedBoundary {
    /// `iterations` ≥ 1 forcing passes per step (1 = plain direct forcing) with gain α
    /// (Eq. 18; 2 is the natural choice with Guo's half-force velocity).
    pub fn new(iterations: usize, gain: f64) -> Result<Self, LbmError> {
        if iterations == 0 || !(gain > 0.0 && gain <= 4.0) {
            return Err(LbmError::InvalidParameter(format!(
                "immersed boundary: iterations {iterations} must be >= 1 and gain {gain} in (0, 4]"
            )));
        }
        Ok(Self {
            iterations,
            gain,
            slots: Vec::new(),
            nodes: Vec::new(),
            stencil: Vec::new(),
            marker_force: Vec::new(),
        })
    }

    /// Resets the slot map entries of the current nodes.
    fn clear_slots(&mut self, size: [usize; 3]) {
        for node in &self.nodes {
            let [x, y, z] = node.cell;
            self.slots[(z * size[1] + y) * size[0] + x] = NO_SLOT;
        }
    }

    /// Force density [N/m³] of each marker from the last [`Self::apply`].
    pub fn marker_forces<R: Real>(&self, fluid: &Fluid<R>) -> Vec<[f64; 3]> {
        let u = fluid.units();
        let scale = u.density * u.dx / (u.dt * u.dt);
        self.marker_force
            .iter()
            .map(|f| f.map(|c| c * scale))
            .collect()
    }

    /// Computes the forcing for the next fluid step (see the module docs), adds it to the
    /// fluid's force field and returns the load on the body about `centre` [m].
    pub fn apply<R: Real>(
        &mut self,
        fluid: &mut Fluid<R>,
        markers: &Markers,
        centre: [f64; 3],
    ) -> Result<Load, LbmError> {
        markers.validate()?;
        let units = *fluid.units();
        let size = fluid.size();
        let faces = fluid.config().faces;
        let body = fluid.body_lattice();
        let cells = size.iter().product();
        if self.slots.len() != cells {
            self.slots = vec![NO_SLOT; cells];
        }
        self.nodes.clear();
        self.stencil.clear();
        self.marker_force.clear();

        // 1. supports and node states
        for (k, x) in markers.positions.iter().enumerate() {
            let xl = x.map(|c| c / units.dx);
            let base = xl.map(|c| c.floor() as i64 - 1);
            let mut weights = [[0.0; 4]; 3];
            for a in 0..3 {
                for (j, w) in weights[a].iter_mut().enumerate() {
                    *w = peskin4((base[a] + j as i64) as f64 - xl[a]);
                }
            }
            let mut inside = false;
            for (dz, wz) in weights[2].iter().enumerate() {
                for (dy, wy) in weights[1].iter().enumerate() {
                    for (dx, wx) in weights[0].iter().enumerate() {
                        let w = wx * wy * wz;
                        let raw = [
                            base[0] + dx as i64,
                            base[1] + dy as i64,
                            base[2] + dz as i64,
                        ];
                        let Some(cell) = resolve(raw, size, &faces) else {
                            continue;
                        };
                        if w == 0.0 || fluid.is_solid(cell) {
                            continue;
                        }
                        inside = true;
                        let id = (cell[2] * size[1] + cell[1]) * size[0] + cell[0];
                        let next = self.nodes.len();
                        if self.slots[id] == NO_SLOT {
                            self.slots[id] = next;
                            let (rho, j) = fluid.lattice_moments(cell);
                            let f = fluid.force_lattice(cell);
                            let velocity =
                                core::array::from_fn(|a| (j[a] + 0.5 * (body[a] + f[a])) / rho);
                            self.nodes.push(Node {
                                cell,
                                rho,
                                velocity,
                                force: [0.0; 3],
                            });
                        }
                        self.stencil.push((self.slots[id], w));
                    }
                }
            }
            if !inside {
                self.clear_slots(size);
                return Err(LbmError::InvalidParameter(format!(
                    "marker {k} at {x:?} m has no fluid node in its kernel support"
                )));
            }
            self.stencil.push((usize::MAX, 0.0)); // end of this marker's stencil
        }

        self.clear_slots(size);

        // 2-3. (multi-)direct forcing, Jacobi sweeps
        let n = markers.len();
        self.marker_force.resize(n, [0.0; 3]);
        let dv: Vec<f64> = markers
            .areas
            .iter()
            .map(|a| a / (units.dx * units.dx))
            .collect();
        let target: Vec<[f64; 3]> = markers
            .velocities
            .iter()
            .map(|u| u.map(|c| units.velocity_to_lattice(c)))
            .collect();
        let mut delta = vec![[0.0; 3]; n];
        for _ in 0..self.iterations {
            let mut cursor = 0;
            for k in 0..n {
                let (mut u, mut rho) = ([0.0; 3], 0.0);
                while self.stencil[cursor].0 != usize::MAX {
                    let (slot, w) = self.stencil[cursor];
                    let node = &self.nodes[slot];
                    rho += w * node.rho;
                    for a in 0..3 {
                        u[a] += w * node.velocity[a];
                    }
                    cursor += 1;
                }
                cursor += 1;
                delta[k] = core::array::from_fn(|a| self.gain * rho * (target[k][a] - u[a]));
            }
            let mut cursor = 0;
            for k in 0..n {
                while self.stencil[cursor].0 != usize::MAX {
                    let (slot, w) = self.stencil[cursor];
                    let node = &mut self.nodes[slot];
                    for a in 0..3 {
                        let f = w * delta[k][a] * dv[k];
                        node.force[a] += f;
                        node.velocity[a] += 0.5 * f / node.rho;
                    }
                    cursor += 1;
                }
                cursor += 1;
                for a in 0..3 {
                    self.marker_force[k][a] += delta[k][a];
                }
            }
        }

        // 4. hand the force to the fluid, reduce the load
        for node in &self.nodes {
            fluid.add_force_lattice(node.cell, node.force);
        }
        let centre_l = centre.map(|c| c / units.dx);
        let (mut force, mut torque) = ([0.0; 3], [0.0; 3]);
        for k in 0..n {
            let f = self.marker_force[k].map(|c| -c * dv[k]);
            let r: [f64; 3] =
                core::array::from_fn(|a| markers.positions[k][a] / units.dx - centre_l[a]);
            for a in 0..3 {
                force[a] += f[a];
            }
            torque[0] += r[1] * f[2] - r[2] * f[1];
            torque[1] += r[2] * f[0] - r[0] * f[2];
            torque[2] += r[0] * f[1] - r[1] * f[0];
        }
        Ok(Load {
            force: force.map(|c| units.force_to_si(c)),
            torque: torque.map(|c| units.torque_to_si(c)),
        })
    }
}

/// Maps a raw lattice coordinate to a cell: periodic axes wrap, others drop outside nodes.
/// Public so that couplings which sample the lattice themselves use the same node rule.
pub fn resolve(raw: [i64; 3], size: [usize; 3], faces: &[Boundary; 6]) -> Option<[usize; 3]> {
    let mut cell = [0usize; 3];
    for a in 0..3 {
        let n = size[a] as i64;
        cell[a] = if faces[2 * a] == Boundary::Periodic {
            raw[a].rem_euclid(n) as usize
        } else if (0..n).contains(&raw[a]) {
            raw[a] as usize
        } else {
            return None;
        };
    }
    Some(cell)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peskin_kernel_partition_of_unity_and_first_moment() {
        for i in 0..50 {
            let r = i as f64 / 50.0;
            let s: f64 = (-3..=3).map(|j| peskin4(r - f64::from(j))).sum();
            let m: f64 = (-3..=3)
                .map(|j| (r - f64::from(j)) * peskin4(r - f64::from(j)))
                .sum();
            assert!((s - 1.0).abs() < 1e-12, "sum {s} at r = {r}");
            assert!(m.abs() < 1e-12, "first moment {m} at r = {r}");
        }
        assert_eq!(peskin4(2.0), 0.0);
        assert!((peskin4(0.0) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn sphere_markers_cover_the_surface() {
        let m = Markers::sphere([1.0, 2.0, 3.0], 0.5, 0.05);
        let area: f64 = m.areas.iter().sum();
        assert!((area - core::f64::consts::PI).abs() < 1e-12);
        for x in &m.positions {
            let r = ((x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2) + (x[2] - 3.0).powi(2)).sqrt();
            assert!((r - 0.5).abs() < 1e-12);
        }
    }
}
