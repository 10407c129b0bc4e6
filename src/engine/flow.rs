//! Ensembles of first-order systems `dy/dt = f(t, y)` in SIMD lanes: the
//! engine of [`crate::engine::batch`] without the gear model, for published ensemble
//! benchmarks (the Lorenz protocol of the DiffEqGPU paper, the driven
//! pendulum of pyBasin/bSTAB) and any other small N-dimensional flow.
//!
//! A [`Flow`] is written once over [`Real`] and evaluated for `R::LANES`
//! cases at a time, each lane with its own parameters. Two drivers spread a
//! list of [`Case`]s over `threads` rayon workers, each worker pulling work
//! from one shared atomic counter:
//!
//! * [`FlowMethod::Rk4`] (and [`FlowMethod::Dp5Fixed`]): fixed steps, every lane in
//!   lockstep; a worker claims [`GROUPS`] × `R::LANES` cases at a time and
//!   steps its groups one after another inside the step loop, so the
//!   out-of-order core overlaps their independent dependency chains (four
//!   groups: 1.9× faster than one for Lorenz in f64x8). RK4 here folds the
//!   constant step into its coefficients (one `mul_add` per stage and
//!   component), which runs Lorenz 25% faster than the general
//!   [`crate::engine::tableau::rk4_step`]; DP5 reuses [`dp5_step`].
//! * [`FlowMethod::Dp54`]: adaptive Dormand–Prince 5(4) with per-lane step size,
//!   accept/reject and clock; a lane that reaches the end time is written out
//!   and refilled with the next case of the queue at once, so lanes stay busy
//!   although cases take different numbers of steps. The step control is
//!   the lane batch's ([`crate::engine::control`]).
//!
//! In the lane loop everything is masks and selects: no branch depends on a
//! lane's value except the rare "did any lane finish?" test, and the only
//! divisions are the error norm's (`crate::engine::tableau::error_norm`). A case's
//! result depends only on its own lane, never on its neighbours, its position
//! in a batch or the number of threads: results are bitwise reproducible for
//! a given lane type. With `f64` as the lane type the same code is the scalar
//! oracle; the vector types agree with it bitwise for fixed steps (Lorenz;
//! the pendulum's [`sin_any`](crate::lanes::sin_any) is the same arithmetic in every lane type too)
//! and to rounding for adaptive steps, whose controller calls `ln`/`exp`
//! (`std`'s for `f64`, `wide`'s polynomials for vectors).

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::engine::control::{accepted, next_size, trial};
use crate::engine::record::Status;
use crate::engine::tableau::{Dp5, dp5_step, error_norm};
use crate::lanes::{Mask, Real};

/// A first-order system of `N` equations with per-lane parameters.
pub trait Flow<const N: usize>: Sync {
    /// The parameters of one case.
    type Params: Copy + Send + Sync;
    /// The parameters of `R::LANES` cases, one per lane.
    type Lanes<R: Real>: Copy + Send;
    /// Lane parameters with every lane holding a valid (harmless) case.
    fn new_lanes<R: Real>(&self) -> Self::Lanes<R>;
    /// Put case parameters `p` into lane `i`.
    fn load<R: Real>(&self, lanes: &mut Self::Lanes<R>, i: usize, p: &Self::Params);
    /// The derivative `f(t, y)` in every lane.
    fn rhs<R: Real>(&self, lanes: &Self::Lanes<R>, t: R, y: &[R; N]) -> [R; N];
}

/// One trajectory to integrate: parameters and initial state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Case<P, const N: usize> {
    pub params: P,
    pub y0: [f64; N],
}

/// The end of one trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowEnd<const N: usize> {
    /// State at the end time (or where it stopped, for a failed case).
    pub y: [f64; N],
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (adaptive only).
    pub rejects: u64,
    pub status: Status,
}

impl<const N: usize> Default for FlowEnd<N> {
    fn default() -> Self {
        FlowEnd {
            y: [f64::NAN; N],
            steps: 0,
            rejects: 0,
            status: Status::Ok,
        }
    }
}

/// The stepping method of an ensemble run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlowMethod {
    /// Classic RK4 with `steps` equal steps over the span (the step folded
    /// into the coefficients: agrees with [`crate::engine::tableau::rk4_step`] to
    /// rounding, not bitwise).
    Rk4 { steps: u64 },
    /// Dormand–Prince 5(4)'s fifth-order solution with `steps` equal steps
    /// (no error control; six evaluations per step like Tsit5).
    Dp5Fixed { steps: u64 },
    /// Adaptive Dormand–Prince 5(4) with Hairer's RMS error norm, initial
    /// step `h0`, and at most `max_steps` attempted steps per case.
    Dp54 {
        rtol: f64,
        atol: f64,
        h0: f64,
        max_steps: u64,
    },
}

