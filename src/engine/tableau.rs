//! Runge–Kutta steps over [`Real`] lanes: the adaptive embedded pairs
//! ([`Pair`]: Dormand–Prince 5(4), Verner 7(6)) and classic fixed-step RK4.
//!
//! Every step takes the derivative at the start of the step (`k1`) and returns
//! the one at its end, so the derivative is evaluated once per stage (DP5 is
//! FSAL: its seventh stage is the first of the next step; Verner's pair ends
//! with one evaluation at the new point, which is the next step's first
//! stage). Step size, error and accept/reject are per lane; the caller selects
//! lane by lane with masks.
//!
//! # Method
//! Dormand & Prince's RK5(4)7M pair with the error estimate of its embedded
//! fourth-order solution, and Verner's "most efficient" 7(6) pair (10 stages)
//! with that of its sixth-order one, both under the standard step controller
//! `h·min(fac_max, max(fac_min, 0.9·err^(−1/(q+1))))`, q the lower order
//! (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4–5). Each step is written
//! out stage by stage, so the compiler sees constant coefficients and no
//! zero terms.
//!
//! # References
//! J. R. Dormand, P. J. Prince, *A family of embedded Runge–Kutta formulae*,
//! J. Comput. Appl. Math. 6 (1980) 19–26.
//! J. H. Verner, *Numerically optimal Runge–Kutta pairs with interpolants*,
//! Numer. Algorithms 53 (2010) 383–396; coefficients of the pair
//! RKV76.IIa ("efficient"), rounded to f64.

use crate::lanes::{Mask, Real};

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Right-hand-side evaluations per accepted or rejected DP5 step (FSAL).
pub const DP5_STAGES: u64 = 6;
/// Right-hand-side evaluations per RK4 step (the first reuses the last).
pub const RK4_STAGES: u64 = 4;

/// The end of one step: new state, derivative there, what the right-hand side
/// reported there (`aux`), and for DP5 the local error estimate.
pub struct StepEnd<R, A, const N: usize> {
    pub y: [R; N],
    pub k: [R; N],
    pub aux: A,
    pub err: [R; N],
}

/// A right-hand side as a step's stages call it: the part that depends on
/// the time alone ([`Stages::at`]) apart from the rest ([`Stages::eval`]), so
/// that stages at one time share it (DP5's last stage and its end, Verner's
/// last two and its end, RK4's two midpoints). A closure `f(t, y)` is one
/// whose time-only part is the time itself.
pub trait Stages<R, const N: usize> {
    /// What an evaluation needs of its time alone.
    type At: Copy;
    /// What the right-hand side reports besides the derivative.
    type Aux;
    /// The time-only part at `t`.
    fn at(&self, t: R) -> Self::At;
    /// The derivative at `y` and the time of `at`.
    fn eval(&mut self, at: &Self::At, y: &[R; N]) -> ([R; N], Self::Aux);
    /// The derivative at `(t, y)`.
    #[inline(always)]
    fn call(&mut self, t: R, y: &[R; N]) -> ([R; N], Self::Aux) {
        let at = self.at(t);
        self.eval(&at, y)
    }
    /// What the time-only parts near one time can be derived from
    /// (the model's phase there, [`crate::engine::oscillator::Oscillator::phase`]).
    type Base: Copy;
    /// The base at `t`.
    fn base(&self, t: R) -> Self::Base;
    /// The time-only part at `t` = the base's time + `dt` (|ω dt| ≤ π/4).
    fn at_near(&self, t: R, base: &Self::Base, dt: R) -> Self::At;
    /// The derivative at `(t, y)`, `t` = the base's time + `dt`.
    #[inline(always)]
    fn call_near(&mut self, t: R, base: &Self::Base, dt: R, y: &[R; N]) -> ([R; N], Self::Aux) {
        let at = self.at_near(t, base, dt);
        self.eval(&at, y)
    }
}

