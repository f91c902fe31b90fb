//! Temporal blocking: [`DEPTH`] time steps per pass over the lattice, so that a plane is
//! read from memory once per pass instead of once per step.
//!
//! The unit of work is the per-step kernel's own task, one plane `z` at one step `s` of the
//! pass (the same [`PlaneRows`] and [`finish_plane`], so the fields are bit-identical to
//! [`Fluid::step`]). With the AA pattern in place, the task (s, z) reads exactly what the
//! tasks (s - 1, z - 1 ..= z + 1) wrote, and every location has one owner per step, so any
//! order that respects these dependencies gives the same result with one lattice. A pass
//! has two phases:
//! 1. *wavefront*: step `s` on the planes `s .. nz - s` (a trapezoid that needs nothing
//!    through the periodic z faces), in the order of `z + s`, so that the planes of all the
//!    steps stay in cache: about `DEPTH + 2` planes;
//! 2. *wedge*: step `s` on the planes `nz - s .. nz` and `0 .. s`, which the trapezoid left
//!    out, each step after the periodic slot-plane copies (z) and the links that the tasks do
//!    not apply themselves ([`super::task_links`]), which bring the halo planes to the
//!    previous step as the link pass after a step does for the whole lattice.
//!
//! The threads share each task: its rows are split into one band per thread (the bands of a
//! step touch disjoint parts of the slot-planes), then the calling thread does the task's
//! periodic rows and links. Splitting the planes into one wavefront per thread instead keeps
//! twice the planes in cache, which this machine's cache did not hold.
//!
//! *Y bands.* Where the `DEPTH + 2` live planes exceed [`WINDOW_BYTES`] (256³ and up) and
//! the x and y faces are periodic, the wavefront runs on one y band of rows at a time, so the
//! live window is `DEPTH + 2` planes of a band. A band is skewed by one row per step: band
//! `b` of rows `Y_b .. Y_(b+1)` takes `Y_b - s .. Y_(b+1) - s` at step `s`, so it needs of
//! step `s - 1` only its own rows and those of the band before it, done already. The rows
//! next to the periodic y faces, `0 ..= s` and `ny - s - 1 .. ny` at step `s` (the first
//! band starts at `s + 1`, the last ends at `ny - s - 1`), form the *seam*, which runs after
//! all the bands in a wavefront of its own; every row the periodic halo rows (y) and the task
//! links (those through an x-y edge) read or write is a seam row, so the seam's tasks do
//! them, and each band's tasks only the periodic row ends (x) of the rows its cells wrote.
//! The wedge then runs on whole planes as before. Every location still has one owner per
//! step and every task comes after those of the step before that it reads (the schedule
//! test checks this cell by cell), so the populations are the per-step kernel's bit for bit.
//!
//! Used where every link other than the tasks' own lies in the halo planes or the planes next
//! to them (a periodic box; walls or free slip on the z faces), no link copies onto another
//! link's source, and no force field is set (it acts on the first step only); elsewhere
//! [`Fluid::advance`] steps one step at a time.

use rayon::prelude::*;

use super::config::Boundary;
use super::kernel::{
    finish_plane, finish_rows, return_task_slots, take_task_slots, PlaneRows, SlotPlanes, StepCtx,
};
use super::links::periodic_slot_planes;
use super::Fluid;
use crate::lattice::{C, Q};
use crate::{LbmError, Real};

/// Time steps per blocked pass.
pub const DEPTH: usize = 4;

/// Rows per thread below which a task is not split between threads.
const MIN_BAND: usize = 8;

/// The cache the live planes of a wavefront should fit in: above it, the planes are cut
/// into y bands (module docs).
pub(super) const WINDOW_BYTES: usize = 16 << 20;

/// Which cell rows of its plane a task runs.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Rows {
    /// All of them.
    All,
    /// Y band `b` of `bands`, skewed by one row per step (module docs).
    Band { b: usize, bands: usize },
    /// The rows next to the periodic y faces that the bands leave out.
    Seam,
}

/// One piece of a pass's work, done in order.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Work {
    /// Step `s` of the pass (from 0) on the rows `rows` of plane `z`.
    Plane { s: usize, z: usize, rows: Rows },
    /// After step `s`: the periodic slot-plane copies (z) and the rest of the link pass.
    Wrap { s: usize },
}

