//! Regularised point forces: the fluid velocity sampled at points with Peskin's 4-point kernel
//! and point forces spread back with the same kernel (Guo forcing, as the immersed boundary
//! spreads its force), for bodies too thin to resolve (Morison-type line elements, point
//! particles) whose force comes from a drag law instead of a no-slip condition.
//!
//! A step is [`PointForces::sample`] (the kernels of the points and the velocity there) then
//! [`PointForces::spread`] (the forces the points exert on the fluid, added to its force
//! field for the next step). Nodes outside a non-periodic face or in a solid are left out of
//! both (the points of a body in open water never reach them).

use rayon::prelude::*;

use crate::fluid::Fluid;
use crate::ibm::{peskin_support, resolve};
use crate::{LbmError, Real};

/// One point's 4×4×4 support: first node (raw lattice coordinates) and 1-D weights per axis.
#[derive(Debug, Clone, Copy)]
struct Support {
    base: [i64; 3],
    weights: [[f64; 4]; 3],
}

impl Support {
    fn new(x: [f64; 3], dx: f64) -> Self {
        let (base, weights) = peskin_support(x, dx);
        Self { base, weights }
    }

    /// `(raw, cell, weight)` of the support's existing fluid nodes with a non-zero weight
    /// (`raw` the node's lattice coordinates before a periodic wrap).
    fn nodes<'a, R: Real>(
        &'a self,
        fluid: &'a Fluid<R>,
    ) -> impl Iterator<Item = ([i64; 3], [usize; 3], f64)> + 'a {
        let (size, faces) = (fluid.size(), fluid.config().faces);
        (0..64).filter_map(move |i| {
            let (x, y, z) = (i % 4, (i / 4) % 4, i / 16);
            let w = self.weights[0][x] * self.weights[1][y] * self.weights[2][z];
            let raw = [
                self.base[0] + x as i64,
                self.base[1] + y as i64,
                self.base[2] + z as i64,
            ];
            resolve(raw, size, &faces)
                .filter(|&cell| w != 0.0 && !fluid.is_solid(cell))
                .map(|cell| (raw, cell, w))
        })
    }
}

/// The box of raw lattice coordinates round the supports, where each node is read once for
/// all the supports that share it (a line's points are closer than a cell): meant for the
/// points of one body, like the immersed boundary's box.
#[derive(Debug, Clone, Copy)]
struct NodeBox {
    lo: [i64; 3],
    extent: [usize; 3],
}

impl NodeBox {
    fn new(supports: &[Support]) -> Self {
        let lo = core::array::from_fn(|a| supports.iter().map(|s| s.base[a]).min().unwrap_or(0));
        let extent = core::array::from_fn(|a| {
            supports
                .iter()
                .map(|s| (s.base[a] + 4 - lo[a]) as usize)
                .max()
                .unwrap_or(0)
        });
        Self { lo, extent }
    }

    fn len(&self) -> usize {
        self.extent.iter().product()
    }

    fn index(&self, raw: [i64; 3]) -> usize {
        let local = core::array::from_fn::<_, 3, _>(|a| (raw[a] - self.lo[a]) as usize);
        (local[2] * self.extent[1] + local[1]) * self.extent[0] + local[0]
    }
}

/// One existing fluid node of a point's support with a non-zero weight: its place in
/// [`PointForces`]'s list of the nodes the supports use, its cell and its weight.
#[derive(Debug, Clone, Copy)]
struct Entry {
    node: usize,
    cell: [usize; 3],
    weight: f64,
}

/// Samples the fluid at points and spreads point forces there; scratch reused between steps.
#[derive(Debug, Clone, Default)]
pub struct PointForces {
    supports: Vec<Support>,
    /// The supports' existing nodes with a non-zero weight, point after point in support
    /// order ([`Support::nodes`]), and where each point's run ends: found once per sample and
    /// used by the spreading too.
    entries: Vec<Entry>,
    ends: Vec<usize>,
    /// Per node of the supports' box ([`NodeBox`]) its place in `cells`, if a support uses
    /// it; the cells the supports use, each once, and their momentum with the half force and
    /// their density (lattice units).
    slots: Vec<Option<usize>>,
    cells: Vec<[usize; 3]>,
    terms: Vec<[f64; 4]>,
    velocities: Vec<[f64; 3]>,
    sampled_step: Option<u64>,
}

