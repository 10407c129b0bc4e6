//! Dense output of one trajectory: the time series behind a time-domain
//! plot, a phase portrait and a Poincaré map (`gearscan trace`).
//!
//! [`trace`] integrates one case of any [`Oscillator`] on the scalar path
//! and samples it at `per_period` evenly spaced phases of every forcing
//! period of a window; `gearscan trace` (`jobs::trace`) does that for a
//! scenario and writes the tables `trace`, `strobe` and `cases`.
//!
//! Time is kept as in the lane integrator ([`crate::engine::batch`]): a period index
//! and the in-period time τ ∈ [−T/2, T/2], τ = 0 at the strobe times. A
//! period starts at τ = 0 (phase 0), runs to τ = T/2, wraps to −T/2 (where
//! the model's [`Oscillator::half_jump`] is applied to y′) and ends at τ = 0
//! again (phase 1 = phase 0 of the next period). Phase φ ∈ [0, ½) is
//! τ = φT, phase φ ∈ [½, 1) is τ = (φ − 1)T, so phase ½ is the state just
//! after the wrap. Every output time is landed on exactly (steps are clipped
//! to it), never interpolated.

use std::f64::consts::PI;

use crate::engine::batch::{Method, Settings};
use crate::engine::oscillator::Oscillator;
use crate::engine::record::Status;
use crate::engine::tableau::{dp5_step, error_norm, next_step};

/// Tolerance of the trace's DP5 steps when the scenario steps with RK4
/// (the trace always steps adaptively, since it lands on every output time).
pub const RK4_TRACE_TOL: f64 = 1e-9;

/// One sample of a trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracePoint {
    /// Time since the start of the traced window.
    pub t: f64,
    /// Period of the window the sample is in, from 0 (the window's end
    /// point is phase 0 of period `periods`).
    pub period: u32,
    /// Fraction of the period, in [0, 1).
    pub phase: f64,
    /// In-period time τ ∈ [−T/2, T/2) of the sample.
    pub tau: f64,
    /// Observed displacement x and x′.
    pub x: f64,
    pub xd: f64,
}

/// A traced trajectory.
#[derive(Clone, Debug)]
pub struct Trace {
    pub points: Vec<TracePoint>,
    /// `Ok`, or why the trace stopped early (the points up to there are kept).
    pub status: Status,
    pub steps: u64,
    pub rejected: u64,
}

/// Step size control of the scalar loop.
struct Stepper {
    rtol: f64,
    atol: f64,
    h: f64,
    h_max: f64,
    h_min: f64,
    rejected: bool,
    steps: u64,
    rejects: u64,
    max_steps: u64,
    limit: f64,
}

/// Integrate one case from observed `(x, x′)` at phase 0, first `skip`
/// periods without output, then `periods` periods with `per_period` samples
/// each (phases `j / per_period`), plus the window's end point.
///
/// Returns the samples in time order. A state that stops being finite or
/// exceeds `settings.diverge_limit` ends the trace with status `Diverged`, a
/// collapsing step or more than `settings.max_steps` steps with `Stalled`.
///
/// # Method
/// Scalar Dormand–Prince 5(4) ([`dp5_step`]) with the lane integrator's
/// step controller and error norm, at the tolerances of `settings.method`
/// ([`RK4_TRACE_TOL`] under RK4), on the same state as the lanes: (y, y′),
/// and with `settings.lyapunov` also two tangent vectors (renormalised every
/// period), whose error control refines the steps where x crosses the
/// backlash edge exactly as in [`crate::engine::batch`]. Every step is clipped to land
/// on the next output time, on τ = T/2 (where y′ takes the model's
/// half-period jump) and on τ = 0, so the samples at phase 0 are the strobe
/// samples of the lanes up to the integration error.
pub fn trace<M: Oscillator>(
    model: &M,
    p: &M::Params,
    settings: &Settings,
    start: (f64, f64),
    skip: u32,
    periods: u32,
    per_period: u32,
) -> Trace {
    if settings.lyapunov {
        trace_n::<M, 6>(model, p, settings, start, skip, periods, per_period)
    } else {
        trace_n::<M, 2>(model, p, settings, start, skip, periods, per_period)
    }
}

