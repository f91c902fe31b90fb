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
//!
//! # Cost (the IB share of the robot plant's step)
//!
//! Step 1 is [`ImmersedBoundary::gather`], steps 2-4 [`ImmersedBoundary::force`]; a coupled
//! rigid body reads [`ImmersedBoundary::samples`] between them, so the lattice is read once
//! per step for both. The
//! supports of a closed body fill most of their bounding box (the robot at Δx = 0.05 m: 211
//! markers, 13 504 stencil entries, a box of 1089 nodes of which 862 are reached), so the
//! nodes live in that dense box, addressed by arithmetic, and only the reached ones are
//! gathered; the kernel weights are computed once per marker and step. The node states and
//! the interpolation at the markers run on the thread pool in chunks of [`CHUNK`] nodes (the
//! robot's box at Δx = 0.05 m is one or two chunks, so nearly serial; at 0.025 m it holds
//! about eight times the nodes, with 522 markers), each node and each marker on its own; the
//! spreading, a scatter, runs by z layers of the box, each layer taking the markers in order.
//! Results are bit-identical to gathering and spreading per stencil entry, whatever the
//! threads: the same values are summed in the same order (zero weights and absent nodes add
//! exact zeros). Measured with `aquafmu bench plant`: see `results/characterize/README.md`.

use rayon::prelude::*;

use crate::fluid::{Boundary, Fluid};
use crate::{LbmError, Real, Units};

/// Support nodes per task of the gather's parallel parts (and 64 stencil entries per marker):
/// a few tens of microseconds of work, so that the pool's hand-off stays a small part of it.
const CHUNK: usize = 1024;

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

/// The 4×4×4 support of a point at `x` [m] on a lattice of spacing `dx`: its first node (raw
/// lattice coordinates) and the 1-D [`peskin4`] weights along each axis (the 3-D weight is
/// their product); shared by the markers and the line elements' point forces.
pub(crate) fn peskin_support(x: [f64; 3], dx: f64) -> ([i64; 3], [[f64; 4]; 3]) {
    let xl = x.map(|c| c / dx);
    let base = xl.map(|c| c.floor() as i64 - 1);
    let weights = core::array::from_fn(|a| {
        core::array::from_fn(|j| peskin4((base[a] + j as i64) as f64 - xl[a]))
    });
    (base, weights)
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

/// Peskin kernel of one marker: the first node of its 4×4×4 support (raw lattice
/// coordinates), the 1-D weights along each axis (the 3-D weight is their product) and,
/// once the step's [`Layout`] is known, its support nodes' coordinates in that box.
#[derive(Debug, Clone, Copy)]
struct Kernel {
    base: [i64; 3],
    weights: [[f64; 4]; 3],
    offsets: [[usize; 4]; 3],
}

impl Kernel {
    /// The kernel of a marker at `x` [m] on a lattice of spacing `dx` (offsets not set).
    fn new(x: [f64; 3], dx: f64) -> Self {
        let (base, weights) = peskin_support(x, dx);
        Self {
            base,
            weights,
            offsets: [[0; 4]; 3],
        }
    }
}

/// Density and unforced velocity `u*` interpolated at a marker, SI.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sample {
    /// Density [kg/m³].
    pub density: f64,
    /// Unforced velocity `u* = (Σ c f + F/2)/ρ` [m/s].
    pub velocity: [f64; 3],
}

/// What the interpolation sums per node, as one 8-lane vector (one wide multiply-add per
/// support node): lattice `ρ`, `u*` (corrected between forcing passes), then SI density and
/// `u*`. Zero at nodes that do not exist, so that every support node can be summed without
/// a branch: a sum that starts at +0 is unchanged, bit for bit, by +0 or -0 terms.
type NodeState = [f64; 8];

