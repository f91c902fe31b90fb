//! The lattice: populations, boundaries, the fused stream-collide step.
//!
//! # Memory layout and streaming (AA pattern, one lattice)
//!
//! One array of populations, plane-blocked structure of arrays padded with a one-cell halo on
//! every side: index `((z' · 19 + q) · ny' + y') · nx' + x'` with `x' = x + 1`, `nx' = nx + 2`
//! (same for y, z). A *slot-plane* is the contiguous `nx' · ny'` array of one direction `q` in
//! one padded plane `z'`.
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
//! The lattice lives on 2 MiB pages ([`crate::HugePageBuffer`]).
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

use pulp::Simd;
use rayon::prelude::*;

use crate::collision::{collide, Collision, KernelParams, Lanes};
use crate::lattice::{opposite, C, Q, W};
use crate::pages::HugePageBuffer;
use crate::{Divergence, LbmError, Real, Units};

/// Below this many values a link or periodic-copy pass runs on the calling thread.
const PARALLEL_MIN: usize = 1 << 14;

/// Marks a link without a wall term.
const NO_TERM: u16 = u16::MAX;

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

/// A D3Q19 lattice with storage precision `R`.
pub struct Fluid<R: Real> {
    config: FluidConfig,
    grid: Grid,
    /// The populations, padded, layout of the module docs, on 2 MiB pages where granted.
    f: HugePageBuffer<R>,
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

/// The padded geometry.
#[derive(Debug, Clone, Copy)]
struct Grid {
    size: [usize; 3],
    /// Padded row length `nx + 2`.
    px: usize,
    /// Padded rows per slot-plane `ny + 2`.
    py: usize,
}

impl Grid {
    fn new(size: [usize; 3]) -> Self {
        Self {
            size,
            px: size[0] + 2,
            py: size[1] + 2,
        }
    }

    /// Length of one slot-plane.
    fn slot_plane(&self) -> usize {
        self.px * self.py
    }

    /// Index of direction `q` at domain coordinates `p` (each in `-1 ..= n`).
    #[inline(always)]
    fn at(&self, q: usize, p: [i64; 3]) -> usize {
        let [x, y, z] = p.map(|c| (c + 1) as usize);
        ((z * Q + q) * self.py + y) * self.px + x
    }
}

/// Domain coordinates as signed integers.
#[inline(always)]
fn signed(cell: [usize; 3]) -> [i64; 3] {
    cell.map(|c| c as i64)
}

/// `p + k c_q`.
#[inline(always)]
fn shifted(p: [i64; 3], q: usize, k: i64) -> [i64; 3] {
    core::array::from_fn(|a| p[a] + k * i64::from(C[q][a]))
}

/// A boundary link: the incoming population `q` of a fluid cell whose source `x - c_q` is a
/// halo or solid cell. Values are copied from `*_src` to `*_dst` (plus the wall term):
/// `pre` after an even step (into the halo location the odd step reads), `post` after an odd
/// step (into the cell's own slot the even step reads).
#[derive(Debug, Clone, Copy)]
struct Link {
    pre_dst: u32,
    pre_src: u32,
    post_dst: u32,
    post_src: u32,
    /// Index into the wall terms, or [`NO_TERM`].
    term: u16,
}

/// One link pass: `f[dst] = f[src] (+ wall term)`, as runs of links whose destinations and
/// sources are both consecutive and whose wall term is the same (a wall face's links form
/// runs of a row's length): each run is a slice copy instead of an indexed gather with a
/// cache miss per link. Sorted by destination; `plane_start[z']` is the first run whose
/// destination lies in padded plane `z'`.
#[derive(Debug, Clone, Default)]
struct LinkPass {
    runs: Vec<LinkRun>,
    plane_start: Vec<usize>,
    /// Number of links (values) in all runs.
    len: usize,
}

/// `len` links `f[dst + k] = f[src + k] (+ wall term)`; their values are `value_at ..` in
/// the gather buffer.
#[derive(Debug, Clone, Copy)]
struct LinkRun {
    dst: usize,
    src: usize,
    len: usize,
    term: u16,
    value_at: usize,
}

impl LinkPass {
    /// From `(dst, src, term)` triples, for planes of `plane` values.
    fn new(mut links: Vec<(u32, u32, u16)>, plane: usize, planes: usize) -> Self {
        links.sort_unstable();
        let mut runs: Vec<LinkRun> = Vec::new();
        for &(dst, src, term) in &links {
            let (dst, src) = (dst as usize, src as usize);
            match runs.last_mut() {
                Some(r)
                    if r.dst + r.len == dst
                        && r.src + r.len == src
                        && r.term == term
                        && r.dst / plane == dst / plane =>
                {
                    r.len += 1
                }
                _ => runs.push(LinkRun {
                    dst,
                    src,
                    len: 1,
                    term,
                    value_at: 0,
                }),
            }
        }
        let mut len = 0;
        for r in &mut runs {
            r.value_at = len;
            len += r.len;
        }
        let mut plane_start = Vec::with_capacity(planes + 1);
        let mut k = 0;
        for z in 0..=planes {
            while k < runs.len() && runs[k].dst < z * plane {
                k += 1;
            }
            plane_start.push(k);
        }
        Self {
            runs,
            plane_start,
            len,
        }
    }