/// Cases claimed at once by a fixed-step worker, in units of `R::LANES`:
/// groups stepped in turn inside the step loop to overlap their latency.
pub const GROUPS: usize = 4;

/// Batches of `R::LANES` lanes an adaptive worker steps in turn (two: 11%
/// faster than one for the pendulum in f64x8, four gains nothing more).
pub const ADAPTIVE_GROUPS: usize = 2;

/// Integrate every case over `span` with `method` on `threads` threads (0:
/// all cores) in lanes of `R`; the outcomes in case order.
pub fn integrate<R: Real, F: Flow<N>, const N: usize>(
    flow: &F,
    cases: &[Case<F::Params, N>],
    span: (f64, f64),
    method: FlowMethod,
    threads: usize,
) -> Vec<FlowEnd<N>> {
    let next = AtomicUsize::new(0);
    let done = Mutex::new(Vec::with_capacity(cases.len()));
    let pool = super::batch::pool(threads);
    let per_claim = match method {
        FlowMethod::Dp54 { .. } => 1,
        _ => GROUPS * R::LANES,
    };
    let workers = pool
        .current_num_threads()
        .min(cases.len().div_ceil(per_claim))
        .max(1);
    pool.scope(|s| {
        for _ in 0..workers {
            s.spawn(|_| {
                let mut out = Vec::new();
                match method {
                    FlowMethod::Rk4 { steps } => {
                        fixed::<R, F, N>(flow, cases, span, steps, false, &next, &mut out)
                    }
                    FlowMethod::Dp5Fixed { steps } => {
                        fixed::<R, F, N>(flow, cases, span, steps, true, &next, &mut out)
                    }
                    FlowMethod::Dp54 { .. } => {
                        let mut batches: [Adaptive<R, F, N>; ADAPTIVE_GROUPS] =
                            std::array::from_fn(|_| {
                                Adaptive::new(flow, cases, span, method, &next)
                            });
                        adaptive(&mut batches, &mut out)
                    }
                }
                done.lock()
                    .expect("no panics while holding the lock")
                    .extend(out);
            });
        }
    });
    let mut results = vec![FlowEnd::default(); cases.len()];
    for (i, o) in done.into_inner().expect("no panics while holding the lock") {
        results[i] = o;
    }
    results
}

/// Lane `i` of each component.
fn lane_of<R: Real, const N: usize>(y: &[R; N], i: usize) -> [f64; N] {
    std::array::from_fn(|k| y[k].lane(i))
}

/// The fixed-step driver: claim `GROUPS` lane groups, step them in lockstep,
/// write them out, repeat until the queue is empty.
fn fixed<R: Real, F: Flow<N>, const N: usize>(
    flow: &F,
    cases: &[Case<F::Params, N>],
    (t0, t1): (f64, f64),
    steps: u64,
    dp5: bool,
    next: &AtomicUsize,
    out: &mut Vec<(usize, FlowEnd<N>)>,
) {
    let block = GROUPS * R::LANES;
    let h = (t1 - t0) / steps as f64;
    loop {
        let first = next.fetch_add(block, Ordering::Relaxed);
        if first >= cases.len() {
            return;
        }
        let n = block.min(cases.len() - first);
        // Lanes past the end of the list repeat the block's first case.
        let case = |g: usize, i: usize| {
            let j = g * R::LANES + i;
            &cases[first + if j < n { j } else { 0 }]
        };
        let mut lanes = [flow.new_lanes::<R>(); GROUPS];
        let mut y = [[R::splat(0.0); N]; GROUPS];
        for g in 0..GROUPS {
            for i in 0..R::LANES {
                let c = case(g, i);
                flow.load(&mut lanes[g], i, &c.params);
                for (yk, &v) in y[g].iter_mut().zip(&c.y0) {
                    *yk = yk.with_lane(i, v);
                }
            }
        }
        let mut k1: [[R; N]; GROUPS] =
            std::array::from_fn(|g| flow.rhs(&lanes[g], R::splat(t0), &y[g]));
        let hv = R::splat(h);
        let coef = [R::splat(0.5 * h), hv, R::splat(h / 6.0), R::splat(h / 3.0)];
        for s in 0..steps {
            let t = R::splat(t0 + s as f64 * h);
            let t_end = R::splat(if s + 1 == steps {
                t1
            } else {
                t0 + (s + 1) as f64 * h
            });
            for g in 0..GROUPS {
                let l = &lanes[g];
                if dp5 {
                    let mut f = |t: R, y: &[R; N]| (flow.rhs(l, t, y), ());
                    let end = dp5_step(&mut f, t, hv, t_end, &y[g], &k1[g]);
                    (y[g], k1[g]) = (end.y, end.k);
                } else {
                    let mut f = |t: R, y: &[R; N]| flow.rhs(l, t, y);
                    (y[g], k1[g]) = rk4_scaled(&mut f, t, &coef, t_end, &y[g], &k1[g]);
                }
            }
        }
        for (g, yg) in y.iter().enumerate() {
            for i in 0..R::LANES {
                let j = g * R::LANES + i;
                if j >= n {
                    break;
                }
                let yi = lane_of(yg, i);
                let status = if yi.iter().all(|v| v.is_finite()) {
                    Status::Ok
                } else {
                    Status::Diverged
                };
                out.push((
                    first + j,
                    FlowEnd {
                        y: yi,
                        steps,
                        rejects: 0,
                        status,
                    },
                ));
            }
        }
    }
}