impl<R: Copy, A, const N: usize, F: FnMut(R, &[R; N]) -> ([R; N], A)> Stages<R, N> for F {
    type At = R;
    type Aux = A;
    #[inline(always)]
    fn at(&self, t: R) -> R {
        t
    }
    #[inline(always)]
    fn eval(&mut self, t: &R, y: &[R; N]) -> ([R; N], A) {
        self(*t, y)
    }
    type Base = ();
    #[inline(always)]
    fn base(&self, _t: R) {}
    #[inline(always)]
    fn at_near(&self, t: R, _base: &(), _dt: R) -> R {
        t
    }
}

/// The time-only part at `t_end`: `at` (the one at `t_next`) where the two
/// times agree in every lane, as they do unless the step lands.
#[inline(always)]
fn at_end<R: Real, const N: usize, S: Stages<R, N>>(
    f: &S,
    at: S::At,
    t_next: R,
    t_end: R,
) -> S::At {
    if t_end.same(t_next).all() {
        at
    } else {
        f.at(t_end)
    }
}

#[inline(always)]
fn comb<R: Real, const N: usize>(y: &[R; N], h: R, terms: &[(f64, &[R; N])]) -> [R; N] {
    std::array::from_fn(|i| {
        let mut s = terms[0].1[i] * R::splat(terms[0].0);
        for &(c, k) in &terms[1..] {
            s = k[i].mul_add(R::splat(c), s);
        }
        s.mul_add(h, y[i])
    })
}

