//! The lattice: populations, boundaries, the fused stream-collide step.
//!
//! # Memory layout and streaming
//!
//! Two lattices (`src`, `dst`) in a plane-blocked structure of arrays: index
//! `((z · 19 + q) · ny + y) · nx + x`. Within a `z` plane each direction is a contiguous
//! `nx · ny` array, so a thread owns whole planes of `dst` (rayon over `z` planes, safe
//! disjoint `&mut` chunks) and reads `src` freely.
//!
//! One step is a fused *pull*: cell `x` gathers `g_q(x) = src_q(x - c_q)` (streaming), collides
//! and writes `dst_q(x)`; then the lattices swap. Between steps `src` holds post-collision
//! populations. Interior rows run a fast path: 19 shifted row slices, processed in blocks of
//! [`BLOCK`] cells copied to a local array (no aliasing, so the collision vectorises), with no
//! per-cell branch. Cells at the ends of a row, rows touching a non-periodic face or a solid
//! cell go through one general gather that applies the boundary conditions.
//!
//! # Boundaries (pull form, link-wise, walls half-way between nodes)
//!
//! A node `(i, j, k)` sits at `(i, j, k) Δx`; a wall on a face is half a cell outside the last
//! node. For an incoming population whose source `x - c_q` lies outside:
//! - periodic: wrap;
//! - no-slip: half-way bounce-back, `g_q(x) = src_q̄(x)`;
//! - velocity: bounce-back with a moving wall, `g_q(x) = src_q̄(x) + 6 w_q ρ₀ c_q·u_w`;
//! - free-slip: specular reflection, the component normal to the face flips:
//!   `g_q(x) = src_q'(x - c_q + (c_q·n) n)`;
//! - outflow: zero gradient, the source coordinate is clamped into the domain.
//!
//! Solid cells (optional mask) are bounced back from like no-slip walls.

use rayon::prelude::*;

use crate::collision::{collide, Collision, KernelParams};
use crate::lattice::{opposite, C, Q, W};
use crate::{Divergence, LbmError, Real, Units};

/// Cells per block of the fast path.
pub const BLOCK: usize = 8;

/// Boundary condition on one face of the box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Boundary {
    /// Periodic (must be set on both faces of the axis).
    Periodic,
    /// No-slip wall, half-way bounce-back.
    NoSlip,
    /// Free-slip (symmetry) wall, e.g. the water surface.
    FreeSlip,
    /// Prescribed velocity [m/s] (moving-wall bounce-back): an inlet or a moving lid.
    Velocity([f64; 3]),
    /// Zero-gradient outflow.
    Outflow,
}

/// The six faces: `[x_min, x_max, y_min, y_max, z_min, z_max]`.
pub type Faces = [Boundary; 6];

/// Everything that defines a fluid lattice.
#[derive(Debug, Clone, PartialEq)]
pub struct FluidConfig {
    /// Cells along x, y, z.
    pub size: [usize; 3],
    /// SI ↔ lattice conversion.
    pub units: Units,
    /// Collision model.
    pub collision: Collision,
    /// Boundary conditions of the faces.
    pub faces: Faces,
    /// Uniform body force density [N/m³] (e.g. a pressure gradient).
    pub body_force: [f64; 3],
    /// Largest admitted local Mach number `|u| / c_s` before the run is stopped.
    pub mach_limit: f64,
}

/// Absorbing (sponge) layers: after collision, cells within `thickness` of a face relax towards
/// the equilibrium of density ρ₀ and `velocity`, `g ← g - σ (g - g^eq_ref)`, with
/// `σ = strength · (1 - d / thickness)²` at distance `d` from the face.
///
/// They absorb the sound that the weakly compressible LBM radiates (an impulsive start, the
/// lift dipole of a vortex street), which free-slip or velocity walls would reflect: at the
/// low lattice speed of sound a channel's transverse acoustic mode lies near the shedding
/// frequency and locks the wake onto it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sponge {
    /// Layer thickness per face [m] (`[x_min, x_max, y_min, y_max, z_min, z_max]`, 0 = none).
    pub thickness: [f64; 6],
    /// Largest relaxation rate per step, in (0, 1].
    pub strength: f64,
    /// Reference velocity [m/s] of the target equilibrium (the free stream).
    pub velocity: [f64; 3],
}

