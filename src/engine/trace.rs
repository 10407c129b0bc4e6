//! Dense output of one trajectory: the time series behind a time-domain
//! plot, a phase portrait and a Poincaré map (`gearscan trace`).
//!
//! [`trace_case`] runs one case exactly as every command runs it, in the
//! lane batch ([`crate::engine::stepper`]) with the run's stepper
//! (crossing-aware by default), and samples it at `per_period` evenly
//! spaced phases of every forcing period of a window ([`TracePoint`],
//! phases as in [`crate::engine::sample`]). The phase-0 rows are the
//! batch's own landings on τ = 0, so they are the case's strobe samples
//! bit for bit; the other phases are side steps to the sample times that
//! leave the case's trajectory untouched, so a traced case and the same
//! case in a grid are one computation.

use std::sync::Mutex;
use std::sync::atomic::AtomicUsize;

use crate::engine::oscillator::Oscillator;
use crate::engine::record::{CaseRecord, Status};
use crate::engine::sample::Sampler;
pub use crate::engine::sample::TracePoint;
use crate::engine::settings::{Chain, Periods, Settings};
use crate::engine::state::{WITH_TANGENTS, WITHOUT_TANGENTS};
use crate::engine::stepper::Batch;
use crate::lanes::{Mask, Real, Wide};

/// A traced trajectory.
#[derive(Clone, Debug)]
pub struct Trace {
    pub points: Vec<TracePoint>,
    /// `Ok`, or why the case stopped early (the points up to there are kept).
    pub status: Status,
    pub steps: u64,
    pub rejected: u64,
}

/// Integrate one case of `p` from observed `(x, x′)` at phase 0 for `skip`
/// periods without output, then `periods` periods with `per_period` samples
/// each (phases `j / per_period`), plus the window's end point: the
/// [`trace_case`] of a case with transient `skip` and record `periods`.
pub fn trace<M: Oscillator>(
    model: &M,
    p: &M::Params,
    settings: &Settings,
    start: (f64, f64),
    skip: u32,
    periods: u32,
    per_period: u32,
) -> Trace {
    let s = Settings {
        transient: Periods::Fixed(skip),
        record: Periods::Fixed(periods),
        ..settings.clone()
    };
    trace_case(model, p, &s, Some(start), (0, periods), per_period).0
}

/// Run one case of `p` from `start` (observed (x, x′) at phase 0, `None`:
/// the model's rest state) as [`crate::engine::batch::run`] does, with the
/// transient of `settings` and at least `window.1` recorded periods, and
/// sample the recorded periods `window.0..window.1` (counted from the end of
/// the transient) at `per_period` phases each, plus phase 0 of period
/// `window.1`. Returns the trace and the case's record.
///
/// The case runs in lanes of the build's width ([`Wide`]), so that it is bit
/// for bit the case of a grid or a sweep started from the same state.
pub fn trace_case<M: Oscillator>(
    model: &M,
    p: &M::Params,
    settings: &Settings,
    start: Option<(f64, f64)>,
    window: (u32, u32),
    per_period: u32,
) -> (Trace, CaseRecord<M::Params>) {
    let (n_t, n_s) = settings.periods(model.omega(p));
    // Exactly the periods asked for: no extended records.
    let s = Settings {
        transient: Periods::Fixed(n_t),
        record: Periods::Fixed(n_s.max(window.1)),
        extend: 0,
        ..settings.clone()
    };
    let chains = [Chain::single(0, p.clone(), start)];
    let from_to = (n_t + window.0, n_t + window.1);
    if s.lyapunov {
        traced::<Wide, M, WITH_TANGENTS>(model, &s, &chains, from_to, per_period)
    } else {
        traced::<Wide, M, WITHOUT_TANGENTS>(model, &s, &chains, from_to, per_period)
    }
}