/// The box of lattice nodes that holds the markers' supports (a closed body's supports fill
/// most of their bounding box): node states are gathered into it once per step and
/// addressed by arithmetic instead of a map from cells to nodes.
#[derive(Debug, Clone, Copy, Default)]
struct Layout {
    /// Raw lattice coordinate of the first node per axis (0 on a wrapped axis).
    lo: [i64; 3],
    /// Nodes per axis.
    extent: [usize; 3],
    /// Axes that are periodic and as long as the lattice: indexed by the wrapped cell
    /// coordinate, so that every cell is one node even where the supports wrap onto
    /// themselves.
    wrapped: [bool; 3],
}

impl Layout {
    /// The box around raw coordinates `lo..=hi` on a lattice of `size` cells.
    fn new(lo: [i64; 3], hi: [i64; 3], size: [usize; 3], faces: &[Boundary; 6]) -> Self {
        let mut layout = Self::default();
        for a in 0..3 {
            let span = hi[a] - lo[a] + 1;
            layout.wrapped[a] = faces[2 * a] == Boundary::Periodic && span >= size[a] as i64;
            (layout.lo[a], layout.extent[a]) = if layout.wrapped[a] {
                (0, size[a])
            } else {
                (lo[a], span.max(0) as usize)
            };
        }
        layout
    }

    fn nodes(&self) -> usize {
        self.extent.iter().product()
    }

    /// Nodes per z layer of the box.
    fn layer(&self) -> usize {
        self.extent[0] * self.extent[1]
    }

    /// Calls `visit(node index, weight)` for the 64 nodes of a kernel's support, zero weights
    /// included, in the order z, y, x (the summation order of the interpolation and the
    /// spreading).
    #[inline]
    fn each_support(&self, kernel: &Kernel, mut visit: impl FnMut(usize, f64)) {
        for z in 0..4 {
            let start = kernel.offsets[2][z] * self.layer();
            self.each_support_row(kernel, z, start, &mut visit);
        }
    }

    /// [`Self::each_support`] restricted to the nodes in z layer `layer` of the box, with
    /// node indices within that layer.
    #[inline]
    fn each_support_in_layer(
        &self,
        kernel: &Kernel,
        layer: usize,
        mut visit: impl FnMut(usize, f64),
    ) {
        for z in (0..4).filter(|&z| kernel.offsets[2][z] == layer) {
            self.each_support_row(kernel, z, 0, &mut visit);
        }
    }

    /// The 16 nodes of a kernel's support in its z plane `z` (index `start` + in-plane
    /// index), order y, x.
    #[inline(always)]
    fn each_support_row(
        &self,
        kernel: &Kernel,
        z: usize,
        start: usize,
        visit: &mut impl FnMut(usize, f64),
    ) {
        let (ex, o, w) = (self.extent[0], &kernel.offsets, &kernel.weights);
        for y in 0..4 {
            let row = start + o[1][y] * ex;
            for x in 0..4 {
                visit(row + o[0][x], w[0][x] * w[1][y] * w[2][z]);
            }
        }
    }

    /// The box coordinates of the four support nodes along each axis of a kernel whose
    /// support starts at raw coordinates `base`.
    fn offsets(&self, base: [i64; 3]) -> [[usize; 4]; 3] {
        core::array::from_fn(|a| {
            core::array::from_fn(|j| {
                let raw = base[a] + j as i64;
                let local = if self.wrapped[a] {
                    raw.rem_euclid(self.extent[a] as i64)
                } else {
                    raw - self.lo[a]
                };
                local as usize
            })
        })
    }
}

/// The support box: per node the lattice cell (`None` outside a non-periodic face or in a
/// solid: no node), whether a marker reaches it with a non-zero weight (only those nodes are
/// gathered and get a force), its state and the force spread to it (lattice units).
#[derive(Debug, Clone, Default)]
struct Patch {
    layout: Layout,
    cells: Vec<Option<[usize; 3]>>,
    reached: Vec<bool>,
    states: Vec<NodeState>,
    force: Vec<[f64; 3]>,
}

