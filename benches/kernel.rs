//! Kernel benchmark: how close the DP5 lane kernel of the gear model comes to
//! the CPU's FMA peak, and which lane width / interleaving is fastest.
//!
//! Prints one table (no criterion: the point is ratios measured in the same
//! run on a noisy shared machine):
//!
//! 1. **FMA peak probe**: `K` independent `mul_add` chains per lane type, on
//!    one thread and on all threads (FMA = 2 flops).
//! 2. **Flop count** of one attempted DP5 step and of one right-hand-side
//!    evaluation, counted by running the same generic code over [`Count`], a
//!    [`Real`] that tallies every operation (see [`Count`] for what is counted
//!    and how `sin_cos`, `ln`, `exp` are charged).
//! 3. **Kernel throughput**: DP5 lane-steps/s and chained RHS evaluations/s
//!    of [`Sim`] (a replica of `run.rs`'s `Batch::step` for the 8-component
//!    Lyapunov state) for `f64`, `f64x4`, `f64x8` and interleaved variants:
//!    [`Group`] (`G` vectors advanced in lockstep, op by op, as one wider
//!    lane type) and [`Alt`] (`G` independent batches stepped one after the
//!    other in the same loop), on 1 and 2 threads, with GFLOP/s and % of the
//!    measured peak.
//! 4. **Engine**: lane-steps/s of the real `run::collect` on a small grid, to
//!    check that the replica is representative.
//!
//! `cargo bench --bench kernel` (about a minute), `cargo bench --bench kernel
//! -- --quick` (a few seconds, for CI smoke), `cargo bench --bench kernel --
//! --profile f64x8 10` (only that kernel for 10 s on one thread, for
//! `perf record -e cpu-clock`; names as in the table, e.g.
//! `"f64x8 x2 alternate"`).
//!
//! Times are per-thread CPU time (`CLOCK_THREAD_CPUTIME_ID`), so other
//! processes on a shared machine cost cache state but not time slices.
//!
//! Measured 2026-12-13 on the 2-core AVX-512 VM (Xeon, 3.3 GHz under load):
//! FMA peak 106 GFLOP/s per core (210 on two); one attempted DP5 step is
//! ≈ 1130 flops per lane (≈ 1150 vector ops); `f64x8` runs at 27.5 % of the
//! FMA peak, two `f64x8` batches stepped alternately at 33 % (1.2×; three
//! or four batches: no further gain), lockstep groups gain nothing
//! (probably register pressure; not verified), `f64x4` is 0.72× and `f64`
//! 0.15× of `f64x8`.

use std::f64::consts::PI;
use std::hint::black_box;
use std::ops::{Add, AddAssign, BitAnd, BitOr, Div, Mul, MulAssign, Neg, Not, Sub, SubAssign};
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::time::Instant;

use gearscan::engine::batch::{Chain, Periods, Settings, collect};
use gearscan::engine::oscillator::{Eval, Oscillator};
use gearscan::engine::recorder::{Jet, Recorder};
use gearscan::engine::tableau::{dp5_step, error_norm, next_step};
use gearscan::lanes::{Mask, Real, Wide4, Wide8};
use gearscan::models::gear::{Form, Gear, GearLanes, Params, Ste};

/// The integrated state of `run.rs` with Lyapunov exponents on:
/// `[y, y′, δy₁, δy₁′, δy₂, δy₂′, Q₁, Q₂]`.
const N: usize = 8;

// ---------------------------------------------------------------------------
// FMA peak probe
// ---------------------------------------------------------------------------

/// `iters` rounds of `K` independent FMA chains `acc = acc·a + b`: with
/// `K ≥ latency × FMA ports` (4 × 2 on AVX-512 cores) this is bound by FMA
/// throughput, not latency. Returns the sum so nothing is optimised away.
#[inline(never)]
fn fma_chains<R: Real, const K: usize>(iters: u64, a: R, b: R) -> R {
    let mut acc: [R; K] = std::array::from_fn(|i| R::splat(1.0 + 1e-3 * i as f64));
    for _ in 0..iters {
        for x in acc.iter_mut() {
            *x = x.mul_add(a, b);
        }
    }
    acc.iter().fold(R::splat(0.0), |s, &x| s + x)
}

/// GFLOP/s of [`fma_chains`] on `threads` threads (each its own chains).
fn fma_peak<R: Real, const K: usize>(iters: u64, threads: usize) -> f64 {
    let secs = on_threads(threads, || {
        let (a, b) = (black_box(R::splat(0.999_999_9)), black_box(R::splat(1e-7)));
        black_box(fma_chains::<R, K>(iters / 10, a, b));
        let t = Clock::start();
        black_box(fma_chains::<R, K>(iters, a, b));
        t.secs()
    });
    (threads as u64 * iters * K as u64 * R::LANES as u64 * 2) as f64 / secs / 1e9
}

/// Run `f` on `threads` threads at once; the slowest thread's result (time).
fn on_threads(threads: usize, f: impl Fn() -> f64 + Sync) -> f64 {
    std::thread::scope(|s| {
        let hs: Vec<_> = (0..threads).map(|_| s.spawn(&f)).collect();
        hs.into_iter()
            .map(|h| h.join().expect("bench thread"))
            .fold(0.0, f64::max)
    })
}

/// Seconds on the POSIX clock `id` (`clock_gettime`), `None` where unavailable.
#[cfg(target_os = "linux")]
fn cpu_clock(id: i32) -> Option<f64> {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
    }
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec of the C layout on 64-bit Linux.
    let rc = unsafe { clock_gettime(id, &mut ts) };
    (rc == 0).then_some(ts.sec as f64 + ts.nsec as f64 * 1e-9)
}

/// No CPU clocks here: wall time is used.
#[cfg(not(target_os = "linux"))]
fn cpu_clock(_id: i32) -> Option<f64> {
    None
}

