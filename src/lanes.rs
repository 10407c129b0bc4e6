//! Lane-generic real numbers: the only module that names `wide`.
//!
//! The model and the integrator are written once over [`Real`] and
//! instantiated for plain `f64` (one lane: the test oracle and the path for odd
//! cases) and for a `wide` vector ([`Wide`]: `f64x8` where AVX-512 is enabled
//! at compile time, `f64x4` otherwise). Branches become masks: comparisons
//! return a [`Real::Mask`] and [`Real::select`] picks per lane.
//!
//! `mul_add` is fused exactly when the target has FMA, for the scalar type as
//! for the vectors, so the two paths round alike where they can; `sin_cos`,
//! `ln` and `exp` are `std`'s for `f64` and `wide`'s polynomials for vectors,
//! so the scalar path is an independent oracle within a stated tolerance.

use std::ops::{Add, AddAssign, BitAnd, BitOr, Div, Mul, MulAssign, Neg, Not, Sub, SubAssign};

/// A per-lane boolean: the result of a lane-wise comparison.
pub trait Mask:
    Copy + Send + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    /// True when at least one lane is set.
    fn any(self) -> bool;
    /// True when every lane is set.
    fn all(self) -> bool;
    /// Bit `i` set when lane `i` is set.
    fn bits(self) -> u32;
}

/// The operations the integrator and the models need, lane by lane.
pub trait Real:
    Copy
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + 'static
{
    /// Lane-wise boolean.
    type Mask: Mask;
    /// Number of lanes.
    const LANES: usize;

    /// All lanes equal to `v`.
    fn splat(v: f64) -> Self;
    /// Value of lane `i`.
    fn lane(self, i: usize) -> f64;
    /// A copy with lane `i` replaced by `v`.
    fn with_lane(self, i: usize, v: f64) -> Self;
    /// Build from a per-lane function.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// `self * a + b`, fused where the target has FMA.
    fn mul_add(self, a: Self, b: Self) -> Self;
    fn abs(self) -> Self;
    fn min(self, o: Self) -> Self;
    fn max(self, o: Self) -> Self;
    fn sqrt(self) -> Self;
    fn ln(self) -> Self;
    fn exp(self) -> Self;
    /// `(sin, cos)`; reduce the argument to one period before calling.
    fn sin_cos(self) -> (Self, Self);
    /// `(sin, cos)` of an argument of size at most π/4, as [`Real::sin_cos`]
    /// computes it there but without the reduction and the quadrant: 17
    /// of its operations instead of about 60 (a Verner step's stages
    /// rotate one phase by it).
    fn sin_cos_small(self) -> (Self, Self);
    fn gt(self, o: Self) -> Self::Mask;
    fn ge(self, o: Self) -> Self::Mask;
    fn lt(self, o: Self) -> Self::Mask;
    fn le(self, o: Self) -> Self::Mask;
    /// Lanes equal to `o`'s (false where either is NaN).
    fn same(self, o: Self) -> Self::Mask;
    /// Finite (neither infinite nor NaN) lanes.
    fn finite(self) -> Self::Mask;
    /// Per lane: `m ? a : b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// A mask with lane `i` set to `v` and the others from `m`.
    fn mask_with(m: Self::Mask, i: usize, v: bool) -> Self::Mask {
        let one = Self::select(m, Self::splat(1.0), Self::splat(0.0));
        Self::splat(0.5).lt(one.with_lane(i, if v { 1.0 } else { 0.0 }))
    }
    /// All lanes false.
    fn none() -> Self::Mask {
        Self::splat(1.0).lt(Self::splat(0.0))
    }
}

impl Mask for bool {
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
    #[inline(always)]
    fn bits(self) -> u32 {
        self as u32
    }
}

