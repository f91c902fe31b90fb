//! A lattice that travels with a body and open faces that follow the flow: moving the
//! contents by whole cells, and changing the boundary condition of a face between steps.

use rayon::prelude::*;

use super::config::Boundary;
use super::grid::Grid;
use super::{equilibrium_deviation, Fluid};
use crate::lattice::{opposite, C, Q};
use crate::{LbmError, Real};

impl<R: Real> Fluid<R> {
    /// Moves the lattice's contents by `by` whole cells along x and y between steps: the fluid
    /// of cell `x + by` comes to cell `x`, so the box travels by `by Δx` over the fluid. Cells
    /// that enter start at the equilibrium of density ρ₀ and velocity `fill` [m/s] (the far
    /// field); what leaves is lost. Every population moves with its cell in either parity of
    /// the access pattern, so a shift by zero changes nothing and the next step continues the
    /// flow exactly as an unshifted one would in the overlap. Refused with solid cells (they
    /// would have to move too) or a periodic x or y axis. The contents are not copied: the
    /// array's start moves (a copy of the whole lattice once per megabyte of travel), and only
    /// the entering cells are written.
    pub fn shift(&mut self, by: [i64; 2], fill: [f64; 3]) -> Result<(), LbmError> {
        if by == [0, 0] {
            return Ok(());
        }
        if !self.solid.is_empty() || (0..4).any(|f| self.config.faces[f] == Boundary::Periodic) {
            return Err(LbmError::InvalidParameter(
                "shift: only a lattice without solid cells and with open x and y faces moves"
                    .into(),
            ));
        }
        let grid = self.grid;
        let u = fill.map(|c| self.config.units.velocity_to_lattice(c));
        let values: [R; Q] = core::array::from_fn(|q| R::of(equilibrium_deviation(q, u)));
        let odd_next = self.steps % 2 == 1;
        // every population moves with its cell, so by one offset in the array: only the
        // array's start moves. Each slot-plane's first or last `|offset|` values then come
        // from beyond its ends: they are an entering cell's population (overwritten here with
        // the far field, slot-plane by slot-plane on the thread pool) or hold none.
        self.f.slide((by[1] * grid.px as i64 + by[0]) as isize);
        self.f
            .par_chunks_exact_mut(grid.slot_plane())
            .enumerate()
            .for_each(|(i, plane)| {
                let (zp, slot) = (i / Q, i % Q);
                // where this slot-plane holds population q of cell p: at p itself in slot q̄
                // (odd step next), or at p + c_q in slot q (even step next)
                let (q, offset) = if odd_next {
                    (opposite(slot), [0; 3])
                } else {
                    (slot, C[slot])
                };
                let z = zp as i64 - 1 - i64::from(offset[2]);
                if (0..grid.size[2] as i64).contains(&z) {
                    let at = [offset[0], offset[1]].map(|o| (o + 1) as usize);
                    fill_entering(plane, grid, by, at, values[q]);
                }
            });
        self.apply_links(true);
        Ok(())
    }

    /// Changes the boundary condition of a face (0-5, order of [`super::Faces`]) between
    /// steps, e.g. an open face that turns from inflow to outflow when the current turns:
    /// the links are reclassified (only when the condition really changes). Periodic faces
    /// cannot be set or replaced this way; a velocity above the Mach limit is refused; on
    /// error nothing changes.
    pub fn set_face(&mut self, face: usize, boundary: Boundary) -> Result<(), LbmError> {
        let Some(&present) = self.config.faces.get(face) else {
            return Err(LbmError::InvalidParameter(format!("face {face} (0-5)")));
        };
        if present == boundary {
            return Ok(());
        }
        if present == Boundary::Periodic || boundary == Boundary::Periodic {
            return Err(LbmError::InvalidParameter(format!(
                "face {face}: a periodic face is set in the configuration only"
            )));
        }
        if let Boundary::Velocity(u) = boundary {
            if matches!(present, Boundary::Velocity(_)) {
                return self.set_wall_velocity(face, u);
            }
            self.check_wall_mach(face, u)?;
        }
        self.config.faces[face] = boundary;
        self.inlet[face] = match boundary {
            Boundary::Velocity(u) => u.map(|c| self.config.units.velocity_to_lattice(c)),
            _ => [0.0; 3],
        };
        self.update_wall_terms();
        self.classify();
        self.apply_links(true);
        Ok(())
    }
}

/// Writes `value` into one slot-plane at the entering cells of a move by `by` (the columns x
/// with `x + by_x` outside the lattice and the rows y with `y + by_y` outside), each at padded
/// position `(x + at_x, y + at_y)`.
fn fill_entering<R: Real>(plane: &mut [R], grid: Grid, by: [i64; 2], at: [usize; 2], value: R) {
    let [nx, ny, _] = grid.size;
    let (columns, rows) = (entering(nx, by[0]), entering(ny, by[1]));
    for y in 0..ny {
        let row = (y + at[1]) * grid.px + at[0];
        let xs = if rows.contains(&y) {
            0..nx
        } else {
            columns.clone()
        };
        plane[row + xs.start..row + xs.end].fill(value);
    }
}

