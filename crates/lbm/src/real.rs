//! Storage precision of the populations: `f32` or `f64`.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

use pulp::Simd;

/// A floating-point type the populations can be stored in.
///
/// The kernel computes in the storage type, so that it vectorises at the full lane width; the
/// populations are stored as deviations from the rest weights (`f_i - w_i`), which keeps `f32`
/// accurate to about `1e-7` of the density instead of `1e-7` of the populations' sum.
///
/// The `simd_*` items are the kernel's explicit SIMD: a register of this type for the
/// instruction set `S` of [`pulp`], and the few operations the collision needs on it.
pub trait Real:
    bytemuck::Pod
    + Send
    + Sync
    + Default
    + Debug
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + 'static
{
    /// Zero.
    const ZERO: Self;
    /// One.
    const ONE: Self;
    /// Name in reports: `"f32"` or `"f64"`.
    const NAME: &'static str;
    /// Converts from `f64` (rounding for `f32`).
    fn of(x: f64) -> Self;
    /// Converts to `f64`.
    fn to_f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;

    /// A SIMD register of `S` holding [`Self::simd_lanes`] values.
    type Simd<S: Simd>: Copy;
    /// Values per register of `S`.
    fn simd_lanes<S: Simd>() -> usize;
    /// Every lane `x`.
    fn simd_splat<S: Simd>(simd: S, x: Self) -> Self::Simd<S>;
    /// Loads exactly [`Self::simd_lanes`] values.
    fn simd_load<S: Simd>(simd: S, from: &[Self]) -> Self::Simd<S>;
    /// Loads fewer values than lanes, the rest zero.
    fn simd_load_partial<S: Simd>(simd: S, from: &[Self]) -> Self::Simd<S>;
    /// Stores exactly [`Self::simd_lanes`] values.
    fn simd_store<S: Simd>(simd: S, to: &mut [Self], v: Self::Simd<S>);
    /// Stores the first `to.len()` (fewer than lanes) values.
    fn simd_store_partial<S: Simd>(simd: S, to: &mut [Self], v: Self::Simd<S>);
    /// `a + b`.
    fn simd_add<S: Simd>(simd: S, a: Self::Simd<S>, b: Self::Simd<S>) -> Self::Simd<S>;
    /// `a - b`.
    fn simd_sub<S: Simd>(simd: S, a: Self::Simd<S>, b: Self::Simd<S>) -> Self::Simd<S>;
    /// `a · b`.
    fn simd_mul<S: Simd>(simd: S, a: Self::Simd<S>, b: Self::Simd<S>) -> Self::Simd<S>;
    /// `a / b`.
    fn simd_div<S: Simd>(simd: S, a: Self::Simd<S>, b: Self::Simd<S>) -> Self::Simd<S>;
    /// `a · b + c`, fused where the instruction set has FMA (AVX2+FMA, AVX-512), two
    /// operations on the SSE2 baseline (never a software `fma`).
    fn simd_mul_add<S: Simd>(
        simd: S,
        a: Self::Simd<S>,
        b: Self::Simd<S>,
        c: Self::Simd<S>,
    ) -> Self::Simd<S>;
    /// Lane-wise maximum.
    fn simd_max<S: Simd>(simd: S, a: Self::Simd<S>, b: Self::Simd<S>) -> Self::Simd<S>;
    /// Lane-wise square root.
    fn simd_sqrt<S: Simd>(simd: S, a: Self::Simd<S>) -> Self::Simd<S>;
    /// 0 in the lanes where `a > 0` and `b ≤ limit`, 1 elsewhere (also for NaN).
    fn simd_outside<S: Simd>(
        simd: S,
        a: Self::Simd<S>,
        b: Self::Simd<S>,
        limit: Self::Simd<S>,
    ) -> Self::Simd<S>;
    /// The largest lane.
    fn simd_reduce_max<S: Simd>(simd: S, a: Self::Simd<S>) -> Self;
}