/// Seconds this thread has run on a CPU (`CLOCK_THREAD_CPUTIME_ID`, ns
/// resolution), so that time slices lost to other processes on a shared
/// machine do not count.
fn thread_cpu() -> Option<f64> {
    cpu_clock(3)
}

/// CPU seconds of the whole process, all threads (`CLOCK_PROCESS_CPUTIME_ID`).
fn process_cpu() -> Option<f64> {
    cpu_clock(2)
}

/// A stopwatch on the thread's CPU time, or on the wall clock without it
/// (or with `KERNEL_WALL` set).
struct Clock(Option<f64>, Instant);

impl Clock {
    fn start() -> Self {
        let cpu = if std::env::var_os("KERNEL_WALL").is_some() {
            None
        } else {
            thread_cpu()
        };
        Clock(cpu, Instant::now())
    }
    fn secs(&self) -> f64 {
        match (self.0, thread_cpu()) {
            (Some(a), Some(b)) => b - a,
            _ => self.1.elapsed().as_secs_f64(),
        }
    }
}

// ---------------------------------------------------------------------------
// Counting lane type
// ---------------------------------------------------------------------------

/// Operation classes tallied by [`Count`].
#[derive(Clone, Copy)]
enum Op {
    /// Additions and subtractions.
    Add,
    Mul,
    /// Fused multiply-adds (2 flops each).
    Fma,
    Div,
    Sqrt,
    /// Vector operations that are no flops but occupy the same ports:
    /// negation, abs, min, max, comparisons, selects, mask logic, rounding,
    /// integer bit tricks inside `sin_cos`/`ln`/`exp`.
    Other,
    /// Calls of `sin_cos`, `ln`, `exp` (their insides are in the classes above).
    SinCos,
    Ln,
    Exp,
}
const OPS: usize = 9;

/// Tallies of [`Count`] (one vector operation counts once, whatever its width).
static TALLY: [AtomicU64; OPS] = [const { AtomicU64::new(0) }; OPS];

#[inline(always)]
fn tick(op: Op, n: u64) {
    TALLY[op as usize].fetch_add(n, Relaxed);
}

/// Operations inside one call of `wide`'s `f64x4`/`f64x8` `sin_cos` (1.7.1,
/// Agner Fog's VCL algorithm), counted from its source on the path without
/// overflow, as `[add, mul, fma, div, sqrt, other]`: `|x|·2/π` (1 mul),
/// rounding and conversion to an integer quadrant (2 other), Cody–Waite
/// reduction in three FMAs, `x²` (1 mul), two degree-5 polynomials in `x²`
/// by Estrin's scheme sharing `x⁴`, `x⁸` (2 mul, 10 FMA), the final
/// `x + x³·p(x²)` and `1 − x²/2 + x⁴·q(x²)` (1 mul, 3 FMA): 5 mul + 16 FMA =
/// 37 flops; quadrant swap, sign fixes, overflow and NaN handling ≈ 22 other
/// (integer and/cmp/shift/xor, selects). The `f64` path calls libm's `sin` and
/// `cos` instead; it is charged the same nominal count.
const SIN_COS_OPS: [u64; 6] = [0, 5, 16, 0, 0, 22];
/// Operations inside `wide`'s `ln` on the path without special values:
/// exponent/mantissa split, a degree-5/degree-5 rational approximation by
/// Estrin's scheme with one division, and the `ln 2` recombination:
/// 6 add + 4 mul + 12 FMA + 1 div = 35 flops, ≈ 12 other.
const LN_OPS: [u64; 6] = [6, 4, 12, 1, 0, 12];
/// Operations inside `wide`'s `exp` on the path without over/underflow:
/// `x·log₂e` rounded, two-term Cody–Waite reduction (2 FMA), a degree-13
/// Taylor polynomial by Estrin's scheme (3 mul, 12 FMA), two `2ⁿ` scalings:
/// 4 add + 6 mul + 14 FMA = 38 flops, ≈ 22 other (range masks and selects).
const EXP_OPS: [u64; 6] = [4, 6, 14, 0, 0, 22];

fn tick_table(t: &[u64; 6]) {
    for (k, &n) in t.iter().enumerate() {
        TALLY[k].fetch_add(n, Relaxed);
    }
}

/// A snapshot of the tallies, per vector of `lanes` lanes.
#[derive(Clone, Copy, Debug, Default)]
struct Counts {
    n: [f64; OPS],
}

impl Counts {
    fn take() -> Self {
        let mut n = [0.0; OPS];
        for (k, a) in TALLY.iter().enumerate() {
            n[k] = a.swap(0, Relaxed) as f64;
        }
        Counts { n }
    }
    fn scale(self, s: f64) -> Self {
        Counts {
            n: self.n.map(|x| x * s),
        }
    }
    /// Flops: FMA = 2, add/mul/div/sqrt = 1, others 0.
    fn flops(&self) -> f64 {
        self.n[0] + self.n[1] + 2.0 * self.n[2] + self.n[3] + self.n[4]
    }
    /// Vector instructions on the FP/vector ports (all classes but calls).
    fn vector_ops(&self) -> f64 {
        self.n[..6].iter().sum()
    }
}

/// A [`Real`] that forwards to `R` and tallies every operation once per
/// vector operation (multiply by `R::LANES` for per-lane flops).
///
/// What is counted is the source as written. The disassembly of the `f64x8`
/// kernel executes the same operations: the model's `e = e₀ + osc` and
/// `e′ = −ω·Σ`, unused by the relative form, are still computed because the
/// form is a run-time field tested after them; `wide`'s NaN-aware `min`/`max`
/// compile to three instructions (`vcmpunordpd`, `vminpd`, masked move), so
/// they count 3 `Other`; negation is one `vxorpd`.
#[derive(Clone, Copy, Debug)]
struct Count<R>(R);

/// Mask of [`Count`]; mask logic counts as `Other`.
#[derive(Clone, Copy, Debug)]
struct CountMask<M>(M);

