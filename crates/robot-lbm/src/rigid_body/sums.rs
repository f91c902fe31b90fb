//! The coupling's sums over the lattice round and inside the body: the enclosed fluid's
//! momentum (over [`Candidates`]) and the ambient shell's mean velocity. Each node's terms are
//! computed on its own (in parallel) and summed in node order, so the results are bit for bit
//! the same whatever the threads.

use lbm::{Fluid, ImmersedBoundary, Real};
use rayon::prelude::*;

use super::{BodyState, AMBIENT_GAP, AMBIENT_WIDTH};
use crate::geometry::Surface;

/// Lattice nodes whose volume fraction may be non-zero: those within
/// `(1/2 + CANDIDATE_MARGIN) Δx` of the surface (or inside) at `pose`. The signed distance is
/// 1-Lipschitz, so the list stays complete while no node's body-frame position has moved by
/// more than `CANDIDATE_MARGIN Δx` since; it is rebuilt from the bounding box after that.
#[derive(Clone, Debug, Default)]
pub(super) struct Candidates {
    pub(super) pose: Option<([f64; 3], f64)>,
    pub(super) nodes: Vec<[usize; 3]>,
}

/// Nodes per task where the coupling's per-node sums run in parallel: tens of microseconds
/// of work, so that the thread pool's hand-off stays a small part of it.
pub(super) const PARALLEL_NODES: usize = 256;

/// Motion (in Δx) after which the enclosed-node candidates are rebuilt.
const CANDIDATE_MARGIN: f64 = 0.5;

impl Candidates {
    /// Rebuilds the enclosed-node candidates once the body has moved too far.
    pub(super) fn refresh(
        &mut self,
        surface: &Surface,
        dx: f64,
        size: [usize; 3],
        state: &BodyState,
    ) {
        let reach = surface.horizontal_extent + 2.0 * dx;
        if let Some((position, heading)) = self.pose {
            let moved = (state.position[0] - position[0]).hypot(state.position[1] - position[1])
                + (state.heading - heading).abs() * reach;
            if moved < CANDIDATE_MARGIN * dx {
                return;
            }
        }
        let limit = (0.5 + CANDIDATE_MARGIN) * dx;
        let turn = (-state.heading).sin_cos();
        let nodes: Vec<_> = node_box(surface, dx, size, state).collect();
        // the distances in parallel, the kept nodes in box order
        let nodes = nodes
            .into_par_iter()
            .with_min_len(PARALLEL_NODES)
            .filter(|&node| body_distance(surface, node, dx, state, turn, limit) < limit)
            .collect();
        *self = Self {
            pose: Some((state.position, state.heading)),
            nodes,
        };
    }
}

/// [`super::RigidBody::ambient_velocity`].
pub(super) fn ambient_velocity<R: Real>(
    surface: &Surface,
    fluid: &Fluid<R>,
    state: &BodyState,
) -> [f64; 2] {
    let dx = fluid.units().dx;
    let inner = surface.horizontal_extent + AMBIENT_GAP * dx;
    let width = AMBIENT_WIDTH * dx;
    let reach = inner + width + dx - surface.horizontal_extent;
    let c = state.position;
    let outer = inner + width;
    let [xs, ys, zs] = box_ranges(surface, dx, fluid.size(), state, reach);
    let rows: Vec<[usize; 2]> = zs.flat_map(|z| ys.clone().map(move |y| [y, z])).collect();
    // each shell node's bump and velocity on its own, in parallel by box rows, summed in
    // box order below (bit for bit the serial result)
    let terms: Vec<(f64, [f64; 3])> = rows
        .par_iter()
        .with_min_len(PARALLEL_NODES / 16)
        .flat_map_iter(|&[y, z]| {
            let ry = y as f64 * dx - c[1];
            let runs = shell_runs(xs.clone(), c[0], ry, inner, outer, dx);
            runs.into_iter().flatten().filter_map(move |x| {
                let r = (x as f64 * dx - c[0]).hypot(ry);
                (!(r <= inner || r >= outer)).then(|| {
                    let bump = (core::f64::consts::PI * (r - inner) / width).sin().powi(2);
                    (bump, fluid.moments([x, y, z]).velocity)
                })
            })
        })
        .collect();
    let (mut weight, mut sum) = (0.0, [0.0; 2]);
    for (bump, u) in &terms {
        weight += bump;
        sum[0] += bump * u[0];
        sum[1] += bump * u[1];
    }
    if weight == 0.0 {
        return [0.0; 2];
    }
    sum.map(|v| v / weight)
}

/// The lattice nodes of the body's bounding box, one Δx to spare.
pub(super) fn node_box(
    surface: &Surface,
    dx: f64,
    size: [usize; 3],
    state: &BodyState,
) -> impl Iterator<Item = [usize; 3]> {
    node_box_with(surface, dx, size, state, dx)
}

/// The lattice nodes of the body's bounding box grown by `spare` m horizontally (one Δx
/// vertically).
fn node_box_with(
    surface: &Surface,
    dx: f64,
    size: [usize; 3],
    state: &BodyState,
    spare: f64,
) -> impl Iterator<Item = [usize; 3]> {
    let [xs, ys, zs] = box_ranges(surface, dx, size, state, spare);
    zs.flat_map(move |z| {
        let xs = xs.clone();
        ys.clone()
            .flat_map(move |y| xs.clone().map(move |x| [x, y, z]))
    })
}