/// Phase 1 for `nz` planes: step `s` on the rows `rows` of the planes `s .. nz - s`, in the
/// order of `z + s`.
fn wavefront(nz: usize, rows: Rows) -> Vec<Work> {
    let mut work = Vec::new();
    for k in 0..nz + DEPTH {
        for s in 0..DEPTH.min(k + 1) {
            let z = k - s;
            if z >= s && z + s < nz {
                work.push(Work::Plane { s, z, rows });
            }
        }
    }
    work
}

/// Phase 2 for `nz` planes: step `s` on `nz - s .. nz` and `0 .. s`, each step after the
/// copies through the z faces.
fn wedge(nz: usize) -> Vec<Work> {
    let mut work = Vec::new();
    for s in 1..DEPTH {
        work.push(Work::Wrap { s: s - 1 });
        work.extend((0..2 * s).map(|i| Work::Plane {
            s,
            z: (nz - s + i) % nz,
            rows: Rows::All,
        }));
    }
    work
}

/// A whole pass for `nz` planes in `bands` y bands: the wavefront of each band in turn, then
/// that of the seam (with one band, the wavefront on whole planes), then the wedge.
fn schedule(nz: usize, bands: usize) -> Vec<Work> {
    let mut work = Vec::new();
    if bands == 1 {
        work.extend(wavefront(nz, Rows::All));
    } else {
        for b in 0..bands {
            work.extend(wavefront(nz, Rows::Band { b, bands }));
        }
        work.extend(wavefront(nz, Rows::Seam));
    }
    work.extend(wedge(nz));
    work
}

/// The cell rows of `rows` at step `s` of a pass on `ny` rows: band `b` starts at its edge
/// `b ny / bands` less `s` (the first band at `s + 1`) and ends where the next starts (the
/// last at `ny - s - 1`); the seam is `0 ..= s` and `ny - s - 1 .. ny`.
fn cell_rows(rows: Rows, s: usize, ny: usize) -> [core::ops::Range<usize>; 2] {
    match rows {
        Rows::All => [0..ny, 0..0],
        Rows::Band { b, bands } => {
            let edge = |b: usize| b * ny / bands;
            let start = if b == 0 { s + 1 } else { edge(b) - s };
            let end = if b + 1 == bands {
                ny - s - 1
            } else {
                edge(b + 1) - s
            };
            [start..end, 0..0]
        }
        Rows::Seam => [0..s + 1, ny - s - 1..ny],
    }
}

/// A pass: the kernel's context and the parity it starts with.
struct Pass<'c, 'a, R: Real> {
    ctx: &'c StepCtx<'a, R>,
    start_odd: bool,
    arch: pulp::Arch,
    threads: usize,
}

impl<R: Real> Pass<'_, '_, R> {
    fn odd(&self, s: usize) -> bool {
        self.start_odd != (s % 2 == 1)
    }

    /// Does `work` in order; returns the first `(s, z)` with a divergence flag.
    fn run<const TRT: bool, const LES: bool>(
        &self,
        work: &[Work],
        planes: &mut SlotPlanes<'_, R>,
    ) -> Option<(usize, usize)> {
        let ctx = self.ctx;
        for &w in work {
            match w {
                Work::Plane { s, z, rows } => {
                    let odd = self.odd(s);
                    let mut slots = take_task_slots(planes, z, odd);
                    let ranges = cell_rows(rows, s, ctx.grid.size[1]);
                    let bad = ranges.iter().any(|r| {
                        !r.is_empty() && self.rows::<TRT, LES>(z, odd, r.clone(), &mut slots)
                    });
                    if !bad {
                        match rows {
                            Rows::All => finish_plane(ctx, z, odd, &mut slots),
                            Rows::Band { .. } => {
                                finish_rows(ctx, z, odd, &mut slots, &ranges, false)
                            }
                            Rows::Seam => finish_rows(ctx, z, odd, &mut slots, &ranges, true),
                        }
                    }
                    return_task_slots(planes, z, odd, slots);
                    if bad {
                        return Some((s, z));
                    }
                }
                Work::Wrap { s } => {
                    let odd_next = !self.odd(s);
                    for (dst, src) in periodic_slot_planes(ctx.grid, ctx.faces, odd_next) {
                        let from = planes[src].take();
                        if let (Some(from), Some(to)) = (&from, planes[dst].as_deref_mut()) {
                            to.copy_from_slice(from);
                        }
                        planes[src] = from;
                    }
                    let rest = ctx.rest[usize::from(!odd_next)];
                    rest.apply_to_slot_planes(planes, ctx.grid.slot_plane(), ctx.wall_terms);
                }
            }
        }
        None
    }

