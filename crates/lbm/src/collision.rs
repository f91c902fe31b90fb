//! Collision operators with Guo's forcing, written once for a SIMD register of cells.
//!
//! All operators are written in two-relaxation-time form: for each pair of opposite directions
//! `(i, ī)` the populations split into a symmetric part `g⁺ = (g_i + g_ī)/2` relaxed with `ω⁺`
//! (sets the viscosity, `ν = c_s² (1/ω⁺ - 1/2)`) and an antisymmetric part `g⁻` relaxed with
//! `ω⁻`. BGK (paper Eq. 10) is the case `ω⁻ = ω⁺`; TRT picks `ω⁻` from the "magic" number
//! `Λ = (1/ω⁺ - 1/2)(1/ω⁻ - 1/2)`, `Λ = 3/16` putting half-way bounce-back walls exactly
//! half-way for Poiseuille flow.
//!
//! Equilibrium (Eq. 12) in deviation form (`g = f - w`, `ρ = 1 + Σ g`):
//! `g_i^eq = w_i [(ρ - 1) + ρ (3 c_i·u + 4.5 (c_i·u)² - 1.5 u²)]`.
//!
//! Guo forcing (Eq. 13 corrected, Guo et al. 2002), `F` a force density:
//! `S_i = w_i [3 (c_i - u) + 9 (c_i·u) c_i]·F`, added as `(1 - ω⁺/2) S⁺ + (1 - ω⁻/2) S⁻`,
//! with the velocity `u = (Σ c_i f_i + F/2)/ρ` (Eq. 16).
//!
//! Smagorinsky LES: the strain rate is local in LBM, `Π^neq = Σ c_i c_i (g_i - g_i^eq)`, which
//! is `Σ c_i c_i g_i - (ρ - 1)/3 I - ρ u u` (the second moment of the D3Q19 equilibrium),
//! `Q = √(Π^neq : Π^neq)`, `|S| = 3 Q / (√2 ρ τ)` (Hou et al. 1996). The viscosity is the larger
//! of the molecular one and Smagorinsky's `(C_s Δx)² |S|`, not their sum: the eddy viscosity
//! stands for the dissipation of the scales the grid does not resolve, and where it is below
//! the molecular viscosity the grid resolves the flow down to its dissipative scales (a
//! laminar boundary layer at a validation case's τ ≈ 0.54 got a tenth of ν more with the sum,
//! +3.8 % on a sphere's drag), while at water's τ − 1/2 ≈ 1e-5 it is the sum to within 1e-5
//! in τ. So `τ = max(τ₀, τ_S)` where `τ_S = 1/2 + 3 (C_s Δx)² |S|` solves
//! `τ_S = (1/2 + √(1/4 + 18 √2 C_s² Q / ρ)) / 2`. The forcing's contribution to `Π^neq` is
//! neglected (it is second order in the force).

use pulp::Simd;

use crate::lattice::{W_EDGE, W_FACE};
use crate::{LbmError, Real};

/// The base collision operator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Operator {
    /// Single relaxation time (the paper's operator, Eq. 10).
    Bgk,
    /// Two relaxation times with the given magic number Λ (3/16 is the usual choice).
    Trt {
        /// Λ = (1/ω⁺ - 1/2)(1/ω⁻ - 1/2).
        magic: f64,
    },
}

/// Collision model: an operator and optionally the Smagorinsky subgrid model on top.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// The base operator.
    pub operator: Operator,
    /// Smagorinsky constant `C_s` (≈ 0.1-0.17), or `None` for no subgrid model.
    pub smagorinsky: Option<f64>,
}

impl Collision {
    /// Plain BGK.
    pub const BGK: Self = Self {
        operator: Operator::Bgk,
        smagorinsky: None,
    };
    /// TRT with Λ = 3/16.
    pub const TRT: Self = Self {
        operator: Operator::Trt { magic: 3.0 / 16.0 },
        smagorinsky: None,
    };

    /// BGK with the Smagorinsky model.
    pub const fn bgk_les(c_s: f64) -> Self {
        Self {
            operator: Operator::Bgk,
            smagorinsky: Some(c_s),
        }
    }