    /// The first value (in the gather buffer) of plane `z`'s runs.
    fn value_start(&self, z: usize) -> usize {
        self.runs
            .get(self.plane_start[z])
            .map_or(self.len, |r| r.value_at)
    }
}

/// Read-only context of one sweep, shared by the threads.
struct StepCtx<'a, R: Real> {
    grid: Grid,
    force: &'a [R],
    force_rows: &'a [bool],
    spans: &'a [(usize, usize)],
    span_start: &'a [usize],
    body: [R; 3],
    has_body: bool,
    params: KernelParams<R>,
    sponge: &'a SpongeProfile<R>,
    faces: &'a Faces,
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
        let padded = (nx + 2)
            .checked_mul(ny + 2)
            .and_then(|v| v.checked_mul((nz + 2) * Q))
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
            grid: Grid::new(config.size),
            sponge,
            f: HugePageBuffer::zeroed(padded),
            force: vec![R::ZERO; cells * 3],
            force_rows: vec![false; ny * nz],
            solid: Vec::new(),
            spans: Vec::new(),
            span_start: Vec::new(),
            pre: LinkPass::default(),
            post: LinkPass::default(),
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

    /// Whether domain coordinates `p` name a fluid cell (not halo, not solid).
    fn is_fluid(&self, p: [i64; 3]) -> bool {
        let inside = (0..3).all(|a| p[a] >= 0 && (p[a] as usize) < self.config.size[a]);
        inside && !self.is_solid(p.map(|c| c as usize))
    }

    /// Fluid spans of every row and the boundary links.
    fn classify(&mut self) {
        let [nx, ny, nz] = self.config.size;
        self.spans.clear();
        self.span_start.clear();
        let mut links = Vec::new();
        for z in 0..nz {
            for y in 0..ny {
                self.span_start.push(self.spans.len());
                let mut x = 0;
                while x < nx {
                    if self.is_solid([x, y, z]) {
                        x += 1;
                        continue;
                    }
                    let x0 = x;
                    while x < nx && !self.is_solid([x, y, z]) {
                        x += 1;
                    }
                    self.spans.push((x0, x - x0));
                }
                for x in 0..nx {
                    if self.is_solid([x, y, z]) {
                        continue;
                    }
                    let here = signed([x, y, z]);
                    for q in 1..Q {
                        let source = shifted(here, q, -1);
                        if !self.is_fluid(source) && !self.by_periodic_copy([x, y, z], q, source) {
                            links.push(self.link([x, y, z], q));
                        }
                    }
                }
            }
        }
        self.span_start.push(self.spans.len());
        let (plane, planes) = (Q * self.grid.slot_plane(), nz + 2);
        let pass = |pick: fn(&Link) -> (u32, u32, u16)| {
            LinkPass::new(links.iter().map(pick).collect(), plane, planes)
        };
        self.pre = pass(|l| (l.pre_dst, l.pre_src, l.term));
        self.post = pass(|l| (l.post_dst, l.post_src, l.term));
        self.link_values = vec![R::ZERO; links.len()];
    }