/// [`trace`] on a state of `N` components: y, y′ and (N = 6) two tangents.
fn trace_n<M: Oscillator, const N: usize>(
    model: &M,
    p: &M::Params,
    settings: &Settings,
    start: (f64, f64),
    skip: u32,
    periods: u32,
    per_period: u32,
) -> Trace {
    let (rtol, atol) = match settings.method {
        Method::Dp54 { rtol, atol } => (rtol, atol),
        Method::Rk4 { .. } => (RK4_TRACE_TOL, RK4_TRACE_TOL),
    };
    let omega = model.omega(p);
    let t_per = 2.0 * PI / omega;
    let half = 0.5 * t_per;
    let mut lanes = model.new_lanes::<f64>();
    model.load(&mut lanes, 0, p);
    let f = |t: f64, s: &[f64; N]| {
        let e = model.eval(&lanes, t, s[0], s[1]);
        let mut d = [0.0; N];
        d[0] = s[1];
        d[1] = e.acc;
        if N == 6 {
            d[2] = s[3];
            d[3] = e.dacc_dy.mul_add(s[2], e.dacc_dv * s[3]);
            d[4] = s[5];
            d[5] = e.dacc_dy.mul_add(s[4], e.dacc_dv * s[5]);
        }
        (d, e)
    };
    let (y0, v0) = model.to_state(p, start.0, start.1);
    let mut y = [0.0; N];
    y[0] = y0;
    y[1] = v0;
    if N == 6 {
        y[2] = 1.0;
        y[5] = 1.0;
    }
    let mut tau = 0.0;
    let mut k1 = f(tau, &y).0;
    let jump = model.half_jump(p).unwrap_or(0.0);
    let h_max = (t_per / 4.0).min(1.0);
    let mut st = Stepper {
        rtol,
        atol,
        h: 1e-3f64.min(h_max),
        h_max,
        h_min: 1e-12 * t_per,
        rejected: false,
        steps: 0,
        rejects: 0,
        max_steps: settings.max_steps,
        limit: settings.diverge_limit,
    };
    let n = per_period.max(1);
    let mut points = Vec::with_capacity((periods as usize) * n as usize + 1);
    let mut status = Status::Ok;
    // Phase j/n of the first half at τ = jT/n, of the second at −(n − j)T/n.
    let first_half: Vec<u32> = (1..n).filter(|&j| 2 * j < n).collect();
    let second_half: Vec<u32> = (1..n).filter(|&j| 2 * j >= n).collect();
    let tau_of = |j: u32| {
        if 2 * j < n {
            j as f64 * t_per / n as f64
        } else {
            -((n - j) as f64) * t_per / n as f64
        }
    };
    let sample = |period: u32, phase: f64, tau: f64, y: &[f64; N]| {
        let e = model.eval(&lanes, tau, y[0], y[1]);
        TracePoint {
            t: (period as f64 + phase) * t_per,
            period,
            phase,
            tau,
            x: e.x,
            xd: e.xd,
        }
    };
    'periods: for k in 0..skip + periods {
        let out = k >= skip;
        let w = k.saturating_sub(skip);
        if out {
            points.push(sample(w, 0.0, tau, &y));
        }
        let mut go = |target: f64, tau: &mut f64, y: &mut [f64; N], k1: &mut [f64; N]| {
            advance(&f, &mut st, tau, y, k1, target)
        };
        for &j in if out { &first_half[..] } else { &[] } {
            if let Err(s) = go(tau_of(j), &mut tau, &mut y, &mut k1) {
                status = s;
                break 'periods;
            }
            points.push(sample(w, j as f64 / n as f64, tau, &y));
        }
        if let Err(s) = go(half, &mut tau, &mut y, &mut k1) {
            status = s;
            break 'periods;
        }
        tau = -half;
        y[1] += jump;
        k1 = f(tau, &y).0;
        for &j in if out { &second_half[..] } else { &[] } {
            if let Err(s) = go(tau_of(j), &mut tau, &mut y, &mut k1) {
                status = s;
                break 'periods;
            }
            points.push(sample(w, j as f64 / n as f64, tau, &y));
        }
        if let Err(s) = go(0.0, &mut tau, &mut y, &mut k1) {
            status = s;
            break 'periods;
        }
        tau = 0.0;
        if N == 6 {
            orthonormalize(&mut y);
            k1 = f(tau, &y).0;
        }
        if out && k + 1 == skip + periods {
            points.push(sample(periods, 0.0, tau, &y));
        }
    }
    Trace {
        points,
        status,
        steps: st.steps,
        rejected: st.rejects,
    }
}

