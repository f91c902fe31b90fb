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
//! *Y bands.* Where the `DEPTH + 2` live planes exceed [`WINDOW_BYTES`] (192³ and up) and
//! the x and y faces are periodic, the wavefront runs on one y band of rows at a time, so the
//! live window is `DEPTH + 2` planes of a band. A band is skewed by one row per step: band
//! `b` of rows `Y_b .. Y_(b+1)` takes `Y_b - s .. Y_(b+1) - s` at step `s`, so it needs of
//! step `s - 1` only its own rows and those of the band before it. The rows next to the
//! periodic y faces, `0 ..= s` and `ny - s - 1 .. ny` at step `s` (the first band starts at
//! `s + 1`, the last ends at `ny - s - 1`), form the *seam*, which has a wavefront of its own
//! after the bands; every row the periodic halo rows (y) and the task links (those through an
//! x-y edge) read or write is a seam row, so the seam's tasks do them, and each band's tasks
//! only the periodic row ends (x) of the rows its cells wrote. The wedge runs on whole planes.
//!
//! *Threads.* The wavefront of each band, then that of the seam, is a *lane*, and each lane
//! runs whole on one thread: a thread takes the next lane not taken, so with two threads
//! they run bands `b` and `b + 1` at once, the second a few planes behind. A task on plane
//! `z` waits until the lane before has done its wavefronts `0 ..= z + DEPTH + 1` (a progress
//! counter per lane, point to point), the last one with a task on the planes `z - 2 ..= z + 2`
//! whose slot-planes (padded planes `z'` ..= `z' + 2`) may meet this task's. So any two tasks
//! that share a slot-plane run in the order of the serial schedule (bands in turn, then the
//! seam: the schedule test checks every (step, row, plane) against the nine it reads, and the
//! lane test every pair of tasks sharing a slot-plane), and tasks that run at once touch
//! disjoint slot-planes, moved to them under a lock. Each thread has its own band's window,
//! so the bands are sized for `WINDOW_BYTES / threads`, and there are as many (or a multiple
//! as many) as threads. The wedge's planes of a step run in parallel, as in a per-step sweep.
//! Without y bands (x or y faces not periodic, or too few rows) there would be one lane, so
//! on more than one thread the pass is declined. The first version shared each task between
//! the threads (its rows split, a fork-join per task, both threads on the same plane): on the
//! quiet machine that took 1.24 to 1.42 times the per-step rate on one thread and 0.94 to 1.01
//! on two (`results/cfd/README.md`).
//!
//! Used where every link other than the tasks' own lies in the halo planes or the planes next
//! to them (a periodic box; walls or free slip on the z faces), no link copies onto another
//! link's source, and no force field is set (it acts on the first step only); elsewhere
//! [`Fluid::advance`] steps one step at a time.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError};

use super::config::Boundary;
use super::kernel::{
    finish_plane, finish_rows, return_task_slots, sweep_planes, take_task_slots, PlaneRows,
    SlotPlanes, StepCtx,
};
use super::links::periodic_slot_planes;
use super::Fluid;
use crate::lattice::Q;
use crate::{LbmError, Real};

/// Time steps per blocked pass.
pub const DEPTH: usize = 8;

/// The cache the live planes of the wavefronts should fit in: above it, the planes are cut
/// into y bands (module docs).
pub(super) const WINDOW_BYTES: usize = 16 << 20;

/// Spins of a thread waiting for the lane before before it yields its core (under load the
/// thread it waits for may not be running).
const SPINS: u32 = 64;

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

/// Step `s` of the pass (from 0) on the rows `rows` of plane `z`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Task {
    s: usize,
    z: usize,
    rows: Rows,
}

/// The wavefront for `nz` planes: step `s` on the rows `rows` of the planes `s .. nz - s`, in
/// the order of `z + s`.
fn wavefront(nz: usize, rows: Rows) -> Vec<Task> {
    let mut tasks = Vec::new();
    for k in 0..nz + DEPTH {
        for s in 0..DEPTH.min(k + 1) {
            let z = k - s;
            if z >= s && z + s < nz {
                tasks.push(Task { s, z, rows });
            }
        }
    }
    tasks
}