/// Density [kg/m³] and velocity [m/s] of one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    /// Density ρ [kg/m³].
    pub density: f64,
    /// Velocity u [m/s] (including the half-force correction of Eq. 16).
    pub velocity: [f64; 3],
}

/// Macroscopic fields in SI, cell index `(z · ny + y) · nx + x`.
#[derive(Debug, Clone, PartialEq)]
pub struct Fields {
    /// Cells along x, y, z.
    pub size: [usize; 3],
    /// Lattice spacing [m].
    pub dx: f64,
    /// Density [kg/m³].
    pub density: Vec<f64>,
    /// Velocity [m/s].
    pub velocity: Vec<[f64; 3]>,
}

impl Fields {
    /// Vorticity `∇ × u` [1/s], central differences (one-sided at the faces).
    pub fn vorticity(&self) -> Vec<[f64; 3]> {
        let [nx, ny, nz] = self.size;
        let id = |x: usize, y: usize, z: usize| (z * ny + y) * nx + x;
        let derivative = |axis: usize, comp: usize, x: usize, y: usize, z: usize| -> f64 {
            let c = [x, y, z];
            let n = self.size[axis];
            if n < 2 {
                return 0.0;
            }
            let (lo, hi) = (c[axis].saturating_sub(1), (c[axis] + 1).min(n - 1));
            let mut a = c;
            let mut b = c;
            a[axis] = lo;
            b[axis] = hi;
            let span = (hi - lo) as f64 * self.dx;
            (self.velocity[id(b[0], b[1], b[2])][comp] - self.velocity[id(a[0], a[1], a[2])][comp])
                / span
        };
        let mut out = vec![[0.0; 3]; self.velocity.len()];
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    out[id(x, y, z)] = [
                        derivative(1, 2, x, y, z) - derivative(2, 1, x, y, z),
                        derivative(2, 0, x, y, z) - derivative(0, 2, x, y, z),
                        derivative(0, 1, x, y, z) - derivative(1, 0, x, y, z),
                    ];
                }
            }
        }
        out
    }
}

/// A D3Q19 lattice with storage precision `R`.
pub struct Fluid<R: Real> {
    config: FluidConfig,
    src: Vec<R>,
    dst: Vec<R>,
    /// Force density field (lattice units), layout `((z · 3 + c) · ny + y) · nx + x`.
    force: Vec<R>,
    /// Rows `(z · ny + y)` whose force field may be non-zero.
    force_rows: Vec<bool>,
    solid: Vec<bool>,
    /// Rows that need the general (boundary-aware) path.
    general_rows: Vec<bool>,
    tau: f64,
    body: [R; 3],
    inlet: [[f64; 3]; 6],
    steps: u64,
    sponge: SpongeProfile<R>,
}

/// The sponge precomputed: σ per coordinate along each axis and the target equilibrium.
#[derive(Debug, Clone, Default)]
struct SpongeProfile<R> {
    /// σ along x (per cell), y and z; empty when there is no sponge.
    sigma: [Vec<R>; 3],
    target: [R; Q],
}