impl<M: Mask> BitAnd for CountMask<M> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        tick(Op::Other, 1);
        CountMask(self.0 & o.0)
    }
}
impl<M: Mask> BitOr for CountMask<M> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        tick(Op::Other, 1);
        CountMask(self.0 | o.0)
    }
}
impl<M: Mask> Not for CountMask<M> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        tick(Op::Other, 1);
        CountMask(!self.0)
    }
}
impl<M: Mask> Mask for CountMask<M> {
    fn any(self) -> bool {
        self.0.any()
    }
    fn bits(self) -> u32 {
        self.0.bits()
    }
}

macro_rules! count_binop {
    ($tr:ident, $f:ident, $op:expr) => {
        impl<R: Real> $tr for Count<R> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                tick($op, 1);
                Count(self.0.$f(o.0))
            }
        }
    };
    ($tr:ident, $f:ident, $atr:ident, $af:ident, $op:expr) => {
        count_binop!($tr, $f, $op);
        impl<R: Real> $atr for Count<R> {
            #[inline(always)]
            fn $af(&mut self, o: Self) {
                tick($op, 1);
                self.0.$af(o.0)
            }
        }
    };
}
count_binop!(Add, add, AddAssign, add_assign, Op::Add);
count_binop!(Sub, sub, SubAssign, sub_assign, Op::Add);
count_binop!(Mul, mul, MulAssign, mul_assign, Op::Mul);
count_binop!(Div, div, Op::Div);

impl<R: Real> Neg for Count<R> {
    type Output = Self;
    fn neg(self) -> Self {
        tick(Op::Other, 1);
        Count(-self.0)
    }
}

impl<R: Real> Real for Count<R> {
    type Mask = CountMask<R::Mask>;
    const LANES: usize = R::LANES;
    fn splat(v: f64) -> Self {
        Count(R::splat(v))
    }
    fn lane(self, i: usize) -> f64 {
        self.0.lane(i)
    }
    fn with_lane(self, i: usize, v: f64) -> Self {
        Count(self.0.with_lane(i, v))
    }
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Count(R::from_fn(f))
    }
    fn mul_add(self, a: Self, b: Self) -> Self {
        tick(Op::Fma, 1);
        Count(self.0.mul_add(a.0, b.0))
    }
    fn abs(self) -> Self {
        tick(Op::Other, 1);
        Count(self.0.abs())
    }
    fn min(self, o: Self) -> Self {
        tick(Op::Other, 3);
        Count(self.0.min(o.0))
    }
    fn max(self, o: Self) -> Self {
        tick(Op::Other, 3);
        Count(self.0.max(o.0))
    }
    fn sqrt(self) -> Self {
        tick(Op::Sqrt, 1);
        Count(self.0.sqrt())
    }
    fn ln(self) -> Self {
        tick(Op::Ln, 1);
        tick_table(&LN_OPS);
        Count(self.0.ln())
    }
    fn exp(self) -> Self {
        tick(Op::Exp, 1);
        tick_table(&EXP_OPS);
        Count(self.0.exp())
    }
    fn sin_cos(self) -> (Self, Self) {
        tick(Op::SinCos, 1);
        tick_table(&SIN_COS_OPS);
        let (s, c) = self.0.sin_cos();
        (Count(s), Count(c))
    }
    fn gt(self, o: Self) -> Self::Mask {
        tick(Op::Other, 1);
        CountMask(self.0.gt(o.0))
    }
    fn ge(self, o: Self) -> Self::Mask {
        tick(Op::Other, 1);
        CountMask(self.0.ge(o.0))
    }
    fn lt(self, o: Self) -> Self::Mask {
        tick(Op::Other, 1);
        CountMask(self.0.lt(o.0))
    }
    fn le(self, o: Self) -> Self::Mask {
        tick(Op::Other, 1);
        CountMask(self.0.le(o.0))
    }
    fn finite(self) -> Self::Mask {
        // Shift, and, compare.
        tick(Op::Other, 3);
        CountMask(self.0.finite())
    }
    fn select(m: Self::Mask, a: Self, b: Self) -> Self {
        tick(Op::Other, 1);
        Count(R::select(m.0, a.0, b.0))
    }
}

// ---------------------------------------------------------------------------
// Interleaved lane type
// ---------------------------------------------------------------------------

/// `G` independent lane vectors of `R` advanced in lockstep: every operation
/// is issued on all `G` vectors back to back, so the `G` dependency chains
/// interleave instruction by instruction (a software `f64x(8G)`).
#[derive(Clone, Copy, Debug)]
struct Group<R, const G: usize>([R; G]);

/// Mask of [`Group`].
#[derive(Clone, Copy, Debug)]
struct GroupMask<M, const G: usize>([M; G]);

impl<M: Mask, const G: usize> BitAnd for GroupMask<M, G> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        GroupMask(std::array::from_fn(|g| self.0[g] & o.0[g]))
    }
}
impl<M: Mask, const G: usize> BitOr for GroupMask<M, G> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        GroupMask(std::array::from_fn(|g| self.0[g] | o.0[g]))
    }
}
impl<M: Mask, const G: usize> Not for GroupMask<M, G> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        GroupMask(self.0.map(|m| !m))
    }
}

impl<M: Mask, const G: usize> Mask for GroupMask<M, G> {
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().fold(false, |a, m| a | m.any())
    }
    /// Vector `g`'s bits at `g·32/G` (a mask does not know its lane count, so
    /// the packing is sparse; the bench tests lanes with [`lane_set`]).
    fn bits(self) -> u32 {
        let stride = 32 / G;
        self.0
            .iter()
            .enumerate()
            .fold(0, |b, (g, m)| b | m.bits() << (g * stride))
    }
}

macro_rules! group_binop {
    ($tr:ident, $f:ident, $atr:ident, $af:ident) => {
        impl<R: Real, const G: usize> $tr for Group<R, G> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                Group(std::array::from_fn(|g| self.0[g].$f(o.0[g])))
            }
        }
        impl<R: Real, const G: usize> $atr for Group<R, G> {
            #[inline(always)]
            fn $af(&mut self, o: Self) {
                for g in 0..G {
                    self.0[g].$af(o.0[g]);
                }
            }
        }
    };
}
group_binop!(Add, add, AddAssign, add_assign);
group_binop!(Sub, sub, SubAssign, sub_assign);
group_binop!(Mul, mul, MulAssign, mul_assign);