impl PointForces {
    /// The fluid velocity [m/s] at each point [m]: `u = (Σ c f + F/2) / ρ` with the body
    /// force and the force already in the field (the immersed boundary's unforced velocity),
    /// interpolated with Peskin's 4-point kernel.
    pub fn sample<R: Real>(
        &mut self,
        fluid: &Fluid<R>,
        points: &[[f64; 3]],
    ) -> Result<&[[f64; 3]], LbmError> {
        let units = *fluid.units();
        let body = fluid.body_lattice();
        self.supports.clear();
        self.velocities.clear();
        if let Some((k, x)) = points
            .iter()
            .enumerate()
            .find(|(_, x)| x.iter().any(|c| !c.is_finite()))
        {
            return Err(LbmError::InvalidParameter(format!(
                "point {k} has a non-finite position {x:?}"
            )));
        }
        self.supports
            .extend(points.iter().map(|x| Support::new(*x, units.dx)));
        // per node the supports use `Σ c f + (F_body + F)/2` and `ρ` once (in parallel, each
        // node on its own), then each point's sum of `w (Σ c f + …) / ρ` over its support in
        // its own order: bit for bit the sums of reading every support node
        let nodes = NodeBox::new(&self.supports);
        self.slots.clear();
        self.slots.resize(nodes.len(), None);
        self.cells.clear();
        self.entries.clear();
        self.ends.clear();
        for support in &self.supports {
            for (raw, cell, weight) in support.nodes(fluid) {
                let slot = &mut self.slots[nodes.index(raw)];
                let node = *slot.get_or_insert_with(|| {
                    self.cells.push(cell);
                    self.cells.len() - 1
                });
                self.entries.push(Entry { node, cell, weight });
            }
            self.ends.push(self.entries.len());
        }
        self.cells
            .par_iter()
            .with_min_len(64)
            .map(|&cell| {
                let (rho, j) = fluid.lattice_moments(cell);
                let f = fluid.force_lattice(cell);
                let m: [f64; 3] = core::array::from_fn(|a| j[a] + 0.5 * (body[a] + f[a]));
                [m[0], m[1], m[2], rho]
            })
            .collect_into_vec(&mut self.terms);
        let terms = &self.terms;
        let velocities = runs(&self.entries, &self.ends).map(|run| {
            let mut u = [0.0; 3];
            for entry in run {
                let [m0, m1, m2, rho] = terms[entry.node];
                for (a, m) in [m0, m1, m2].into_iter().enumerate() {
                    u[a] += entry.weight * m / rho;
                }
            }
            u.map(|v| units.velocity_to_si(v))
        });
        self.velocities.extend(velocities);
        self.sampled_step = Some(fluid.steps());
        Ok(&self.velocities)
    }

    /// Adds the forces [N] the points exert on the fluid (one per point of the last
    /// [`Self::sample`], on the same lattice step) to the fluid's force field.
    pub fn spread<R: Real>(
        &mut self,
        fluid: &mut Fluid<R>,
        forces: &[[f64; 3]],
    ) -> Result<(), LbmError> {
        if self.sampled_step != Some(fluid.steps()) || forces.len() != self.supports.len() {
            return Err(LbmError::InvalidParameter(format!(
                "point forces: {} forces for the {} points of a sample on this lattice step",
                forces.len(),
                self.supports.len()
            )));
        }
        self.sampled_step = None;
        let to_lattice = 1.0 / fluid.units().force_to_si(1.0);
        for (run, force) in runs(&self.entries, &self.ends).zip(forces) {
            for entry in run {
                fluid.add_force_lattice(entry.cell, force.map(|c| c * entry.weight * to_lattice));
            }
        }
        Ok(())
    }
}

/// Each point's run of `entries`, point after point (`ends`: where each run ends).
fn runs<'a>(entries: &'a [Entry], ends: &'a [usize]) -> impl Iterator<Item = &'a [Entry]> {
    let starts = core::iter::once(0).chain(ends.iter().copied());
    starts.zip(ends).map(|(start, &end)| &entries[start..end])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ibm::tests::uniform_box;

    /// A uniform stream is sampled exactly (partition of unity, also across a periodic face),
    /// and a spread force changes the fluid's momentum by exactly its impulse per step.
    #[test]
    fn samples_a_stream_and_spreads_the_impulse() {
        let u = [0.1, -0.03, 0.02];
        let mut fluid = uniform_box(u);
        let points = [[0.053, 0.047, 0.031], [0.001, 0.099, 0.079]];
        let mut forces = PointForces::default();
        for v in forces.sample(&fluid, &points).unwrap() {
            for a in 0..3 {
                assert!((v[a] - u[a]).abs() < 1e-12, "{v:?}");
            }
        }
        assert!(forces.spread(&mut fluid, &[[0.0; 3]]).is_err(), "count");
        let f = [[2e-3, 0.0, -1e-3], [0.0, 1e-3, 0.0]];
        let momentum = |fluid: &Fluid<f64>| -> [f64; 3] {
            let (units, size) = (*fluid.units(), fluid.size());
            let mut p = [0.0; 3];
            for z in 0..size[2] {
                for y in 0..size[1] {
                    for x in 0..size[0] {
                        let m = fluid.moments([x, y, z]);
                        for a in 0..3 {
                            p[a] += m.density * m.velocity[a] * units.dx.powi(3);
                        }
                    }
                }
            }
            p
        };
        let before = momentum(&fluid);
        forces.spread(&mut fluid, &f).unwrap();
        assert!(forces.spread(&mut fluid, &f).is_err(), "spread twice");
        let dt = fluid.units().dt;
        fluid.step().unwrap();
        let after = momentum(&fluid);
        for a in 0..3 {
            let impulse = (f[0][a] + f[1][a]) * dt;
            assert!(
                (after[a] - before[a] - impulse).abs() < 1e-9 * impulse.abs().max(1e-12) + 1e-15,
                "axis {a}: {} against {impulse}",
                after[a] - before[a]
            );
        }
    }
}