impl<R: Real> SpongeProfile<R> {
    fn new(size: [usize; 3], units: &Units, sponge: Option<&Sponge>) -> Self {
        let Some(sp) = sponge else {
            return Self {
                sigma: Default::default(),
                target: [R::ZERO; Q],
            };
        };
        let sigma = core::array::from_fn(|axis| {
            (0..size[axis])
                .map(|i| {
                    let mut s: f64 = 0.0;
                    for (side, d) in [(0, i as f64 + 0.5), (1, (size[axis] - i) as f64 - 0.5)] {
                        let t = sp.thickness[2 * axis + side] / units.dx;
                        if t > 0.0 && d < t {
                            s = s.max(sp.strength * (1.0 - d / t).powi(2));
                        }
                    }
                    R::of(s)
                })
                .collect()
        });
        let u = sp.velocity.map(|c| units.velocity_to_lattice(c));
        let u2: f64 = u.iter().map(|c| c * c).sum();
        let target = core::array::from_fn(|q| {
            let cu: f64 = (0..3).map(|a| f64::from(C[q][a]) * u[a]).sum();
            R::of(W[q] * (3.0 * cu + 4.5 * cu * cu - 1.5 * u2))
        });
        Self { sigma, target }
    }

    fn active(&self) -> bool {
        !self.sigma[0].is_empty()
    }

    /// σ of the row `(y, z)` from the y and z layers.
    fn row(&self, y: usize, z: usize) -> R {
        if !self.active() {
            return R::ZERO;
        }
        let (a, b) = (self.sigma[1][y], self.sigma[2][z]);
        if a > b {
            a
        } else {
            b
        }
    }
}