/// The SIMD items of [`Real`] for one type, from pulp's methods of that type.
macro_rules! simd_real {
    ($vector:ident, $lanes:ident, $splat:ident, $as_simd:ident, $as_mut_simd:ident,
     $partial_load:ident, $partial_store:ident, $mul_add:ident, $sqrt:ident, $and_mask:ident,
     $greater:ident, $less_equal:ident, $select:ident, $reduce_max:ident,
     $($name:ident = $pulp:ident),* $(,)?) => {
        type Simd<S: Simd> = S::$vector;
        #[inline(always)]
        fn simd_lanes<S: Simd>() -> usize {
            S::$lanes
        }
        #[inline(always)]
        fn simd_splat<S: Simd>(simd: S, x: Self) -> Self::Simd<S> {
            simd.$splat(x)
        }
        #[inline(always)]
        fn simd_load<S: Simd>(_simd: S, from: &[Self]) -> Self::Simd<S> {
            S::$as_simd(from).0[0]
        }
        #[inline(always)]
        fn simd_load_partial<S: Simd>(simd: S, from: &[Self]) -> Self::Simd<S> {
            simd.$partial_load(from)
        }
        #[inline(always)]
        fn simd_store<S: Simd>(_simd: S, to: &mut [Self], v: Self::Simd<S>) {
            S::$as_mut_simd(to).0[0] = v;
        }
        #[inline(always)]
        fn simd_store_partial<S: Simd>(simd: S, to: &mut [Self], v: Self::Simd<S>) {
            simd.$partial_store(to, v)
        }
        #[inline(always)]
        fn simd_mul_add<S: Simd>(
            simd: S,
            a: Self::Simd<S>,
            b: Self::Simd<S>,
            c: Self::Simd<S>,
        ) -> Self::Simd<S> {
            simd.$mul_add(a, b, c)
        }
        #[inline(always)]
        fn simd_sqrt<S: Simd>(simd: S, a: Self::Simd<S>) -> Self::Simd<S> {
            simd.$sqrt(a)
        }
        #[inline(always)]
        fn simd_outside<S: Simd>(
            simd: S,
            a: Self::Simd<S>,
            b: Self::Simd<S>,
            limit: Self::Simd<S>,
        ) -> Self::Simd<S> {
            let zero = simd.$splat(0.0);
            let inside = simd.$and_mask(simd.$greater(a, zero), simd.$less_equal(b, limit));
            simd.$select(inside, zero, simd.$splat(1.0))
        }
        #[inline(always)]
        fn simd_reduce_max<S: Simd>(simd: S, a: Self::Simd<S>) -> Self {
            simd.$reduce_max(a)
        }
        $(
            #[inline(always)]
            fn $name<S: Simd>(simd: S, a: Self::Simd<S>, b: Self::Simd<S>) -> Self::Simd<S> {
                simd.$pulp(a, b)
            }
        )*
    };
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    simd_real!(
        f32s,
        F32_LANES,
        splat_f32s,
        as_simd_f32s,
        as_mut_simd_f32s,
        partial_load_f32s,
        partial_store_f32s,
        mul_add_e_f32s,
        sqrt_f32s,
        and_m32s,
        greater_than_f32s,
        less_than_or_equal_f32s,
        select_f32s,
        reduce_max_f32s,
        simd_add = add_f32s,
        simd_sub = sub_f32s,
        simd_mul = mul_f32s,
        simd_div = div_f32s,
        simd_max = max_f32s,
    );
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const NAME: &'static str = "f64";
    #[inline(always)]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    simd_real!(
        f64s,
        F64_LANES,
        splat_f64s,
        as_simd_f64s,
        as_mut_simd_f64s,
        partial_load_f64s,
        partial_store_f64s,
        mul_add_e_f64s,
        sqrt_f64s,
        and_m64s,
        greater_than_f64s,
        less_than_or_equal_f64s,
        select_f64s,
        reduce_max_f64s,
        simd_add = add_f64s,
        simd_sub = sub_f64s,
        simd_mul = mul_f64s,
        simd_div = div_f64s,
        simd_max = max_f64s,
    );
}