impl Real for f64 {
    type Mask = bool;
    const LANES: usize = 1;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn lane(self, _i: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn with_lane(self, _i: usize, v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        #[cfg(target_feature = "fma")]
        {
            f64::mul_add(self, a, b)
        }
        #[cfg(not(target_feature = "fma"))]
        {
            self * a + b
        }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn sin_cos_small(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn same(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m { a } else { b }
    }
}

/// `x` reduced by a whole number of turns to [−π, π], for any finite `x`
/// below 2⁵¹ in size: Cody–Waite reduction by 2π without division or
/// branches, the same arithmetic in every lane type. Angles that grow
/// without bound (a rotating pendulum) go through this before
/// [`Real::sin_cos`].
#[inline(always)]
pub fn reduce_angle<R: Real>(x: R) -> R {
    use std::f64::consts::TAU;
    // 1.5·2⁵²: adding and subtracting it rounds to the nearest integer.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    // 2π − TAU, the part the f64 constant cannot hold.
    const TAU_LO: f64 = 2.449_293_598_294_706_4e-16;
    let n = (x * R::splat(1.0 / TAU) + R::splat(ROUND)) - R::splat(ROUND);
    let r = (-n).mul_add(R::splat(TAU), x);
    (-n).mul_add(R::splat(TAU_LO), r)
}

/// `sin x` for any finite `x` below 2⁵¹ in size, without division or
/// branches: Cody–Waite reduction by 2π to [−π, π], the fold
/// sin r = sin(±π − r) to [−π/2, π/2], then the odd Taylor polynomial to
/// x²³ (truncation below 1e-20). The same arithmetic in every lane type, so
/// the scalar path agrees with the vectors bitwise; within 2 ulp of `std`'s
/// `sin` on the reduced argument.
#[inline(always)]
pub fn sin_any<R: Real>(x: R) -> R {
    use std::f64::consts::{FRAC_PI_2, PI};
    // π − PI, the part the f64 constant cannot hold.
    const PI_LO: f64 = 1.224_646_799_147_353_2e-16;
    // (−1)ᵏ/(2k + 1)! for k = 11 down to 1.
    const C: [f64; 11] = [
        -3.868170170630684e-23,
        1.9572941063391263e-20,
        -8.22063524662433e-18,
        2.8114572543455206e-15,
        -7.647163731819816e-13,
        1.6059043836821613e-10,
        -2.505210838544172e-08,
        2.7557319223985893e-06,
        -0.0001984126984126984,
        0.008333333333333333,
        -0.16666666666666666,
    ];
    let r = reduce_angle(x);
    let hi = (R::splat(PI) - r) + R::splat(PI_LO);
    let lo = (R::splat(-PI) - r) - R::splat(PI_LO);
    let r = R::select(
        r.gt(R::splat(FRAC_PI_2)),
        hi,
        R::select(r.lt(R::splat(-FRAC_PI_2)), lo, r),
    );
    let r2 = r * r;
    let mut p = R::splat(C[0]);
    for &c in &C[1..] {
        p = p.mul_add(r2, R::splat(c));
    }
    (p * r2).mul_add(r, r)
}

/// `wide`'s `sin_cos` (Agner Fog's polynomials on Cephes' constants) with
/// the quadrant kept in floating point. `wide` converts the quadrant to an
/// integer vector, which without AVX-512DQ is four scalar conversions per
/// call: one sin_cos per right-hand-side evaluation made that 5 % of a scan.
/// Every finite argument below 2⁵³ in size gets `wide`'s result bit for bit,
/// a non-finite one NaN (`tests::sin_cos_is_wides_bit_for_bit`); `wide`'s
/// branch for arguments beyond 2⁵⁵ is left out (7 % of a Verner run's
/// instructions; callers reduce their arguments). With `small` true it is
/// the polynomials alone, for arguments in [−π/4, π/4], where the reduction
/// does nothing (`tests::sin_cos_small_is_sin_cos_there`).
macro_rules! wide_sin_cos {
    ($t:ident, $x:expr) => {
        wide_sin_cos!($t, $x, false)
    };
    ($t:ident, $x:expr, $small:literal) => {{
        use wide::$t as W;
        // Cephes' constants as published (and as `wide` writes them).
        #[allow(clippy::excessive_precision)]
        const SIN: [f64; 6] = [
            -1.66666666666666307295E-1,
            8.33333333332211858878E-3,
            -1.98412698295895385996E-4,
            2.75573136213857245213E-6,
            -2.50507477628578072866E-8,
            1.58962301576546568060E-10,
        ];
        #[allow(clippy::excessive_precision)]
        const COS: [f64; 6] = [
            4.16666666666665929218E-2,
            -1.38888888888730564116E-3,
            2.48015872888517045348E-5,
            -2.75573141792967388112E-7,
            2.08757008419747316778E-9,
            -1.13585365213876817300E-11,
        ];
        // π/2 in three parts (Cody–Waite).
        #[allow(clippy::excessive_precision)]
        const DP: [f64; 3] = [
            7.853981554508209228515625E-1 * 2.,
            7.94662735614792836714E-9 * 2.,
            3.06161699786838294307E-17 * 2.,
        ];
        // c0 + c1 z + … + c5 z⁵, in `wide`'s order of operations.
        let poly = |z: W, c: [f64; 6]| {
            let k = W::splat;
            let z2 = z * z;
            let z4 = z2 * z2;
            k(c[3]).mul_add(z, k(c[2])).mul_add(
                z2,
                k(c[5])
                    .mul_add(z, k(c[4]))
                    .mul_add(z4, k(c[1]).mul_add(z, k(c[0]))),
            )
        };
        let v: W = $x;
        // The kernel on [−π/4, π/4]: sin and cos of the reduced argument.
        let kernel = |x: W| {
            let x2 = x * x;
            let s = (x * x2).mul_add(poly(x2, SIN), x);
            let c = (x2 * x2).mul_add(poly(x2, COS), x2.mul_neg_add(W::splat(0.5), W::splat(1.0)));
            (s, c)
        };
        if $small {
            kernel(v)
        } else {
            let xa = v.abs();
            let y = (xa * W::splat(2.0 / std::f64::consts::PI)).round_ties_even();
            let x = y.mul_neg_add(
                W::splat(DP[2]),
                y.mul_neg_add(W::splat(DP[1]), y.mul_neg_add(W::splat(DP[0]), xa)),
            );
            let (s, c) = kernel(x);
            // The quadrant y mod 4, exact while y < 2⁵³.
            let q = y - W::splat(4.0) * (y * W::splat(0.25)).floor();
            let (q1, q2, q3) = (
                q.simd_eq(W::splat(1.0)),
                q.simd_eq(W::splat(2.0)),
                q.simd_eq(W::splat(3.0)),
            );
            let swap = q1 | q3;
            let sign = W::splat(-0.0);
            let sin = swap.select(c, s) ^ (((q2 | q3) & sign) ^ (v & sign));
            let cos = swap.select(s, c) ^ ((q1 | q2) & sign);
            // A non-finite argument is NaN through the reduction already.
            (sin, cos)
        }
    }};
}

macro_rules! wide_real {
    ($t:ident, $n:expr) => {
        impl Mask for wide::$t {
            #[inline(always)]
            fn any(self) -> bool {
                wide::$t::any(self)
            }
            #[inline(always)]
            fn all(self) -> bool {
                wide::$t::all(self)
            }
            #[inline(always)]
            fn bits(self) -> u32 {
                self.to_bitmask()
            }
        }

        impl Real for wide::$t {
            type Mask = wide::$t;
            const LANES: usize = $n;

            #[inline(always)]
            fn splat(v: f64) -> Self {
                wide::$t::splat(v)
            }
            #[inline(always)]
            fn lane(self, i: usize) -> f64 {
                self.to_array()[i]
            }
            #[inline(always)]
            fn with_lane(self, i: usize, v: f64) -> Self {
                let mut a = self.to_array();
                a[i] = v;
                wide::$t::new(a)
            }
            #[inline(always)]
            fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
                wide::$t::new(std::array::from_fn(f))
            }
            #[inline(always)]
            fn mul_add(self, a: Self, b: Self) -> Self {
                wide::$t::mul_add(self, a, b)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                wide::$t::abs(self)
            }
            #[inline(always)]
            fn min(self, o: Self) -> Self {
                wide::$t::min(self, o)
            }
            #[inline(always)]
            fn max(self, o: Self) -> Self {
                wide::$t::max(self, o)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                wide::$t::sqrt(self)
            }
            #[inline(always)]
            fn ln(self) -> Self {
                wide::$t::ln(self)
            }
            #[inline(always)]
            fn exp(self) -> Self {
                wide::$t::exp(self)
            }
            #[inline(always)]
            fn sin_cos(self) -> (Self, Self) {
                wide_sin_cos!($t, self)
            }
            #[inline(always)]
            fn sin_cos_small(self) -> (Self, Self) {
                wide_sin_cos!($t, self, true)
            }
            #[inline(always)]
            fn gt(self, o: Self) -> Self {
                self.simd_gt(o)
            }
            #[inline(always)]
            fn ge(self, o: Self) -> Self {
                self.simd_ge(o)
            }
            #[inline(always)]
            fn lt(self, o: Self) -> Self {
                self.simd_lt(o)
            }
            #[inline(always)]
            fn le(self, o: Self) -> Self {
                self.simd_le(o)
            }
            #[inline(always)]
            fn same(self, o: Self) -> Self {
                self.simd_eq(o)
            }
            #[inline(always)]
            fn finite(self) -> Self {
                self.is_finite()
            }
            #[inline(always)]
            fn select(m: Self, a: Self, b: Self) -> Self {
                opaque::$t(m.select(a, b))
            }
        }
    };
}

/// Lane vectors passed through an empty `asm` block, which the compiler
/// cannot see into: what [`Real::select`] returns on AVX2.
///
/// LLVM 22 turns `state = select(mask, new, state)`, the way a batch keeps
/// each lane's state where its step was not taken, into a masked store
/// (`vmaskmovpd`). AMD's Zen cores execute that store slowly and cannot
/// forward it to the load of the same state in the next step; the
/// stepper's state updates cost 9–12 % of a loose run's CPU time
/// (docs/PERFORMANCE.md, section 21). From the block's output register the
/// select stays a blend and the store a plain one; the values are the same
/// bit for bit. AVX-512 builds are left as they were: their masked stores
/// use mask registers, and no AVX-512 host was at hand to measure them.
#[cfg(all(
    target_arch = "x86_64",
    target_feature = "avx",
    not(target_feature = "avx512f")
))]
#[allow(unsafe_code)]
mod opaque {
    use core::arch::{asm, x86_64::__m256d};
    use core::mem::transmute;