/// Read-only context of one step, shared by the threads.
struct StepCtx<'a, R: Real> {
    size: [usize; 3],
    faces: &'a Faces,
    inlet: &'a [[f64; 3]; 6],
    src: &'a [R],
    force: &'a [R],
    force_rows: &'a [bool],
    solid: &'a [bool],
    general_rows: &'a [bool],
    body: [R; 3],
    has_body: bool,
    params: KernelParams<R>,
    sponge: &'a SpongeProfile<R>,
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
        let cells = nx
            .checked_mul(ny)
            .and_then(|v| v.checked_mul(nz))
            .filter(|c| c.checked_mul(2 * Q * core::mem::size_of::<R>()).is_some())
            .ok_or_else(|| {
                LbmError::InvalidParameter(format!("lattice {:?} too large", config.size))
            })?;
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
            sponge,
            src: vec![R::ZERO; cells * Q],
            dst: vec![R::ZERO; cells * Q],
            force: vec![R::ZERO; cells * 3],
            force_rows: vec![false; ny * nz],
            solid: Vec::new(),
            general_rows: vec![false; ny * nz],
            tau,
            body,
            inlet,
            steps: 0,
            config,
        };
        fluid.classify_rows();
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

    #[inline(always)]
    fn index(&self, x: usize, y: usize, z: usize, q: usize) -> usize {
        let [nx, ny, _] = self.config.size;
        ((z * Q + q) * ny + y) * nx + x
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
        self.classify_rows();
    }

    /// Whether a cell is solid.
    pub fn is_solid(&self, cell: [usize; 3]) -> bool {
        let [nx, ny, _] = self.config.size;
        !self.solid.is_empty() && self.solid[(cell[2] * ny + cell[1]) * nx + cell[0]]
    }

    fn classify_rows(&mut self) {
        let [nx, ny, nz] = self.config.size;
        let faces = self.config.faces;
        for z in 0..nz {
            for y in 0..ny {
                let on_face = (y == 0 && faces[2] != Boundary::Periodic)
                    || (y + 1 == ny && faces[3] != Boundary::Periodic)
                    || (z == 0 && faces[4] != Boundary::Periodic)
                    || (z + 1 == nz && faces[5] != Boundary::Periodic);
                let mut near_solid = false;
                if !self.solid.is_empty() {
                    for dz in -1i64..=1 {
                        for dy in -1i64..=1 {
                            let yy = (y as i64 + dy).rem_euclid(ny as i64) as usize;
                            let zz = (z as i64 + dz).rem_euclid(nz as i64) as usize;
                            let base = (zz * ny + yy) * nx;
                            near_solid |= self.solid[base..base + nx].iter().any(|&s| s);
                        }
                    }
                }
                self.general_rows[z * ny + y] = on_face || near_solid || nx < 3;
            }
        }
    }

    /// Sets every fluid cell to the equilibrium of density ρ₀ and the given velocity [m/s].
    pub fn initialise(&mut self, velocity: impl Fn([usize; 3]) -> [f64; 3] + Sync) {
        let [nx, ny, _] = self.config.size;
        let units = self.config.units;
        let plane = Q * nx * ny;
        let solid = &self.solid;
        self.src
            .par_chunks_mut(plane)
            .enumerate()
            .for_each(|(z, chunk)| {
                for y in 0..ny {
                    for x in 0..nx {
                        let cell = (z * ny + y) * nx + x;
                        let u = if !solid.is_empty() && solid[cell] {
                            [0.0; 3]
                        } else {
                            velocity([x, y, z]).map(|c| units.velocity_to_lattice(c))
                        };
                        let u2: f64 = u.iter().map(|c| c * c).sum();
                        for q in 0..Q {
                            let cu: f64 = (0..3).map(|a| f64::from(C[q][a]) * u[a]).sum();
                            chunk[(q * ny + y) * nx + x] =
                                R::of(W[q] * (3.0 * cu + 4.5 * cu * cu - 1.5 * u2));
                        }
                    }
                }
            });
        self.dst.copy_from_slice(&self.src);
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
        core::array::from_fn(|c| self.force[((z * 3 + c) * ny + y) * nx + x].to_f64())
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

    fn ctx(&self) -> StepCtx<'_, R> {
        StepCtx {
            size: self.config.size,
            faces: &self.config.faces,
            inlet: &self.inlet,
            src: &self.src,
            force: &self.force,
            force_rows: &self.force_rows,
            solid: &self.solid,
            general_rows: &self.general_rows,
            body: self.body,
            has_body: self.body.iter().any(|b| *b != R::ZERO),
            params: KernelParams::new(&self.config.collision, self.tau, self.config.mach_limit),
            sponge: &self.sponge,
        }
    }

    /// One fused stream-collide step with the force field set since the last step (then cleared).
    ///
    /// On divergence the state before the step is kept and an error says where and when.
    pub fn step(&mut self) -> Result<(), LbmError> {
        let [nx, ny, _] = self.config.size;
        let plane = Q * nx * ny;
        let trt = matches!(self.config.collision.operator, crate::Operator::Trt { .. });
        let les = self.config.collision.smagorinsky.is_some();
        let mut dst = core::mem::take(&mut self.dst);
        let bad = {
            let ctx = self.ctx();
            let ctx = &ctx;
            dst.par_chunks_mut(plane)
                .enumerate()
                .map(|(z, out)| match (trt, les) {
                    (false, false) => plane_step::<R, false, false>(ctx, z, out),
                    (true, false) => plane_step::<R, true, false>(ctx, z, out),
                    (false, true) => plane_step::<R, false, true>(ctx, z, out),
                    (true, true) => plane_step::<R, true, true>(ctx, z, out),
                })
                .reduce(|| false, |a, b| a | b)
        };
        if bad {
            let err = self.locate_divergence(&dst);
            self.dst = dst;
            return Err(err);
        }
        self.dst = core::mem::replace(&mut self.src, dst);
        self.steps += 1;
        self.clear_force();
        Ok(())
    }

    /// One collisionless (free-streaming) step with the kernel's access pattern and no
    /// arithmetic: the bandwidth reference of `aquafmu bench lbm`.
    ///
    /// Interior rows copy 19 shifted slices; boundary handling is periodic wrap only, so use it
    /// on a fully periodic box.
    pub fn free_streaming_step(&mut self) {
        let [nx, ny, nz] = self.config.size;
        let plane = Q * nx * ny;
        let src = &self.src;
        let mut dst = core::mem::take(&mut self.dst);
        dst.par_chunks_mut(plane).enumerate().for_each(|(z, out)| {
            for y in 0..ny {
                for q in 0..Q {
                    let [cx, cy, cz] = C[q];
                    let ys = wrap(y as i64 - i64::from(cy), ny);
                    let zs = wrap(z as i64 - i64::from(cz), nz);
                    let from = ((zs * Q + q) * ny + ys) * nx;
                    let to = (q * ny + y) * nx;
                    let s = &src[from..from + nx];
                    let d = &mut out[to..to + nx];
                    match cx {
                        0 => d.copy_from_slice(s),
                        1 => {
                            d[1..].copy_from_slice(&s[..nx - 1]);
                            d[0] = s[nx - 1];
                        }
                        _ => {
                            d[..nx - 1].copy_from_slice(&s[1..]);
                            d[nx - 1] = s[0];
                        }
                    }
                }
            }
        });
        self.dst = core::mem::replace(&mut self.src, dst);
        self.steps += 1;
    }

    fn locate_divergence(&self, dst: &[R]) -> LbmError {
        let [nx, ny, nz] = self.config.size;
        let limit = self.config.mach_limit;
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let g: [f64; Q] =
                        core::array::from_fn(|q| dst[self.index(x, y, z, q)].to_f64());
                    let (rho, j) = raw_moments(&g);
                    let mach = (j.iter().map(|c| c * c).sum::<f64>()).sqrt() / rho * 3f64.sqrt();
                    let reason = if g.iter().any(|v| !v.is_finite()) {
                        Divergence::NotANumber
                    } else if rho <= 0.0 {
                        Divergence::NonPositiveDensity(rho)
                    } else if mach > limit {
                        Divergence::MachAboveLimit { mach, limit }
                    } else {
                        continue;
                    };
                    return self.diverged([x, y, z], reason);
                }
            }
        }
        // The kernel's check uses the pre-collision velocity with the half force; if the
        // post-collision state looks sane everywhere, report the largest Mach number.
        self.diverged(
            [0, 0, 0],
            Divergence::MachAboveLimit {
                mach: f64::NAN,
                limit,
            },
        )
    }

    fn diverged(&self, cell: [usize; 3], reason: Divergence) -> LbmError {
        LbmError::Diverged {
            step: self.steps + 1,
            time: (self.steps + 1) as f64 * self.config.units.dt,
            cell,
            position: self.position(cell),
            reason,
        }
    }

    /// Post-streaming (pre-collision) populations of a cell, boundaries applied.
    pub(crate) fn pulled(&self, cell: [usize; 3]) -> [f64; Q] {
        let ctx = self.ctx();
        core::array::from_fn(|q| pull(&ctx, cell[0], cell[1], cell[2], q).to_f64())
    }

    /// Lattice density and momentum `Σ c f` (no force correction) of a cell, after streaming.
    pub(crate) fn lattice_moments(&self, cell: [usize; 3]) -> (f64, [f64; 3]) {
        raw_moments(&self.pulled(cell))
    }

    /// Density and velocity of one cell [SI], with the body force's half-step correction.
    pub fn moments(&self, cell: [usize; 3]) -> Moments {
        let (rho, j) = self.lattice_moments(cell);
        let body = self.body_lattice();
        let units = &self.config.units;
        Moments {
            density: rho * units.density,
            velocity: core::array::from_fn(|a| units.velocity_to_si((j[a] + 0.5 * body[a]) / rho)),
        }
    }

    /// Density and velocity of every cell [SI].
    pub fn fields(&self) -> Fields {
        let [nx, ny, nz] = self.config.size;
        let cells: Vec<_> = (0..nx * ny * nz)
            .into_par_iter()
            .map(|i| {
                let cell = [i % nx, (i / nx) % ny, i / (nx * ny)];
                if self.is_solid(cell) {
                    Moments {
                        density: self.config.units.density,
                        velocity: [0.0; 3],
                    }
                } else {
                    self.moments(cell)
                }
            })
            .collect();
        Fields {
            size: self.config.size,
            dx: self.config.units.dx,
            density: cells.iter().map(|m| m.density).collect(),
            velocity: cells.iter().map(|m| m.velocity).collect(),
        }
    }

    /// Total mass in lattice units (Σ ρ over fluid cells), for conservation checks.
    pub fn lattice_mass(&self) -> f64 {
        let [nx, ny, nz] = self.config.size;
        (0..nx * ny * nz)
            .into_par_iter()
            .map(|i| {
                let cell = [i % nx, (i / nx) % ny, i / (nx * ny)];
                if self.is_solid(cell) {
                    0.0
                } else {
                    let g: [f64; Q] = core::array::from_fn(|q| {
                        self.src[self.index(cell[0], cell[1], cell[2], q)].to_f64()
                    });
                    raw_moments(&g).0
                }
            })
            .sum()
    }

    /// The populations between steps (post-collision, deviation form `f_i - w_i`, layout of the
    /// module docs): with [`Self::steps`] and the wall velocities of [`Self::config`] this is the
    /// whole evolving state, e.g. for a snapshot that [`Self::restore`] continues bit-identically.
    pub fn populations(&self) -> &[R] {
        &self.src
    }

    /// Restores a state taken with [`Self::populations`] and [`Self::steps`] from a lattice of
    /// the same configuration (wall velocities are restored with [`Self::set_wall_velocity`]).
    pub fn restore(&mut self, populations: &[R], steps: u64) -> Result<(), LbmError> {
        if populations.len() != self.src.len() {
            return Err(LbmError::InvalidParameter(format!(
                "restore: {} populations for a lattice of {}",
                populations.len(),
                self.src.len()
            )));
        }
        self.src.copy_from_slice(populations);
        self.steps = steps;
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
        let lattice = velocity.map(|c| self.config.units.velocity_to_lattice(c));
        let mach = lattice.iter().map(|c| c * c).sum::<f64>().sqrt() * 3f64.sqrt();
        if !(mach <= self.config.mach_limit) {
            return Err(LbmError::InvalidParameter(format!(
                "face {face}: wall velocity {velocity:?} m/s is Mach {mach:.3}, above the limit {}",
                self.config.mach_limit
            )));
        }
        self.config.faces[face] = Boundary::Velocity(velocity);
        self.inlet[face] = lattice;
        Ok(())
    }
}