/// One Dormand–Prince 5(4) step of size `h` from `(t, y)` with `k1 = f(t, y)`.
///
/// `f(t, y)` returns the derivative and an auxiliary value; the last stage is
/// evaluated at exactly `t_end` (which the caller sets to `t + h`, or to a
/// landing time it wants hit without rounding).
#[inline(always)]
pub fn dp5_step<R: Real, A, const N: usize>(
    f: &mut impl Stages<R, N, Aux = A>,
    t: R,
    h: R,
    t_end: R,
    y: &[R; N],
    k1: &[R; N],
) -> StepEnd<R, A, N> {
    let st = |c: f64| R::splat(c).mul_add(h, t);
    let (k2, _) = f.call(st(C2), &comb(y, h, &[(A21, k1)]));
    let (k3, _) = f.call(st(C3), &comb(y, h, &[(A31, k1), (A32, &k2)]));
    let (k4, _) = f.call(st(C4), &comb(y, h, &[(A41, k1), (A42, &k2), (A43, &k3)]));
    let y5 = comb(y, h, &[(A51, k1), (A52, &k2), (A53, &k3), (A54, &k4)]);
    let (k5, _) = f.call(st(C5), &y5);
    let y6 = comb(
        y,
        h,
        &[(A61, k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
    );
    let a6 = f.at(t + h);
    let (k6, _) = f.eval(&a6, &y6);
    let yn = comb(
        y,
        h,
        &[(B1, k1), (B3, &k3), (B4, &k4), (B5, &k5), (B6, &k6)],
    );
    let (k7, aux) = f.eval(&at_end(f, a6, t + h, t_end), &yn);
    let z = [R::splat(0.0); N];
    let err = comb(
        &z,
        h,
        &[
            (E1, k1),
            (E3, &k3),
            (E4, &k4),
            (E5, &k5),
            (E6, &k6),
            (E7, &k7),
        ],
    );
    StepEnd {
        y: yn,
        k: k7,
        aux,
        err,
    }
}

/// One classic fourth-order Runge–Kutta step; `err` is zero.
#[inline(always)]
pub fn rk4_step<R: Real, A, const N: usize>(
    f: &mut impl Stages<R, N, Aux = A>,
    t: R,
    h: R,
    t_end: R,
    y: &[R; N],
    k1: &[R; N],
) -> StepEnd<R, A, N> {
    let half = R::splat(0.5) * h;
    let mid = f.at(t + half);
    let (k2, _) = f.eval(&mid, &comb(y, h, &[(0.5, k1)]));
    let (k3, _) = f.eval(&mid, &comb(y, h, &[(0.5, &k2)]));
    let a4 = f.at(t + h);
    let (k4, _) = f.eval(&a4, &comb(y, h, &[(1.0, &k3)]));
    let sixth = 1.0 / 6.0;
    let third = 1.0 / 3.0;
    let yn = comb(
        y,
        h,
        &[(sixth, k1), (third, &k2), (third, &k3), (sixth, &k4)],
    );
    let (k, aux) = f.eval(&at_end(f, a4, t + h, t_end), &yn);
    StepEnd {
        y: yn,
        k,
        aux,
        err: [R::splat(0.0); N],
    }
}

// Verner's efficient 7(6) pair: nodes, stage rows (a_i2 = 0 for i ≥ 4), the
// seventh-order weights and the error weights b − d̂ (d̂: the sixth order).
const V_C: [f64; 8] = [
    0.005,
    0.10888888888888888,
    0.16333333333333333,
    0.4555,
    0.6095094489978381,
    0.884,
    0.925,
    1.0,
];
const V_A3: [f64; 2] = [-1.07679012345679, 1.185679012345679];
const V_A4: [f64; 2] = [0.04083333333333333, 0.1225];
const V_A5: [f64; 3] = [0.6389139236255726, -2.455672638223657, 2.272258714598084];
const V_A6: [f64; 4] = [
    -2.6615773750187572,
    10.804513886456137,
    -8.3539146573962,
    0.820487594956657,
];
const V_A7: [f64; 5] = [
    6.067741434696771,
    -24.711273635911084,
    20.427517930788895,
    -1.9061579788166472,
    1.006172249242068,
];
const V_A8: [f64; 6] = [
    12.054670076253203,
    -49.75478495046899,
    41.142888638604674,
    -4.461760149974004,
    2.042334822239175,
    -0.09834843665406108,
];
const V_A9: [f64; 7] = [
    10.138146522881808,
    -42.6411360317175,
    35.76384003992257,
    -4.3480228403929075,
    2.0098622683770357,
    0.3487490460338272,
    -0.27143900510483127,
];
const V_A10: [f64; 6] = [
    -45.030072034298676,
    187.3272437654589,
    -154.02882369350186,
    18.56465306347536,
    -7.141809679295079,
    1.3088085781613785,
];
// Weights of stages 1, 4–9 (b₂ = b₃ = b₁₀ = 0).
const V_B: [f64; 7] = [
    0.04715561848627222,
    0.25750564298434153,
    0.2621665397741262,
    0.15216092656738558,
    0.49399691700324844,
    -0.29430311714032503,
    0.0813174723249511,
];
// Error weights of stages 1, 4–10.
const V_E: [f64; 8] = [
    0.0025470118799310456,
    -0.00965839487279575,
    0.0420647097563969,
    -0.0666822437469301,
    0.26500974646212816,
    -0.29430311714032503,
    0.0813174723249511,
    -0.020295184663356284,
];

/// Right-hand-side evaluations per attempted Verner 7(6) step: nine stages
/// after the first, and the derivative at the new point (the next first).
pub const VERN7_STAGES: u64 = 10;

/// One Verner 7(6) step of size `h` from `(t, y)` with `k1 = f(t, y)`; as
/// [`dp5_step`], the derivative at the end is evaluated at exactly `t_end`.
#[inline(always)]
pub fn vern7_step<R: Real, A, const N: usize>(
    f: &mut impl Stages<R, N, Aux = A>,
    t: R,
    h: R,
    t_end: R,
    y: &[R; N],
    k1: &[R; N],
) -> StepEnd<R, A, N> {
    let st = |c: f64| R::splat(c).mul_add(h, t);
    // Every stage's time-only part from one phase at mid-step: a step is at
    // most T/4, so each is within π/4 of it.
    let mid = f.base(st(0.5));
    let dt = |c: f64| R::splat(c - 0.5) * h;
    let (a3, a4, a5, a6) = (V_A3, V_A4, V_A5, V_A6);
    let (a7, a8, a9, a10) = (V_A7, V_A8, V_A9, V_A10);
    let (k2, _) = f.call_near(st(V_C[0]), &mid, dt(V_C[0]), &comb(y, h, &[(V_C[0], k1)]));
    let (k3, _) = f.call_near(
        st(V_C[1]),
        &mid,
        dt(V_C[1]),
        &comb(y, h, &[(a3[0], k1), (a3[1], &k2)]),
    );
    let (k4, _) = f.call_near(
        st(V_C[2]),
        &mid,
        dt(V_C[2]),
        &comb(y, h, &[(a4[0], k1), (a4[1], &k3)]),
    );
    let y5 = comb(y, h, &[(a5[0], k1), (a5[1], &k3), (a5[2], &k4)]);
    let (k5, _) = f.call_near(st(V_C[3]), &mid, dt(V_C[3]), &y5);
    let y6 = comb(
        y,
        h,
        &[(a6[0], k1), (a6[1], &k3), (a6[2], &k4), (a6[3], &k5)],
    );
    let (k6, _) = f.call_near(st(V_C[4]), &mid, dt(V_C[4]), &y6);
    let y7 = comb(
        y,
        h,
        &[
            (a7[0], k1),
            (a7[1], &k3),
            (a7[2], &k4),
            (a7[3], &k5),
            (a7[4], &k6),
        ],
    );
    let (k7, _) = f.call_near(st(V_C[5]), &mid, dt(V_C[5]), &y7);
    let y8 = comb(
        y,
        h,
        &[
            (a8[0], k1),
            (a8[1], &k3),
            (a8[2], &k4),
            (a8[3], &k5),
            (a8[4], &k6),
            (a8[5], &k7),
        ],
    );
    let (k8, _) = f.call_near(st(V_C[6]), &mid, dt(V_C[6]), &y8);
    let y9 = comb(
        y,
        h,
        &[
            (a9[0], k1),
            (a9[1], &k3),
            (a9[2], &k4),
            (a9[3], &k5),
            (a9[4], &k6),
            (a9[5], &k7),
            (a9[6], &k8),
        ],
    );
    let a9 = f.at_near(t + h, &mid, R::splat(0.5) * h);
    let (k9, _) = f.eval(&a9, &y9);
    let y10 = comb(
        y,
        h,
        &[
            (a10[0], k1),
            (a10[1], &k3),
            (a10[2], &k4),
            (a10[3], &k5),
            (a10[4], &k6),
            (a10[5], &k7),
        ],
    );
    let (k10, _) = f.eval(&a9, &y10);
    let b = V_B;
    let yn = comb(
        y,
        h,
        &[
            (b[0], k1),
            (b[1], &k4),
            (b[2], &k5),
            (b[3], &k6),
            (b[4], &k7),
            (b[5], &k8),
            (b[6], &k9),
        ],
    );
    let (kn, aux) = f.eval(&at_end(f, a9, t + h, t_end), &yn);
    let e = V_E;
    let z = [R::splat(0.0); N];
    let err = comb(
        &z,
        h,
        &[
            (e[0], k1),
            (e[1], &k4),
            (e[2], &k5),
            (e[3], &k6),
            (e[4], &k7),
            (e[5], &k8),
            (e[6], &k9),
            (e[7], &k10),
        ],
    );
    StepEnd {
        y: yn,
        k: kn,
        aux,
        err,
    }
}

/// An adaptive embedded pair: its step and what the controller and the
/// evaluation count need to know of it. The lane batch is compiled once per
/// pair, so every step is inlined with its constant coefficients.
pub trait Pair {
    /// Right-hand-side evaluations per attempted step.
    const EVALS: u64;
    /// The controller's factor err^(−1/k) for an error norm `err` > 0,
    /// before the safety factor and the clamps of [`next_step`]: DP5's
    /// k = 5 by `ln` and `exp`, Verner's k = 8 by three square roots.
    fn growth<R: Real>(err: R) -> R;
    /// The pair's order is above the quintic Hermite interpolant's (fifth),
    /// so what is located on it is refined ([`crate::engine::stepper`]): the
    /// extremes of x on side steps, the tangents at a crossing for its
    /// interpolated time. For DP5 the interpolant is at its order.
    const REFINE: bool;
    /// Each lane remembers the recurring places of its orbit
    /// ([`crate::engine::stepper`]): the first step after a crossing or the
    /// strobe landing is the one that worked there last period
    /// (`Batch::recall`), and a step is aimed at the phase of the last
    /// crossing (`Batch::aim`), whose impacts are then counted at the mode
    /// switches. Off for DP5, whose results stay as in earlier releases bit
    /// for bit (recall alone would save DP5 4 % of its evaluations at rtol
    /// 1e-8).
    const RECALL: bool;
    /// Lanes with smooth forcing step over τ = T/2 instead of landing on it
    /// (`Batch::glide` in [`crate::engine::stepper`]). Off for DP5, as
    /// [`Self::RECALL`].
    const GLIDE: bool;
    /// The record's quadratures (∫x, ∫x²) are error-controlled from the
    /// settle periods on ([`quadrature_norm`]), so a step is bounded by what
    /// x² needs rather than by a fixed h ≤ 1. Off for DP5, as
    /// [`Self::RECALL`].
    const QUADRATURE: bool;
    /// One step, as [`dp5_step`].
    fn step<R: Real, A, const N: usize>(
        f: &mut impl Stages<R, N, Aux = A>,
        t: R,
        h: R,
        t_end: R,
        y: &[R; N],
        k1: &[R; N],
    ) -> StepEnd<R, A, N>;
}

/// Dormand–Prince 5(4).
pub struct Dp5;
/// Verner's efficient 7(6).
pub struct Vern7;

impl Pair for Dp5 {
    const EVALS: u64 = DP5_STAGES;
    const REFINE: bool = false;
    const RECALL: bool = false;
    const GLIDE: bool = false;
    const QUADRATURE: bool = false;
    #[inline(always)]
    fn growth<R: Real>(err: R) -> R {
        (R::splat(-0.2) * err.ln()).exp()
    }
    #[inline(always)]
    fn step<R: Real, A, const N: usize>(
        f: &mut impl Stages<R, N, Aux = A>,
        t: R,
        h: R,
        t_end: R,
        y: &[R; N],
        k1: &[R; N],
    ) -> StepEnd<R, A, N> {
        dp5_step(f, t, h, t_end, y, k1)
    }
}

impl Pair for Vern7 {
    const EVALS: u64 = VERN7_STAGES;
    const REFINE: bool = true;
    const RECALL: bool = true;
    const GLIDE: bool = true;
    const QUADRATURE: bool = true;
    /// err^(−1/8) rather than the estimate's own err^(−1/7): three square
    /// roots and a division instead of `ln` and `exp` on the step's
    /// dependency chain, and the slightly damped response rejects fewer
    /// steps (on the work–precision grid at rtol 1e-5: 17 % fewer
    /// rejections, 0.6 % more accepted steps, 9 % less time;
    /// docs/PERFORMANCE.md, section 11).
    #[inline(always)]
    fn growth<R: Real>(err: R) -> R {
        R::splat(1.0) / err.sqrt().sqrt().sqrt()
    }
    #[inline(always)]
    fn step<R: Real, A, const N: usize>(
        f: &mut impl Stages<R, N, Aux = A>,
        t: R,
        h: R,
        t_end: R,
        y: &[R; N],
        k1: &[R; N],
    ) -> StepEnd<R, A, N> {
        vern7_step(f, t, h, t_end, y, k1)
    }
}

/// Hairer's scaled RMS error norm over the first `m` components.
#[inline(always)]
pub fn error_norm<R: Real, const N: usize>(
    err: &[R; N],
    y: &[R; N],
    yn: &[R; N],
    m: usize,
    rtol: R,
    atol: R,
) -> R {
    let mut s = R::splat(0.0);
    for i in 0..m {
        let sc = rtol.mul_add(y[i].abs().max(yn[i].abs()), atol);
        let q = err[i] / sc;
        s = q.mul_add(q, s);
    }
    (s * R::splat(1.0 / m as f64)).sqrt()
}

/// The error norm of the quadratures ∫(x − c) and ∫(x − c)² (the last two
/// components of `err`) over a step of size `h`, per unit of time against
/// `ax`, the size of x (and `ax`² that of x²): errors that stay under it
/// add up over a record to at most the tolerance's share of ∫|x| and ∫x².
/// The quadratures do not feed back into the solution, so only this norm
/// sees their error; x² oscillates at twice x's frequency, and a step that
/// x alone allows loses digits of x_rms.
#[inline(always)]
pub fn quadrature_norm<R: Real, const N: usize>(err: &[R; N], h: R, ax: R, rtol: R, atol: R) -> R {
    let e1 = err[N - 2] / (h * rtol.mul_add(ax, atol));
    let e2 = err[N - 1] / (h * rtol.mul_add(ax * ax, atol));
    e1.abs().max(e2.abs())
}

/// The next step size from an error norm and the pair's growth factor
/// ([`Pair::growth`]): grows at most 10×, shrinks at most 5×, never grows
/// right after a rejection.
#[inline(always)]
pub fn next_step<R: Real, P: Pair>(h: R, err: R, rejected_before: R::Mask) -> R {
    // The floor keeps the factor finite when the error vanishes.
    let fac = R::splat(0.9) * P::growth(err.max(R::splat(1e-30)));
    let hi = R::select(rejected_before, R::splat(1.0), R::splat(10.0));
    h * fac.min(hi).max(R::splat(0.2))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stepper of the test problem.
    type Stepper = fn(&mut F, f64, f64, f64, &[f64; 2], &[f64; 2]) -> StepEnd<f64, (), 2>;

    /// y″ = −y: global error after integrating to t = 2 with fixed steps.
    fn global_error(step: Stepper, n: usize) -> f64 {
        let mut f: F = |_t, y| ([y[1], -y[0]], ());
        let h = 2.0 / n as f64;
        let mut y = [1.0, 0.0];
        let mut k = f(0.0, &y).0;
        for i in 0..n {
            let t = i as f64 * h;
            let e = step(&mut f, t, h, t + h, &y, &k);
            y = e.y;
            k = e.k;
        }
        ((y[0] - 2f64.cos()).powi(2) + (y[1] + 2f64.sin()).powi(2)).sqrt()
    }
    type F = fn(f64, &[f64; 2]) -> ([f64; 2], ());

    #[test]
    fn observed_orders_are_five_and_four() {
        let p5 = (global_error(dp5_step, 20) / global_error(dp5_step, 40)).log2();
        let p4 = (global_error(rk4_step, 20) / global_error(rk4_step, 40)).log2();
        assert!((p5 - 5.0).abs() < 0.3, "DP5 order {p5}");
        assert!((p4 - 4.0).abs() < 0.2, "RK4 order {p4}");
    }

    #[test]
    fn observed_order_of_verner_is_seven() {
        let p7 = (global_error(vern7_step, 5) / global_error(vern7_step, 10)).log2();
        assert!((p7 - 7.0).abs() < 0.3, "Verner order {p7}");
        assert!(global_error(vern7_step, 10) < 1e-8);
    }

    #[test]
    fn verner_error_estimate_is_seventh_order_local() {
        // A nonlinear problem, so no stage can be exact by symmetry.
        let mut f = |_t: f64, y: &[f64; 2]| ([y[1], -y[0].sin()], ());
        let y = [1.0, 0.0];
        let k = f(0.0, &y).0;
        let e1 = vern7_step(&mut f, 0.0, 0.2, 0.2, &y, &k).err[0].abs();
        let e2 = vern7_step(&mut f, 0.0, 0.1, 0.1, &y, &k).err[0].abs();
        assert!((e1 / e2).log2() > 6.5, "{}", (e1 / e2).log2());
    }

    #[test]
    fn error_estimate_is_fifth_order_local() {
        let mut f: F = |_t, y| ([y[1], -y[0]], ());
        let y = [1.0, 0.0];
        let k = f(0.0, &y).0;
        let e1 = dp5_step(&mut f, 0.0, 0.1, 0.1, &y, &k).err[0].abs();
        let e2 = dp5_step(&mut f, 0.0, 0.05, 0.05, &y, &k).err[0].abs();
        assert!((e1 / e2).log2() > 4.5, "{}", (e1 / e2).log2());
    }
}
