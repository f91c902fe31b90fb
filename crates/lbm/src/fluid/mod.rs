//! The lattice: populations, boundaries, the fused stream-collide step.
//!
//! # Memory layout and streaming (AA pattern, one lattice)
//!
//! One array of populations, plane-blocked structure of arrays padded with a one-cell halo on
//! every side: index `(z' · 19 + q) · s + y' · nx' + x'` with `x' = x + 1`, `nx' = nx + 2`
//! (same for y, z). A *slot-plane* is the contiguous `nx' · ny'` array of one direction `q` in
//! one padded plane `z'`; the stride `s` between slot-planes is `nx' · ny'` rounded up so that
//! slot-planes do not alias in the cache (`grid`).
//!
//! Streaming is in place, alternating two access patterns (Bailey et al. 2009, "AA"):
//! - **even step** (`steps` even before it): cell `x` reads `f_q` from its own slot `q`,
//!   collides and writes `f*_q` into its own slot `q̄`: purely local;
//! - **odd step**: cell `x` reads the incoming `f_q` from slot `q̄` at `x - c_q` (where the even
//!   step's neighbour left it), collides and writes `f*_q` into slot `q` at `x + c_q`, where
//!   the next even step finds it.
//!
//! In both, the 19 locations a cell reads are the 19 it writes, and no two cells share one, so
//! the step needs one lattice and no write-allocate traffic. Threads: an even-step task owns
//! the 19 slot-planes of its `z` plane; an odd-step task for plane `z` owns the slot-planes
//! `(q, z + c_qz)`, each of which has exactly one owner; the `&mut` slot-planes are handed out
//! by moving them, so the crate needs no `unsafe`. Every fluid cell runs the same kernel:
//! the task's slot-planes are ordered by the incoming population they hold, each fluid span
//! of a row becomes 19 row slices, and a register of cells at a time (16 `f32` / 8 `f64` with
//! AVX-512) is loaded straight from them, collided with explicit SIMD ([`pulp::Simd`],
//! [`crate::Real`]'s `simd_*` items; FMA where the instruction set has it) and stored back,
//! the span's tail with masked loads and stores. The instruction set is picked at run time
//! ([`pulp::Arch::dispatch`]: AVX-512, AVX2 + FMA, or the scalar baseline). The periodic rows
//! and row ends of a task's slot-planes are copied by the task itself while they are in cache.
//! The lattice lives on 2 MiB pages ([`crate::HugePageBuffer`]); a lattice whose x and y faces
//! are open keeps some slack around it there, so that [`Fluid::shift`] moves where the array
//! starts instead of copying it.
//!
//! # Boundaries (pull form, link-wise, walls half-way between nodes)
//!
//! A node `(i, j, k)` sits at `(i, j, k) Δx`; a wall on a face is half a cell outside the last
//! node. For an incoming population whose source `x - c_q` lies outside, `f*` denoting the
//! post-collision populations of the previous step:
//! - periodic: wrap;
//! - no-slip: half-way bounce-back, `g_q(x) = f*_q̄(x)`;
//! - velocity: bounce-back with a moving wall, `g_q(x) = f*_q̄(x) + 6 w_q ρ₀ c_q·u_w`;
//! - free-slip: specular reflection, the component normal to the face flips:
//!   `g_q(x) = f*_q'(x - c_q + (c_q·n) n)`;
//! - outflow: zero gradient, the source coordinate is clamped into the domain.
//!
//! Solid cells (optional mask) are bounced back from like no-slip walls; a wall beats the
//! other rules on a diagonal link. Each such *link* (fluid cell, direction whose source is a
//! halo or solid cell) is precomputed once; between steps a pass writes its value where the
//! next step reads it: after an even step into the halo location the odd step reads, after an
//! odd step into the cell's own slot. Links through one periodic face alone are whole
//! slot-plane, row or row-end copies instead.
//!
//! # Files
//!
//! `config` (what defines a lattice), `grid` (the padded layout), `links` (boundary links and
//! the link pass), `task_links` (the links a sweep's tasks apply themselves while their
//! slot-planes are in cache), `sponge` (absorbing layers), `kernel` (the sweep and its SIMD kernel),
//! `diagnostics` (moments, fields, divergence), `window` (moving the contents by whole cells,
//! changing a face's condition); this file holds the lattice and its lifecycle.