fn raw_moments(g: &[f64; Q]) -> (f64, [f64; 3]) {
    let rho = 1.0 + g.iter().sum::<f64>();
    let mut j = [0.0; 3];
    for q in 0..Q {
        for a in 0..3 {
            j[a] += f64::from(C[q][a]) * g[q];
        }
    }
    (rho, j)
}

#[inline(always)]
fn wrap(i: i64, n: usize) -> usize {
    i.rem_euclid(n as i64) as usize
}

/// The incoming population `q` at cell `(x, y, z)`: streaming with the boundary rules.
#[inline]
fn pull<R: Real>(ctx: &StepCtx<'_, R>, x: usize, y: usize, z: usize, q: usize) -> R {
    let [nx, ny, _] = ctx.size;
    let here = [x, y, z];
    let mut c = C[q];
    let mut s = [0usize; 3];
    let mut wall: Option<usize> = None;
    for axis in 0..3 {
        let n = ctx.size[axis];
        let from = here[axis] as i64 - i64::from(C[q][axis]);
        if from >= 0 && (from as usize) < n {
            s[axis] = from as usize;
            continue;
        }
        let face = 2 * axis + usize::from(from >= n as i64);
        match ctx.faces[face] {
            Boundary::Periodic => s[axis] = wrap(from, n),
            Boundary::NoSlip | Boundary::Velocity(_) => {
                wall = Some(face);
                s[axis] = here[axis];
            }
            Boundary::FreeSlip => {
                c[axis] = -c[axis];
                s[axis] = here[axis];
            }
            Boundary::Outflow => s[axis] = here[axis],
        }
    }
    let opp = opposite(q);
    let own = ((z * Q + opp) * ny + y) * nx + x;
    if let Some(face) = wall {
        let u = ctx.inlet[face];
        let cu: f64 = (0..3).map(|a| f64::from(C[q][a]) * u[a]).sum();
        return ctx.src[own] + R::of(6.0 * W[q] * cu);
    }
    if !ctx.solid.is_empty() && ctx.solid[(s[2] * ny + s[1]) * nx + s[0]] {
        return ctx.src[own];
    }
    let dir = if c == C[q] { q } else { direction_of(c) };
    ctx.src[((s[2] * Q + dir) * ny + s[1]) * nx + s[0]]
}