/// The lanes of a pass for `nz` planes in `bands` y bands: the wavefront of each band, then
/// that of the seam (with one band, the wavefront on whole planes).
fn lanes(nz: usize, bands: usize) -> Vec<Vec<Task>> {
    if bands == 1 {
        return vec![wavefront(nz, Rows::All)];
    }
    (0..bands)
        .map(|b| wavefront(nz, Rows::Band { b, bands }))
        .chain([wavefront(nz, Rows::Seam)])
        .collect()
}

/// For each task of `lane`, how many tasks of `before` (the lane before it) must be done
/// first: its wavefronts `0 ..= z + DEPTH + 1` (module docs).
fn needs(lane: &[Task], before: &[Task]) -> Vec<usize> {
    lane.iter()
        .map(|t| before.partition_point(|u| u.z + u.s <= t.z + DEPTH + 1))
        .collect()
}

/// The planes of the wedge at step `s` (1 .. DEPTH) for `nz` planes: `nz - s .. nz`, `0 .. s`.
fn wedge_planes(nz: usize, s: usize) -> impl Iterator<Item = usize> {
    (0..2 * s).map(move |i| (nz - s + i) % nz)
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

/// Waits until `done` reaches `count` or `stop` is set: spins, then yields.
fn wait_for(done: &AtomicUsize, count: usize, stop: &AtomicBool) {
    let mut spins = 0;
    while done.load(Ordering::Acquire) < count && !stop.load(Ordering::Relaxed) {
        if spins < SPINS {
            core::hint::spin_loop();
            spins += 1;
        } else {
            std::thread::yield_now();
        }
    }
}

/// The lock's contents; a panic elsewhere (re-raised by the scope) cannot leave them torn.
fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A pass: the kernel's context and the parity it starts with.
struct Pass<'c, 'a, R: Real> {
    ctx: &'c StepCtx<'a, R>,
    start_odd: bool,
    arch: pulp::Arch,
}

impl<R: Real> Pass<'_, '_, R> {
    fn odd(&self, s: usize) -> bool {
        self.start_odd != (s % 2 == 1)
    }

    /// Both phases on the threads of the pool; returns the first `(s, z)` with a divergence
    /// flag.
    fn run<const TRT: bool, const LES: bool>(
        &self,
        bands: usize,
        planes: &mut SlotPlanes<'_, R>,
    ) -> Option<(usize, usize)> {
        let nz = self.ctx.grid.size[2];
        if let Some(flag) = self.run_lanes::<TRT, LES>(&lanes(nz, bands), planes) {
            return Some(flag);
        }
        for s in 1..DEPTH {
            self.wrap(s - 1, planes);
            let odd = self.odd(s);
            let bad =
                sweep_planes::<R, TRT, LES, false>(self.ctx, planes, wedge_planes(nz, s), odd);
            if let Some(z) = bad {
                return Some((s, z));
            }
        }
        None
    }

    /// The lanes, each whole on one thread, each task after those of the lane before that it
    /// must follow (module docs); the first `(s, z)` with a divergence flag, after which the
    /// threads stop.
    fn run_lanes<const TRT: bool, const LES: bool>(
        &self,
        lanes: &[Vec<Task>],
        planes: &mut SlotPlanes<'_, R>,
    ) -> Option<(usize, usize)> {
        let waits: Vec<Vec<usize>> = (0..lanes.len())
            .map(|l| match l {
                0 => vec![0; lanes[0].len()],
                _ => needs(&lanes[l], &lanes[l - 1]),
            })
            .collect();
        let done: Vec<AtomicUsize> = lanes.iter().map(|_| AtomicUsize::new(0)).collect();
        let next_lane = AtomicUsize::new(0);
        let stop = AtomicBool::new(false);
        let flag = Mutex::new(None);
        let planes = Mutex::new(planes);
        let worker = || loop {
            let l = next_lane.fetch_add(1, Ordering::Relaxed);
            let Some(lane) = lanes.get(l) else {
                return;
            };
            for (j, &task) in lane.iter().enumerate() {
                if l > 0 {
                    wait_for(&done[l - 1], waits[l][j], &stop);
                }
                if stop.load(Ordering::Relaxed) {
                    return;
                }
                let odd = self.odd(task.s);
                let mut slots = take_task_slots(&mut lock(&planes), task.z, odd);
                let bad = self.task::<TRT, LES>(task, &mut slots);
                return_task_slots(&mut lock(&planes), task.z, odd, slots);
                if bad {
                    let mut first = lock(&flag);
                    *first = Some(first.map_or((task.s, task.z), |f: (usize, usize)| {
                        f.min((task.s, task.z))
                    }));
                    stop.store(true, Ordering::Relaxed);
                    return;
                }
                done[l].store(j + 1, Ordering::Release);
            }
        };
        rayon::scope(|scope| {
            for _ in 1..rayon::current_num_threads() {
                scope.spawn(|_| worker());
            }
            worker();
        });
        flag.into_inner().unwrap_or_else(PoisonError::into_inner)
    }

    /// Step `task.s` on its cell rows of plane `task.z`, then the periodic rows and links of
    /// its part; whether a cell diverged.
    fn task<const TRT: bool, const LES: bool>(
        &self,
        task: Task,
        slots: &mut [&mut [R]; Q],
    ) -> bool {
        let ctx = self.ctx;
        let Task { s, z, rows } = task;
        let odd = self.odd(s);
        let ranges = cell_rows(rows, s, ctx.grid.size[1]);
        let bad = ranges.iter().any(|r| {
            !r.is_empty()
                && self.arch.dispatch(PlaneRows::<R, TRT, LES, false> {
                    ctx,
                    z,
                    odd,
                    rows: r.clone(),
                    slots: slots.each_mut().map(|slot| &mut **slot),
                })
        });
        if !bad {
            match rows {
                Rows::All => finish_plane(ctx, z, odd, slots),
                Rows::Band { .. } => finish_rows(ctx, z, odd, slots, &ranges, false),
                Rows::Seam => finish_rows(ctx, z, odd, slots, &ranges, true),
            }
        }
        bad
    }

    /// After step `s`: the periodic slot-plane copies (z) and the rest of the link pass.
    fn wrap(&self, s: usize, planes: &mut SlotPlanes<'_, R>) {
        let ctx = self.ctx;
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

    /// Whether the x and y faces are periodic, as the y bands need (module docs).
    fn periodic_xy(&self) -> bool {
        self.config.faces[..4]
            .iter()
            .all(|f| *f == Boundary::Periodic)
    }

    /// Y bands for one wavefront: one, unless its live planes (`DEPTH + 2`) exceed
    /// `window_bytes` and the x and y faces are periodic (then the only task links are those
    /// through an x-y edge, which lie in the seam); enough bands for their live window to fit,
    /// each of at least `2 DEPTH` rows.
    fn y_bands(&self, window_bytes: usize) -> usize {
        let ny = self.grid.size[1];
        let row_bytes = self.grid.px * Q * core::mem::size_of::<R>();
        let live_rows = window_bytes / ((DEPTH + 2) * row_bytes);
        if !self.periodic_xy() || live_rows >= ny {
            return 1;
        }
        ny.div_ceil(live_rows.max(1)).min(ny / (2 * DEPTH)).max(1)
    }

    /// Y bands of a pass on `threads` threads: those for each thread's share of the window,
    /// and on more than one thread at least one band per thread, a multiple of them where the
    /// rows allow (each thread runs a band at a time); `None` where bands are not possible on
    /// more than one thread (one lane would leave the others idle: module docs).
    fn lane_bands(&self, window_bytes: usize, threads: usize) -> Option<usize> {
        let bands = self.y_bands(window_bytes / threads);
        let most = self.grid.size[1] / (2 * DEPTH);
        match threads {
            1 => Some(bands),
            _ if self.periodic_xy() && most >= 2 => {
                Some(bands.max(threads).next_multiple_of(threads).min(most))
            }
            _ => None,
        }
    }

    /// One pass of [`DEPTH`] steps, or `false` (nothing done) where the lattice does not
    /// allow it.
    fn blocked_pass(&mut self, window_bytes: usize) -> Result<bool, LbmError> {
        if let Some(err) = &self.diverged {
            return Err(err.clone());
        }
        let threads = rayon::current_num_threads();
        let bands = match self.lane_bands(window_bytes, threads) {
            Some(bands) if self.blockable() => bands,
            _ => return Ok(false),
        };
        let trt = matches!(self.config.collision.operator, crate::Operator::Trt { .. });
        let les = self.config.collision.smagorinsky.is_some();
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
        let start_odd = self.steps % 2 == 1;
        let (mut planes, ctx) = self.sweep_parts();
        let pass = Pass {
            ctx: &ctx,
            start_odd,
            arch: pulp::Arch::new(),
        };
        pass.run::<TRT, LES>(bands, &mut planes)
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
        // the fewest rows of a band
        const B: usize = 2 * DEPTH;
        let bgk = |size, threads, bands| {
            same_as_per_step::<f32>(size, periodic, Collision::BGK, threads, true, bands)
        };
        for threads in [1, 2, 3] {
            bgk([12, 3 * B + 1, 31], threads, 1);
            // y bands of B rows (the fewest) and one more, and of B + 1 and B + 2
            bgk([12, 3 * B + 1, 31], threads, 3);
            bgk([10, 4 * B + 5, 20], threads, 4);
        }
        same_as_per_step::<f64>([12, B + 1, 24], periodic, Collision::BGK, 2, true, 1);
        same_as_per_step::<f64>([12, 2 * B, 24], periodic, Collision::BGK, 2, true, 2);
        same_as_per_step::<f32>(
            [9, 2 * B, 20],
            periodic,
            Collision::trt_les(0.16),
            2,
            true,
            1,
        );
        same_as_per_step::<f32>(
            [9, 5 * B, 20],
            periodic,
            Collision::trt_les(0.16),
            2,
            true,
            5,
        );
        same_as_per_step::<f64>([12, B + 3, 22], walls_z, Collision::TRT, 2, true, 1);
        same_as_per_step::<f64>([12, 4 * B + 1, 22], walls_z, Collision::TRT, 2, true, 4);
        // too few rows for a band per thread: whole planes on one thread; on two, one step
        // at a time
        same_as_per_step::<f64>([12, B + 2, 22], periodic, Collision::TRT, 1, true, 1);
        same_as_per_step::<f64>([12, B + 2, 22], periodic, Collision::TRT, 2, true, 1);
        // links through the x walls in every plane: one step at a time
        same_as_per_step::<f32>([12, B + 2, 22], walls_x, Collision::BGK, 2, false, 1);
        // too few planes for a pass
        same_as_per_step::<f32>(
            [12, B + 2, 2 * DEPTH + 1],
            periodic,
            Collision::BGK,
            2,
            false,
            1,
        );
    }

    /// Y bands only with periodic x and y faces, and only where the window is exceeded.
    #[test]
    fn y_bands_where_the_window_is_exceeded() {
        let periodic = [Boundary::Periodic; 6];
        let mut walls_y = periodic;
        walls_y[2] = Boundary::NoSlip;
        walls_y[3] = Boundary::NoSlip;
        // 8 bands of the fewest rows
        let ny = 16 * DEPTH;
        let fluid = boxed::<f32>([30, ny, 20], periodic, Collision::BGK);
        // 19 × 32 × 4 bytes a row, DEPTH + 2 live planes
        let row = 2432 * (DEPTH + 2);
        assert_eq!(fluid.y_bands(row * ny), 1);
        assert_eq!(fluid.y_bands(row * ny / 4), 4);
        assert_eq!(fluid.y_bands(row * (ny / 4 + 4)), 4);
        assert_eq!(fluid.y_bands(row * ny * 5 / 8), 2);
        assert_eq!(fluid.y_bands(1), 8);
        // on more threads, bands for each one's share of the window, a multiple of them
        assert_eq!(fluid.lane_bands(row * ny, 1), Some(1));
        assert_eq!(fluid.lane_bands(row * ny, 2), Some(2));
        assert_eq!(fluid.lane_bands(row * ny * 5 / 8, 2), Some(4));
        assert_eq!(fluid.lane_bands(row * ny * 3 / 4, 3), Some(6));
        let fluid = boxed::<f32>([30, ny, 20], walls_y, Collision::BGK);
        assert_eq!(fluid.y_bands(1), 1);
        // one lane: one thread only
        assert_eq!(fluid.lane_bands(1, 1), Some(1));
        assert_eq!(fluid.lane_bands(row * ny, 2), None);
        let fluid = boxed::<f32>([30, 4 * DEPTH - 1, 20], periodic, Collision::BGK);
        assert_eq!(fluid.lane_bands(1, 2), None);
    }

    /// The serial schedule of a pass: the lanes in turn, then the wedge.
    fn schedule(nz: usize, bands: usize) -> Vec<Task> {
        let wedge = (1..DEPTH).flat_map(|s| {
            wedge_planes(nz, s).map(move |z| Task {
                s,
                z,
                rows: Rows::All,
            })
        });
        lanes(nz, bands).concat().into_iter().chain(wedge).collect()
    }

    /// Every (step, row, plane) of a pass exactly once, each after the nine (row, plane)
    /// of the step before it that it reads (wrapping), in y bands or not.
    #[test]
    fn the_schedule_covers_every_step_once_in_dependency_order() {
        let (b, least) = (2 * DEPTH, 2 * DEPTH + 2);
        let cases = [
            (b + 1, least, 1),
            (2 * b, least + 1, 2),
            (3 * b + 1, 24, 3),
            (4 * b + 5, least, 4),
        ];
        for (ny, nz, bands) in cases {
            let mut done = vec![vec![[false; DEPTH]; ny]; nz];
            for Task { s, z, rows } in schedule(nz, bands) {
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

    /// Lanes run at once on different threads: a task of lane `l` starts once the lanes
    /// before have done the tasks it waits for ([`needs`], and so on back: the lane before
    /// waited in turn); every task of an earlier lane that shares a slot-plane with it (the
    /// padded planes `z ..= z + 2`) is among those, so the two run in the serial order.
    #[test]
    fn lanes_run_tasks_that_share_a_slot_plane_in_the_serial_order() {
        let least = 2 * DEPTH + 2;
        for (nz, bands) in [(least, 2), (least + 1, 2), (24, 3), (31, 4), (64, 8)] {
            let lanes = lanes(nz, bands);
            let waits: Vec<Vec<usize>> = (1..lanes.len())
                .map(|l| needs(&lanes[l], &lanes[l - 1]))
                .collect();
            let share = |a: &Task, b: &Task| a.z.abs_diff(b.z) <= 2;
            for l in 1..lanes.len() {
                for (j, task) in lanes[l].iter().enumerate() {
                    // the tasks of lane m certainly done when this one starts
                    let mut done = waits[l - 1][j];
                    for m in (0..l).rev() {
                        let late = lanes[m][done..].iter().find(|u| share(u, task));
                        assert!(
                            late.is_none(),
                            "{nz} planes, {bands} bands: lane {l} {task:?} may meet lane {m} {late:?}"
                        );
                        done = match (m, done) {
                            (0, _) | (_, 0) => 0,
                            _ => waits[m - 1][done - 1],
                        };
                    }
                }
            }
        }
    }
}