    /// The barrier. With its own `target_feature`, code of this crate
    /// inlined into one built without AVX (rustdoc's doctests) calls it
    /// instead of failing to find a `ymm` register; here it is inlined.
    #[target_feature(enable = "avx")]
    #[inline]
    fn keep(mut r: __m256d) -> __m256d {
        // SAFETY: the empty template reads and writes this register only.
        unsafe {
            asm!("/* {0} */", inout(ymm_reg) r, options(pure, nomem, nostack, preserves_flags))
        };
        r
    }

    #[inline(always)]
    pub(super) fn f64x4(x: wide::f64x4) -> wide::f64x4 {
        // SAFETY: `f64x4` is an `__m256d` here (same size, every bit
        // pattern valid both ways); `keep` needs AVX, which this build has.
        unsafe { transmute::<__m256d, wide::f64x4>(keep(transmute::<wide::f64x4, __m256d>(x))) }
    }

    #[inline(always)]
    pub(super) fn f64x8(x: wide::f64x8) -> wide::f64x8 {
        // SAFETY: without AVX-512 an `f64x8` is two `__m256d` (as above).
        unsafe {
            let [a, b] = transmute::<wide::f64x8, [__m256d; 2]>(x);
            transmute::<[__m256d; 2], wide::f64x8>([keep(a), keep(b)])
        }
    }
}