fn direction_of(c: [i32; 3]) -> usize {
    C.iter().position(|d| *d == c).unwrap_or(0)
}

/// One cell through the general path; returns the divergence flag.
fn cell_general<R: Real, const TRT: bool, const LES: bool>(
    ctx: &StepCtx<'_, R>,
    x: usize,
    y: usize,
    z: usize,
    out: &mut [R],
) -> bool {
    let [nx, ny, _] = ctx.size;
    let cell = (z * ny + y) * nx + x;
    if !ctx.solid.is_empty() && ctx.solid[cell] {
        for q in 0..Q {
            out[(q * ny + y) * nx + x] = R::ZERO;
        }
        return false;
    }
    let mut g: [[R; 1]; Q] = core::array::from_fn(|q| [pull(ctx, x, y, z, q)]);
    let bad = if ctx.has_body || ctx.force_rows[z * ny + y] {
        let f: [[R; 1]; 3] =
            core::array::from_fn(|c| [ctx.force[((z * 3 + c) * ny + y) * nx + x] + ctx.body[c]]);
        collide::<R, 1, TRT, LES, true>(&mut g, &f, &ctx.params)
    } else {
        collide::<R, 1, TRT, LES, false>(&mut g, &[[R::ZERO]; 3], &ctx.params)
    };
    if ctx.sponge.active() {
        let row = ctx.sponge.row(y, z);
        let sx = ctx.sponge.sigma[0][x];
        absorb(
            &mut g,
            &[if sx > row { sx } else { row }],
            &ctx.sponge.target,
        );
    }
    for q in 0..Q {
        out[(q * ny + y) * nx + x] = g[q][0];
    }
    bad
}