    /// TRT with the Smagorinsky model.
    pub fn trt_les(c_s: f64) -> Self {
        Self {
            operator: Operator::Trt { magic: 3.0 / 16.0 },
            smagorinsky: Some(c_s),
        }
    }

    /// A short name for reports, e.g. `"bgk"`, `"trt+les"`.
    pub fn name(&self) -> &'static str {
        match (self.operator, self.smagorinsky.is_some()) {
            (Operator::Bgk, false) => "bgk",
            (Operator::Bgk, true) => "bgk+les",
            (Operator::Trt { .. }, false) => "trt",
            (Operator::Trt { .. }, true) => "trt+les",
        }
    }

    /// The smallest relaxation time this model accepts.
    ///
    /// BGK is linearly unstable well before τ = 1/2 once the flow is under-resolved; TRT keeps
    /// the antisymmetric modes damped and goes closer; with the subgrid model the effective τ
    /// grows with the local strain, so any τ above 1/2 is admitted.
    pub fn min_tau(&self) -> f64 {
        match (self.operator, self.smagorinsky.is_some()) {
            (_, true) => 0.5 + 1e-9,
            (Operator::Bgk, false) => 0.505,
            (Operator::Trt { .. }, false) => 0.5005,
        }
    }

    /// Checks the model's own parameters and `tau` against [`Self::min_tau`].
    pub fn validate(&self, tau: f64) -> Result<(), LbmError> {
        if let Operator::Trt { magic } = self.operator {
            if !(magic > 0.0 && magic.is_finite()) {
                return Err(LbmError::InvalidParameter(format!(
                    "TRT magic number {magic} must be > 0"
                )));
            }
        }
        if let Some(c) = self.smagorinsky {
            if !(c > 0.0 && c < 1.0) {
                return Err(LbmError::InvalidParameter(format!(
                    "Smagorinsky constant {c} outside (0, 1)"
                )));
            }
        }
        if !(tau >= self.min_tau()) {
            return Err(LbmError::RelaxationTooClose {
                tau,
                min_tau: self.min_tau(),
                operator: self.name(),
            });
        }
        Ok(())
    }
}

/// Per-step constants of the kernel, in storage precision.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KernelParams<R> {
    pub omega_plus: R,
    pub omega_minus: R,
    pub tau0: R,
    /// `18 √2 C_s²`.
    pub les_coefficient: R,
    /// 90 % of the largest `Π^neq : Π^neq / ρ²` at which `τ_S ≤ τ₀`: below it [`collide`]
    /// takes `τ = τ₀` without the square roots.
    pub les_quiet: R,
    /// `1/τ₀` and TRT's `ω⁻` at `τ₀`, in storage precision as the kernel computes them.
    pub les_quiet_omega: [R; 2],
    /// Λ of TRT (used with LES, where ω⁻ follows the local τ).
    pub magic: R,
    /// Largest admitted `u²` (Mach limit).
    pub u2_limit: R,
}

impl<R: Real> KernelParams<R> {
    pub(crate) fn new(collision: &Collision, tau: f64, mach_limit: f64) -> Self {
        let omega_plus = 1.0 / tau;
        let (omega_minus, magic) = match collision.operator {
            Operator::Bgk => (omega_plus, 0.0),
            Operator::Trt { magic } => (1.0 / (magic / (tau - 0.5) + 0.5), magic),
        };
        let c = collision.smagorinsky.unwrap_or(0.0);
        let les_coefficient = 18.0 * core::f64::consts::SQRT_2 * c * c;
        // τ_S ≤ τ₀ ⇔ C' √(Π^neq : Π^neq) / ρ ≤ 4 τ₀ (τ₀ - 1/2) with C' = 18 √2 C_s² (module
        // docs). Near the bound the rounded τ_S is off by a few units in the last place of 1/2
        // (in f32 at the plant's τ₀ = 0.500024, about 0.5 % of τ₀ - 1/2); 90 % of the bound on
        // Π^neq : Π^neq (95 % on the norm) keeps it clear of τ₀, so that the shortcut gives
        // the formula's result bit for bit (the quiet-shortcut test). At half the bound the
        // plant's lattice step at Δx = 0.025 m took 5-7 % longer.
        let bound = 4.0 * tau * (tau - 0.5) / les_coefficient.max(f64::MIN_POSITIVE);
        let (tau0, half) = (R::of(tau), R::of(0.5));
        Self {
            omega_plus: R::of(omega_plus),
            omega_minus: R::of(omega_minus),
            tau0,
            les_coefficient: R::of(les_coefficient),
            les_quiet: R::of(0.9 * bound * bound),
            les_quiet_omega: [
                R::ONE / tau0,
                R::ONE / (R::of(magic) / (tau0 - half) + half),
            ],
            magic: R::of(magic),
            u2_limit: R::of(mach_limit * mach_limit / 3.0),
        }
    }
}

