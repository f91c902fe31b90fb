//! Boundary links: the fluid spans of each row, the pull rule of each face, and the link pass
//! that writes every link's value (and the periodic copies) where the next step reads it.

use rayon::prelude::*;

use super::config::{Boundary, Faces};
use super::grid::{shifted, signed, Grid};
use super::Fluid;
use crate::lattice::{opposite, C, Q, W};
use crate::Real;

/// Below this many values a link or periodic-copy pass runs on the calling thread.
const PARALLEL_MIN: usize = 1 << 14;

/// Marks a link without a wall term.
pub(super) const NO_TERM: u16 = u16::MAX;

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
pub(super) struct LinkPass {
    runs: Vec<LinkRun>,
    plane_start: Vec<usize>,
    /// Number of links (values) in all runs.
    len: usize,
    /// No destination is also a source: the runs can then be copied straight within the
    /// lattice, in any order, with no gather buffer.
    disjoint: bool,
    /// The middle plane's first index: the runs before `lower_runs` write below it, and those
    /// of them and of the rest that read on the same side, all but `straddling`, can be copied
    /// on two threads, one half of the lattice each.
    split: usize,
    lower_runs: usize,
    straddling: Vec<usize>,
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
    pub(super) fn new(mut links: Vec<(u32, u32, u16)>, plane: usize, planes: usize) -> Self {
        let mut sources: Vec<u32> = links.iter().map(|l| l.1).collect();
        sources.sort_unstable();
        let disjoint = links.iter().all(|l| sources.binary_search(&l.0).is_err());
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
        let split = planes / 2 * plane;
        let lower_runs = plane_start[planes / 2];
        let below = |i: usize| i < split;
        let straddling = (0..runs.len())
            .filter(|&k| {
                let r = &runs[k];
                let (first, last) = (below(r.dst), below(r.dst + r.len - 1));
                first != last || first != below(r.src) || first != below(r.src + r.len - 1)
            })
            .collect();
        Self {
            runs,
            plane_start,
            len,
            disjoint,
            split,
            lower_runs,
            straddling,
        }
    }

    /// Copies a disjoint pass's runs in place: those writing below [`Self::split`] and those
    /// writing above on two threads (each reads its own half), then the few that read across.
    fn copy_disjoint<R: Real>(&self, f: &mut [R], wall_terms: &[R]) {
        // the runs `first ..` of `runs` into `f`, which starts at lattice index `base`
        let copy = |f: &mut [R], runs: &[LinkRun], first: usize, base: usize| {
            let from = self.straddling.partition_point(|&k| k < first);
            let mut straddling = self.straddling[from..].iter().peekable();
            for (k, run) in (first..).zip(runs) {
                if straddling.next_if_eq(&&k).is_none() {
                    copy_in_place(f, run, base, wall_terms);
                }
            }
        };
        let (lower, upper) = f.split_at_mut(self.split);
        let (low_runs, high_runs) = self.runs.split_at(self.lower_runs);
        rayon::join(
            || copy(lower, low_runs, 0, 0),
            || copy(upper, high_runs, self.lower_runs, self.split),
        );
        for &k in &self.straddling {
            copy_in_place(f, &self.runs[k], 0, wall_terms);
        }
    }

    /// Whether no destination of the pass is also a source of it.
    pub(super) fn disjoint(&self) -> bool {
        self.disjoint
    }