impl Patch {
    /// The 8-lane interpolation ([`NodeState`]) at a kernel.
    fn interpolate(&self, kernel: &Kernel) -> NodeState {
        let mut sum = [0.0; 8];
        self.layout.each_support(kernel, |id, w| {
            let state = &self.states[id];
            for (s, v) in sum.iter_mut().zip(state) {
                *s += w * v;
            }
        });
        sum
    }
}

/// The direct-forcing immersed boundary; holds scratch space reused from step to step, so a
/// step allocates nothing once the vectors have grown.
///
/// A step is [`Self::gather`] (the fluid state of the markers' supports, gathered once, and
/// its interpolation at the markers) then [`Self::force`] (the forcing passes and the
/// spreading, on those same nodes); [`Self::apply`] does both. A coupling that needs the
/// interpolated fluid before it sets the marker velocities (an implicit rigid body) reads
/// [`Self::samples`] in between. The results are bit-identical to gathering per stencil
/// entry: the same values summed in the same order.
///
/// The scratch box spans the bounding box of all markers' supports: meant for one compact
/// body (or bodies close together); give distant bodies an instance each.
#[derive(Debug, Clone)]
pub struct ImmersedBoundary {
    iterations: usize,
    gain: f64,
    kernels: Vec<Kernel>,
    patch: Patch,
    /// Lattice `(ρ, u*)` interpolated at each marker (for the current forcing pass).
    interpolated: Vec<(f64, [f64; 3])>,
    /// The gather's 8-lane interpolation at each marker.
    interpolation: Vec<NodeState>,
    samples: Vec<Sample>,
    /// The lattice step and the marker positions of the last gather (`None` once a
    /// [`Self::force`] used it), so that a force on other markers or another step is refused.
    gathered_step: Option<u64>,
    gathered_positions: Vec<[f64; 3]>,
    /// The lattice step of the node states, if no reached node had a force in the field
    /// then (see [`Self::gathered_velocity`]).
    states_step: Option<u64>,
    delta: Vec<[f64; 3]>,
    marker_force: Vec<[f64; 3]>,
    /// The node states and interpolation a [`Self::trial`] restores.
    saved_states: Vec<NodeState>,
    saved_interpolated: Vec<(f64, [f64; 3])>,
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
            kernels: Vec::new(),
            patch: Patch::default(),
            interpolated: Vec::new(),
            interpolation: Vec::new(),
            samples: Vec::new(),
            gathered_step: None,
            gathered_positions: Vec::new(),
            states_step: None,
            delta: Vec::new(),
            marker_force: Vec::new(),
            saved_states: Vec::new(),
            saved_interpolated: Vec::new(),
        })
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

    /// Density and unforced velocity at each marker from the last [`Self::gather`].
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Computes the forcing for the next fluid step (see the module docs), adds it to the
    /// fluid's force field and returns the load on the body about `centre` [m]:
    /// [`Self::gather`] then [`Self::force`].
    pub fn apply<R: Real>(
        &mut self,
        fluid: &mut Fluid<R>,
        markers: &Markers,
        centre: [f64; 3],
    ) -> Result<Load, LbmError> {
        self.gather(fluid, markers)?;
        self.force(fluid, markers, centre)
    }

    /// Step 1 of the module docs: the markers' kernels, the fluid state of their supports
    /// (density and `u*` with the body force and the force already in the field) and its
    /// interpolation at the markers ([`Self::samples`]).
    pub fn gather<R: Real>(&mut self, fluid: &Fluid<R>, markers: &Markers) -> Result<(), LbmError> {
        markers.validate()?;
        self.gathered_step = None;
        self.states_step = None;
        let units = *fluid.units();
        let size = fluid.size();
        let faces = fluid.config().faces;

        // the kernels and the box round their supports
        self.kernels.clear();
        self.kernels
            .extend(markers.positions.iter().map(|x| Kernel::new(*x, units.dx)));
        let (mut lo, mut hi) = ([0; 3], [-1; 3]);
        for (k, kernel) in self.kernels.iter().enumerate() {
            let base = kernel.base;
            for a in 0..3 {
                (lo[a], hi[a]) = if k == 0 {
                    (base[a], base[a] + 3)
                } else {
                    (lo[a].min(base[a]), hi[a].max(base[a] + 3))
                };
            }
        }
        let patch = &mut self.patch;
        let layout = Layout::new(lo, hi, size, &faces);
        patch.layout = layout;
        for kernel in &mut self.kernels {
            kernel.offsets = layout.offsets(kernel.base);
        }

        // the box's nodes and those the markers reach, each z layer on its own
        let nodes = layout.nodes();
        let chunk = layout.layer().max(1);
        patch.cells.clear();
        patch.cells.resize(nodes, None);
        patch
            .cells
            .par_chunks_mut(chunk)
            .enumerate()
            .for_each(|(z, cells)| {
                let ([x0, y0, z0], ex) = (layout.lo, layout.extent[0]);
                for (i, cell) in cells.iter_mut().enumerate() {
                    let raw = [x0 + (i % ex) as i64, y0 + (i / ex) as i64, z0 + z as i64];
                    *cell = resolve(raw, size, &faces).filter(|&cell| !fluid.is_solid(cell));
                }
            });
        patch.reached.clear();
        patch.reached.resize(nodes, false);
        for (k, kernel) in self.kernels.iter().enumerate() {
            let mut existing = false;
            layout.each_support(kernel, |id, w| {
                if w != 0.0 && patch.cells[id].is_some() {
                    patch.reached[id] = true;
                    existing = true;
                }
            });
            if !existing {
                return Err(LbmError::InvalidParameter(format!(
                    "marker {k} at {:?} m has no fluid node in its kernel support",
                    markers.positions[k]
                )));
            }
        }

        // their states (each node on its own: the threads' share changes nothing)
        let body = fluid.body_lattice();
        patch.states.clear();
        patch.states.resize(nodes, [0.0; 8]);
        let field_free = patch
            .states
            .par_chunks_mut(CHUNK)
            .zip(patch.cells.par_chunks(CHUNK))
            .zip(patch.reached.par_chunks(CHUNK))
            .map(|((states, cells), reached)| {
                let mut field_free = true;
                for ((state, cell), &reached) in states.iter_mut().zip(cells).zip(reached) {
                    let (Some(cell), true) = (cell, reached) else {
                        continue;
                    };
                    let (rho, j) = fluid.lattice_moments(*cell);
                    let f = fluid.force_lattice(*cell);
                    field_free &= f == [0.0; 3];
                    let u: [f64; 3] =
                        core::array::from_fn(|a| (j[a] + 0.5 * (body[a] + f[a])) / rho);
                    let u_si = u.map(|v| units.velocity_to_si(v));
                    *state = [
                        rho,
                        u[0],
                        u[1],
                        u[2],
                        rho * units.density,
                        u_si[0],
                        u_si[1],
                        u_si[2],
                    ];
                }
                field_free
            })
            .reduce(|| true, |a, b| a && b);

        // and their interpolation at the markers
        self.kernels
            .par_iter()
            .with_min_len(CHUNK / 64)
            .map(|kernel| patch.interpolate(kernel))
            .collect_into_vec(&mut self.interpolation);
        self.interpolated.clear();
        self.samples.clear();
        for s in &self.interpolation {
            self.interpolated.push((s[0], [s[1], s[2], s[3]]));
            self.samples.push(Sample {
                density: s[4],
                velocity: [s[5], s[6], s[7]],
            });
        }
        self.gathered_positions.clone_from(&markers.positions);
        self.gathered_step = Some(fluid.steps());
        self.states_step = field_free.then_some(fluid.steps());
        Ok(())
    }

    /// The velocity [m/s] at `cell` of the last [`Self::gather`] on this lattice step, if
    /// the cell was a support node and the force field was empty there: then it is bit for
    /// bit [`Fluid::moments`]'s velocity, without reading the lattice again (for a coupling's
    /// sums over the body's interior).
    pub fn gathered_velocity<R: Real>(
        &self,
        fluid: &Fluid<R>,
        cell: [usize; 3],
    ) -> Option<[f64; 3]> {
        if self.states_step != Some(fluid.steps()) {
            return None;
        }
        let layout = &self.patch.layout;
        let mut id = 0;
        for a in (0..3).rev() {
            let local = if layout.wrapped[a] {
                cell[a] as i64
            } else {
                cell[a] as i64 - layout.lo[a]
            };
            if !(0..layout.extent[a] as i64).contains(&local) {
                return None;
            }
            id = id * layout.extent[a] + local as usize;
        }
        let state = &self.patch.states[id];
        (self.patch.reached[id] && self.patch.cells[id] == Some(cell))
            .then(|| [state[5], state[6], state[7]])
    }

    /// Steps 2-4 of the module docs from the last [`Self::gather`] of the same markers on the
    /// same lattice step (their velocities may have changed since): the forcing passes, the
    /// force added to the fluid's force field, and the load on the body about `centre` [m].
    pub fn force<R: Real>(
        &mut self,
        fluid: &mut Fluid<R>,
        markers: &Markers,
        centre: [f64; 3],
    ) -> Result<Load, LbmError> {
        self.check_gathered(fluid, markers)?;
        self.gathered_step = None;
        let units = *fluid.units();
        self.passes(&units, markers, true);
        let patch = &self.patch;
        for ((cell, &reached), force) in patch.cells.iter().zip(&patch.reached).zip(&patch.force) {
            if let (Some(cell), true) = (cell, reached) {
                fluid.add_force_lattice(*cell, *force);
            }
        }
        Ok(self.load(&units, markers, centre))
    }

    /// The load [`Self::force`] would return for `markers` (the last [`Self::gather`]'s, on
    /// the same lattice step, with any velocities), without forcing the fluid; the gather
    /// stays usable. With `with_fluid` false the fluid's velocity at the supports counts as
    /// zero: the passes are linear in the marker velocities and that velocity together (their
    /// density is the gathered one), so this is the part of the load linear in the marker
    /// velocities, and a coupled body's implicit response to its own velocity under several
    /// passes is a few trials. [`Self::marker_forces`] then holds the trial's.
    pub fn trial<R: Real>(
        &mut self,
        fluid: &Fluid<R>,
        markers: &Markers,
        centre: [f64; 3],
        with_fluid: bool,
    ) -> Result<Load, LbmError> {
        self.check_gathered(fluid, markers)?;
        let units = *fluid.units();
        // the node states are read (and corrected) only by the passes after the first
        let restore_states = self.iterations > 1;
        if restore_states {
            self.saved_states.clone_from(&self.patch.states);
        }
        self.saved_interpolated.clone_from(&self.interpolated);
        if !with_fluid {
            if restore_states {
                for state in &mut self.patch.states {
                    state[1..4].fill(0.0);
                }
            }
            for (_, u) in &mut self.interpolated {
                *u = [0.0; 3];
            }
        }
        self.passes(&units, markers, false);
        if restore_states {
            core::mem::swap(&mut self.patch.states, &mut self.saved_states);
        }
        core::mem::swap(&mut self.interpolated, &mut self.saved_interpolated);
        Ok(self.load(&units, markers, centre))
    }

    /// Refuses markers other than the last gather's, or a gather of another lattice step.
    fn check_gathered<R: Real>(&self, fluid: &Fluid<R>, markers: &Markers) -> Result<(), LbmError> {
        if self.gathered_step != Some(fluid.steps()) || self.gathered_positions != markers.positions
        {
            return Err(LbmError::InvalidParameter(
                "immersed boundary: force() and trial() need a gather() of the same markers on the same lattice step"
                    .into(),
            ));
        }
        markers.validate()
    }

    /// Steps 2-3: the (multi-)direct forcing passes, Jacobi sweeps, the first on the gathered
    /// interpolation; the markers' force in `marker_force` and, if `spread` (a trial needs
    /// only the markers'), the nodes' in `patch.force`.
    fn passes(&mut self, units: &Units, markers: &Markers, spread: bool) {
        let n = markers.len();
        let dx2 = units.dx * units.dx;
        self.marker_force.clear();
        self.marker_force.resize(n, [0.0; 3]);
        self.delta.resize(n, [0.0; 3]);
        let patch = &mut self.patch;
        patch.force.clear();
        if spread {
            patch.force.resize(patch.states.len(), [0.0; 3]);
        }
        for pass in 0..self.iterations {
            if pass > 0 {
                for (kernel, lattice) in self.kernels.iter().zip(&mut self.interpolated) {
                    let s = patch.interpolate(kernel);
                    *lattice = (s[0], [s[1], s[2], s[3]]);
                }
            }
            for (k, delta) in self.delta.iter_mut().enumerate() {
                let (rho, u) = self.interpolated[k];
                let target = markers.velocities[k].map(|c| units.velocity_to_lattice(c));
                *delta = core::array::from_fn(|a| self.gain * rho * (target[a] - u[a]));
            }
            let correct = pass + 1 < self.iterations;
            for (force, delta) in self.marker_force.iter_mut().zip(&self.delta) {
                for a in 0..3 {
                    force[a] += delta[a];
                }
            }
            if !(spread || correct) {
                continue;
            }
            // spread in marker order, each z layer of the box on its own: a fixed summation
            // order per node whatever the threads (zero weights and absent nodes add zeros or
            // nothing that is used)
            let (kernels, delta, layout) = (&self.kernels, &self.delta, &patch.layout);
            let spread_layer =
                |layer: usize, mut force: Option<&mut [[f64; 3]]>, states: &mut [NodeState]| {
                    let reached = &patch.reached[layer * layout.layer()..];
                    for (k, kernel) in kernels.iter().enumerate() {
                        let (delta, dv) = (delta[k], markers.areas[k] / dx2);
                        layout.each_support_in_layer(kernel, layer, |id, w| {
                            let f: [f64; 3] = core::array::from_fn(|a| w * delta[a] * dv);
                            if let Some(force) = force.as_deref_mut() {
                                for a in 0..3 {
                                    force[id][a] += f[a];
                                }
                            }
                            if correct && reached[id] {
                                let state = &mut states[id];
                                for a in 0..3 {
                                    state[1 + a] += 0.5 * f[a] / state[0];
                                }
                            }
                        });
                    }
                };
            // (`max`: an empty box has no layers, and no chunks of any length)
            let chunk = layout.layer().max(1);
            let states = patch.states.par_chunks_mut(chunk);
            if spread {
                patch
                    .force
                    .par_chunks_mut(chunk)
                    .zip(states)
                    .enumerate()
                    .for_each(|(layer, (force, states))| spread_layer(layer, Some(force), states));
            } else {
                states
                    .enumerate()
                    .for_each(|(layer, states)| spread_layer(layer, None, states));
            }
        }
    }

    /// Step 4's load on the body about `centre` from the markers' forces.
    fn load(&self, units: &Units, markers: &Markers, centre: [f64; 3]) -> Load {
        let dx2 = units.dx * units.dx;
        let centre_l = centre.map(|c| c / units.dx);
        let (mut force, mut torque) = ([0.0; 3], [0.0; 3]);
        for (k, marker_force) in self.marker_force.iter().enumerate() {
            let f = marker_force.map(|c| -c * (markers.areas[k] / dx2));
            let r: [f64; 3] =
                core::array::from_fn(|a| markers.positions[k][a] / units.dx - centre_l[a]);
            for a in 0..3 {
                force[a] += f[a];
            }
            torque[0] += r[1] * f[2] - r[2] * f[1];
            torque[1] += r[2] * f[0] - r[0] * f[2];
            torque[2] += r[0] * f[1] - r[1] * f[0];
        }
        Load {
            force: force.map(|c| units.force_to_si(c)),
            torque: torque.map(|c| units.torque_to_si(c)),
        }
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
pub(crate) mod tests;