/// Weights of the nine opposite pairs `(2k+1, 2k+2)`.
const PAIR_W: [f64; 9] = [
    W_FACE, W_FACE, W_FACE, W_EDGE, W_EDGE, W_EDGE, W_EDGE, W_EDGE, W_EDGE,
];

/// One SIMD register of cells: every operation is lane-wise, so a run of cells is computed
/// with packed instructions of the dispatched instruction set `S` and no shuffles.
#[derive(Clone, Copy)]
pub(crate) struct Lanes<R: Real, S: Simd> {
    simd: S,
    v: R::Simd<S>,
}

impl<R: Real, S: Simd> Lanes<R, S> {
    #[inline(always)]
    pub(crate) fn splat(simd: S, x: R) -> Self {
        Self {
            simd,
            v: R::simd_splat(simd, x),
        }
    }
    /// The [`Real::simd_lanes`] values of `from`.
    #[inline(always)]
    pub(crate) fn load(simd: S, from: &[R]) -> Self {
        Self {
            simd,
            v: R::simd_load(simd, from),
        }
    }
    /// The first `from.len()` lanes from `from` (fewer than a register), the rest zero.
    #[inline(always)]
    pub(crate) fn load_partial(simd: S, from: &[R]) -> Self {
        Self {
            simd,
            v: R::simd_load_partial(simd, from),
        }
    }
    #[inline(always)]
    pub(crate) fn store(self, to: &mut [R]) {
        R::simd_store(self.simd, to, self.v);
    }
    #[inline(always)]
    pub(crate) fn store_partial(self, to: &mut [R]) {
        R::simd_store_partial(self.simd, to, self.v);
    }
    /// `self · b + c`, one rounding where the CPU has FMA.
    #[inline(always)]
    pub(crate) fn mul_add(self, b: Self, c: Self) -> Self {
        self.with(R::simd_mul_add(self.simd, self.v, b.v, c.v))
    }
    #[inline(always)]
    pub(crate) fn max(self, o: Self) -> Self {
        self.with(R::simd_max(self.simd, self.v, o.v))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.with(R::simd_sqrt(self.simd, self.v))
    }
    /// The largest lane.
    #[inline(always)]
    pub(crate) fn reduce_max(self) -> R {
        R::simd_reduce_max(self.simd, self.v)
    }
    #[inline(always)]
    fn with(self, v: R::Simd<S>) -> Self {
        Self { simd: self.simd, v }
    }
    #[inline(always)]
    fn constant(self, x: R) -> Self {
        Self::splat(self.simd, x)
    }
}

macro_rules! lane_op {
    ($trait:ident, $method:ident, $simd:ident) => {
        impl<R: Real, S: Simd> core::ops::$trait for Lanes<R, S> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                self.with(R::$simd(self.simd, self.v, o.v))
            }
        }
        impl<R: Real, S: Simd> core::ops::$trait<R> for Lanes<R, S> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: R) -> Self {
                self.with(R::$simd(self.simd, self.v, R::simd_splat(self.simd, o)))
            }
        }
    };
}
lane_op!(Add, add, simd_add);
lane_op!(Sub, sub, simd_sub);
lane_op!(Mul, mul, simd_mul);
lane_op!(Div, div, simd_div);

