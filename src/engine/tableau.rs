//! Runge–Kutta steps over [`Real`] lanes: adaptive Dormand–Prince 5(4) and
//! classic fixed-step RK4.
//!
//! Both take the derivative at the start of the step (`k1`) and return the one
//! at its end, so the derivative is evaluated once per stage (DP5 is FSAL: its
//! seventh stage is the first of the next step). Step size, error and
//! accept/reject are per lane; the caller selects lane by lane with masks.
//!
//! # Method
//! Dormand & Prince's RK5(4)7M pair with the error estimate of its embedded
//! fourth-order solution and the standard step controller
//! `h·min(fac_max, max(fac_min, 0.9·err^(−1/5)))` (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, §II.4–5).
//!
//! # References
//! J. R. Dormand, P. J. Prince, *A family of embedded Runge–Kutta formulae*,
//! J. Comput. Appl. Math. 6 (1980) 19–26.

use crate::lanes::Real;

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
    f: &mut impl FnMut(R, &[R; N]) -> ([R; N], A),
    t: R,
    h: R,
    t_end: R,
    y: &[R; N],
    k1: &[R; N],
) -> StepEnd<R, A, N> {
    let st = |c: f64| R::splat(c).mul_add(h, t);
    let (k2, _) = f(st(C2), &comb(y, h, &[(A21, k1)]));
    let (k3, _) = f(st(C3), &comb(y, h, &[(A31, k1), (A32, &k2)]));
    let (k4, _) = f(st(C4), &comb(y, h, &[(A41, k1), (A42, &k2), (A43, &k3)]));
    let y5 = comb(y, h, &[(A51, k1), (A52, &k2), (A53, &k3), (A54, &k4)]);
    let (k5, _) = f(st(C5), &y5);
    let y6 = comb(
        y,
        h,
        &[(A61, k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
    );
    let (k6, _) = f(t + h, &y6);
    let yn = comb(
        y,
        h,
        &[(B1, k1), (B3, &k3), (B4, &k4), (B5, &k5), (B6, &k6)],
    );
    let (k7, aux) = f(t_end, &yn);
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
    f: &mut impl FnMut(R, &[R; N]) -> ([R; N], A),
    t: R,
    h: R,
    t_end: R,
    y: &[R; N],
    k1: &[R; N],
) -> StepEnd<R, A, N> {
    let half = R::splat(0.5) * h;
    let (k2, _) = f(t + half, &comb(y, h, &[(0.5, k1)]));
    let (k3, _) = f(t + half, &comb(y, h, &[(0.5, &k2)]));
    let (k4, _) = f(t + h, &comb(y, h, &[(1.0, &k3)]));
    let sixth = 1.0 / 6.0;
    let third = 1.0 / 3.0;
    let yn = comb(
        y,
        h,
        &[(sixth, k1), (third, &k2), (third, &k3), (sixth, &k4)],
    );
    let (k, aux) = f(t_end, &yn);
    StepEnd {
        y: yn,
        k,
        aux,
        err: [R::splat(0.0); N],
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

/// The next step size from an error norm: grows at most 10×, shrinks at most
/// 5×, never grows right after a rejection.
#[inline(always)]
pub fn next_step<R: Real>(h: R, err: R, rejected_before: R::Mask) -> R {
    // err^(−1/5); the floor keeps ln finite when the error vanishes.
    let fac = R::splat(0.9) * (R::splat(-0.2) * err.max(R::splat(1e-30)).ln()).exp();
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
    fn error_estimate_is_fifth_order_local() {
        let mut f: F = |_t, y| ([y[1], -y[0]], ());
        let y = [1.0, 0.0];
        let k = f(0.0, &y).0;
        let e1 = dp5_step(&mut f, 0.0, 0.1, 0.1, &y, &k).err[0].abs();
        let e2 = dp5_step(&mut f, 0.0, 0.05, 0.05, &y, &k).err[0].abs();
        assert!((e1 / e2).log2() > 4.5, "{}", (e1 / e2).log2());
    }
}