    /// The kernel on the cell rows `cells` of plane `z`, one band of them per thread: a band
    /// reads the incoming `q` of its rows `y` at the rows `y - c_qy` (odd step) or `y` of slot
    /// `q`, so each slot-plane is cut at the bands' first rows shifted so.
    fn rows<const TRT: bool, const LES: bool>(
        &self,
        z: usize,
        odd: bool,
        cells: core::ops::Range<usize>,
        slots: &mut [&mut [R]; Q],
    ) -> bool {
        let px = self.ctx.grid.px;
        let bands = self.threads.min(cells.len() / MIN_BAND).max(1);
        let first_row = |b: usize| cells.start + b * cells.len() / bands;
        let mut parts: Vec<([&mut [R]; Q], [usize; Q])> = (0..bands)
            .map(|_| (core::array::from_fn(|_| Default::default()), [0; Q]))
            .collect();
        for (q, slot) in slots.iter_mut().enumerate() {
            let shift = if odd { i64::from(C[q][1]) } else { 0 };
            let mut rest: &mut [R] = slot;
            let mut at = 0;
            for (b, (part, base)) in parts.iter_mut().enumerate() {
                let end = if b + 1 == bands {
                    at + rest.len()
                } else {
                    (first_row(b + 1) as i64 + 1 - shift) as usize * px
                };
                let (band, tail) = core::mem::take(&mut rest).split_at_mut(end - at);
                (part[q], base[q], rest, at) = (band, at, tail, end);
            }
        }
        let ctx = self.ctx;
        let band = |(b, (slots, base)): (usize, ([&mut [R]; Q], [usize; Q]))| {
            self.arch.dispatch(PlaneRows::<R, TRT, LES, false> {
                ctx,
                z,
                odd,
                rows: first_row(b)..first_row(b + 1),
                slots,
                base,
            })
        };
        if bands == 1 {
            parts.into_iter().enumerate().any(band)
        } else {
            parts
                .into_par_iter()
                .enumerate()
                .map(band)
                .reduce(|| false, |a, b| a || b)
        }
    }
}

impl<R: Real> Fluid<R> {
    /// Takes `steps` steps: the same as [`Self::step`] called `steps` times, bit for bit, but
    /// [`DEPTH`] steps per pass over the lattice where it allows (module docs). The force
    /// field set before acts on the first step, as with [`Self::step`]. On divergence the
    /// error names a diverged cell and its step, and the lattice refuses further steps.
    pub fn advance(&mut self, steps: u64) -> Result<(), LbmError> {
        self.advance_in_window(steps, WINDOW_BYTES)
    }

    /// [`Self::advance`] with y bands where the live planes exceed `window_bytes`.
    fn advance_in_window(&mut self, steps: u64, window_bytes: usize) -> Result<(), LbmError> {
        let mut left = steps;
        while left >= DEPTH as u64 && self.blocked_pass(window_bytes)? {
            left -= DEPTH as u64;
        }
        for _ in 0..left {
            self.step()?;
        }
        Ok(())
    }

    /// Whether a blocked pass gives the per-step result (module docs).
    fn blockable(&self) -> bool {
        let nz = self.grid.size[2];
        let slot_plane = self.grid.slot_plane();
        let near_z_faces = |g: usize| {
            let plane = g / Q;
            plane <= 1 || plane >= nz
        };
        nz >= 2 * DEPTH + 2
            && self.pre.disjoint()
            && self.post.disjoint()
            && !self.force_rows.contains(&true)
            && [&self.pre_rest, &self.post_rest]
                .iter()
                .all(|pass| pass.slot_planes(slot_plane).all(near_z_faces))
    }

    /// Y bands per pass: one, unless the live planes of the wavefront (`DEPTH + 2`) exceed
    /// `window_bytes` and the x and y faces are periodic (then the only task links are those
    /// through an x-y edge, which lie in the seam); enough bands for their live window to fit,
    /// each of at least `2 DEPTH` rows.
    fn y_bands(&self, window_bytes: usize) -> usize {
        let ny = self.grid.size[1];
        let periodic_xy = self.config.faces[..4]
            .iter()
            .all(|f| *f == Boundary::Periodic);
        let row_bytes = self.grid.px * Q * core::mem::size_of::<R>();
        let live_rows = window_bytes / ((DEPTH + 2) * row_bytes);
        if !periodic_xy || live_rows >= ny {
            return 1;
        }
        ny.div_ceil(live_rows.max(1)).min(ny / (2 * DEPTH)).max(1)
    }