mod blocking;
mod config;
mod diagnostics;
mod grid;
mod kernel;
mod links;
mod sponge;
mod task_links;
mod window;

pub use blocking::DEPTH as BLOCK_DEPTH;
pub use config::{Boundary, Faces, FluidConfig, Sponge};
pub use diagnostics::{Fields, Moments};

use crate::lattice::{opposite, C, Q, W};
use crate::pages::SlidingBuffer;
use crate::{LbmError, Real, Units};
use grid::{shifted, signed, Grid};
use links::LinkPass;
use sponge::SpongeProfile;
use task_links::TaskLinks;

/// Population `q` of the equilibrium of density ρ₀ and lattice velocity `u`, in the stored
/// deviation form `f_q - w_q`.
fn equilibrium_deviation(q: usize, u: [f64; 3]) -> f64 {
    let u2: f64 = u.iter().map(|c| c * c).sum();
    let cu: f64 = (0..3).map(|a| f64::from(C[q][a]) * u[a]).sum();
    W[q] * (3.0 * cu + 4.5 * cu * cu - 1.5 * u2)
}

/// How far the population array of a lattice can slide without a copy ([`Fluid::shift`]):
/// 1 MiB each way (thousands of cells of travel across the rows of the plant's window), at
/// most the array's length; none for a lattice that cannot shift (periodic x or y faces).
fn shift_slack(faces: &Faces, len: usize, element_bytes: usize) -> usize {
    const SLACK_BYTES: usize = 1 << 20;
    if faces[..4].contains(&Boundary::Periodic) {
        0
    } else {
        (SLACK_BYTES / element_bytes).min(len)
    }
}

/// A D3Q19 lattice with storage precision `R`.
pub struct Fluid<R: Real> {
    config: FluidConfig,
    grid: Grid,
    /// [`Grid::pull_offsets`], for [`Self::pulled`].
    pull: [[isize; Q]; 2],
    /// The populations, padded, layout of the module docs, on 2 MiB pages where granted.
    f: SlidingBuffer<R>,
    /// Force density field (lattice units), layout `((z · 3 + c) · ny + y) · nx + x`.
    force: Vec<R>,
    /// Rows `(z · ny + y)` whose force field may be non-zero.
    force_rows: Vec<bool>,
    solid: Vec<bool>,
    /// Runs of fluid cells `(x0, len)` of row `r` = `spans[span_start[r]..span_start[r + 1]]`.
    spans: Vec<(usize, usize)>,
    span_start: Vec<usize>,
    /// The link pass after an even step (`pre`) and after an odd step (`post`).
    pre: LinkPass,
    post: LinkPass,
    /// The same without the links that the sweep's tasks apply themselves (`task_links`).
    pre_rest: LinkPass,
    post_rest: LinkPass,
    task_links: TaskLinks,
    /// Scratch for the link values (gathered in parallel, then scattered plane by plane).
    link_values: Vec<R>,
    /// `6 w_q c_q·u_w` per face and direction (lattice units), index `face · Q + q`.
    wall_terms: Vec<R>,
    tau: f64,
    body: [R; 3],
    inlet: [[f64; 3]; 6],
    steps: u64,
    sponge: SpongeProfile<R>,
    /// Set by a step that diverged: the lattice refuses to step until initialised or restored.
    diverged: Option<LbmError>,
}

