//! Kernel benchmark: how close the DP5 lane kernel of the gear model comes to
//! the CPU's FMA peak, and which lane width / interleaving is fastest.
//!
//! Prints one table (no criterion: the point is ratios measured in the same
//! run on a noisy shared machine):
//!
//! 1. **FMA peak probe**: `K` independent `mul_add` chains per lane type, on
//!    one thread and on all threads (FMA = 2 flops).
//! 2. **Flop count** of one attempted step of the engine's own lane batch
//!    and of one right-hand-side evaluation, counted by running the batch
//!    over [`Count`], a [`Real`] that tallies every operation (see [`Count`]
//!    for what is counted and how `sin_cos`, `ln`, `exp` are charged).
//! 3. **Kernel throughput**: lane-steps/s of the engine's batch
//!    (`batch::bench_steps`: the `Batch` a run builds, its plain DP5 and its
//!    crossing-aware DP5 stepper, the 8-component Lyapunov state, lanes that
//!    never change case) and chained RHS evaluations/s (`state::rhs`) for
//!    `f64`, `f64x4`, `f64x8`, and two batches stepped alternately in one
//!    loop ("x2 alternate", what a run's worker does), on 1 and 2 threads,
//!    with GFLOP/s and % of the measured peak.
//! 4. **Whole runs**: lane-steps/s of `batch::collect` on a small grid
//!    (landings, records and case changes included).
//!
//! `cargo bench --bench kernel` (a few minutes), `cargo bench --bench kernel
//! -- --quick` (seconds, for CI smoke), `cargo bench --bench kernel --
//! --profile "f64x8 x2 alternate cross" 10` (only that kernel for 10 s on
//! one thread, for `perf record -e cpu-clock`; names as in the table).
//!
//! Times are per-thread CPU time (`CLOCK_THREAD_CPUTIME_ID`), so other
//! processes on a shared machine cost cache state but not time slices.
//!
//! Measured 2026-12-16 on the 2-core AVX-512 VM (Xeon, 3.25 GHz; load
//! average ≈ 2.9 from other builds, so the 2-thread column shares its
//! cores): FMA peak 104 GFLOP/s per core (208 on two); one attempted step
//! of the batch is ≈ 1110 flops per lane plain, ≈ 1260 crossing-aware
//! (f64x8: the crossing search and its retakes). One `f64x8` batch runs at
//! 28 % of the FMA peak plain and 25 % crossing-aware; two batches stepped
//! alternately are 0.98–1.04× of one (the replica this bench used to time
//! measured 1.2× on 2026-12-13: the real step, with its events and
//! crossing search, does not gain from it); `f64x4` is 0.7–0.8× and `f64`
//! 0.12–0.17× of `f64x8`. Whole runs: 1.6e7 lane-steps per CPU second in
//! `f64x8`.

use std::cell::Cell;
use std::f64::consts::PI;
use std::hint::black_box;
use std::ops::{Add, AddAssign, BitAnd, BitOr, Div, Mul, MulAssign, Neg, Not, Sub, SubAssign};
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::time::Instant;

use gearscan::engine::batch::{Chain, Method, Periods, Settings, bench_steps, collect};
use gearscan::engine::oscillator::Oscillator;
use gearscan::engine::state::{WITH_TANGENTS, rhs};
use gearscan::lanes::{Mask, Real, Wide4, Wide8};
use gearscan::models::gear::{Form, Gear, GearLanes, Params, Ste};

/// The integrated state with Lyapunov exponents on (the default):
/// `[y, y′, δy₁, δy₁′, δy₂, δy₂′, Q₁, Q₂]`.
const N: usize = WITH_TANGENTS;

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

