//! Boundary links that the sweep's own tasks apply: those whose destination and source both
//! lie in slot-planes one task owns (the x and y faces' links in the plane of their cell, and
//! every outflow link, which copies within one slot-plane). The task writes them right after
//! its rows, while they are in cache, and the link pass after the sweep leaves them out: an
//! x face's links are single values a padded row apart, and the pass paid a cache miss for
//! each (three quarters of its time on the plant's lattice).
//!
//! The result is the link pass's, bit for bit: the pass is used this way only when no
//! destination of it is a source of it (so the order of the copies does not matter), and with
//! a periodic face only for links of populations with `c_z = 0`: the task has done the
//! periodic rows before its links, and the periodic slot-plane copies (z), which run after
//! the sweep, only move populations with `c_z ≠ 0`. In a periodic box these are the links
//! through an x-y edge; the temporal blocking (`blocking`) relies on them being task links.

use super::config::Boundary;
use super::links::{LinkPass, NO_TERM};
use super::Fluid;
use crate::lattice::{opposite, C, Q};
use crate::Real;

/// `count` runs of `len` links `slots[dst_slot][dst + i · stride + k] = slots[src_slot][src +
/// i · stride + k] (+ wall term)` in the slot-planes of one task, ordered as the task holds
/// them (by incoming population): a y face's links are a run of a row's length, an x face's
/// links one run of one value per padded row (`stride` the row length).
#[derive(Debug, Clone, Copy)]
pub(super) struct TaskLink {
    dst_slot: u8,
    src_slot: u8,
    dst: u32,
    src: u32,
    len: u32,
    count: u32,
    stride: u32,
    term: u16,
}

/// The task links of each plane's task, for the sweep of each parity (`[even, odd]`).
pub(super) type TaskLinks = [Vec<Vec<TaskLink>>; 2];

/// The task (plane `z`) of a sweep of parity `odd` that owns slot-plane `g` (padded plane ·
/// Q + slot), and the slot-plane's place in that task's array (see the sweep's tasks).
fn owner(g: usize, odd: bool, nz: usize) -> Option<(usize, usize)> {
    let (plane, slot) = (g / Q, g % Q);
    let dz = if odd { i64::from(C[slot][2]) } else { 0 };
    let z = plane as i64 - 1 - dz;
    let place = if odd { opposite(slot) } else { slot };
    (0..nz as i64).contains(&z).then_some((z as usize, place))
}

impl<R: Real> Fluid<R> {
    /// Splits the link passes into the task links of the sweeps and the rest (module docs);
    /// without the conditions there, the rest is the whole pass.
    pub(super) fn split_task_links(&mut self, links: &[(u32, u32, u32, u32, u16)]) {
        let nz = self.config.size[2];
        let disjoint = self.pre.disjoint() && self.post.disjoint();
        let periodic = self.config.faces.contains(&Boundary::Periodic);
        let slot_plane = self.grid.slot_plane();
        // the periodic slot-plane copies (z) run after the sweep and before the rest of the
        // pass; a link moving only populations with c_z = 0 never meets them
        let in_plane = |i: u32| C[i as usize / slot_plane % Q][2] == 0;
        let allowed =
            |dst: u32, src: u32| disjoint && (!periodic || (in_plane(dst) && in_plane(src)));
        let (plane, planes) = (Q * slot_plane, nz + 2);
        for (parity, odd) in [(0, false), (1, true)] {
            let mut tasks: Vec<Vec<TaskLink>> = vec![Vec::new(); nz];
            let mut rest = Vec::new();
            let mut sorted: Vec<(u32, u32, u16)> = links
                .iter()
                .map(|&(pre_dst, pre_src, post_dst, post_src, term)| {
                    // after an even step the pre pass, after an odd one the post pass
                    if odd {
                        (post_dst, post_src, term)
                    } else {
                        (pre_dst, pre_src, term)
                    }
                })
                .collect();
            sorted.sort_unstable();
            for (dst, src, term) in sorted {
                let at = |i: u32| owner(i as usize / slot_plane, odd, nz);
                match (at(dst), at(src)) {
                    (Some((z, dst_slot)), Some((zs, src_slot))) if allowed(dst, src) && z == zs => {
                        push_link(
                            &mut tasks[z],
                            TaskLink {
                                dst_slot: dst_slot as u8,
                                src_slot: src_slot as u8,
                                dst: dst % slot_plane as u32,
                                src: src % slot_plane as u32,
                                len: 1,
                                count: 1,
                                stride: 0,
                                term,
                            },
                        );
                    }
                    _ => rest.push((dst, src, term)),
                }
            }
            // the pass after an even sweep is `pre`, after an odd one `post`
            let rest = LinkPass::new(rest, plane, planes);
            if odd {
                self.post_rest = rest;
            } else {
                self.pre_rest = rest;
            }
            self.task_links[parity] = tasks.into_iter().map(strided).collect();
        }
    }
}