/// Relaxes post-collision populations towards the sponge's target equilibrium.
#[inline(always)]
fn absorb<R: Real, const B: usize>(g: &mut [[R; B]; Q], sigma: &[R; B], target: &[R; Q]) {
    for q in 0..Q {
        for l in 0..B {
            g[q][l] = g[q][l] - sigma[l] * (g[q][l] - target[q]);
        }
    }
}

fn plane_step<R: Real, const TRT: bool, const LES: bool>(
    ctx: &StepCtx<'_, R>,
    z: usize,
    out: &mut [R],
) -> bool {
    let [nx, ny, _] = ctx.size;
    let mut bad = false;
    for y in 0..ny {
        let row = z * ny + y;
        if ctx.general_rows[row] {
            for x in 0..nx {
                bad |= cell_general::<R, TRT, LES>(ctx, x, y, z, out);
            }
            continue;
        }
        let forced = ctx.has_body || ctx.force_rows[row];
        let span = |x0: usize, len: usize, out: &mut [R]| {
            if forced {
                row_fast::<R, TRT, LES, true>(ctx, y, z, x0, len, out)
            } else {
                row_fast::<R, TRT, LES, false>(ctx, y, z, x0, len, out)
            }
        };
        if ctx.faces[0] == Boundary::Periodic {
            bad |= span(0, 1, out) | span(nx - 1, 1, out);
        } else {
            bad |= cell_general::<R, TRT, LES>(ctx, 0, y, z, out);
            bad |= cell_general::<R, TRT, LES>(ctx, nx - 1, y, z, out);
        }
        bad |= span(1, nx - 2, out);
    }
    bad
}