/// One classic RK4 step with the step size folded into the coefficients
/// (`coef` = h/2, h, h/6, h/3): one `mul_add` per stage and component.
#[inline(always)]
fn rk4_scaled<R: Real, const N: usize>(
    f: &mut impl FnMut(R, &[R; N]) -> [R; N],
    t: R,
    coef: &[R; 4],
    t_end: R,
    y: &[R; N],
    k1: &[R; N],
) -> ([R; N], [R; N]) {
    let [h2, h, h6, h3] = *coef;
    let k2 = f(t + h2, &std::array::from_fn(|i| k1[i].mul_add(h2, y[i])));
    let k3 = f(t + h2, &std::array::from_fn(|i| k2[i].mul_add(h2, y[i])));
    let k4 = f(t + h, &std::array::from_fn(|i| k3[i].mul_add(h, y[i])));
    let yn: [R; N] = std::array::from_fn(|i| {
        let s = k1[i].mul_add(h6, y[i]);
        let s = k2[i].mul_add(h3, s);
        let s = k3[i].mul_add(h3, s);
        k4[i].mul_add(h6, s)
    });
    let k = f(t_end, &yn);
    (yn, k)
}

/// One batch of `R::LANES` adaptive lanes, each with its own case, clock and
/// step size.
struct Adaptive<'a, R: Real, F: Flow<N>, const N: usize> {
    flow: &'a F,
    cases: &'a [Case<F::Params, N>],
    next: &'a AtomicUsize,
    t1: f64,
    t0: f64,
    rtol: R,
    atol: R,
    h0: f64,
    max_steps: R,
    lanes: F::Lanes<R>,
    y: [R; N],
    k1: [R; N],
    t: R,
    t_end: R,
    h: R,
    /// Floor of the step size, relative to the span.
    h_min: R,
    active: R::Mask,
    rejected: R::Mask,
    steps: R,
    rejects: R,
    /// The case index in each lane (meaningless where idle).
    case: Vec<usize>,
}

impl<'a, R: Real, F: Flow<N>, const N: usize> Adaptive<'a, R, F, N> {
    fn new(
        flow: &'a F,
        cases: &'a [Case<F::Params, N>],
        (t0, t1): (f64, f64),
        method: FlowMethod,
        next: &'a AtomicUsize,
    ) -> Self {
        let FlowMethod::Dp54 {
            rtol,
            atol,
            h0,
            max_steps,
        } = method
        else {
            unreachable!("the adaptive driver runs FlowMethod::Dp54")
        };
        let z = R::splat(0.0);
        let mut b = Adaptive {
            flow,
            cases,
            next,
            t0,
            t1,
            rtol: R::splat(rtol),
            atol: R::splat(atol),
            h0,
            max_steps: R::splat(max_steps as f64),
            lanes: flow.new_lanes(),
            y: [z; N],
            k1: [z; N],
            t: R::splat(t0),
            t_end: R::splat(t0),
            h: z,
            h_min: R::splat(1e-14 * (t1 - t0).abs().max(f64::MIN_POSITIVE)),
            active: R::none(),
            rejected: R::none(),
            steps: z,
            rejects: z,
            case: vec![0; R::LANES],
        };
        for i in 0..R::LANES {
            b.take(i);
        }
        b.refresh(b.active);
        b
    }