    /// Whether the incoming `q` at `cell`, whose raw source is `source`, comes through one
    /// periodic face alone from a fluid cell: then [`Self::apply_links`] moves it with whole
    /// slot-planes (z), rows (y) or row ends (x) instead of a link.
    fn by_periodic_copy(&self, cell: [usize; 3], q: usize, source: [i64; 3]) -> bool {
        let size = self.config.size;
        let outside: Vec<usize> = (0..3)
            .filter(|&a| source[a] < 0 || source[a] >= size[a] as i64)
            .collect();
        let (dir, _, wall) = pull_rule(&self.config.faces, size, cell, q, |s| self.is_solid(s));
        matches!(outside[..], [a] if self.config.faces[2 * a] == Boundary::Periodic)
            && dir == q
            && wall.is_none()
    }

    /// The link of the incoming population `q` at fluid `cell` from the pull rule.
    fn link(&self, cell: [usize; 3], q: usize) -> Link {
        let (dir, source, wall) = pull_rule(&self.config.faces, self.config.size, cell, q, |s| {
            self.is_solid(s)
        });
        let (g, here, s) = (&self.grid, signed(cell), signed(source));
        let index = |i: usize| i as u32; // the array length fits u32 (checked in `new`)
        Link {
            pre_dst: index(g.at(opposite(q), shifted(here, q, -1))),
            pre_src: index(g.at(opposite(dir), s)),
            post_dst: index(g.at(q, here)),
            post_src: index(g.at(dir, shifted(s, dir, 1))),
            term: wall.map_or(NO_TERM, |face| (face * Q + q) as u16),
        }
    }

    fn update_wall_terms(&mut self) {
        for face in 0..6 {
            let u = self.inlet[face];
            for q in 0..Q {
                let cu: f64 = (0..3).map(|a| f64::from(C[q][a]) * u[a]).sum();
                self.wall_terms[face * Q + q] = R::of(6.0 * W[q] * cu);
            }
        }
    }

    /// Writes every link's value where the next step reads it (see the module docs): the
    /// values are gathered in parallel (reads only), then scattered plane by plane. The
    /// periodic rows are copied here too unless a sweep has just done them (`rows` false).
    fn apply_links(&mut self, rows: bool) {
        let Self {
            f,
            pre,
            post,
            link_values,
            wall_terms,
            grid,
            steps,
            config,
            ..
        } = self;
        let f = &mut f[..];
        let odd_next = *steps % 2 == 1;
        periodic_copies(f, *grid, &config.faces, odd_next, rows);
        let pass = if odd_next { &*pre } else { &*post };
        let wall_terms = &*wall_terms;
        // the values of one run, from `read` into `to`
        let gather = |read: &[R], run: &LinkRun, to: &mut [R]| {
            copy_run(to, &read[run.src..run.src + run.len]);
            if run.term != NO_TERM {
                let term = wall_terms[usize::from(run.term)];
                for v in to.iter_mut() {
                    *v += term;
                }
            }
        };
        let values = &mut link_values[..pass.len];
        if pass.len < PARALLEL_MIN {
            // small lattices: rayon's overhead would exceed the work
            for run in &pass.runs {
                gather(f, run, &mut values[run.value_at..run.value_at + run.len]);
            }
            for run in &pass.runs {
                copy_run(
                    &mut f[run.dst..run.dst + run.len],
                    &values[run.value_at..run.value_at + run.len],
                );
            }
            return;
        }
        // gather (reads only) plane by plane of destinations, then scatter plane by plane
        let planes = pass.plane_start.len() - 1;
        let mut chunks = Vec::with_capacity(planes);
        let mut rest = values;
        for z in 0..planes {
            let (chunk, tail) = rest.split_at_mut(pass.value_start(z + 1) - pass.value_start(z));
            chunks.push(chunk);
            rest = tail;
        }
        let read = &*f;
        chunks.into_par_iter().enumerate().for_each(|(z, chunk)| {
            let first = pass.value_start(z);
            for run in &pass.runs[pass.plane_start[z]..pass.plane_start[z + 1]] {
                let at = run.value_at - first;
                gather(read, run, &mut chunk[at..at + run.len]);
            }
        });
        let values = &link_values[..pass.len];
        let plane = Q * grid.slot_plane();
        f.par_chunks_mut(plane).enumerate().for_each(|(z, chunk)| {
            let base = z * plane;
            for run in &pass.runs[pass.plane_start[z]..pass.plane_start[z + 1]] {
                copy_run(
                    &mut chunk[run.dst - base..run.dst - base + run.len],
                    &values[run.value_at..run.value_at + run.len],
                );
            }
        });
    }