/// Elsewhere the vectors pass unchanged.
#[cfg(not(all(
    target_arch = "x86_64",
    target_feature = "avx",
    not(target_feature = "avx512f")
)))]
mod opaque {
    #[inline(always)]
    pub(super) fn f64x4(x: wide::f64x4) -> wide::f64x4 {
        x
    }

    #[inline(always)]
    pub(super) fn f64x8(x: wide::f64x8) -> wide::f64x8 {
        x
    }
}

wide_real!(f64x4, 4);
wide_real!(f64x8, 8);

/// The lane type of this build: eight lanes where AVX-512 is enabled at
/// compile time, four otherwise.
#[cfg(target_feature = "avx512f")]
pub type Wide = wide::f64x8;
/// The lane type of this build: eight lanes where AVX-512 is enabled at
/// compile time, four otherwise.
#[cfg(not(target_feature = "avx512f"))]
pub type Wide = wide::f64x4;

/// Lane count of [`Wide`], for reports and file metadata.
pub const WIDTH: usize = <Wide as Real>::LANES;

/// The instruction set this build's code was compiled for, for file
/// metadata (`gearscan.kernel`): `x86-64-v4` with AVX-512 (the image
/// `scripts/build_release.sh` embeds), `x86-64-v3` with AVX2 and FMA (the
/// default build), `x86-64` for older x86 targets, else the architecture.
pub const KERNEL: &str = if cfg!(target_feature = "avx512f") {
    "x86-64-v4"
} else if cfg!(all(target_feature = "avx2", target_feature = "fma")) {
    "x86-64-v3"
} else if cfg!(target_arch = "x86_64") {
    "x86-64"
} else {
    std::env::consts::ARCH
};

/// The narrower vector, so tests can check that results do not depend on width.
pub type Wide4 = wide::f64x4;
/// The wider vector (two `f64x4` halves without AVX-512).
pub type Wide8 = wide::f64x8;

#[cfg(test)]
mod tests {
    use super::*;