/// Cells `x0 .. x0 + n` of an interior row: shifted slices, blocks of [`BLOCK`] cells.
/// The span must not straddle the x wrap: `x0 - c_x` and `x0 + n - 1 - c_x`, taken modulo nx,
/// must bound a contiguous range (true for the interior `1 .. nx-1` and for single cells).
fn row_fast<R: Real, const TRT: bool, const LES: bool, const FORCED: bool>(
    ctx: &StepCtx<'_, R>,
    y: usize,
    z: usize,
    x0: usize,
    n: usize,
    out: &mut [R],
) -> bool {
    let [nx, ny, nz] = ctx.size;
    let src: [&[R]; Q] = core::array::from_fn(|q| {
        let [cx, cy, cz] = C[q];
        let ys = wrap(y as i64 - i64::from(cy), ny);
        let zs = wrap(z as i64 - i64::from(cz), nz);
        let start = ((zs * Q + q) * ny + ys) * nx + wrap(x0 as i64 - i64::from(cx), nx);
        &ctx.src[start..start + n]
    });
    let mut chunks = out.chunks_exact_mut(nx * ny);
    let mut dst: [&mut [R]; Q] = core::array::from_fn(|_| {
        let plane = chunks.next().unwrap_or_default();
        &mut plane[y * nx + x0..y * nx + x0 + n]
    });
    let force: [&[R]; 3] = core::array::from_fn(|c| {
        let start = ((z * 3 + c) * ny + y) * nx + x0;
        &ctx.force[start..start + n]
    });
    let sponge_row = ctx.sponge.row(y, z);
    let sponge_x: &[R] = if ctx.sponge.active() {
        &ctx.sponge.sigma[0][x0..x0 + n]
    } else {
        &[]
    };
    let mut bad = false;
    let mut i = 0;
    while i + BLOCK <= n {
        bad |= block::<R, BLOCK, TRT, LES, FORCED>(
            ctx, &src, &mut dst, &force, sponge_x, sponge_row, i,
        );
        i += BLOCK;
    }
    while i < n {
        bad |=
            block::<R, 1, TRT, LES, FORCED>(ctx, &src, &mut dst, &force, sponge_x, sponge_row, i);
        i += 1;
    }
    bad
}

#[inline(always)]
fn block<R: Real, const B: usize, const TRT: bool, const LES: bool, const FORCED: bool>(
    ctx: &StepCtx<'_, R>,
    src: &[&[R]; Q],
    dst: &mut [&mut [R]; Q],
    force: &[&[R]; 3],
    sponge_x: &[R],
    sponge_row: R,
    i: usize,
) -> bool {
    let mut g = [[R::ZERO; B]; Q];
    for q in 0..Q {
        g[q].copy_from_slice(&src[q][i..i + B]);
    }
    let mut f = [[R::ZERO; B]; 3];
    if FORCED {
        for c in 0..3 {
            f[c].copy_from_slice(&force[c][i..i + B]);
            for v in &mut f[c] {
                *v += ctx.body[c];
            }
        }
    }
    let bad = collide::<R, B, TRT, LES, FORCED>(&mut g, &f, &ctx.params);
    if !sponge_x.is_empty() {
        let sigma: [R; B] = core::array::from_fn(|l| {
            let s = sponge_x[i + l];
            if s > sponge_row {
                s
            } else {
                sponge_row
            }
        });
        if sigma.iter().any(|s| *s > R::ZERO) {
            absorb(&mut g, &sigma, &ctx.sponge.target);
        }
    }
    for q in 0..Q {
        dst[q][i..i + B].copy_from_slice(&g[q]);
    }
    bad
}