/// [`trace_case`] in one lane of a batch over a state of `N` components,
/// sampling the periods `from..to` counted from the case's start.
fn traced<R: Real, M: Oscillator, const N: usize>(
    model: &M,
    s: &Settings,
    chains: &[Chain<M::Params>; 1],
    (from, to): (u32, u32),
    per_period: u32,
) -> (Trace, CaseRecord<M::Params>) {
    let next = AtomicUsize::new(0);
    let out = Mutex::new(None);
    let sink = |r: CaseRecord<M::Params>| {
        *out.lock().expect("no panics while holding the lock") = Some(r);
    };
    let mut b = Batch::<R, M, N>::new(model, s, chains, &next, &sink);
    b.start(1);
    let t_per = 2.0 * std::f64::consts::PI / model.omega(&chains[0].points[0]);
    let mut sampler = Sampler::new(from, to, per_period, t_per);
    // Phase 0 of the case's first period is its start (later ones land).
    let (x, v) = (b.jet.x.lane(0), b.jet.v.lane(0));
    let at = sampler.period_start(0, x, v);
    b.sample_at = b.sample_at.with_lane(0, at);
    b.slots[0].sampler = Some(sampler);
    while b.active.any() {
        b.step_any::<true>();
    }
    let points = b.slots[0]
        .sampler
        .take()
        .expect("the traced lane keeps its sampler")
        .points;
    drop(b);
    let record = out
        .into_inner()
        .expect("no panics while holding the lock")
        .expect("the case ends with a record");
    let trace = Trace {
        points,
        status: record.status,
        steps: record.steps,
        rejected: record.rejected,
    };
    (trace, record)
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::engine::oscillator::Eval;
    use crate::engine::settings::Method;
    use crate::lanes::Real;

    /// `x″ + δx′ + x = γ cos ωt`: a forced linear oscillator, whose exact
    /// solution the trace must follow (the engine knows no model of its own).
    struct Linear;

    #[derive(Clone, Debug)]
    struct LinearParams {
        omega: f64,
        delta: f64,
        gamma: f64,
    }

    impl Oscillator for Linear {
        type Params = LinearParams;
        type Lanes<R: Real> = [R; 3];
        fn new_lanes<R: Real>(&self) -> [R; 3] {
            [R::splat(1.0), R::splat(0.0), R::splat(0.0)]
        }
        fn load<R: Real>(&self, l: &mut [R; 3], i: usize, p: &LinearParams) {
            for (k, v) in [p.omega, p.delta, p.gamma].into_iter().enumerate() {
                l[k] = l[k].with_lane(i, v);
            }
        }
        fn eval<R: Real>(&self, l: &[R; 3], tau: R, y: R, v: R) -> Eval<R> {
            let (_, c) = (l[0] * tau).sin_cos();
            let acc = l[2] * c - l[1] * v - y;
            Eval {
                acc,
                dacc_dy: R::splat(-1.0),
                dacc_dv: -l[1],
                x: y,
                xd: v,
                xdd: acc,
            }
        }
        crate::engine::oscillator::drive_is_time!();

        fn omega(&self, p: &LinearParams) -> f64 {
            p.omega
        }
        fn with_omega(&self, p: &LinearParams, omega: f64) -> LinearParams {
            LinearParams { omega, ..p.clone() }
        }
        fn rest(&self, _p: &LinearParams) -> (f64, f64) {
            (0.0, 0.0)
        }
        fn mean_trace(&self, p: &LinearParams) -> f64 {
            -p.delta
        }
    }

    #[test]
    fn linear_oscillator_matches_its_exact_solution() {
        // x″ + δx′ + x = γ cos ωt from x = x′ = 0.
        let p = LinearParams {
            omega: 1.3,
            delta: 0.2,
            gamma: 0.7,
        };
        let s = Settings {
            method: Method::Dp54 {
                rtol: 1e-10,
                atol: 1e-10,
            },
            ..Settings::default()
        };
        let tr = trace(&Linear, &p, &s, (0.0, 0.0), 2, 3, 16);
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