impl<R: Real> Fluid<R> {
    /// Builds the lattice at rest (ρ = ρ₀, u = 0) after validating the configuration.
    pub fn new(config: FluidConfig) -> Result<Self, LbmError> {
        let [nx, ny, nz] = config.size;
        if nx == 0 || ny == 0 || nz == 0 {
            return Err(LbmError::InvalidParameter(format!(
                "empty lattice {:?}",
                config.size
            )));
        }
        let too_large =
            || LbmError::InvalidParameter(format!("lattice {:?} too large", config.size));
        let cells = nx
            .checked_mul(ny)
            .and_then(|v| v.checked_mul(nz))
            .ok_or_else(too_large)?;
        let grid = Grid::new(config.size, core::mem::size_of::<R>()).ok_or_else(too_large)?;
        let padded = grid
            .len()
            .filter(|&n| u32::try_from(n).is_ok())
            .ok_or_else(too_large)?;
        for axis in 0..3 {
            let (lo, hi) = (config.faces[2 * axis], config.faces[2 * axis + 1]);
            if (lo == Boundary::Periodic) != (hi == Boundary::Periodic) {
                return Err(LbmError::InvalidParameter(format!(
                    "axis {axis}: periodic on one face only ({lo:?} / {hi:?})"
                )));
            }
        }
        if !(config.mach_limit > 0.0) {
            return Err(LbmError::InvalidParameter(format!(
                "mach_limit {} must be > 0",
                config.mach_limit
            )));
        }
        let tau = config.units.tau();
        config.collision.validate(tau)?;
        let units = config.units;
        let body = config
            .body_force
            .map(|f| R::of(units.force_density_to_lattice(f)));
        let inlet = config.faces.map(|b| match b {
            Boundary::Velocity(u) => u.map(|c| units.velocity_to_lattice(c)),
            _ => [0.0; 3],
        });
        for (face, u) in inlet.iter().enumerate() {
            let speed = u.iter().map(|c| c * c).sum::<f64>().sqrt();
            if speed * 3f64.sqrt() > config.mach_limit {
                return Err(LbmError::InvalidParameter(format!(
                    "face {face}: wall velocity is Mach {:.3}, above the limit {}",
                    speed * 3f64.sqrt(),
                    config.mach_limit
                )));
            }
        }
        let sponge = SpongeProfile::new(config.size, &units, None);
        let mut fluid = Self {
            grid,
            pull: grid.pull_offsets(),
            sponge,
            f: SlidingBuffer::zeroed(
                padded,
                shift_slack(&config.faces, padded, core::mem::size_of::<R>()),
            ),
            force: vec![R::ZERO; cells * 3],
            force_rows: vec![false; ny * nz],
            solid: Vec::new(),
            spans: Vec::new(),
            span_start: Vec::new(),
            pre: LinkPass::default(),
            post: LinkPass::default(),
            pre_rest: LinkPass::default(),
            post_rest: LinkPass::default(),
            task_links: Default::default(),
            link_values: Vec::new(),
            wall_terms: vec![R::ZERO; 6 * Q],
            tau,
            body,
            inlet,
            steps: 0,
            config,
            diverged: None,
        };
        fluid.update_wall_terms();
        fluid.classify();
        Ok(fluid)
    }

    /// The configuration.
    pub fn config(&self) -> &FluidConfig {
        &self.config
    }

    /// Cells along x, y, z.
    pub fn size(&self) -> [usize; 3] {
        self.config.size
    }

    /// The units.
    pub fn units(&self) -> &Units {
        &self.config.units
    }