    fn check<R: Real>() {
        let xs = R::from_fn(|i| -3.0 + 0.7 * i as f64);
        for i in 0..R::LANES {
            let x = xs.lane(i);
            let (s, c) = xs.sin_cos();
            assert!((s.lane(i) - x.sin()).abs() < 1e-15);
            assert!((c.lane(i) - x.cos()).abs() < 1e-15);
            assert!((xs.abs().exp().ln().lane(i) - x.abs()).abs() < 1e-14);
            let m = xs.gt(R::splat(0.0));
            assert_eq!(m.bits() >> i & 1 == 1, x > 0.0);
            let sel = R::select(m, R::splat(1.0), R::splat(2.0));
            assert_eq!(sel.lane(i), if x > 0.0 { 1.0 } else { 2.0 });
            let m2 = R::mask_with(R::none(), i, true);
            assert_eq!(m2.bits(), 1 << i);
        }
        assert!(!R::none().any());
        let bad = R::splat(1.0).with_lane(0, f64::NAN);
        assert_eq!((!bad.finite()).bits(), 1);
    }

    /// Arguments of every quadrant and sign, tiny to huge, and the special values.
    fn sin_cos_args() -> Vec<f64> {
        let mut v = vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e-300,
            1e300,
        ];
        let mut x = 1e-9_f64;
        while x < 1e16 {
            for k in 0..8 {
                let a = x * (1.0 + 0.37 * k as f64);
                v.extend([a, -a]);
            }
            x *= 1.7;
        }
        for k in -400..=400 {
            // Multiples of π/4 and their neighbours: the quadrant boundaries.
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            v.extend([a, a.next_up(), a.next_down()]);
        }
        v
    }

    #[test]
    fn sin_cos_is_wides_bit_for_bit() {
        let args = sin_cos_args();
        for w in args.chunks(8) {
            let w8 = Wide8::from_fn(|i| w[i % w.len()]);
            let w4 = Wide4::from_fn(|i| w[i % w.len()]);
            let (ours, theirs) = (Real::sin_cos(w8), wide::f64x8::sin_cos(w8));
            let (ours4, theirs4) = (Real::sin_cos(w4), wide::f64x4::sin_cos(w4));
            for i in 0..8 {
                let x = w8.lane(i);
                if !x.is_finite() {
                    // NaN either way, if not with `wide`'s bits.
                    for r in [ours.0, ours.1, theirs.0, theirs.1] {
                        assert!(r.lane(i).is_nan(), "sin_cos({x})");
                    }
                    if i < 4 {
                        assert!(ours4.0.lane(i).is_nan() && ours4.1.lane(i).is_nan());
                    }
                    continue;
                }
                if x.abs() >= 2f64.powi(53) {
                    continue;
                }
                let b = |r: Wide8| r.lane(i).to_bits();
                assert_eq!(b(ours.0), b(theirs.0), "sin {x:e}");
                assert_eq!(b(ours.1), b(theirs.1), "cos {x:e}");
                if i < 4 {
                    let b4 = |r: Wide4| r.lane(i).to_bits();
                    assert_eq!(b4(ours4.0), b4(theirs4.0), "sin {x:e}");
                    assert_eq!(b4(ours4.1), b4(theirs4.1), "cos {x:e}");
                }
            }
        }
    }

    #[test]
    fn sin_cos_small_is_sin_cos_there() {
        // The stage phases' offsets: every argument in [−π/4, π/4].
        let q = std::f64::consts::FRAC_PI_4;
        let mut args: Vec<f64> = sin_cos_args()
            .into_iter()
            .filter(|x| x.abs() <= q)
            .collect();
        args.extend((0..=4000).map(|k| q * (k as f64 / 2000.0 - 1.0)));
        args.extend([q, -q, q.next_down(), 0.0, -0.0]);
        for w in args.chunks(8) {
            let w8 = Wide8::from_fn(|i| w[i % w.len()]);
            let w4 = Wide4::from_fn(|i| w[i % w.len()]);
            let (small, full) = (w8.sin_cos_small(), w8.sin_cos());
            let (small4, full4) = (w4.sin_cos_small(), w4.sin_cos());
            // Bit for bit, but for the sign of sin(−0) (+0 here).
            let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a == 0.0 && b == 0.0);
            for i in 0..8 {
                let x = w8.lane(i);
                assert!(same(small.0.lane(i), full.0.lane(i)), "sin {x:e}");
                assert!(same(small.1.lane(i), full.1.lane(i)), "cos {x:e}");
                if i < 4 {
                    assert!(same(small4.0.lane(i), full4.0.lane(i)), "sin {x:e}");
                    assert!(same(small4.1.lane(i), full4.1.lane(i)), "cos {x:e}");
                }
            }
        }
    }

    #[test]
    fn lane_ops_match_scalar() {
        check::<f64>();
        check::<Wide4>();
        check::<Wide8>();
    }
}