/// [`node_box_with`]'s box as its node ranges along x, y and z.
fn box_ranges(
    surface: &Surface,
    dx: f64,
    size: [usize; 3],
    state: &BodyState,
    spare: f64,
) -> [core::ops::Range<usize>; 3] {
    let c = state.position;
    let reach = surface.horizontal_extent + spare;
    let [z_lo, z_hi] = surface.vertical_extent;
    let range = |lo: f64, hi: f64, n: usize| -> core::ops::Range<usize> {
        let a = (lo / dx).floor().max(0.0) as usize;
        let b = ((hi / dx).ceil() as usize + 1).min(n);
        a..b.max(a)
    };
    let (xs, ys) = (
        range(c[0] - reach, c[0] + reach, size[0]),
        range(c[1] - reach, c[1] + reach, size[1]),
    );
    [xs, ys, range(c[2] + z_lo - dx, c[2] + z_hi + dx, size[2])]
}

/// Signed distance from node `(x, y, z)` to the body at `state`, m, where it is below
/// `limit` (elsewhere a value ≥ `limit`, see [`Surface::signed_distance_below`]); `turn`
/// is `(sin, cos)` of `-ψ`.
fn body_distance(
    surface: &Surface,
    [x, y, z]: [usize; 3],
    dx: f64,
    state: &BodyState,
    turn: (f64, f64),
    limit: f64,
) -> f64 {
    let c = state.position;
    let r = [
        x as f64 * dx - c[0],
        y as f64 * dx - c[1],
        z as f64 * dx - c[2],
    ];
    surface.signed_distance_below(crate::geometry::rotate_z_by(r, turn), limit)
}

/// [`super::RigidBody::enclosed_momentum`] over the given nodes (all those with `φ > 0` among them):
/// each node's terms in parallel (on its own, so bit for bit whatever the threads), summed
/// in node order.
pub(super) fn enclosed_sum<R: Real>(
    surface: &Surface,
    ib: &ImmersedBoundary,
    fluid: &Fluid<R>,
    state: &BodyState,
    nodes: &[[usize; 3]],
) -> [f64; 3] {
    let dx = fluid.units().dx;
    let rho = fluid.units().density;
    let c = state.position;
    let turn = (-state.heading).sin_cos();
    // φ = 0 from d = Δx/2 on: the distance is needed only below that
    let terms: Vec<_> = nodes
        .par_iter()
        .with_min_len(PARALLEL_NODES)
        .map(|&node| {
            let d = body_distance(surface, node, dx, state, turn, 0.5 * dx);
            let phi = (0.5 - d / dx).clamp(0.0, 1.0);
            (phi > 0.0).then(|| {
                let u = ib
                    .gathered_velocity(fluid, node)
                    .unwrap_or_else(|| fluid.moments(node).velocity);
                (
                    phi,
                    node[0] as f64 * dx - c[0],
                    node[1] as f64 * dx - c[1],
                    u,
                )
            })
        })
        .collect();
    let (mut weight, mut spin_weight) = (0.0, 0.0);
    let mut total = [0.0; 3];
    for (phi, rx, ry, u) in terms.into_iter().flatten() {
        weight += phi;
        spin_weight += phi * (rx * rx + ry * ry);
        total[0] += phi * u[0];
        total[1] += phi * u[1];
        total[2] += phi * (rx * u[1] - ry * u[0]);
    }
    if weight == 0.0 {
        return [0.0; 3];
    }
    let mass = rho * surface.volume;
    [
        mass * total[0] / weight,
        mass * total[1] / weight,
        if spin_weight > 0.0 {
            rho * surface.yaw_moment * total[2] / spin_weight
        } else {
            0.0
        },
    ]
}

/// The runs of a box row's x range `xs` (nodes `x Δx`) that hold every node whose horizontal
/// distance from the centre `(c_x, ·)`, with `r_y` the row's offset, lies between `inner` and
/// `outer`: the one or two chords of the annulus, each widened by a cell so that the exact
/// distance test on their nodes selects the same nodes, in the same order, as on the whole row
/// (the runs do not overlap).
fn shell_runs(
    xs: core::ops::Range<usize>,
    c_x: f64,
    r_y: f64,
    inner: f64,
    outer: f64,
    dx: f64,
) -> [core::ops::Range<usize>; 2] {
    let half_chord = |r: f64| (r * r - r_y * r_y).max(0.0).sqrt();
    let (far, near) = (half_chord(outer) + dx, half_chord(inner) - dx);
    let clip = |lo: f64, hi: f64| {
        let a = ((lo / dx).floor().max(0.0) as usize).clamp(xs.start, xs.end);
        let b = ((hi / dx).ceil().max(0.0) as usize + 1).clamp(a, xs.end);
        a..b
    };
    if r_y.abs() >= outer + dx {
        return [xs.start..xs.start, xs.start..xs.start];
    }
    if near <= 0.0 {
        return [clip(c_x - far, c_x + far), xs.end..xs.end];
    }
    let left = clip(c_x - far, c_x - near);
    let right = clip(c_x + near, c_x + far);
    let start = right.start.max(left.end);
    [left, start..right.end.max(start)]
}