    /// Sets every fluid cell to the equilibrium of density ρ₀ and the given velocity [m/s],
    /// as if it were the post-collision state of the previous step.
    pub fn initialise(&mut self, velocity: impl Fn([usize; 3]) -> [f64; 3] + Sync) {
        let [nx, ny, nz] = self.config.size;
        let units = self.config.units;
        let odd_next = self.steps % 2 == 1;
        let grid = self.grid;
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    if self.is_solid([x, y, z]) {
                        continue;
                    }
                    let u = velocity([x, y, z]).map(|c| units.velocity_to_lattice(c));
                    let u2: f64 = u.iter().map(|c| c * c).sum();
                    let here = signed([x, y, z]);
                    for q in 0..Q {
                        let cu: f64 = (0..3).map(|a| f64::from(C[q][a]) * u[a]).sum();
                        // where the step that produced post-collision f*_q would have put it
                        let at = if odd_next {
                            grid.at(opposite(q), here)
                        } else {
                            grid.at(q, shifted(here, q, 1))
                        };
                        self.f[at] = R::of(W[q] * (3.0 * cu + 4.5 * cu * cu - 1.5 * u2));
                    }
                }
            }
        }
        self.diverged = None;
        self.apply_links(true);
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

    /// Runs the kernel over every fluid cell in the current parity; returns the first plane
    /// with a divergence flag.
    fn sweep<const TRT: bool, const LES: bool, const COPY: bool>(&mut self) -> Option<usize> {
        let grid = self.grid;
        let nz = grid.size[2];
        let odd = self.steps % 2 == 1;
        let ctx = StepCtx {
            grid,
            force: &self.force,
            force_rows: &self.force_rows,
            spans: &self.spans,
            span_start: &self.span_start,
            body: self.body,
            has_body: self.body.iter().any(|b| *b != R::ZERO),
            params: KernelParams::new(&self.config.collision, self.tau, self.config.mach_limit),
            sponge: &self.sponge,
            faces: &self.config.faces,
        };
        let ctx = &ctx;
        let arch = pulp::Arch::new();
        let run = |(z, slots): (usize, [&mut [R]; Q])| {
            let bad = arch.dispatch(PlaneStep::<R, TRT, LES, COPY> { ctx, z, odd, slots });
            bad.then_some(z)
        };
        let first = |a: Option<usize>, b: Option<usize>| match (a, b) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let mut slot_planes: Vec<Option<&mut [R]>> = self
            .f
            .chunks_exact_mut(grid.slot_plane())
            .map(Some)
            .collect();
        // Each slot-plane has exactly one owner (module docs), so every `take` succeeds.
        let mut owned =
            |plane: usize, q: usize| slot_planes[plane * Q + q].take().unwrap_or_default();
        let tasks: Vec<(usize, [&mut [R]; Q])> = (0..nz)
            .map(|z| {
                // by the incoming population q they hold: direction j = q (even) or q̄ (odd)
                let slots = core::array::from_fn(|q| {
                    let j = if odd { opposite(q) } else { q };
                    let dz = if odd { i64::from(C[j][2]) } else { 0 };
                    owned((z as i64 + 1 + dz) as usize, j)
                });
                (z, slots)
            })
            .collect();
        tasks.into_par_iter().map(run).reduce(|| None, first)
    }

    /// Finds the cell that tripped the divergence flag in plane `z` of the step just run (its
    /// post-collision state, where the step wrote it).
    fn locate_divergence(&self, z: usize) -> LbmError {
        let [nx, ny, _] = self.config.size;
        let limit = self.config.mach_limit;
        let odd = self.steps % 2 == 1;
        let f = &self.f[..];
        for y in 0..ny {
            for x in 0..nx {
                if self.is_solid([x, y, z]) {
                    continue;
                }
                let here = signed([x, y, z]);
                let g: [f64; Q] = core::array::from_fn(|q| {
                    let at = if odd {
                        self.grid.at(q, shifted(here, q, 1))
                    } else {
                        self.grid.at(opposite(q), here)
                    };
                    f[at].to_f64()
                });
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
        // The kernel's check uses the pre-collision velocity with the half force; if the
        // post-collision state looks sane everywhere, report the plane.
        self.diverged(
            [0, 0, z],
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

    /// Post-streaming (pre-collision) populations of a fluid cell, boundaries applied: a direct
    /// read in either parity (after an odd step from the cell's own slots, after an even step
    /// from the neighbours' swapped slots and the filled halo).
    pub(crate) fn pulled(&self, cell: [usize; 3]) -> [f64; Q] {
        let here = signed(cell);
        let odd_next = self.steps % 2 == 1;
        let f = &self.f[..];
        // a plain loop: `array::from_fn`'s closure was not inlined here (19 calls per cell in
        // the immersed boundary's gather)
        let mut g = [0.0; Q];
        for (q, v) in g.iter_mut().enumerate() {
            let at = if odd_next {
                self.grid.at(opposite(q), shifted(here, q, -1))
            } else {
                self.grid.at(q, here)
            };
            *v = f[at].to_f64();
        }
        g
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

    /// Density and velocity of every cell [SI], e.g. for the VTK writer; refused (with the
    /// step's error) while the lattice holds a diverged state, so no NaN reaches an output file.
    pub fn fields(&self) -> Result<Fields, LbmError> {
        if let Some(err) = &self.diverged {
            return Err(err.clone());
        }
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
        Ok(Fields {
            size: self.config.size,
            dx: self.config.units.dx,
            density: cells.iter().map(|m| m.density).collect(),
            velocity: cells.iter().map(|m| m.velocity).collect(),
        })
    }

    /// Total mass in lattice units (Σ ρ over fluid cells, after streaming), for conservation
    /// checks.
    pub fn lattice_mass(&self) -> f64 {
        let [nx, ny, nz] = self.config.size;
        (0..nx * ny * nz)
            .into_par_iter()
            .map(|i| {
                let cell = [i % nx, (i / nx) % ny, i / (nx * ny)];
                if self.is_solid(cell) {
                    0.0
                } else {
                    self.lattice_moments(cell).0
                }
            })
            .sum()
    }

    /// The raw population array between steps (deviation form `f_i - w_i`, padded layout of
    /// the module docs, in the access pattern of the parity of [`Self::steps`]): with the step
    /// count and the wall velocities of [`Self::config`] this is the whole evolving state, e.g.
    /// for a snapshot that [`Self::restore`] continues bit-identically.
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
        self.update_wall_terms();
        self.apply_links(true);
        Ok(())
    }
}

/// Copies a link run: a single value inline (the links through an x face are runs of one,
/// and a `memcpy` call per value cost more than the copy), longer runs as slices.
#[inline(always)]
fn copy_run<R: Real>(to: &mut [R], from: &[R]) {
    if let ([t], [f]) = (&mut *to, from) {
        *t = *f;
    } else {
        to.copy_from_slice(from);
    }
}

/// The periodic part of the link pass (see [`Fluid::apply_links`]): whole slot-planes (z),
/// rows (y) and row ends (x) copied into the halo after an even step and back out of it after
/// an odd one; the rows and row ends only when the sweep has not done them already (`rows`).
/// Values that reach a halo row or plane through a second face, a wall or a solid cell are
/// wrong here and overwritten by the links, which run afterwards.
fn periodic_copies<R: Real>(f: &mut [R], grid: Grid, faces: &Faces, odd_next: bool, rows: bool) {
    let nz = grid.size[2] as i64;
    let slot_of = |q: usize| if odd_next { opposite(q) } else { q };
    if faces[4] == Boundary::Periodic {
        for q in (1..Q).filter(|&q| C[q][2] != 0) {
            let (dst, src) = periodic_pair(i64::from(C[q][2]), nz, odd_next);
            let from = grid.at(slot_of(q), [-1, -1, src]);
            f.copy_within(
                from..from + grid.slot_plane(),
                grid.at(slot_of(q), [-1, -1, dst]),
            );
        }
    }
    if !rows || !(faces[0] == Boundary::Periodic || faces[2] == Boundary::Periodic) {
        return;
    }
    // rows and row ends stay within a slot-plane: one task per interior plane
    let copy_rows = |plane: &mut [R]| {
        for (slot, values) in plane.chunks_exact_mut(grid.slot_plane()).enumerate() {
            periodic_rows(values, grid, faces, slot_of(slot), odd_next);
        }
    };
    let [nx, ny, _] = grid.size;
    let plane = Q * grid.slot_plane();
    if grid.size[2] * (ny + nx) * Q < PARALLEL_MIN {
        f.chunks_mut(plane)
            .skip(1)
            .take(grid.size[2])
            .for_each(copy_rows);
    } else {
        f.par_chunks_mut(plane)
            .skip(1)
            .take(grid.size[2])
            .for_each(copy_rows);
    }
}

/// The periodic rows (y) and row ends (x) of one slot-plane `values` that holds population
/// `q` (see [`periodic_copies`]); the sweep runs it on its own slot-planes while they are
/// still in cache.
#[inline(always)]
fn periodic_rows<R: Real>(values: &mut [R], grid: Grid, faces: &Faces, q: usize, odd_next: bool) {
    let [nx, ny, _] = grid.size.map(|n| n as i64);
    let [cx, cy, _] = C[q].map(i64::from);
    // index within the slot-plane of row y, column x (domain coordinates)
    let at = |y: i64, x: i64| (y + 1) as usize * grid.px + (x + 1) as usize;
    if cy != 0 && faces[2] == Boundary::Periodic {
        let (dst, src) = periodic_pair(cy, ny, odd_next);
        let from = at(src, -1);
        values.copy_within(from..from + grid.px, at(dst, -1));
    }
    if cx != 0 && faces[0] == Boundary::Periodic {
        let (dst, src) = periodic_pair(cx, nx, odd_next);
        for y in 0..ny {
            values[at(y, dst)] = values[at(y, src)];
        }
    }
}

/// (destination, source) coordinate along an axis of `n` cells of a periodic copy for a
/// direction component `c`: after an even step the halo takes the wrapped cells' values,
/// after an odd step the wrapped cells take the halo's.
#[inline(always)]
fn periodic_pair(c: i64, n: i64, odd_next: bool) -> (i64, i64) {
    let dst = match (odd_next, c > 0) {
        (true, true) => -1,
        (true, false) => n,
        (false, true) => 0,
        (false, false) => n - 1,
    };
    (dst, dst + c * n)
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

/// The pull rule for the incoming population `q` at fluid `cell`: it is the post-collision
/// population `dir` of fluid cell `source`, plus the wall term of face `wall` if any.
fn pull_rule(
    faces: &Faces,
    size: [usize; 3],
    cell: [usize; 3],
    q: usize,
    is_solid: impl Fn([usize; 3]) -> bool,
) -> (usize, [usize; 3], Option<usize>) {
    let mut c = C[q];
    let mut s = [0usize; 3];
    let mut wall: Option<usize> = None;
    for axis in 0..3 {
        let n = size[axis];
        let from = cell[axis] as i64 - i64::from(C[q][axis]);
        if from >= 0 && (from as usize) < n {
            s[axis] = from as usize;
            continue;
        }
        let face = 2 * axis + usize::from(from >= n as i64);
        match faces[face] {
            Boundary::Periodic => s[axis] = from.rem_euclid(n as i64) as usize,
            Boundary::NoSlip | Boundary::Velocity(_) => {
                wall = Some(face);
                s[axis] = cell[axis];
            }
            Boundary::FreeSlip => {
                c[axis] = -c[axis];
                s[axis] = cell[axis];
            }
            Boundary::Outflow => s[axis] = cell[axis],
        }
    }
    if wall.is_some() || is_solid(s) {
        return (opposite(q), cell, wall);
    }
    let dir = C.iter().position(|d| *d == c).unwrap_or(q);
    (dir, s, None)
}

/// One `z` plane of a sweep, run by [`pulp::Arch::dispatch`] inside a function compiled for
/// the best instruction set of the CPU (AVX-512, AVX2 + FMA, or the SSE2 baseline): all below
/// is `#[inline(always)]` so that the whole kernel is compiled for that target.
struct PlaneStep<'a, 'b, R: Real, const TRT: bool, const LES: bool, const COPY: bool> {
    ctx: &'a StepCtx<'b, R>,
    z: usize,
    odd: bool,
    /// The 19 slot-planes the task owns, by the incoming population `q` they hold (direction
    /// `q` in an even step, `q̄` of the plane `z - c_qz` in an odd one); the outgoing `q̄` is
    /// written where the incoming `q` was read.
    slots: [&'a mut [R]; Q],
}

impl<R: Real, const TRT: bool, const LES: bool, const COPY: bool> pulp::WithSimd
    for PlaneStep<'_, '_, R, TRT, LES, COPY>
{
    type Output = bool;
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> bool {
        let Self {
            ctx,
            z,
            odd,
            mut slots,
        } = self;
        let [_, ny, _] = ctx.grid.size;
        let px = ctx.grid.px;
        // where in its slot-plane the incoming q of a cell is, relative to the cell's own
        // padded index: at x - c_q in an odd step
        let offset: [isize; Q] = core::array::from_fn(|q| {
            let c = if odd { C[q] } else { [0; 3] };
            -(c[1] as isize * px as isize + c[0] as isize)
        });
        let mut bad = false;
        for y in 0..ny {
            let row = z * ny + y;
            let forced = ctx.has_body || ctx.force_rows[row];
            for &(x0, n) in &ctx.spans[ctx.span_start[row]..ctx.span_start[row + 1]] {
                let here = ((y + 1) * px + x0 + 1) as isize;
                let start = offset.map(|o| (here + o) as usize);
                let span = Span {
                    simd,
                    ctx,
                    start,
                    n,
                    y,
                    z,
                    x0,
                };
                bad |= if COPY {
                    span.run::<TRT, LES, false, true>(&mut slots)
                } else if forced {
                    span.run::<TRT, LES, true, false>(&mut slots)
                } else {
                    span.run::<TRT, LES, false, false>(&mut slots)
                };
            }
        }
        // the periodic rows of the slot-planes just written, while they are in cache (slot q
        // now holds the outgoing q̄)
        if !bad {
            for (q, values) in slots.iter_mut().enumerate() {
                periodic_rows(values, ctx.grid, ctx.faces, opposite(q), !odd);
            }
        }
        bad
    }
}

/// One run of fluid cells `x0 .. x0 + n` of row `(y, z)`; the incoming population `q` of cell
/// `x0 + i` is `slots[q][start[q] + i]`.
struct Span<'a, 'b, R: Real, S: Simd> {
    simd: S,
    ctx: &'a StepCtx<'b, R>,
    start: [usize; Q],
    n: usize,
    y: usize,
    z: usize,
    x0: usize,
}

impl<R: Real, S: Simd> Span<'_, '_, R, S> {
    /// Collides and streams the span: whole registers of cells loaded straight from the 19
    /// slot-planes, the tail with masked loads and stores (the unused lanes collide a fluid at
    /// rest). Returns whether a cell diverged.
    #[inline(always)]
    fn run<const TRT: bool, const LES: bool, const FORCED: bool, const COPY: bool>(
        &self,
        slots: &mut [&mut [R]; Q],
    ) -> bool {
        let ctx = self.ctx;
        let [nx, ny, _] = ctx.grid.size;
        let (n, x0) = (self.n, self.x0);
        let force: [&[R]; 3] = core::array::from_fn(|c| {
            let start = ((self.z * 3 + c) * ny + self.y) * nx + x0;
            &ctx.force[start..start + n]
        });
        let sponge_x: &[R] = if ctx.sponge.active() {
            &ctx.sponge.sigma[0][x0..x0 + n]
        } else {
            &[]
        };
        let sponge_row = Lanes::splat(self.simd, ctx.sponge.row(self.y, self.z));
        // the span's 19 row slices, each of length n (so the loop below needs no bounds
        // checks), written out so that every index is a constant
        macro_rules! rows {
            ($($slot:ident $q:literal)*) => {{
                let [$($slot),*] = slots;
                [$(&mut $slot[self.start[$q]..self.start[$q] + n]),*]
            }};
        }
        let mut rows: [&mut [R]; Q] = rows!(
            s0 0 s1 1 s2 2 s3 3 s4 4 s5 5 s6 6 s7 7 s8 8 s9 9 s10 10 s11 11 s12 12 s13 13 s14 14
            s15 15 s16 16 s17 17 s18 18
        );
        let lanes = R::simd_lanes::<S>();
        let mut outside = Lanes::splat(self.simd, R::ZERO);
        let mut i = 0;
        while i + lanes <= n {
            let flags = self.cells::<TRT, LES, FORCED, COPY, true>(
                &mut rows, i, lanes, &force, sponge_x, sponge_row,
            );
            outside = outside.max(flags);
            i += lanes;
        }
        if i < n {
            let flags = self.cells::<TRT, LES, FORCED, COPY, false>(
                &mut rows,
                i,
                n - i,
                &force,
                sponge_x,
                sponge_row,
            );
            outside = outside.max(flags);
        }
        outside.reduce_max() > R::ZERO
    }

    /// The register of cells `i .. i + len` (`len` is the lane count when `FULL`, fewer in the
    /// span's tail): load, collide, store each outgoing `q̄` where the incoming `q` was read.
    /// Returns the divergence flags.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn cells<
        const TRT: bool,
        const LES: bool,
        const FORCED: bool,
        const COPY: bool,
        const FULL: bool,
    >(
        &self,
        rows: &mut [&mut [R]; Q],
        i: usize,
        len: usize,
        force: &[&[R]; 3],
        sponge_x: &[R],
        sponge_row: Lanes<R, S>,
    ) -> Lanes<R, S> {
        let simd = self.simd;
        let load = |from: &[R]| {
            if FULL {
                Lanes::load(simd, &from[..len])
            } else {
                Lanes::load_partial(simd, &from[..len])
            }
        };
        macro_rules! load_all {
            ($($q:literal)*) => { [$(load(&rows[$q][i..])),*] };
        }
        let mut cell: [Lanes<R, S>; Q] = load_all!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18);
        let mut outside = Lanes::splat(simd, R::ZERO);
        if !COPY {
            let force = core::array::from_fn(|c| {
                if FORCED {
                    load(&force[c][i..]) + self.ctx.body[c]
                } else {
                    Lanes::splat(simd, R::ZERO)
                }
            });
            outside = collide::<R, S, TRT, LES, FORCED>(&mut cell, &force, &self.ctx.params);
            if !sponge_x.is_empty() {
                // g ← g - σ (g - g^eq_ref)
                let sigma = load(&sponge_x[i..]).max(sponge_row);
                let neg_sigma = Lanes::splat(simd, R::ZERO) - sigma;
                for q in 0..Q {
                    let target = self.ctx.sponge.target[q];
                    cell[q] = (cell[q] - target).mul_add(neg_sigma, cell[q]);
                }
            }
        }
        // unrolled: constant slot indices, the 19 registers stored straight from the collision
        macro_rules! store {
            ($($q:literal)*) => {$({
                let to = &mut rows[opposite($q)][i..i + len];
                if FULL {
                    cell[$q].store(to);
                } else {
                    cell[$q].store_partial(to);
                }
            })*};
        }
        store!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18);
        outside
    }
}