    /// The slot-planes (padded plane · Q + slot) the pass reads or writes.
    pub(super) fn slot_planes(&self, slot_plane: usize) -> impl Iterator<Item = usize> + '_ {
        self.runs.iter().flat_map(move |run| {
            (0..run.len).flat_map(move |k| [run.dst + k, run.src + k].map(|i| i / slot_plane))
        })
    }

    /// Applies a disjoint pass to the slot-planes it touches (index as in
    /// [`Self::slot_planes`]): the copies that [`Fluid::apply_links`] makes on the whole
    /// lattice, in any order since no destination is a source.
    pub(super) fn apply_to_slot_planes<R: Real>(
        &self,
        planes: &mut [Option<&mut [R]>],
        slot_plane: usize,
        wall_terms: &[R],
    ) {
        for run in &self.runs {
            for k in 0..run.len {
                let (dst, src) = (run.dst + k, run.src + k);
                let Some(value) = planes[src / slot_plane]
                    .as_deref()
                    .map(|p| p[src % slot_plane])
                else {
                    continue;
                };
                let value = if run.term == NO_TERM {
                    value
                } else {
                    value + wall_terms[usize::from(run.term)]
                };
                if let Some(to) = planes[dst / slot_plane].as_deref_mut() {
                    to[dst % slot_plane] = value;
                }
            }
        }
    }

    /// The first value (in the gather buffer) of plane `z`'s runs.
    fn value_start(&self, z: usize) -> usize {
        self.runs
            .get(self.plane_start[z])
            .map_or(self.len, |r| r.value_at)
    }
}

impl<R: Real> Fluid<R> {
    /// Whether domain coordinates `p` name a fluid cell (not halo, not solid).
    fn is_fluid(&self, p: [i64; 3]) -> bool {
        let inside = (0..3).all(|a| p[a] >= 0 && (p[a] as usize) < self.config.size[a]);
        inside && !self.is_solid(p.map(|c| c as usize))
    }