/// The nine opposite pairs' values of an expression in `p`, written out: `array::from_fn`'s
/// closure is not always inlined where the kernel is instantiated in another crate, and its
/// SIMD operations then become calls (the TRT+LES plant step ran 6x slower).
#[rustfmt::skip]
macro_rules! per_pair {
    (|$p:ident| $e:expr) => {[
        { let $p = 0; $e }, { let $p = 1; $e }, { let $p = 2; $e },
        { let $p = 3; $e }, { let $p = 4; $e }, { let $p = 5; $e },
        { let $p = 6; $e }, { let $p = 7; $e }, { let $p = 8; $e },
    ]};
}

/// Collides one register of cells in place (post-streaming → post-collision populations,
/// deviation form).
///
/// `force` holds the force density per cell when `FORCED`. `TRT` selects the antisymmetric
/// rate from Λ when the LES changes τ locally; `LES` switches the subgrid model on.
/// Returns 1 in the lanes of cells with a NaN, a non-positive density or a velocity above the
/// Mach limit, 0 elsewhere: no branch, every step a packed instruction.
#[inline(always)]
pub(crate) fn collide<R: Real, S: Simd, const TRT: bool, const LES: bool, const FORCED: bool>(
    f: &mut [Lanes<R, S>; 19],
    force: &[Lanes<R, S>; 3],
    k: &KernelParams<R>,
) -> Lanes<R, S> {
    let half = R::of(0.5);
    let one = f[0].constant(R::ONE);
    let three = R::of(3.0);
    // pair sums and differences: density, momentum and the (anti)symmetric parts
    let sum: [Lanes<R, S>; 9] = per_pair!(|p| f[2 * p + 1] + f[2 * p + 2]);
    let d: [Lanes<R, S>; 9] = per_pair!(|p| f[2 * p + 1] - f[2 * p + 2]);
    let rho_dev = f[0]
        + (((sum[0] + sum[1]) + (sum[2] + sum[3])) + ((sum[4] + sum[5]) + (sum[6] + sum[7])))
        + sum[8];
    let rho = rho_dev + one;
    let jx = (d[0] + d[3]) + (d[4] + d[5]) + d[6];
    let jy = (d[1] + d[3]) - (d[4] - d[7]) + d[8];
    let jz = (d[2] + d[5]) - (d[6] - d[7]) - d[8];
    let inv_rho = one / rho;
    let [fx, fy, fz] = *force;
    // ρu = j + F/2 (Eq. 16)
    let rho_u = if FORCED {
        [
            fx.mul_add(f[0].constant(half), jx),
            fy.mul_add(f[0].constant(half), jy),
            fz.mul_add(f[0].constant(half), jz),
        ]
    } else {
        [jx, jy, jz]
    };
    let (ux, uy, uz) = (rho_u[0] * inv_rho, rho_u[1] * inv_rho, rho_u[2] * inv_rho);
    let u2 = ux.mul_add(ux, uy.mul_add(uy, uz * uz));
    let outside = Lanes {
        simd: one.simd,
        v: R::simd_outside(one.simd, rho.v, u2.v, R::simd_splat(one.simd, k.u2_limit)),
    };

    let cu = [
        ux,
        uy,
        uz,
        ux + uy,
        ux - uy,
        ux + uz,
        ux - uz,
        uy + uz,
        uy - uz,
    ];
    // geq_{2p+1} = sym_p + asym_p, geq_{2p+2} = sym_p - asym_p
    let base = (rho * u2).mul_add(one.constant(R::of(-1.5)), rho_dev);
    let rho45 = rho * R::of(4.5);
    // sym_p · scale = w_p (base + 4.5 ρ (c_p·u)²) · scale
    let sym = |p: usize, scale: Lanes<R, S>| {
        let w = R::of(PAIR_W[p]);
        ((rho45 * scale * w) * cu[p]).mul_add(cu[p], base * scale * w)
    };
    let (omega_plus, omega_minus) = if LES {
        // -Π^neq = Σ c c g^eq - Σ c c g with the D3Q19 equilibrium's second moment
        // Σ c c g^eq = (ρ - 1)/3 I + ρ u u (the sign drops out of Π^neq : Π^neq)
        let [jx, jy, jz] = rho_u;
        let third = rho_dev * R::of(1.0 / 3.0);
        // the pair sums of the edges in the xy, xz and yz planes
        let (exy, exz, eyz) = (sum[3] + sum[4], sum[5] + sum[6], sum[7] + sum[8]);
        let pxx = jx.mul_add(ux, third - (sum[0] + exy + exz));
        let pyy = jy.mul_add(uy, third - (sum[1] + exy + eyz));
        let pzz = jz.mul_add(uz, third - (sum[2] + exz + eyz));
        let pxy = jx.mul_add(uy, sum[4] - sum[3]);
        let pxz = jx.mul_add(uz, sum[6] - sum[5]);
        let pyz = jy.mul_add(uz, sum[8] - sum[7]);
        let off = pxy.mul_add(pxy, pxz.mul_add(pxz, pyz * pyz));
        let pp = pxx.mul_add(pxx, pyy.mul_add(pyy, pzz.mul_add(pzz, off + off)));
        // where the eddy viscosity is below the molecular one in every lane by a margin (most
        // of a quiet far field), τ = τ₀ without the two square roots and the division
        let quiet = (rho * rho).mul_add(one.constant(-k.les_quiet), pp);
        if quiet.reduce_max() < R::ZERO {
            let [op, om] = k.les_quiet_omega;
            (one.constant(op), one.constant(if TRT { om } else { op }))
        } else {
            let q = (pp.sqrt() * inv_rho)
                .mul_add(one.constant(k.les_coefficient), one.constant(R::of(0.25)));
            let tau = ((q.sqrt() + half) * half).max(one.constant(k.tau0));
            let op = one / tau;
            let om = if TRT {
                one / (one.constant(k.magic) / (tau - half) + half)
            } else {
                op
            };
            (op, om)
        }
    } else {
        (one.constant(k.omega_plus), one.constant(k.omega_minus))
    };

    // With a = (Σ + Δ)/2, b = (Σ - Δ)/2 for the pair sum Σ and difference Δ:
    // a* = a - ω⁺ (Σ/2 - sym) - ω⁻ (Δ/2 - asym) (+ sources) = P + M and b* = P - M with
    // P = (1 - ω⁺)/2 Σ + ω⁺ sym and M = (1 - ω⁻)/2 Δ + ω⁻ asym.
    let (keep_plus, keep_minus) = ((one - omega_plus) * half, (one - omega_minus) * half);
    // ω⁻ asym_p = 3 ω⁻ ρ w_p c_p·u
    let rho3_minus = rho * omega_minus * three;
    let mut plus = [one; 9];
    let mut pair = |p: usize, sym_term: Lanes<R, S>, asym_term: Lanes<R, S>| {
        plus[p] = sum[p].mul_add(keep_plus, sym_term);
        let minus = d[p].mul_add(keep_minus, asym_term);
        f[2 * p + 1] = plus[p] + minus;
        f[2 * p + 2] = plus[p] - minus;
    };
    if FORCED {
        let src_plus = one - omega_plus * half;
        let src_minus = one - omega_minus * half;
        let uf = ux.mul_add(fx, uy.mul_add(fy, uz * fz));
        let cf = [
            fx,
            fy,
            fz,
            fx + fy,
            fx - fy,
            fx + fz,
            fx - fz,
            fy + fz,
            fy - fz,
        ];
        for p in 0..9 {
            let w = R::of(PAIR_W[p]);
            let s_sym = (cu[p] * cf[p] * R::of(9.0) - uf * three) * w;
            let s_asym = cf[p] * (three * w);
            let sym_term = src_plus.mul_add(s_sym, sym(p, omega_plus));
            let asym_term = (rho3_minus * w).mul_add(cu[p], src_minus * s_asym);
            pair(p, sym_term, asym_term);
        }
    } else {
        for p in 0..9 {
            let w = R::of(PAIR_W[p]);
            pair(p, sym(p, omega_plus), (rho3_minus * w) * cu[p]);
        }
    }
    // The collision conserves mass, so the rest population closes the balance,
    // f*_0 = (ρ - 1) - 2 Σ P: equal to f_0 - ω⁺ (f_0 - f_0^eq) - (1 - ω⁺/2) 3 w_0 u·F, but with no
    // bias from the rounded weights (whose sum is not exactly 1 in f32), which made f32 lose
    // mass slowly in proportion to u².
    let sum_plus = ((plus[0] + plus[1]) + (plus[2] + plus[3]))
        + ((plus[4] + plus[5]) + (plus[6] + plus[7]))
        + plus[8];
    f[0] = sum_plus.mul_add(one.constant(R::of(-2.0)), rho_dev);
    outside
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::{C, W as WQ};

    fn moments(g: &[[f64; 1]; 19]) -> (f64, [f64; 3]) {
        let rho = 1.0 + g.iter().map(|x| x[0]).sum::<f64>();
        let mut j = [0.0; 3];
        for q in 0..19 {
            for a in 0..3 {
                j[a] += f64::from(C[q][a]) * g[q][0];
            }
        }
        (rho, j)
    }

    /// [`collide`] on one cell (pulp's scalar instruction set): whether it is flagged.
    fn collide_one<const TRT: bool, const LES: bool, const FORCED: bool>(
        g: &mut [[f64; 1]; 19],
        force: &[[f64; 1]; 3],
        k: &KernelParams<f64>,
    ) -> bool {
        let simd = pulp::Scalar::new();
        let mut cell = g.map(|v| Lanes::splat(simd, v[0]));
        let force = force.map(|v| Lanes::splat(simd, v[0]));
        let outside = collide::<f64, _, TRT, LES, FORCED>(&mut cell, &force, k);
        *g = cell.map(|v| [v.reduce_max()]);
        outside.reduce_max() > 0.0
    }

    fn sample() -> [[f64; 1]; 19] {
        core::array::from_fn(|q| [WQ[q] * (0.02 * ((q * 7 % 5) as f64 - 2.0)) + 0.001 * q as f64])
    }

    fn check_conservation<const TRT: bool, const LES: bool>(collision: Collision) {
        let k = KernelParams::<f64>::new(&collision, 0.6, 1.0);
        let force = [[1e-3], [-2e-3], [5e-4]];
        let mut g = sample();
        let (rho0, j0) = moments(&g);
        let bad = collide_one::<TRT, LES, true>(&mut g, &force, &k);
        assert!(!bad);
        let (rho1, j1) = moments(&g);
        assert!((rho1 - rho0).abs() < 1e-14, "mass not conserved");
        for a in 0..3 {
            // Guo: momentum changes by exactly the force
            assert!(
                (j1[a] - j0[a] - force[a][0]).abs() < 1e-14,
                "momentum {a}: {} vs {}",
                j1[a] - j0[a],
                force[a][0]
            );
        }
    }

    #[test]
    fn operators_conserve_mass_and_add_the_force_to_momentum() {
        check_conservation::<false, false>(Collision::BGK);
        check_conservation::<true, false>(Collision::TRT);
        check_conservation::<false, true>(Collision::bgk_les(0.16));
        check_conservation::<true, true>(Collision::trt_les(0.16));
    }

    #[test]
    fn equilibrium_is_a_fixed_point_of_bgk() {
        let (rho, u) = (1.02, [0.05, -0.03, 0.02]);
        let mut g: [[f64; 1]; 19] = core::array::from_fn(|q| {
            let cu: f64 = (0..3).map(|a| f64::from(C[q][a]) * u[a]).sum();
            let u2: f64 = u.iter().map(|x| x * x).sum();
            [WQ[q] * ((rho - 1.0) + rho * (3.0 * cu + 4.5 * cu * cu - 1.5 * u2))]
        });
        let before = g;
        let k = KernelParams::<f64>::new(&Collision::BGK, 0.8, 1.0);
        collide_one::<false, false, false>(&mut g, &[[0.0]; 3], &k);
        for q in 0..19 {
            assert!((g[q][0] - before[q][0]).abs() < 1e-15);
        }
    }

    #[test]
    fn divergence_flags_nan_and_mach() {
        let k = KernelParams::<f64>::new(&Collision::BGK, 0.8, 0.3);
        let mut g = sample();
        g[3][0] = f64::NAN;
        assert!(collide_one::<false, false, false>(&mut g, &[[0.0]; 3], &k));
        let mut fast = sample();
        fast[1][0] += 0.3; // u_x ≈ 0.3 > 0.3 c_s
        assert!(collide_one::<false, false, false>(
            &mut fast,
            &[[0.0]; 3],
            &k
        ));
    }

    /// Runs [`collide`] with the instruction set the kernel dispatches to.
    struct CollideCell<'a, R: Real, const TRT: bool> {
        g: [R; 19],
        k: &'a KernelParams<R>,
    }

    impl<R: Real, const TRT: bool> pulp::WithSimd for CollideCell<'_, R, TRT> {
        type Output = [R; 19];
        fn with_simd<S: Simd>(self, simd: S) -> [R; 19] {
            let mut cell = self.g.map(|v| Lanes::splat(simd, v));
            let force = [Lanes::splat(simd, R::ZERO); 3];
            collide::<R, S, TRT, true, false>(&mut cell, &force, self.k);
            cell.map(|v| v.reduce_max())
        }
    }

    /// Below the quiet threshold [`collide`] takes τ = τ₀ without the square roots; up to
    /// and past it that gives the formula's result bit for bit (the formula alone runs with
    /// a threshold of zero), in f32 and f64, BGK and TRT, for τ₀ from the plant's
    /// near-inviscid 0.500024 up, with the dispatched and the scalar instruction sets.
    #[test]
    fn the_quiet_shortcut_equals_the_formula_up_to_its_threshold() {
        fn check<R: Real, const TRT: bool>(collision: Collision) {
            for tau in [0.500024, 0.5004, 0.52, 0.6, 0.9] {
                let k = KernelParams::<R>::new(&collision, tau, 1.0);
                let formula = KernelParams {
                    les_quiet: R::ZERO,
                    ..k
                };
                let (rho, u) = (1.01, [0.04, -0.03, 0.01]);
                // an xy shear, Π^neq_xy = ε / 2, so Π^neq : Π^neq / ρ² = ε² / 2ρ², swept from
                // 1 % to 120 % of the threshold
                let threshold = k.les_quiet.to_f64();
                for step in 1..=240 {
                    let ratio = (0.01 * 1.02_f64.powi(step - 1)).min(1.2);
                    let eps = rho * (2.0 * ratio * threshold).sqrt();
                    let g: [R; 19] = core::array::from_fn(|q| {
                        let c = C[q].map(f64::from);
                        let cu = c[0] * u[0] + c[1] * u[1] + c[2] * u[2];
                        let u2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
                        let eq = (rho - 1.0) + rho * (3.0 * cu + 4.5 * cu * cu - 1.5 * u2);
                        R::of(WQ[q] * eq + eps * WQ[q] * c[0] * c[1] * 4.5)
                    });
                    let arch = pulp::Arch::new();
                    let fast = arch.dispatch(CollideCell::<R, TRT> { g, k: &k });
                    let slow = arch.dispatch(CollideCell::<R, TRT> { g, k: &formula });
                    let bits = |v: [R; 19]| v.map(|x| x.to_f64().to_bits());
                    assert_eq!(
                        bits(fast),
                        bits(slow),
                        "tau {tau}, {ratio:.3} of the threshold"
                    );
                    let scalar = pulp::Scalar::new();
                    let fast =
                        pulp::WithSimd::with_simd(CollideCell::<R, TRT> { g, k: &k }, scalar);
                    let slow =
                        pulp::WithSimd::with_simd(CollideCell::<R, TRT> { g, k: &formula }, scalar);
                    assert_eq!(bits(fast), bits(slow), "scalar, tau {tau}, {ratio:.3}");
                }
            }
        }
        check::<f32, false>(Collision::bgk_les(0.16));
        check::<f32, true>(Collision::trt_les(0.16));
        check::<f64, false>(Collision::bgk_les(0.16));
        check::<f64, true>(Collision::trt_les(0.16));
    }

    #[test]
    fn too_small_tau_is_refused_with_a_clear_error() {
        let err = Collision::BGK.validate(0.5001).unwrap_err();
        assert!(matches!(err, LbmError::RelaxationTooClose { .. }));
        assert!(err.to_string().contains("too close to 0.5"));
        assert!(Collision::bgk_les(0.16).validate(0.5001).is_ok());
    }
}