/// The cells `c` of an axis of `n` with `c + by` outside `0..n` (one end's `|by|` cells).
fn entering(n: usize, by: i64) -> core::ops::Range<usize> {
    let k = by.unsigned_abs().min(n as u64) as usize;
    if by >= 0 {
        n - k..n
    } else {
        0..k
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::FluidConfig;
    use crate::{Collision, PhysicalParams, Units};

    const FAR: [f64; 3] = [0.03, -0.02, 0.0];

    /// The former shift, row by row and cell by cell: the reference of [`Fluid::shift`].
    fn shift_row_by_row<R: Real>(fluid: &mut Fluid<R>, by: [i64; 2], fill: [f64; 3]) {
        let grid = fluid.grid;
        let (px, py) = (grid.px as i64, grid.size[1] as i64 + 2);
        let x0 = (-by[0]).max(0);
        let x1 = (px - by[0]).min(px);
        if x0 < x1 {
            let len = (x1 - x0) as usize;
            for plane in fluid.f.chunks_exact_mut(grid.slot_plane()) {
                for i in 0..py {
                    let y = if by[1] >= 0 { i } else { py - 1 - i };
                    let ys = y + by[1];
                    if (0..py).contains(&ys) {
                        let (dst, src) = ((y * px + x0) as usize, (ys * px + x0 + by[0]) as usize);
                        plane.copy_within(src..src + len, dst);
                    }
                }
            }
        }
        let [nx, ny, nz] = fluid.config.size;
        let u = fill.map(|c| fluid.config.units.velocity_to_lattice(c));
        let (nx_i, ny_i) = (nx as i64, ny as i64);
        let entering = |n: i64, b: i64| (0..n).filter(move |&c| !(0..n).contains(&(c + b)));
        for z in 0..nz {
            for y in 0..ny {
                if !(0..ny_i).contains(&(y as i64 + by[1])) {
                    for x in 0..nx {
                        fluid.set_equilibrium([x, y, z], u);
                    }
                    continue;
                }
                for x in entering(nx_i, by[0]) {
                    fluid.set_equilibrium([x as usize, y, z], u);
                }
            }
        }
        fluid.apply_links(true);
    }

    fn open_box<R: Real>() -> Fluid<R> {
        let units = Units::new(PhysicalParams {
            viscosity: 5e-3,
            density: 1000.0,
            dx: 0.01,
            max_velocity: 0.2,
            max_lattice_velocity: 0.1,
        })
        .unwrap();
        let mut fluid = Fluid::new(FluidConfig {
            size: [11, 9, 4],
            units,
            collision: Collision::TRT,
            faces: [
                Boundary::Velocity(FAR),
                Boundary::Outflow,
                Boundary::Outflow,
                Boundary::Velocity(FAR),
                Boundary::FreeSlip,
                Boundary::FreeSlip,
            ],
            body_force: [0.0; 3],
            mach_limit: 0.5,
        })
        .unwrap();
        fluid.initialise(|[x, y, z]| {
            let (dx, dy) = (x as f64 - 5.0, y as f64 - 4.0);
            let bump = 0.05 * (-(dx * dx + dy * dy) / 6.0).exp();
            [FAR[0] - bump * dy, FAR[1] + bump * dx, 0.01 * z as f64]
        });
        fluid
    }

    /// Every cell's populations as the next step reads them (in either parity), as bits.
    fn state<R: Real>(fluid: &Fluid<R>) -> Vec<u64> {
        let [nx, ny, nz] = fluid.config.size;
        let mut bits = Vec::with_capacity(nx * ny * nz * Q);
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    bits.extend(fluid.pulled([x, y, z]).map(f64::to_bits));
                }
            }
        }
        bits
    }

    fn moves_like_the_row_by_row_copy<R: Real>() {
        let moves = [
            [1, 0],
            [-1, 0],
            [0, 1],
            [0, -1],
            [1, 1],
            [-1, 1],
            [1, -1],
            [3, -2],
            [-2, 3],
            [12, 0],
            [0, -10],
            [-13, 11],
        ];
        for by in moves {
            for steps_before in [4, 5] {
                let (mut moved, mut reference) = (open_box::<R>(), open_box::<R>());
                for _ in 0..steps_before {
                    moved.step().unwrap();
                    reference.step().unwrap();
                }
                moved.shift(by, FAR).unwrap();
                shift_row_by_row(&mut reference, by, FAR);
                // the same state after the move and on every step after it
                for after in 0..4 {
                    assert!(
                        state(&moved) == state(&reference),
                        "by {by:?} after {steps_before} steps, {after} steps on"
                    );
                    moved.step().unwrap();
                    reference.step().unwrap();
                }
            }
        }
        // a walk of moves between steps, as the plant's window makes
        let (mut moved, mut reference) = (open_box::<R>(), open_box::<R>());
        for (k, by) in moves.into_iter().cycle().take(40).enumerate() {
            moved.shift(by, FAR).unwrap();
            shift_row_by_row(&mut reference, by, FAR);
            moved.step().unwrap();
            reference.step().unwrap();
            assert!(
                state(&moved) == state(&reference),
                "walk move {k} by {by:?}"
            );
        }
    }

    #[test]
    fn a_shift_moves_every_cell_like_the_row_by_row_copy_bit_for_bit() {
        moves_like_the_row_by_row_copy::<f32>();
        moves_like_the_row_by_row_copy::<f64>();
    }
}