    /// Relaxation time τ (Eq. 14).
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.config.units.dt
    }

    /// Position [m] of a node.
    pub fn position(&self, cell: [usize; 3]) -> [f64; 3] {
        cell.map(|c| c as f64 * self.config.units.dx)
    }

    /// Adds absorbing layers (replacing any previous ones).
    pub fn set_sponge(&mut self, sponge: Sponge) -> Result<(), LbmError> {
        if !(sponge.strength > 0.0 && sponge.strength <= 1.0)
            || sponge.thickness.iter().any(|t| !(*t >= 0.0))
        {
            return Err(LbmError::InvalidParameter(format!(
                "sponge strength {} must be in (0, 1] and thicknesses >= 0",
                sponge.strength
            )));
        }
        self.sponge = SpongeProfile::new(self.config.size, &self.config.units, Some(&sponge));
        Ok(())
    }

    /// Marks cells as solid (`true`) or fluid; solid cells are bounced back from.
    pub fn set_solid(&mut self, is_solid: impl Fn([usize; 3]) -> bool) {
        let [nx, ny, nz] = self.config.size;
        let mut solid = vec![false; nx * ny * nz];
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    solid[(z * ny + y) * nx + x] = is_solid([x, y, z]);
                }
            }
        }
        self.solid = if solid.iter().any(|&s| s) {
            solid
        } else {
            Vec::new()
        };
        self.classify();
        self.apply_links(true);
    }

    /// Whether a cell is solid.
    pub fn is_solid(&self, cell: [usize; 3]) -> bool {
        let [nx, ny, _] = self.config.size;
        !self.solid.is_empty() && self.solid[(cell[2] * ny + cell[1]) * nx + cell[0]]
    }

    /// Sets every fluid cell to the equilibrium of density ρ₀ and the given velocity [m/s],
    /// as if it were the post-collision state of the previous step.
    pub fn initialise(&mut self, velocity: impl Fn([usize; 3]) -> [f64; 3] + Sync) {
        let [nx, ny, nz] = self.config.size;
        let units = self.config.units;
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    if self.is_solid([x, y, z]) {
                        continue;
                    }
                    let u = velocity([x, y, z]).map(|c| units.velocity_to_lattice(c));
                    self.set_equilibrium([x, y, z], u);
                }
            }
        }
        self.diverged = None;
        self.apply_links(true);
    }

    /// Writes the equilibrium of density ρ₀ and lattice velocity `u` into one cell, where the
    /// step that produced post-collision populations would have put them.
    fn set_equilibrium(&mut self, cell: [usize; 3], u: [f64; 3]) {
        let odd_next = self.steps % 2 == 1;
        let here = signed(cell);
        for q in 0..Q {
            let at = if odd_next {
                self.grid.at(opposite(q), here)
            } else {
                self.grid.at(q, shifted(here, q, 1))
            };
            self.f[at] = R::of(equilibrium_deviation(q, u));
        }
    }

    /// Adds a lattice force density to one cell for the next step (used by the immersed boundary).
    pub(crate) fn add_force_lattice(&mut self, cell: [usize; 3], f: [f64; 3]) {
        let [nx, ny, _] = self.config.size;
        let [x, y, z] = cell;
        for (c, fc) in f.iter().enumerate() {
            self.force[((z * 3 + c) * ny + y) * nx + x] += R::of(*fc);
        }
        self.force_rows[z * ny + y] = true;
    }

    /// The force density (lattice units) currently in the field at a cell.
    pub(crate) fn force_lattice(&self, cell: [usize; 3]) -> [f64; 3] {
        let [nx, ny, _] = self.config.size;
        let [x, y, z] = cell;
        let value = |c: usize| self.force[((z * 3 + c) * ny + y) * nx + x].to_f64();
        [value(0), value(1), value(2)]
    }

    /// Body force density in lattice units.
    pub(crate) fn body_lattice(&self) -> [f64; 3] {
        self.body.map(|b| b.to_f64())
    }

    fn clear_force(&mut self) {
        let [nx, ny, nz] = self.config.size;
        for z in 0..nz {
            for y in 0..ny {
                if core::mem::take(&mut self.force_rows[z * ny + y]) {
                    for c in 0..3 {
                        let base = ((z * 3 + c) * ny + y) * nx;
                        self.force[base..base + nx].fill(R::ZERO);
                    }
                }
            }
        }
    }

    /// One fused stream-collide step with the force field set since the last step (then cleared).
    ///
    /// On divergence an error says where and when; the lattice then holds the diverged state
    /// and refuses further steps (with the same error) until [`Self::initialise`] or
    /// [`Self::restore`].
    pub fn step(&mut self) -> Result<(), LbmError> {
        if let Some(err) = &self.diverged {
            return Err(err.clone());
        }
        let trt = matches!(self.config.collision.operator, crate::Operator::Trt { .. });
        let les = self.config.collision.smagorinsky.is_some();
        let bad = match (trt, les) {
            (false, false) => self.sweep::<false, false, false>(),
            (true, false) => self.sweep::<true, false, false>(),
            (false, true) => self.sweep::<false, true, false>(),
            (true, true) => self.sweep::<true, true, false>(),
        };
        if let Some(z) = bad {
            let err = self.locate_divergence(z);
            self.diverged = Some(err.clone());
            return Err(err);
        }
        self.steps += 1;
        self.apply_links(false);
        self.clear_force();
        Ok(())
    }

    /// One collisionless (free-streaming) step with the kernel's access pattern and no
    /// arithmetic: the bandwidth reference of `aquafmu bench lbm` (the same sweep and link
    /// pass as [`Self::step`], the collision replaced by the identity).
    pub fn free_streaming_step(&mut self) {
        self.sweep::<false, false, true>();
        self.steps += 1;
        self.apply_links(false);
    }

    /// The raw population array between steps (deviation form `f_i - w_i`, padded layout of
    /// the module docs, in the access pattern of the parity of [`Self::steps`]): with the step
    /// count and the wall velocities of [`Self::config`] this is the whole evolving state, e.g.
    /// for a snapshot that [`Self::restore`] continues bit-identically. Slots that hold no
    /// population (halo slots no cell streams into, the slot-planes' padding) may hold any
    /// value after a [`Self::shift`]; [`Self::pulled`] reads a cell's populations alone.
    pub fn populations(&self) -> &[R] {
        &self.f
    }

    /// Restores a state taken with [`Self::populations`] and [`Self::steps`] from a lattice of
    /// the same configuration (wall velocities are restored with [`Self::set_wall_velocity`]).
    pub fn restore(&mut self, populations: &[R], steps: u64) -> Result<(), LbmError> {
        if populations.len() != self.f.len() {
            return Err(LbmError::InvalidParameter(format!(
                "restore: {} populations for a lattice of {}",
                populations.len(),
                self.f.len()
            )));
        }
        self.f.copy_from_slice(populations);
        self.steps = steps;
        self.diverged = None;
        self.apply_links(true);
        self.clear_force();
        Ok(())
    }

    /// Changes the velocity [m/s] of a [`Boundary::Velocity`] face (0-5, order of [`Faces`])
    /// between steps: a time-varying inlet or current. Refuses other faces and velocities
    /// above the Mach limit, leaving everything unchanged.
    pub fn set_wall_velocity(&mut self, face: usize, velocity: [f64; 3]) -> Result<(), LbmError> {
        if !matches!(self.config.faces.get(face), Some(Boundary::Velocity(_))) {
            return Err(LbmError::InvalidParameter(format!(
                "face {face} is not a velocity boundary"
            )));
        }
        let lattice = self.check_wall_mach(face, velocity)?;
        self.config.faces[face] = Boundary::Velocity(velocity);
        self.inlet[face] = lattice;
        self.update_wall_terms();
        self.apply_links(true);
        Ok(())
    }

    /// The lattice velocity of a wall velocity [m/s], refused above the Mach limit.
    fn check_wall_mach(&self, face: usize, velocity: [f64; 3]) -> Result<[f64; 3], LbmError> {
        let lattice = velocity.map(|c| self.config.units.velocity_to_lattice(c));
        let mach = lattice.iter().map(|c| c * c).sum::<f64>().sqrt() * 3f64.sqrt();
        if !(mach <= self.config.mach_limit) {
            return Err(LbmError::InvalidParameter(format!(
                "face {face}: wall velocity {velocity:?} m/s is Mach {mach:.3}, above the limit {}",
                self.config.mach_limit
            )));
        }
        Ok(lattice)
    }
}