    /// Fluid spans of every row and the boundary links.
    pub(super) fn classify(&mut self) {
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
        let ends: Vec<_> = links
            .iter()
            .map(|l| (l.pre_dst, l.pre_src, l.post_dst, l.post_src, l.term))
            .collect();
        self.split_task_links(&ends);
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

    pub(super) fn update_wall_terms(&mut self) {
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
    /// periodic rows are copied here too unless a sweep has just done them (`rows` false),
    /// and then its tasks have also applied their task links ([`super::task_links`]).
    pub(super) fn apply_links(&mut self, rows: bool) {
        let Self {
            f,
            pre,
            post,
            pre_rest,
            post_rest,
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
        let pass = match (odd_next, rows) {
            (true, true) => &*pre,
            (true, false) => &*pre_rest,
            (false, true) => &*post,
            (false, false) => &*post_rest,
        };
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
        if pass.disjoint {
            // every value is read before anything overwrites it: copied in place; on the
            // calling thread below `PARALLEL_MIN` values (then less work than two thread-pool
            // wake-ups cost), else on two threads by halves of the lattice (the plant's
            // lattice: 182 000 values, 8 % of its step on one thread)
            if pass.len < PARALLEL_MIN {
                for run in &pass.runs {
                    copy_in_place(f, run, 0, wall_terms);
                }
            } else {
                pass.copy_disjoint(f, wall_terms);
            }
            return;
        }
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
}

/// Copies a run of a disjoint pass within `f`, which starts at index `base` of the lattice.
#[inline(always)]
fn copy_in_place<R: Real>(f: &mut [R], run: &LinkRun, base: usize, wall_terms: &[R]) {
    let (dst, src) = (run.dst - base, run.src - base);
    if run.len == 1 {
        f[dst] = f[src];
    } else {
        f.copy_within(src..src + run.len, dst);
    }
    if run.term != NO_TERM {
        let term = wall_terms[usize::from(run.term)];
        for v in &mut f[dst..dst + run.len] {
            *v += term;
        }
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
    let slot_of = |q: usize| if odd_next { opposite(q) } else { q };
    let slot_plane = grid.slot_plane();
    for (dst, src) in periodic_slot_planes(grid, faces, odd_next) {
        f.copy_within(src * slot_plane..(src + 1) * slot_plane, dst * slot_plane);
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

/// The whole slot-plane copies of a periodic z axis after a step (see [`periodic_copies`]):
/// `(destination, source)` slot-plane indices (padded plane · Q + slot).
pub(super) fn periodic_slot_planes(
    grid: Grid,
    faces: &Faces,
    odd_next: bool,
) -> impl Iterator<Item = (usize, usize)> {
    let nz = grid.size[2] as i64;
    let periodic = faces[4] == Boundary::Periodic;
    (1..Q)
        .filter(move |&q| periodic && C[q][2] != 0)
        .map(move |q| {
            let slot = if odd_next { opposite(q) } else { q };
            let (dst, src) = periodic_pair(i64::from(C[q][2]), nz, odd_next);
            let index = |z: i64| (z + 1) as usize * Q + slot;
            (index(dst), index(src))
        })
}

/// The periodic rows (y) and row ends (x) of one slot-plane `values` that holds population
/// `q` (see [`periodic_copies`]); the sweep runs it on its own slot-planes while they are
/// still in cache.
#[inline(always)]
pub(super) fn periodic_rows<R: Real>(
    values: &mut [R],
    grid: Grid,
    faces: &Faces,
    q: usize,
    odd_next: bool,
) {
    periodic_halo_row(values, grid, faces, q, odd_next);
    periodic_row_ends(values, grid, faces, q, odd_next, 0..grid.size[1]);
}

/// Index within a slot-plane of row `y`, column `x` (domain coordinates).
#[inline(always)]
fn in_slot_plane(grid: Grid, y: i64, x: i64) -> usize {
    (y + 1) as usize * grid.px + (x + 1) as usize
}

/// The periodic row (y) of [`periodic_rows`]: a whole padded row.
#[inline(always)]
pub(super) fn periodic_halo_row<R: Real>(
    values: &mut [R],
    grid: Grid,
    faces: &Faces,
    q: usize,
    odd_next: bool,
) {
    let cy = i64::from(C[q][1]);
    if cy != 0 && faces[2] == Boundary::Periodic {
        let (dst, src) = periodic_pair(cy, grid.size[1] as i64, odd_next);
        let from = in_slot_plane(grid, src, -1);
        values.copy_within(from..from + grid.px, in_slot_plane(grid, dst, -1));
    }
}

/// The periodic row ends (x) of [`periodic_rows`] on the rows `rows` of the slot-plane.
#[inline(always)]
pub(super) fn periodic_row_ends<R: Real>(
    values: &mut [R],
    grid: Grid,
    faces: &Faces,
    q: usize,
    odd_next: bool,
    rows: core::ops::Range<usize>,
) {
    let cx = i64::from(C[q][0]);
    if cx != 0 && faces[0] == Boundary::Periodic {
        let (dst, src) = periodic_pair(cx, grid.size[0] as i64, odd_next);
        for y in rows.start as i64..rows.end as i64 {
            values[in_slot_plane(grid, y, dst)] = values[in_slot_plane(grid, y, src)];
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::task_links::tests::open_box;

    /// The two-thread copy of a disjoint pass (halves of the lattice, then the runs that read
    /// across) writes what the serial copy writes, bit for bit, for both parities.
    #[test]
    fn a_disjoint_pass_copied_by_halves_equals_the_serial_copy() {
        let fluid = open_box([48, 40, 10]);
        let start: Vec<f32> = (0..fluid.populations().len())
            .map(|i| (i % 7919) as f32 * 1e-3)
            .collect();
        let passes = [&fluid.pre_rest, &fluid.post_rest, &fluid.pre, &fluid.post];
        assert!(passes.iter().any(|p| !p.straddling.is_empty()));
        for pass in passes {
            assert!(pass.disjoint && pass.len >= PARALLEL_MIN, "{}", pass.len);
            assert!(pass.lower_runs > 0 && pass.lower_runs < pass.runs.len());
            let (mut serial, mut halves) = (start.clone(), start.clone());
            for run in &pass.runs {
                copy_in_place(&mut serial, run, 0, &fluid.wall_terms);
            }
            pass.copy_disjoint(&mut halves, &fluid.wall_terms);
            assert!(serial
                .iter()
                .zip(&halves)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
            assert!(serial != start);
        }
    }
}
