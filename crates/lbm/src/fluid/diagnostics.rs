//! Reading the lattice: the moments of a cell, the SI fields and their vorticity, the lattice
//! mass, and where a step diverged.

use rayon::prelude::*;

use super::grid::{shifted, signed};
use super::Fluid;
use crate::lattice::{opposite, C, Q};
use crate::{Divergence, LbmError, Real};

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

impl<R: Real> Fluid<R> {
    /// Finds the cell that tripped the divergence flag in plane `z` of the step just run (its
    /// post-collision state, where the step wrote it).
    pub(super) fn locate_divergence(&self, z: usize) -> LbmError {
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
    /// from the neighbours' swapped slots and the filled halo), in the stored deviation form
    /// `f_q - w_q`: with the step count, the state that the next step continues from.
    pub fn pulled(&self, cell: [usize; 3]) -> [f64; Q] {
        let base = self.grid.at(0, signed(cell));
        let offsets = &self.pull[usize::from(self.steps % 2 == 1)];
        let f = &self.f[..];
        // a plain loop: `array::from_fn`'s closure was not inlined here (19 calls per cell in
        // the immersed boundary's gather)
        let mut g = [0.0; Q];
        for (v, &offset) in g.iter_mut().zip(offsets) {
            *v = f[base.wrapping_add_signed(offset)].to_f64();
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

    /// [`Self::moments`]'s velocity [m/s] of each of `cells`, in parallel (each cell on its
    /// own: bit for bit the same whatever the threads), for sums over a few thousand cells.
    pub fn velocities(&self, cells: &[[usize; 3]]) -> Vec<[f64; 3]> {
        cells
            .par_iter()
            .with_min_len(256)
            .map(|&cell| self.moments(cell).velocity)
            .collect()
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
}

/// Per axis the directions with a non-zero velocity component (10 of the 19), in `q` order,
/// and that component.
const AXIS_TERMS: [[(usize, f64); 10]; 3] = {
    let mut terms = [[(0, 0.0); 10]; 3];
    let mut a = 0;
    while a < 3 {
        let (mut q, mut n) = (0, 0);
        while q < Q {
            if C[q][a] != 0 {
                terms[a][n] = (q, C[q][a] as f64);
                n += 1;
            }
            q += 1;
        }
        a += 1;
    }
    terms
};

/// `ρ = 1 + Σ g` and `j = Σ c g` of the deviations `g`. The momentum sums only the directions
/// whose component is non-zero, in `q` order: for finite `g` bit for bit the full sum, whose
/// zero terms add ±0 to a sum that starts at +0 and is never -0 (round to nearest), so change
/// nothing.
fn raw_moments(g: &[f64; Q]) -> (f64, [f64; 3]) {
    let rho = 1.0 + g.iter().sum::<f64>();
    let mut j = [0.0; 3];
    for a in 0..3 {
        for &(q, c) in &AXIS_TERMS[a] {
            j[a] += c * g[q];
        }
    }
    (rho, j)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The momentum over the non-zero components is bit for bit the full `Σ c g`, also where
    /// the terms cancel exactly.
    #[test]
    fn raw_moments_is_the_full_sum_bit_for_bit() {
        let full = |g: &[f64; Q]| -> [f64; 3] {
            core::array::from_fn(|a| (0..Q).fold(0.0, |s, q| s + f64::from(C[q][a]) * g[q]))
        };
        let mut x = 0x2545_f491_4f6c_dd1d_u64;
        let mut cases = vec![[0.1; Q], [-0.0; Q], [0.0; Q]];
        for _ in 0..1000 {
            cases.push(core::array::from_fn(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let unit = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                unit * 10f64.powi((x % 7) as i32 - 5)
            }));
        }
        for g in &cases {
            let (rho, j) = raw_moments(g);
            assert_eq!(j.map(f64::to_bits), full(g).map(f64::to_bits), "{g:?}");
            assert_eq!(rho, 1.0 + g.iter().sum::<f64>());
        }
    }
}