/// Gram–Schmidt on the two tangent vectors (components 2..6), as the lanes
/// do once per period.
fn orthonormalize<const N: usize>(y: &mut [f64; N]) {
    let (ax, av, bx, bv) = (y[2], y[3], y[4], y[5]);
    let r1 = ax.hypot(av);
    let (qx, qv) = (ax / r1, av / r1);
    let d = bx * qx + bv * qv;
    let (cx, cv) = (bx - d * qx, bv - d * qv);
    let r2 = cx.hypot(cv);
    y[2] = qx;
    y[3] = qv;
    y[4] = cx / r2;
    y[5] = cv / r2;
}

/// Step from `tau` to exactly `target` (≥ `tau`), as the lanes do: a step
/// that would leave a sliver is stretched to land.
fn advance<E, const N: usize>(
    f: &impl Fn(f64, &[f64; N]) -> ([f64; N], E),
    st: &mut Stepper,
    tau: &mut f64,
    y: &mut [f64; N],
    k1: &mut [f64; N],
    target: f64,
) -> std::result::Result<(), Status> {
    let mut f = |t: f64, s: &[f64; N]| f(t, s);
    while *tau < target {
        let rem = target - *tau;
        let land = st.h * 1.01 >= rem;
        let h = if land { rem } else { st.h };
        let t_end = if land { target } else { *tau + h };
        let end = dp5_step(&mut f, *tau, h, t_end, y, k1);
        let errn = error_norm(&end.err, y, &end.y, N, st.rtol, st.atol);
        let accept = errn <= 1.0;
        let hn = next_step(h, errn, st.rejected);
        let hn = if accept && land { hn.max(st.h) } else { hn };
        st.h = hn.min(st.h_max);
        st.rejected = !accept;
        if accept {
            *y = end.y;
            *k1 = end.k;
            *tau = t_end;
            st.steps += 1;
        } else {
            st.rejects += 1;
        }
        let bad = |v: f64| !v.is_finite() || v.abs() > st.limit;
        if !errn.is_finite() || bad(y[0]) || bad(y[1]) {
            return Err(Status::Diverged);
        }
        if st.h < st.h_min || st.steps + st.rejects > st.max_steps {
            return Err(Status::Stalled);
        }
        if accept && land {
            break;
        }
    }
    Ok(())
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::duffing::{Duffing, DuffingParams};

    #[test]
    fn linear_oscillator_matches_its_exact_solution() {
        // x″ + δx′ + x = γ cos ωt from x = x′ = 0 (Duffing with β = 0).
        let p = DuffingParams {
            omega: 1.3,
            delta: 0.2,
            alpha: 1.0,
            beta: 0.0,
            gamma: 0.7,
        };
        let s = Settings {
            method: Method::Dp54 {
                rtol: 1e-10,
                atol: 1e-10,
            },
            ..Settings::default()
        };
        let tr = trace(&Duffing, &p, &s, (0.0, 0.0), 2, 3, 16);
        assert_eq!(tr.status, Status::Ok);
        assert_eq!(tr.points.len(), 3 * 16 + 1);
        // Steady-state amplitude and phase of the particular solution.
        let (w, d) = (p.omega, p.delta);
        let den = (1.0 - w * w).powi(2) + (d * w).powi(2);
        let (a, b) = (p.gamma * (1.0 - w * w) / den, p.gamma * d * w / den);
        // Homogeneous part from x(0) = x′(0) = 0.
        let wd = (1.0 - d * d / 4.0).sqrt();
        let (c1, c2) = (-a, -(b * w + d / 2.0 * a) / wd);
        let t_per = 2.0 * PI / w;
        for q in &tr.points {
            let t = q.t + 2.0 * t_per;
            let decay = (-d / 2.0 * t).exp();
            let x = a * (w * t).cos()
                + b * (w * t).sin()
                + decay * (c1 * (wd * t).cos() + c2 * (wd * t).sin());
            assert!((q.x - x).abs() < 1e-8, "t = {t}: {} vs {x}", q.x);
        }
        assert_eq!(tr.points[16].period, 1);
        assert_eq!(tr.points[8].phase, 0.5);
        assert!((tr.points[8].tau + 0.5 * t_per).abs() < 1e-15);
        assert_eq!(tr.points.last().unwrap().period, 3);
    }
}