    /// Load lane `i` with the queue's next case, or leave it idle.
    fn take(&mut self, i: usize) -> bool {
        let c = self.next.fetch_add(1, Ordering::Relaxed);
        let set = |r: &mut R, i: usize, v: f64| *r = r.with_lane(i, v);
        if c >= self.cases.len() {
            // Idle: a zero step that never lands and never counts.
            self.active = R::mask_with(self.active, i, false);
            set(&mut self.h, i, 0.0);
            let t = self.t.lane(i);
            set(&mut self.t_end, i, t);
            return false;
        }
        let case = &self.cases[c];
        self.case[i] = c;
        self.flow.load(&mut self.lanes, i, &case.params);
        for k in 0..N {
            set(&mut self.y[k], i, case.y0[k]);
        }
        set(&mut self.t, i, self.t0);
        set(&mut self.t_end, i, self.t1);
        set(&mut self.h, i, self.h0.min(self.t1 - self.t0));
        set(&mut self.steps, i, 0.0);
        set(&mut self.rejects, i, 0.0);
        self.active = R::mask_with(self.active, i, true);
        self.rejected = R::mask_with(self.rejected, i, false);
        true
    }

    /// Evaluate the derivative afresh in the lanes of `m`.
    fn refresh(&mut self, m: R::Mask) {
        let d = self.flow.rhs(&self.lanes, self.t, &self.y);
        for (k1, d) in self.k1.iter_mut().zip(d) {
            *k1 = R::select(m, d, *k1);
        }
    }

    /// One attempted step in every lane; finished lanes are written to `out`
    /// and refilled. Returns false once every lane is idle.
    #[inline(always)]
    fn step(&mut self, out: &mut Vec<(usize, FlowEnd<N>)>) -> bool {
        if !self.active.any() {
            return false;
        }
        let tr = trial(self.t, self.t_end, self.h, !R::none());
        let (h, t_end, land) = (tr.h, tr.t_end, tr.land);
        let (flow, lanes) = (self.flow, &self.lanes);
        let mut f = |t: R, y: &[R; N]| (flow.rhs(lanes, t, y), ());
        let end = dp5_step(&mut f, self.t, h, t_end, &self.y, &self.k1);
        let errn = error_norm(&end.err, &self.y, &end.y, N, self.rtol, self.atol);
        let accept = accepted(errn, self.active);
        for k in 0..N {
            self.y[k] = R::select(accept, end.y[k], self.y[k]);
            self.k1[k] = R::select(accept, end.k[k], self.k1[k]);
        }
        self.t = R::select(accept, t_end, self.t);
        // No largest step: the span bounds it.
        let inf = R::splat(f64::INFINITY);
        let (hn, _) = next_size::<R, Dp5>(&tr, self.h, errn, self.rejected, accept & land, inf);
        self.h = R::select(self.active, hn, self.h);
        self.rejected = self.active & !accept;
        let (one, zero) = (R::splat(1.0), R::splat(0.0));
        self.steps += R::select(accept, one, zero);
        self.rejects += R::select(self.active & !accept, one, zero);
        let mut bad = !errn.finite() | self.h.lt(self.h_min);
        for k in 0..N {
            bad = bad | !self.y[k].finite();
        }
        let bad = self.active & (bad | (self.steps + self.rejects).ge(self.max_steps));
        let landed = accept & land;
        let ended = (landed | bad) & self.active;
        if ended.any() {
            self.finish(ended, landed, out);
        }
        true
    }

    /// Write out the lanes of `ended` and refill them from the queue.
    #[cold]
    fn finish(&mut self, ended: R::Mask, landed: R::Mask, out: &mut Vec<(usize, FlowEnd<N>)>) {
        let (eb, lb) = (ended.bits(), landed.bits());
        let mut fresh = R::none();
        for i in 0..R::LANES {
            if eb >> i & 1 == 0 {
                continue;
            }
            let y = lane_of(&self.y, i);
            let finite = y.iter().all(|v| v.is_finite());
            let status = if lb >> i & 1 == 1 && finite {
                Status::Ok
            } else if finite {
                Status::Stalled
            } else {
                Status::Diverged
            };
            out.push((
                self.case[i],
                FlowEnd {
                    y,
                    steps: self.steps.lane(i) as u64,
                    rejects: self.rejects.lane(i) as u64,
                    status,
                },
            ));
            if self.take(i) {
                fresh = R::mask_with(fresh, i, true);
            }
        }
        if fresh.any() {
            self.refresh(fresh);
        }
    }
}

/// The adaptive driver: step the worker's batches in turn until all are idle.
fn adaptive<R: Real, F: Flow<N>, const N: usize>(
    batches: &mut [Adaptive<R, F, N>],
    out: &mut Vec<(usize, FlowEnd<N>)>,
) {
    loop {
        let mut any = false;
        for b in batches.iter_mut() {
            any |= b.step(out);
        }
        if !any {
            return;
        }
    }
}