/// Appends a link, extending the last run where it continues it.
fn push_link(links: &mut Vec<TaskLink>, link: TaskLink) {
    if let Some(last) = links.last_mut() {
        if last.dst_slot == link.dst_slot
            && last.src_slot == link.src_slot
            && last.term == link.term
            && last.dst + last.len == link.dst
            && last.src + last.len == link.src
        {
            last.len += 1;
            return;
        }
    }
    links.push(link);
}

/// The runs of one task with those of the same shape a constant stride apart merged into one
/// entry (the order of the copies is free: the task links are disjoint, module docs).
fn strided(mut runs: Vec<TaskLink>) -> Vec<TaskLink> {
    let shape = |l: &TaskLink| {
        let offset = i64::from(l.dst) - i64::from(l.src);
        (l.dst_slot, l.src_slot, l.term, l.len, offset)
    };
    runs.sort_unstable_by_key(|l| (shape(l), l.dst));
    let mut merged: Vec<TaskLink> = Vec::with_capacity(runs.len());
    for run in runs {
        if let Some(last) = merged.last_mut().filter(|last| shape(last) == shape(&run)) {
            let step = run.dst - (last.dst + (last.count - 1) * last.stride);
            if (last.count == 1 && step >= last.len) || step == last.stride {
                last.stride = step;
                last.count += 1;
                continue;
            }
        }
        merged.push(run);
    }
    merged
}

/// Applies a task's links to its slot-planes `slots` (after its rows, module docs).
#[inline(always)]
pub(super) fn apply_task_links<R: Real>(
    slots: &mut [&mut [R]; Q],
    links: &[TaskLink],
    wall_terms: &[R],
) {
    for link in links {
        let (len, stride) = (link.len as usize, link.stride as usize);
        let (to, from) = (usize::from(link.dst_slot), usize::from(link.src_slot));
        let term = (link.term != NO_TERM).then(|| wall_terms[usize::from(link.term)]);
        for i in 0..link.count as usize {
            let (dst, src) = (
                link.dst as usize + i * stride,
                link.src as usize + i * stride,
            );
            for k in 0..len {
                let value = slots[from][src + k];
                slots[to][dst + k] = match term {
                    Some(term) => value + term,
                    None => value,
                };
            }
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use crate::{Boundary, Collision, Fluid, FluidConfig, PhysicalParams, Units};

    /// An open box of `size` cells: an inflow, outflows, free-slip bottom and top, a moving
    /// interior.
    pub(in crate::fluid) fn open_box(size: [usize; 3]) -> Fluid<f32> {
        let units = Units::new(PhysicalParams {
            viscosity: 5e-3,
            density: 1000.0,
            dx: 0.01,
            max_velocity: 0.2,
            max_lattice_velocity: 0.1,
        })
        .unwrap();
        let far = [0.03, -0.02, 0.0];
        let mut fluid = Fluid::new(FluidConfig {
            size,
            units,
            collision: Collision::trt_les(0.16),
            faces: [
                Boundary::Velocity(far),
                Boundary::Outflow,
                Boundary::Outflow,
                Boundary::Velocity(far),
                Boundary::FreeSlip,
                Boundary::FreeSlip,
            ],
            body_force: [0.0; 3],
            mach_limit: 0.5,
        })
        .unwrap();
        fluid.initialise(|[x, y, z]| {
            let bump = 0.01 * ((x * 7 + y * 3 + z * 5) % 11) as f64;
            [far[0] + bump, far[1] - bump, 0.5 * bump]
        });
        fluid
    }

    /// After a step of either parity, the sweep's task links and the rest of the link pass
    /// have written every link: the whole pass again changes no bit.
    #[test]
    fn task_links_and_the_rest_are_the_whole_link_pass() {
        let mut fluid = open_box([13, 9, 5]);
        let counts: Vec<usize> = fluid
            .task_links
            .iter()
            .map(|tasks| {
                tasks
                    .iter()
                    .map(|t| t.iter().map(|l| (l.len * l.count) as usize).sum::<usize>())
                    .sum()
            })
            .collect();
        assert!(counts.iter().all(|&n| n > 0), "{counts:?}");
        for _ in 0..2 {
            fluid.step().unwrap();
            let stepped = fluid.populations().to_vec();
            fluid.apply_links(true);
            let same = stepped
                .iter()
                .zip(fluid.populations())
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "step {}", fluid.steps());
        }
    }
}