impl<R: Real, const G: usize> Div for Group<R, G> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        Group(std::array::from_fn(|g| self.0[g] / o.0[g]))
    }
}
impl<R: Real, const G: usize> Neg for Group<R, G> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map1(|x| -x)
    }
}

impl<R: Real, const G: usize> Group<R, G> {
    /// `f` on each vector. A plain loop: `array::map` with a large `f` (`ln`,
    /// `exp`, `sin_cos`) is not inlined and would send every value through
    /// memory and a call.
    #[inline(always)]
    fn map1(self, f: impl Fn(R) -> R) -> Self {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = f(*x);
        }
        Group(r)
    }
    #[inline(always)]
    fn cmp(self, o: Self, f: impl Fn(R, R) -> R::Mask) -> GroupMask<R::Mask, G> {
        GroupMask(std::array::from_fn(|g| f(self.0[g], o.0[g])))
    }
}

impl<R: Real, const G: usize> Real for Group<R, G> {
    type Mask = GroupMask<R::Mask, G>;
    const LANES: usize = G * R::LANES;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Group([R::splat(v); G])
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i / R::LANES].lane(i % R::LANES)
    }
    #[inline(always)]
    fn with_lane(mut self, i: usize, v: f64) -> Self {
        let g = i / R::LANES;
        self.0[g] = self.0[g].with_lane(i % R::LANES, v);
        self
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        Group(std::array::from_fn(|g| R::from_fn(|i| f(g * R::LANES + i))))
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        Group(std::array::from_fn(|g| self.0[g].mul_add(a.0[g], b.0[g])))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map1(R::abs)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Group(std::array::from_fn(|g| self.0[g].min(o.0[g])))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Group(std::array::from_fn(|g| self.0[g].max(o.0[g])))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map1(R::sqrt)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        self.map1(R::ln)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        self.map1(R::exp)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (mut s, mut c) = (self.0, self.0);
        for g in 0..G {
            (s[g], c[g]) = self.0[g].sin_cos();
        }
        (Group(s), Group(c))
    }
    #[inline(always)]
    fn gt(self, o: Self) -> Self::Mask {
        self.cmp(o, R::gt)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> Self::Mask {
        self.cmp(o, R::ge)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Self::Mask {
        self.cmp(o, R::lt)
    }
    #[inline(always)]
    fn le(self, o: Self) -> Self::Mask {
        self.cmp(o, R::le)
    }
    #[inline(always)]
    fn finite(self) -> Self::Mask {
        GroupMask(std::array::from_fn(|g| self.0[g].finite()))
    }
    #[inline(always)]
    fn select(m: Self::Mask, a: Self, b: Self) -> Self {
        Group(std::array::from_fn(|g| R::select(m.0[g], a.0[g], b.0[g])))
    }
    fn mask_with(m: Self::Mask, i: usize, v: bool) -> Self::Mask {
        let mut m = m;
        let g = i / R::LANES;
        m.0[g] = R::mask_with(m.0[g], i % R::LANES, v);
        m
    }
}

/// Whether lane `i` of mask `m` is set (any lane type; for rare events).
fn lane_set<R: Real>(m: R::Mask, i: usize) -> bool {
    R::select(m, R::splat(1.0), R::splat(0.0)).lane(i) > 0.5
}

// ---------------------------------------------------------------------------
// The kernel: a replica of run.rs's Batch::step
// ---------------------------------------------------------------------------

/// The right-hand side of the 8-component state, as `run.rs` forms it.
#[inline(always)]
fn rhs<R: Real>(g: &Gear, l: &GearLanes<R>, shift: R, t: R, s: &[R; N]) -> ([R; N], Eval<R>) {
    let e = g.eval(l, t, s[0], s[1]);
    let dx = e.x - shift;
    let d = [
        s[1],
        e.acc,
        s[3],
        e.dacc_dy.mul_add(s[2], e.dacc_dv * s[3]),
        s[5],
        e.dacc_dy.mul_add(s[4], e.dacc_dv * s[5]),
        dx,
        dx * dx,
    ];
    (d, e)
}

/// ω of lane `i`: a golden-ratio sequence over [0.6, 1] (the default scan's
/// range), so every lane width samples the same spread of dynamics.
fn lane_omega(i: usize) -> f64 {
    0.6 + 0.4 * (0.5 + 0.618_033_988_749_895 * i as f64).fract()
}

/// One batch of `R::LANES` cases of the `paper-light` gear (relative form,
/// sine STE, Lyapunov state, rtol = atol = 1e-8), always recording, stepped
/// exactly like `run.rs`'s `Batch::step`; landings at τ = T/2 wrap to −T/2,
/// landings at τ = 0 orthonormalise the tangents and re-evaluate the
/// derivative (as `run.rs`), cases never end.
struct Sim<R: Real> {
    g: Gear,
    l: GearLanes<R>,
    y: [R; N],
    k1: [R; N],
    jet: Jet<R>,
    tau: R,
    tau_end: R,
    h: R,
    half_t: R,
    h_max: R,
    h_min: R,
    limit: R,
    shift: R,
    active: R::Mask,
    rec: R::Mask,
    rejected: R::Mask,
    recorder: Recorder<R>,
    steps: R,
    rejects: R,
}

const RTOL: f64 = 1e-8;
const ATOL: f64 = 1e-8;

impl<R: Real> Sim<R> {
    fn new() -> Self {
        let base = Params::preset("paper-light").expect("a built-in preset");
        let g = Gear::new(Form::Relative, Ste::Sine, [&base]);
        let mut l = g.new_lanes::<R>();
        let ps: Vec<Params> = (0..R::LANES)
            .map(|i| Params {
                omega: lane_omega(i),
                ..base.clone()
            })
            .collect();
        for (i, p) in ps.iter().enumerate() {
            g.load(&mut l, i, p);
        }
        let lane = |f: &dyn Fn(&Params) -> f64| R::from_fn(|i| f(&ps[i]));
        let (x0, v0) = g.rest(&base);
        let half_t = lane(&|p| PI / p.omega);
        let z = R::splat(0.0);
        let y = [
            R::splat(x0),
            R::splat(v0),
            R::splat(1.0),
            z,
            z,
            R::splat(1.0),
            z,
            z,
        ];
        let shift = R::splat(x0);
        let (k1, e) = rhs(&g, &l, shift, z, &y);
        let all = z.lt(R::splat(1.0));
        let mut recorder = Recorder::default();
        for i in 0..R::LANES {
            recorder.reset_lane(i, x0);
        }
        Sim {
            g,
            l,
            y,
            k1,
            jet: Jet {
                x: e.x,
                v: e.xd,
                a: e.xdd,
            },
            tau: z,
            tau_end: half_t,
            h: lane(&|p| (2.0 * PI / p.omega / 4.0).min(1.0).min(1e-3)),
            half_t,
            h_max: lane(&|p| (2.0 * PI / p.omega / 4.0).min(1.0)),
            h_min: lane(&|p| 1e-12 * 2.0 * PI / p.omega),
            limit: R::splat(1e3 * (1.0 + 2.0 * (x0.abs() + v0.abs()))),
            shift,
            active: all,
            rec: all,
            rejected: R::none(),
            recorder,
            steps: z,
            rejects: z,
        }
    }

    /// One attempted step in every lane: `run.rs`'s `Batch::step` for DP5.
    #[inline(always)]
    fn step(&mut self) {
        let rem = self.tau_end - self.tau;
        let h_try = self.h;
        let land = (h_try * R::splat(1.01)).ge(rem);
        let h = R::select(land, rem, h_try);
        let t_end = R::select(land, self.tau_end, self.tau + h);
        let (g, l, shift) = (&self.g, &self.l, self.shift);
        let mut f = |t: R, s: &[R; N]| rhs(g, l, shift, t, s);
        let end = dp5_step(&mut f, self.tau, h, t_end, &self.y, &self.k1);
        let errn = error_norm(
            &end.err,
            &self.y,
            &end.y,
            N - 2,
            R::splat(RTOL),
            R::splat(ATOL),
        );
        let accept = errn.le(R::splat(1.0)) & self.active;
        let jet = Jet {
            x: end.aux.x,
            v: end.aux.xd,
            a: end.aux.xdd,
        };
        self.recorder.step(accept & self.rec, h, &self.jet, &jet);
        for i in 0..N {
            self.y[i] = R::select(accept, end.y[i], self.y[i]);
            self.k1[i] = R::select(accept, end.k[i], self.k1[i]);
        }
        self.jet = Jet {
            x: R::select(accept, jet.x, self.jet.x),
            v: R::select(accept, jet.v, self.jet.v),
            a: R::select(accept, jet.a, self.jet.a),
        };
        self.tau = R::select(accept, t_end, self.tau);
        let one = R::splat(1.0);
        let zero = R::splat(0.0);
        let hn = next_step(h, errn, self.rejected);
        let hn = R::select(accept & land, hn.max(h_try), hn).min(self.h_max);
        self.h = R::select(self.active, hn, self.h);
        self.rejected = self.active & !accept;
        self.steps += R::select(accept, one, zero);
        self.rejects += R::select(self.active & !accept, one, zero);
        let lim = self.limit;
        let bad = self.active
            & (!errn.finite()
                | !self.y[0].finite()
                | !self.y[1].finite()
                | self.y[0].abs().gt(lim)
                | self.y[1].abs().gt(lim)
                | self.h.lt(self.h_min)
                | (self.steps + self.rejects).gt(R::splat(5e7)));
        let landed = accept & land & !bad;
        if (bad | landed).any() {
            self.events(landed, bad);
        }
    }

    /// Landings (as `run.rs`'s `landed` + `refresh`); bad lanes stop.
    #[cold]
    fn events(&mut self, landed: R::Mask, bad: R::Mask) {
        let mut dirty = R::none();
        for i in 0..R::LANES {
            if lane_set::<R>(bad, i) {
                self.active = R::mask_with(self.active, i, false);
                self.rec = R::mask_with(self.rec, i, false);
                self.h = self.h.with_lane(i, 0.0);
            } else if lane_set::<R>(landed, i) {
                let half = self.half_t.lane(i);
                if self.tau_end.lane(i) > 0.0 {
                    self.tau = self.tau.with_lane(i, -half);
                    self.tau_end = self.tau_end.with_lane(i, 0.0);
                } else {
                    self.tau_end = self.tau_end.with_lane(i, half);
                    self.orthonormalize(i);
                    dirty = R::mask_with(dirty, i, true);
                }
            }
        }
        if dirty.any() {
            let (d, e) = rhs(&self.g, &self.l, self.shift, self.tau, &self.y);
            for (k1, d) in self.k1.iter_mut().zip(d) {
                *k1 = R::select(dirty, d, *k1);
            }
            self.jet = Jet {
                x: R::select(dirty, e.x, self.jet.x),
                v: R::select(dirty, e.xd, self.jet.v),
                a: R::select(dirty, e.xdd, self.jet.a),
            };
        }
    }

    /// Gram–Schmidt on lane `i`'s tangents (`run.rs`'s `orthonormalize`).
    fn orthonormalize(&mut self, i: usize) {
        let g = |k: usize| self.y[k].lane(i);
        let (ax, av, bx, bv) = (g(2), g(3), g(4), g(5));
        let r1 = ax.hypot(av);
        let (qx, qv) = (ax / r1, av / r1);
        let d = bx * qx + bv * qv;
        let (cx, cv) = (bx - d * qx, bv - d * qv);
        let r2 = cx.hypot(cv);
        for (k, val) in [(2, qx), (3, qv), (4, cx / r2), (5, cv / r2)] {
            self.y[k] = self.y[k].with_lane(i, val);
        }
    }

    /// Lanes still active (not diverged or stalled).
    fn active_lanes(&self) -> u32 {
        (0..R::LANES)
            .filter(|&i| lane_set::<R>(self.active, i))
            .count() as u32
    }

    /// Rejected fraction of the attempted steps so far.
    fn reject_share(&self) -> f64 {
        let s: f64 = (0..R::LANES).map(|i| self.steps.lane(i)).sum();
        let r: f64 = (0..R::LANES).map(|i| self.rejects.lane(i)).sum();
        r / (s + r).max(1.0)
    }
}

/// Something that advances some lanes by one attempted DP5 step.
trait Stepper {
    /// Lanes advanced per [`Stepper::step`].
    const LANES: usize;
    /// Lanes of one value of the lane type (what one counted op covers).
    const VEC_LANES: usize;
    fn new() -> Self;
    fn step(&mut self);
    /// Chained RHS evaluations `y ← y + 10⁻³·f(τ, y)`, each depending on the
    /// last (the shape of the DP5 stage chain), `n` per batch.
    fn rhs_chain(&mut self, n: u64);
    fn active_lanes(&self) -> u32;
    fn reject_share(&self) -> f64;
    fn consume(&self);
}

impl<R: Real> Stepper for Sim<R> {
    const LANES: usize = R::LANES;
    const VEC_LANES: usize = R::LANES;
    fn new() -> Self {
        Sim::new()
    }
    #[inline(always)]
    fn step(&mut self) {
        Sim::step(self)
    }
    fn rhs_chain(&mut self, n: u64) {
        let h = R::splat(1e-3);
        let mut y = self.y;
        let mut t = self.tau;
        for _ in 0..n {
            let (d, _) = rhs(&self.g, &self.l, self.shift, t, &y);
            for i in 0..N {
                y[i] = d[i].mul_add(h, y[i]);
            }
            t += h;
            t = R::select(t.gt(self.half_t), t - self.half_t - self.half_t, t);
        }
        self.y = y;
        self.tau = t;
    }
    fn active_lanes(&self) -> u32 {
        Sim::active_lanes(self)
    }
    fn reject_share(&self) -> f64 {
        Sim::reject_share(self)
    }
    fn consume(&self) {
        black_box(&self.y);
    }
}

/// `G` independent batches of `R`, stepped one after the other in one loop
/// (interleaving left to the out-of-order core).
struct Alt<R: Real, const G: usize>([Sim<R>; G]);

impl<R: Real, const G: usize> Stepper for Alt<R, G> {
    const LANES: usize = G * R::LANES;
    const VEC_LANES: usize = R::LANES;
    fn new() -> Self {
        Alt(std::array::from_fn(|_| Sim::new()))
    }
    #[inline(always)]
    fn step(&mut self) {
        for s in self.0.iter_mut() {
            s.step();
        }
    }
    fn rhs_chain(&mut self, n: u64) {
        // Interleave at the evaluation level: one evaluation of each batch
        // per round.
        for _ in 0..n {
            for s in self.0.iter_mut() {
                s.rhs_chain(1);
            }
        }
    }
    fn active_lanes(&self) -> u32 {
        self.0.iter().map(|s| s.active_lanes()).sum()
    }
    fn reject_share(&self) -> f64 {
        self.0.iter().map(|s| s.reject_share()).sum::<f64>() / G as f64
    }
    fn consume(&self) {
        for s in &self.0 {
            s.consume();
        }
    }
}

/// Steps before any measurement: past the start-up with tiny steps.
const WARM: u64 = 300;

/// `steps` attempted steps of `S` on each of `threads` threads after warm-up;
/// returns the slowest thread's seconds.
#[inline(never)]
fn time_steps<S: Stepper>(steps: u64, threads: usize) -> f64 {
    on_threads(threads, || {
        let mut s = S::new();
        for _ in 0..WARM {
            s.step();
        }
        let t = Clock::start();
        for _ in 0..steps {
            s.step();
        }
        let secs = t.secs();
        s.consume();
        assert_eq!(s.active_lanes() as usize, S::LANES, "a lane diverged");
        secs
    })
}

/// `n` chained RHS evaluations of `S` per thread; the slowest thread's seconds.
#[inline(never)]
fn time_rhs<S: Stepper>(n: u64, threads: usize) -> f64 {
    on_threads(threads, || {
        let mut s = S::new();
        s.rhs_chain(n / 10);
        let t = Clock::start();
        s.rhs_chain(n);
        let secs = t.secs();
        s.consume();
        secs
    })
}

/// Per-lane operation counts of one attempted step and of one chained RHS
/// evaluation of `S` (whose lane type must be a [`Count`]), averaged over
/// `steps` steps after warm-up; also the rejected share.
fn count<S: Stepper>(steps: u64) -> (Counts, Counts, f64) {
    let mut s = S::new();
    for _ in 0..WARM {
        s.step();
    }
    Counts::take();
    for _ in 0..steps {
        s.step();
    }
    // One counted op covers VEC_LANES lanes; S advances S::LANES lanes.
    let per_lane = |n: u64| S::VEC_LANES as f64 / (S::LANES as f64 * n as f64);
    let per_step = Counts::take().scale(per_lane(steps));
    let rej = s.reject_share();
    s.rhs_chain(steps);
    let per_rhs = Counts::take().scale(per_lane(steps));
    (per_step, per_rhs, rej)
}

// ---------------------------------------------------------------------------
// The table
// ---------------------------------------------------------------------------

/// One measured kernel variant.
struct Kernel {
    name: &'static str,
    lanes: usize,
    steps: fn(u64, usize) -> f64,
    rhs: fn(u64, usize) -> f64,
    count: fn(u64) -> (Counts, Counts, f64),
}

macro_rules! kernel {
    ($name:expr, $s:ty, $c:ty) => {
        Kernel {
            name: $name,
            lanes: <$s as Stepper>::LANES,
            steps: time_steps::<$s>,
            rhs: time_rhs::<$s>,
            count: count::<$c>,
        }
    };
}

fn kernels() -> Vec<Kernel> {
    type G<R, const K: usize> = Group<R, K>;
    vec![
        kernel!("f64", Sim<f64>, Sim<Count<f64>>),
        kernel!("f64x4", Sim<Wide4>, Sim<Count<Wide4>>),
        kernel!("f64x8", Sim<Wide8>, Sim<Count<Wide8>>),
        kernel!(
            "f64x4 x2 lockstep",
            Sim<G<Wide4, 2>>,
            Sim<Count<G<Wide4, 2>>>
        ),
        kernel!(
            "f64x4 x4 lockstep",
            Sim<G<Wide4, 4>>,
            Sim<Count<G<Wide4, 4>>>
        ),
        kernel!(
            "f64x8 x2 lockstep",
            Sim<G<Wide8, 2>>,
            Sim<Count<G<Wide8, 2>>>
        ),
        kernel!(
            "f64x8 x4 lockstep",
            Sim<G<Wide8, 4>>,
            Sim<Count<G<Wide8, 4>>>
        ),
        kernel!(
            "f64x4 x2 alternate",
            Alt<Wide4, 2>,
            Alt<Count<Wide4>, 2>
        ),
        kernel!(
            "f64x8 x2 alternate",
            Alt<Wide8, 2>,
            Alt<Count<Wide8>, 2>
        ),
        kernel!(
            "f64x8 x3 alternate",
            Alt<Wide8, 3>,
            Alt<Count<Wide8>, 3>
        ),
        kernel!(
            "f64x8 x4 alternate",
            Alt<Wide8, 4>,
            Alt<Count<Wide8>, 4>
        ),
    ]
}

/// Lane-steps per CPU second of the real engine (`run::collect`) on `n` cases of
/// the `paper-light` gear, ω over [0.6, 1], Lyapunov on, 20 + 20 periods
/// (per process CPU second: the same figure on 1 and 2 threads is perfect
/// scaling; idle rayon workers' spinning counts against it).
fn engine<R: Real>(n: usize, threads: usize) -> (f64, f64) {
    let base = Params::preset("paper-light").expect("a built-in preset");
    let chains: Vec<Chain<Params>> = (0..n)
        .map(|k| Chain {
            id: k as u64,
            points: vec![Params {
                omega: lane_omega(k),
                ..base.clone()
            }],
            start: None,
        })
        .collect();
    let g = Gear::new(Form::Relative, Ste::Sine, [&base]);
    let s = Settings {
        transient: Periods::Fixed(20),
        record: Periods::Fixed(20),
        ..Settings::default()
    };
    let (c0, t) = (process_cpu(), Instant::now());
    let recs = collect::<R, _>(&g, &s, black_box(&chains), threads);
    let secs = match (c0, process_cpu()) {
        (Some(a), Some(b)) if std::env::var_os("KERNEL_WALL").is_none() => b - a,
        _ => t.elapsed().as_secs_f64(),
    };
    let steps: u64 = recs.iter().map(|r| r.steps + r.rejected).sum();
    (steps as f64 / secs, secs)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick") || std::env::var_os("KERNEL_QUICK").is_some();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let ks = kernels();

    if let Some(p) = args.iter().position(|a| a == "--profile") {
        let name = args.get(p + 1).map_or("f64x8", |s| s.as_str());
        let secs: f64 = args.get(p + 2).and_then(|s| s.parse().ok()).unwrap_or(10.0);
        let k = ks
            .iter()
            .find(|k| k.name == name)
            .unwrap_or_else(|| panic!("no kernel {name}"));
        let probe = 2000;
        let dt = (k.steps)(probe, 1);
        let n = (secs / dt * probe as f64) as u64;
        println!("profiling {name}: {n} steps on one thread");
        let dt = (k.steps)(n, 1);
        println!(
            "{:.3e} lane-steps/s",
            n as f64 * k.lanes as f64 / dt.max(1e-9)
        );
        return;
    }

    let scale = if quick { 0.1 } else { 1.0 };
    let rounds = if quick { 1 } else { 3 };
    println!(
        "gearscan kernel bench{}: {threads} threads available; best of {rounds} round(s), rounds interleaved",
        if quick { " (quick)" } else { "" }
    );
    println!(
        "clock: {} (n threads: n x the per-thread rate, i.e. both cores busy at once)",
        if Clock::start().0.is_some() {
            "per-thread CPU time (CLOCK_THREAD_CPUTIME_ID), so other processes' time slices do not count; KERNEL_WALL=1 for wall time"
        } else {
            "wall time"
        }
    );

    // 1. Peak.
    let it = (2e9 * scale) as u64;
    let mut peak = [[0.0f64; 2]; 5];
    for _ in 0..rounds {
        for (j, &th) in [1, threads].iter().enumerate() {
            let r = [
                fma_peak::<Wide8, 8>(it / 8, th),
                fma_peak::<Wide8, 16>(it / 16, th),
                fma_peak::<Wide8, 24>(it / 24, th),
                fma_peak::<Wide4, 16>(it / 16, th),
                fma_peak::<f64, 16>(it / 16, th),
            ];
            for (p, v) in peak.iter_mut().zip(r) {
                p[j] = p[j].max(v);
            }
        }
    }
    println!("\n1. FMA peak probe (K independent acc = acc*a + b chains; FMA = 2 flops)");
    println!(
        "   {:<16} {:>14} {:>14}",
        "probe",
        "1 thr GFLOP/s",
        format!("{threads} thr GFLOP/s")
    );
    for (name, p) in [
        "f64x8 K=8",
        "f64x8 K=16",
        "f64x8 K=24",
        "f64x4 K=16",
        "f64 K=16",
    ]
    .iter()
    .zip(peak)
    {
        println!("   {name:<16} {:>14.1} {:>14.1}", p[0], p[1]);
    }
    let p1 = peak[..3].iter().map(|p| p[0]).fold(0.0, f64::max);
    let pn = peak[..3].iter().map(|p| p[1]).fold(0.0, f64::max);
    println!(
        "   peak = best f64x8: {p1:.1} GFLOP/s on 1 thread, {pn:.1} on {threads}; \
         implied clock {:.2} GHz (2 FMA ports x 8 lanes x 2 flops)",
        p1 / 32.0
    );

    // 2. Counts.
    let cs = if quick { 500 } else { 4000 };
    let counts: Vec<(Counts, Counts, f64)> = ks.iter().map(|k| (k.count)(cs)).collect();
    println!(
        "\n2. Operations per lane, counted by the Count<R> lane type over {cs} steps (after {WARM}):"
    );
    println!("   flops: add/sub, mul, div, sqrt = 1, FMA = 2; other = non-flop vector ops");
    println!(
        "   (neg/abs/cmp/select/mask = 1, NaN-aware min/max = 3); sin_cos = 5 mul + 16 FMA + 22 other, \
         ln = 6+4+12 FMA+1 div, exp = 4+6+14 FMA (wide's polynomials, see the source)"
    );
    println!(
        "   {:<22} {:>6} {:>6} {:>6} {:>5} {:>5} {:>6} {:>7} {:>7} {:>5} {:>6}",
        "kernel", "add", "mul", "fma", "div", "sqrt", "other", "flops", "vec ops", "s/c", "rej %"
    );
    for (k, (st, rh, rej)) in ks.iter().zip(&counts) {
        for (what, c) in [("step", st), ("rhs", rh)] {
            println!(
                "   {:<22} {:>6.1} {:>6.1} {:>6.1} {:>5.2} {:>5.2} {:>6.1} {:>7.1} {:>7.1} {:>5.2} {:>6}",
                format!("{} {what}", k.name),
                c.n[0],
                c.n[1],
                c.n[2],
                c.n[3],
                c.n[4],
                c.n[5],
                c.flops(),
                c.vector_ops(),
                c.n[6],
                if what == "step" {
                    format!("{:.1}", 100.0 * rej)
                } else {
                    String::new()
                }
            );
        }
    }

    // 3. Throughput.
    let target_lane_steps = 4e6 * scale;
    let target_rhs = 2e7 * scale;
    let mut best = vec![[[f64::INFINITY; 2]; 2]; ks.len()];
    let sizes: Vec<(u64, u64)> = ks
        .iter()
        .map(|k| {
            let f = if k.name == "f64" { 0.25 } else { 1.0 };
            (
                (f * target_lane_steps / k.lanes as f64) as u64,
                (f * target_rhs / k.lanes as f64) as u64,
            )
        })
        .collect();
    let thr = [1, threads];
    for _ in 0..rounds {
        for (j, &th) in thr.iter().enumerate() {
            for (b, (k, &(ns, nr))) in best.iter_mut().zip(ks.iter().zip(&sizes)) {
                let ts = (k.steps)(ns, th) / ns as f64;
                let tr = (k.rhs)(nr, th) / nr as f64;
                b[j][0] = b[j][0].min(ts);
                b[j][1] = b[j][1].min(tr);
            }
        }
    }
    let fx8 = ks
        .iter()
        .position(|k| k.name == "f64x8")
        .expect("f64x8 kernel");
    for (j, &th) in thr.iter().enumerate() {
        let pk = if j == 0 { p1 } else { pn };
        println!(
            "\n3.{} Kernel on {th} thread(s): per lane; GFLOP/s from the counts above; peak {pk:.1} GFLOP/s",
            j + 1
        );
        println!(
            "   {:<20} {:>5} {:>11} {:>8} {:>7} {:>8} {:>11} {:>8} {:>7} {:>8}",
            "kernel",
            "lanes",
            "steps/s",
            "GFLOP/s",
            "% peak",
            "vs f64x8",
            "RHS/s",
            "GFLOP/s",
            "% peak",
            "vs f64x8"
        );
        for (k, (b, (st, rh, _))) in ks.iter().zip(best.iter().zip(&counts)) {
            let sps = th as f64 * k.lanes as f64 / b[j][0];
            let rps = th as f64 * k.lanes as f64 / b[j][1];
            let base_s = th as f64 * 8.0 / best[fx8][j][0];
            let base_r = th as f64 * 8.0 / best[fx8][j][1];
            let gs = sps * st.flops() / 1e9;
            let gr = rps * rh.flops() / 1e9;
            println!(
                "   {:<20} {:>5} {:>11.3e} {:>8.1} {:>7.1} {:>8.2} {:>11.3e} {:>8.1} {:>7.1} {:>8.2}",
                k.name,
                k.lanes,
                sps,
                gs,
                100.0 * gs / pk,
                sps / base_s,
                rps,
                gr,
                100.0 * gr / pk,
                rps / base_r
            );
        }
    }

    // 4. Engine.
    let n = if quick { 32 } else { 128 };
    println!(
        "\n4. Engine check: run::collect, {n} paper-light cases, 20+20 periods, lane-steps (accepted + rejected) per process CPU second"
    );
    println!(
        "   {:<10} {:>12} {:>12}",
        "lane type",
        "1 thread",
        format!("{threads} threads")
    );
    for (name, f) in [
        ("f64x8", engine::<Wide8> as fn(usize, usize) -> (f64, f64)),
        ("f64x4", engine::<Wide4>),
        ("f64", engine::<f64>),
    ] {
        let m = if name == "f64" { n / 4 } else { n };
        let a = (0..rounds).map(|_| f(m, 1).0).fold(0.0, f64::max);
        let b = (0..rounds).map(|_| f(m, threads).0).fold(0.0, f64::max);
        println!("   {name:<10} {a:>12.3e} {b:>12.3e}");
    }
}