/// Operations inside one call of the vector `sin_cos` (`lanes.rs`: `wide`
/// 1.7.1's, Agner Fog's VCL algorithm, with the quadrant kept in floating
/// point), counted from its source on the path without overflow, as
/// `[add, mul, fma, div, sqrt, other]`: `|x|·2/π` (1 mul), rounding (1
/// other), the quadrant y mod 4 (2 mul, 1 add, a floor), Cody–Waite
/// reduction in three FMAs, `x²` (1 mul), two degree-5 polynomials in `x²`
/// by Estrin's scheme sharing `x⁴`, `x⁸` (2 mul, 10 FMA), the final
/// `x + x³·p(x²)` and `1 − x²/2 + x⁴·q(x²)` (1 mul, 3 FMA): 1 add + 7 mul +
/// 16 FMA = 40 flops; quadrant swap, sign fixes, overflow and NaN handling
/// ≈ 22 other (compares, and/or/xor, selects). The `f64` path calls libm's
/// `sin` and `cos` instead; it is charged the same nominal count.
const SIN_COS_OPS: [u64; 6] = [1, 7, 16, 0, 0, 22];
/// [`SIN_COS_OPS`] without the reduction and the quadrant (`sin_cos_small`,
/// arguments within π/4): `x²`, `x⁴`, `x⁸`, `x³` (4 mul), the polynomials
/// and the final terms (13 FMA) = 30 flops.
const SIN_COS_SMALL_OPS: [u64; 6] = [0, 4, 13, 0, 0, 0];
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
    fn all(self) -> bool {
        self.0.all()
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
    fn sin_cos_small(self) -> (Self, Self) {
        tick_table(&SIN_COS_SMALL_OPS);
        let (s, c) = self.0.sin_cos_small();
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
    fn same(self, o: Self) -> Self::Mask {
        tick(Op::Other, 1);
        CountMask(self.0.same(o.0))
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
// The kernel: the engine's own lane batch
// ---------------------------------------------------------------------------

/// ω of lane `i`: a golden-ratio sequence over [0.6, 1] (the default scan's
/// range), so every lane width samples the same spread of dynamics.
fn lane_omega(i: usize) -> f64 {
    0.6 + 0.4 * (0.5 + 0.618_033_988_749_895 * i as f64).fract()
}

/// The gear of the kernel: `paper-light` (relative form, sine STE).
fn gear() -> (Gear, Params) {
    let base = Params::preset("paper-light").expect("a built-in preset");
    (Gear::new(Form::Relative, Ste::Sine, [&base]), base)
}

/// `n` one-case chains of the kernel's gear (ω by [`lane_omega`]).
fn lane_chains(n: usize) -> Vec<Chain<Params>> {
    let (_, base) = gear();
    (0..n)
        .map(|k| Chain {
            id: k as u64,
            points: vec![Params {
                omega: lane_omega(k),
                ..base.clone()
            }],
            start: None,
        })
        .collect()
}

/// The default settings (rtol = atol = 1e-8, Lyapunov on) with a transient
/// no kernel run reaches, so lanes never change case; `cross`:
/// crossing-aware stepping (the default) or plain; `vern7`: Verner 7(6)
/// (the default pair at this tolerance) or DP5.
fn kernel_settings(cross: bool, vern7: bool) -> Settings {
    Settings {
        method: if vern7 {
            Method::Vern7 {
                rtol: 1e-8,
                atol: 1e-8,
            }
        } else {
            Method::Dp54 {
                rtol: 1e-8,
                atol: 1e-8,
            }
        },
        transient: Periods::Fixed(1_000_000),
        record: Periods::Fixed(1),
        crossings: cross,
        ..Settings::default()
    }
}

/// Steps before any measurement: past the start-up with tiny steps.
const WARM: u64 = 300;

/// Seconds per attempted lane-step of one batch of `R` (`pair`: two batches
/// stepped alternately, as a run's worker does) on each of `threads`
/// threads, `steps` steps after warm-up; the slowest thread's figure.
#[inline(never)]
fn time_steps<R: Real>(steps: u64, threads: usize, cross: bool, pair: bool, vern7: bool) -> f64 {
    let (g, _) = gear();
    let s = kernel_settings(cross, vern7);
    let batches = if pair { 2 } else { 1 };
    let chains = lane_chains(batches * R::LANES);
    on_threads(threads, || {
        let c = Clock::start();
        let clock = || c.secs();
        let (secs, lane_steps) =
            bench_steps::<R, Gear>(&g, &s, black_box(&chains), (WARM, steps), pair, &clock);
        assert_eq!(
            lane_steps,
            steps * (batches * R::LANES) as u64,
            "a lane ended"
        );
        secs / lane_steps as f64
    })
}

/// Seconds per chained right-hand-side evaluation (the engine's
/// [`rhs`] of the Lyapunov state) of one vector of `R` on each of
/// `threads` threads; the slowest thread's figure per lane.
#[inline(never)]
fn time_rhs<R: Real>(n: u64, threads: usize) -> f64 {
    on_threads(threads, || {
        let mut y = rhs_start::<R>();
        let (g, l) = rhs_lanes::<R>();
        rhs_chain(&g, &l, &mut y, n / 10);
        let t = Clock::start();
        rhs_chain(&g, &l, &mut y, n);
        let secs = t.secs();
        black_box(&y);
        secs / (n * R::LANES as u64) as f64
    })
}

/// The state the RHS chain starts from: near rest, unit tangents.
fn rhs_start<R: Real>() -> [R; N] {
    let mut y = [R::splat(0.0); N];
    y[0] = R::splat(0.1);
    y[2] = R::splat(1.0);
    y[5] = R::splat(1.0);
    y
}

fn rhs_lanes<R: Real>() -> (Gear, GearLanes<R>) {
    let (g, _) = gear();
    let mut l = g.new_lanes::<R>();
    for (i, c) in lane_chains(R::LANES).iter().enumerate() {
        g.load(&mut l, i, &c.points[0]);
    }
    (g, l)
}

/// `n` evaluations, each feeding the next (an Euler step of 1e-3, τ kept
/// within the period).
#[inline(never)]
fn rhs_chain<R: Real>(g: &Gear, l: &GearLanes<R>, y: &mut [R; N], n: u64) {
    let h = R::splat(1e-3);
    let (zero, half) = (R::splat(0.0), R::splat(PI / 0.8));
    let mut t = zero;
    for _ in 0..n {
        let (d, _) = rhs::<R, Gear, N, false>(g, l, zero, zero, t, y);
        for i in 0..N {
            y[i] = d[i].mul_add(h, y[i]);
        }
        t += h;
        t = R::select(t.gt(half), t - half - half, t);
    }
}

/// Per-lane operation counts of one attempted step (of the real batch, lane
/// type `C`, a [`Count`]) over `steps` steps after warm-up, and of one
/// chained RHS evaluation.
fn count<C: Real>(steps: u64, cross: bool, pair: bool, vern7: bool) -> (Counts, Counts) {
    let (g, _) = gear();
    let s = kernel_settings(cross, vern7);
    let chains = lane_chains(if pair { 2 } else { 1 } * C::LANES);
    // The first clock call starts the tally after warm-up, the second takes it.
    let calls = Cell::new(0);
    let got = Cell::new(Counts::default());
    let clock = || {
        let c = Counts::take();
        if calls.get() == 1 {
            got.set(c);
        }
        calls.set(calls.get() + 1);
        0.0
    };
    let (_, lane_steps) = bench_steps::<C, Gear>(&g, &s, &chains, (WARM, steps), pair, &clock);
    // One counted op covers C::LANES lanes.
    let per_step = got.get().scale(C::LANES as f64 / lane_steps as f64);
    let mut y = rhs_start::<C>();
    let (g, l) = rhs_lanes::<C>();
    Counts::take();
    rhs_chain(&g, &l, &mut y, steps);
    let per_rhs = Counts::take().scale(1.0 / steps as f64);
    (per_step, per_rhs)
}

// ---------------------------------------------------------------------------
// The table
// ---------------------------------------------------------------------------

/// One measured kernel variant.
struct Kernel {
    name: &'static str,
    /// Lanes stepped per loop round (both batches of a pair).
    lanes: usize,
    /// Crossing-aware stepping (else plain).
    cross: bool,
    pair: bool,
    /// Verner 7(6) (else DP5).
    vern7: bool,
    steps: fn(u64, usize, bool, bool, bool) -> f64,
    rhs: fn(u64, usize) -> f64,
    count: fn(u64, bool, bool, bool) -> (Counts, Counts),
}

macro_rules! kernel {
    ($name:expr, $r:ty, $c:ty, $cross:expr, $pair:expr, $vern7:expr) => {
        Kernel {
            name: $name,
            lanes: <$r as Real>::LANES * if $pair { 2 } else { 1 },
            cross: $cross,
            pair: $pair,
            vern7: $vern7,
            steps: time_steps::<$r>,
            rhs: time_rhs::<$r>,
            count: count::<$c>,
        }
    };
}

fn kernels() -> Vec<Kernel> {
    let mut v = Vec::new();
    for cross in [true, false] {
        v.extend([
            kernel!("f64", f64, Count<f64>, cross, false, false),
            kernel!("f64x4", Wide4, Count<Wide4>, cross, false, false),
            kernel!("f64x8", Wide8, Count<Wide8>, cross, false, false),
            kernel!(
                "f64x4 x2 alternate",
                Wide4,
                Count<Wide4>,
                cross,
                true,
                false
            ),
            kernel!(
                "f64x8 x2 alternate",
                Wide8,
                Count<Wide8>,
                cross,
                true,
                false
            ),
        ]);
    }
    for cross in [true, false] {
        v.extend([
            kernel!("f64x4", Wide4, Count<Wide4>, cross, false, true),
            kernel!("f64x8", Wide8, Count<Wide8>, cross, false, true),
            kernel!("f64x8 x2 alternate", Wide8, Count<Wide8>, cross, true, true),
        ]);
    }
    v
}

/// A kernel's name with its stepper and pair.
fn label(k: &Kernel) -> String {
    format!(
        "{} {}{}",
        k.name,
        if k.cross { "cross" } else { "plain" },
        if k.vern7 { " vern7" } else { "" }
    )
}

/// Lane-steps per CPU second of whole runs (`batch::collect`: landings,
/// records and case changes included) on `n` cases of
/// the `paper-light` gear, ω over [0.6, 1], Lyapunov on, 20 + 20 periods
/// (per process CPU second: the same figure on 1 and 2 threads is perfect
/// scaling; idle rayon workers' spinning counts against it).
fn engine<R: Real>(n: usize, threads: usize) -> (f64, f64) {
    let (g, _) = gear();
    let chains = lane_chains(n);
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
            .find(|k| label(k) == name || k.name == name)
            .unwrap_or_else(|| panic!("no kernel {name}"));
        let probe = 2000;
        let dt = (k.steps)(probe, 1, k.cross, k.pair, k.vern7) * k.lanes as f64;
        let n = (secs / dt) as u64;
        println!("profiling {}: {n} steps on one thread", label(k));
        let dt = (k.steps)(n, 1, k.cross, k.pair, k.vern7);
        println!("{:.3e} lane-steps/s", 1.0 / dt.max(1e-18));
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
    // The best vector probe, f64x4 or f64x8: on AVX2 an f64x8 chain is two
    // ymm registers, so 24 chains spill, and f64x4 can be the faster probe.
    let p1 = peak[..4].iter().map(|p| p[0]).fold(0.0, f64::max);
    let pn = peak[..4].iter().map(|p| p[1]).fold(0.0, f64::max);
    println!(
        "   peak = best vector probe: {p1:.1} GFLOP/s on 1 thread, {pn:.1} on {threads}; \
         {:.2} flops per ns (x 1e9/clock = flops per cycle)",
        p1
    );

    // 2. Counts.
    let cs = if quick { 500 } else { 4000 };
    let counts: Vec<(Counts, Counts)> = ks
        .iter()
        .map(|k| (k.count)(cs, k.cross, k.pair, k.vern7))
        .collect();
    println!(
        "\n2. Operations per lane, counted by the Count<R> lane type over {cs} steps of the engine's batch (after {WARM}):"
    );
    println!("   flops: add/sub, mul, div, sqrt = 1, FMA = 2; other = non-flop vector ops");
    println!(
        "   (neg/abs/cmp/select/mask = 1, NaN-aware min/max = 3); sin_cos = 5 mul + 16 FMA + 22 other, \
         ln = 6+4+12 FMA+1 div, exp = 4+6+14 FMA (wide's polynomials, see the source)"
    );
    println!(
        "   {:<30} {:>6} {:>6} {:>6} {:>5} {:>5} {:>6} {:>7} {:>7} {:>5}",
        "kernel", "add", "mul", "fma", "div", "sqrt", "other", "flops", "vec ops", "s/c"
    );
    for (k, (st, rh)) in ks.iter().zip(&counts) {
        // The RHS is the same for every stepper and pairing: shown once.
        let rows: &[(&str, &Counts)] = if k.cross && !k.pair && !k.vern7 {
            &[("step", st), ("rhs", rh)]
        } else {
            &[("step", st)]
        };
        for (what, c) in rows {
            println!(
                "   {:<30} {:>6.1} {:>6.1} {:>6.1} {:>5.2} {:>5.2} {:>6.1} {:>7.1} {:>7.1} {:>5.2}",
                format!("{} {what}", label(k)),
                c.n[0],
                c.n[1],
                c.n[2],
                c.n[3],
                c.n[4],
                c.n[5],
                c.flops(),
                c.vector_ops(),
                c.n[6],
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
                let ts = (k.steps)(ns, th, k.cross, k.pair, k.vern7);
                let tr = (k.rhs)(nr, th);
                b[j][0] = b[j][0].min(ts);
                b[j][1] = b[j][1].min(tr);
            }
        }
    }
    for (j, &th) in thr.iter().enumerate() {
        let pk = if j == 0 { p1 } else { pn };
        println!(
            "\n3.{} Kernel on {th} thread(s): per lane; GFLOP/s from the counts above; peak {pk:.1} GFLOP/s",
            j + 1
        );
        println!(
            "   {:<30} {:>5} {:>11} {:>8} {:>7} {:>8} {:>11} {:>8} {:>7} {:>8}",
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
        for (k, (b, (st, rh))) in ks.iter().zip(best.iter().zip(&counts)) {
            // Against one f64x8 batch with the same stepper.
            let base = ks
                .iter()
                .position(|o| o.name == "f64x8" && o.cross == k.cross && o.vern7 == k.vern7)
                .expect("an f64x8 kernel per stepper");
            let sps = th as f64 / b[j][0];
            let rps = th as f64 / b[j][1];
            let base_s = th as f64 / best[base][j][0];
            let base_r = th as f64 / best[base][j][1];
            let gs = sps * st.flops() / 1e9;
            let gr = rps * rh.flops() / 1e9;
            println!(
                "   {:<30} {:>5} {:>11.3e} {:>8.1} {:>7.1} {:>8.2} {:>11.3e} {:>8.1} {:>7.1} {:>8.2}",
                label(k),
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
        "\n4. Whole runs: batch::collect, {n} paper-light cases, 20+20 periods, lane-steps (accepted + rejected) per process CPU second"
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