    /// One pass of [`DEPTH`] steps, or `false` (nothing done) where the lattice does not
    /// allow it.
    fn blocked_pass(&mut self, window_bytes: usize) -> Result<bool, LbmError> {
        if let Some(err) = &self.diverged {
            return Err(err.clone());
        }
        if !self.blockable() {
            return Ok(false);
        }
        let trt = matches!(self.config.collision.operator, crate::Operator::Trt { .. });
        let les = self.config.collision.smagorinsky.is_some();
        let bands = self.y_bands(window_bytes);
        let flag = match (trt, les) {
            (false, false) => self.blocked_phases::<false, false>(bands),
            (true, false) => self.blocked_phases::<true, false>(bands),
            (false, true) => self.blocked_phases::<false, true>(bands),
            (true, true) => self.blocked_phases::<true, true>(bands),
        };
        if let Some((s, z)) = flag {
            self.steps += s as u64;
            let err = self.locate_divergence(z);
            self.diverged = Some(err.clone());
            return Err(err);
        }
        self.steps += DEPTH as u64;
        self.apply_links(false);
        Ok(true)
    }

    /// A pass in `bands` y bands; the first divergence flag `(s, z)` if any.
    fn blocked_phases<const TRT: bool, const LES: bool>(
        &mut self,
        bands: usize,
    ) -> Option<(usize, usize)> {
        let nz = self.grid.size[2];
        let start_odd = self.steps % 2 == 1;
        let (mut planes, ctx) = self.sweep_parts();
        let pass = Pass {
            ctx: &ctx,
            start_odd,
            arch: pulp::Arch::new(),
            threads: rayon::current_num_threads(),
        };
        pass.run::<TRT, LES>(&schedule(nz, bands), &mut planes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Boundary, Collision, FluidConfig, Units};

    /// A box of `size` with the given faces, a sheared start and a body force.
    fn boxed<R: Real>(size: [usize; 3], faces: [Boundary; 6], collision: Collision) -> Fluid<R> {
        let units = Units::lattice(0.56, 0.05).unwrap();
        let mut fluid = Fluid::<R>::new(FluidConfig {
            size,
            units,
            collision,
            faces,
            // about 1e-6 and -2e-6 in lattice units
            body_force: [0.4, 0.0, -0.8],
            mach_limit: 0.5,
        })
        .unwrap();
        fluid.initialise(|[x, y, z]| {
            let s = (x as f64 * 0.7 + y as f64 * 1.3 + z as f64 * 0.4).sin();
            // up to 0.05 in lattice units
            [1.0 * s, -0.6 * s, 0.4 * (y as f64 * 0.5).cos()]
        });
        fluid
    }

    /// `steps` steps one at a time and with [`Fluid::advance`] (in `bands` y bands: the
    /// window that gives them), from an even and an odd step count, with `threads` threads:
    /// the same populations bit for bit (halo included), and the blocked passes were taken
    /// where `blocked`.
    fn same_as_per_step<R: Real>(
        size: [usize; 3],
        faces: [Boundary; 6],
        collision: Collision,
        threads: usize,
        blocked: bool,
        bands: usize,
    ) {
        let window = if bands == 1 { WINDOW_BYTES } else { 1 };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            for first in [0, 1] {
                let mut reference = boxed::<R>(size, faces, collision);
                let mut fluid = boxed::<R>(size, faces, collision);
                for _ in 0..first {
                    reference.step().unwrap();
                    fluid.step().unwrap();
                }
                assert_eq!(fluid.blockable(), blocked, "{size:?} {faces:?}");
                assert_eq!(fluid.y_bands(window), bands, "{size:?} {faces:?}");
                let steps = 2 * DEPTH as u64 + 1;
                for _ in 0..steps {
                    reference.step().unwrap();
                }
                fluid.advance_in_window(steps, window).unwrap();
                assert_eq!(fluid.steps(), reference.steps());
                let differ = reference
                    .populations()
                    .iter()
                    .zip(fluid.populations())
                    .filter(|(a, b)| a.to_f64().to_bits() != b.to_f64().to_bits())
                    .count();
                assert_eq!(
                    differ, 0,
                    "{size:?} {faces:?} {collision:?} {threads} threads, {bands} bands, start {first}"
                );
            }
        });
    }

    #[test]
    fn blocked_passes_are_bit_identical_to_single_steps() {
        let periodic = [Boundary::Periodic; 6];
        let mut walls_z = periodic;
        walls_z[4] = Boundary::NoSlip;
        walls_z[5] = Boundary::FreeSlip;
        let mut walls_x = periodic;
        walls_x[0] = Boundary::NoSlip;
        walls_x[1] = Boundary::NoSlip;
        for threads in [1, 2, 3] {
            same_as_per_step::<f32>([12, 25, 31], periodic, Collision::BGK, threads, true, 1);
            // y bands of 8 rows (the fewest), and of 9 and 10
            same_as_per_step::<f32>([12, 25, 31], periodic, Collision::BGK, threads, true, 3);
            same_as_per_step::<f32>([10, 37, 20], periodic, Collision::BGK, threads, true, 4);
        }
        same_as_per_step::<f64>([12, 17, 24], periodic, Collision::BGK, 2, true, 1);
        same_as_per_step::<f64>([12, 16, 24], periodic, Collision::BGK, 2, true, 2);
        same_as_per_step::<f32>([9, 16, 20], periodic, Collision::trt_les(0.16), 2, true, 1);
        same_as_per_step::<f32>([9, 40, 20], periodic, Collision::trt_les(0.16), 2, true, 5);
        same_as_per_step::<f64>([12, 19, 22], walls_z, Collision::TRT, 2, true, 1);
        same_as_per_step::<f64>([12, 33, 22], walls_z, Collision::TRT, 2, true, 4);
        // links through the x walls in every plane: one step at a time
        same_as_per_step::<f32>([12, 10, 22], walls_x, Collision::BGK, 2, false, 1);
        // too few planes for a pass
        same_as_per_step::<f32>([12, 10, 9], periodic, Collision::BGK, 2, false, 1);
    }

    /// Y bands only with periodic x and y faces, and only where the window is exceeded.
    #[test]
    fn y_bands_where_the_window_is_exceeded() {
        let periodic = [Boundary::Periodic; 6];
        let mut walls_y = periodic;
        walls_y[2] = Boundary::NoSlip;
        walls_y[3] = Boundary::NoSlip;
        let fluid = boxed::<f32>([30, 64, 20], periodic, Collision::BGK);
        // 19 × 32 × 4 bytes a row, 6 live planes: 14592 bytes per live row
        assert_eq!(fluid.y_bands(14592 * 64), 1);
        assert_eq!(fluid.y_bands(14592 * 16), 4);
        assert_eq!(fluid.y_bands(14592 * 20), 4);
        assert_eq!(fluid.y_bands(14592 * 40), 2);
        assert_eq!(fluid.y_bands(1), 8);
        let fluid = boxed::<f32>([30, 64, 20], walls_y, Collision::BGK);
        assert_eq!(fluid.y_bands(1), 1);
    }

    /// Every (step, row, plane) of a pass exactly once, each after the nine (row, plane)
    /// of the step before it that it reads (wrapping), in y bands or not.
    #[test]
    fn the_schedule_covers_every_step_once_in_dependency_order() {
        for (ny, nz, bands) in [(9, 10, 1), (16, 11, 2), (25, 24, 3), (37, 10, 4)] {
            let mut done = vec![vec![[false; DEPTH]; ny]; nz];
            for w in schedule(nz, bands) {
                let Work::Plane { s, z, rows } = w else {
                    continue;
                };
                for y in cell_rows(rows, s, ny).into_iter().flatten() {
                    let at = format!("{ny}x{nz} in {bands}: step {s} row {y} plane {z}");
                    assert!(!done[z][y][s], "{at} twice");
                    if s > 0 {
                        for (dy, dz) in [ny - 1, 0, 1]
                            .into_iter()
                            .flat_map(|dy| [nz - 1, 0, 1].map(|dz| (dy, dz)))
                        {
                            let (m, n) = ((y + dy) % ny, (z + dz) % nz);
                            assert!(done[n][m][s - 1], "{at} before row {m} plane {n}");
                        }
                    }
                    done[z][y][s] = true;
                }
            }
            assert!(
                done.iter().flatten().all(|d| d.iter().all(|&x| x)),
                "{ny}x{nz} in {bands}: not covered"
            );
        }
    }
}
