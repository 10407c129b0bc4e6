//! Lane batches over rayon: chains of cases advanced side by side, each lane
//! with its own clock, step size and position in its chain.
//!
//! A worker thread owns one batch of `R::LANES` lanes and pulls chains from a
//! shared queue; when a lane's chain ends it takes the next one, so batches
//! stay full until the queue is empty. A case's result depends only on its own
//! lane: masks select per lane, nothing reduces across lanes except the
//! "does any lane need this?" tests that skip rare work.
//!
//! The integrated state of a lane is `[y, y′, (δy₁, δy₁′, δy₂, δy₂′), Q₁, Q₂]`:
//! the model state, two tangent vectors when Lyapunov exponents are on, and
//! the quadratures `Q₁ = ∫(x − c)`, `Q₂ = ∫(x − c)²` whose values at the end
//! of the record window give the exact time averages (c is x at the start of
//! the record window, which keeps the variance free of cancellation).

use std::f64::consts::PI;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::engine::crossing::{locate_exit, mode_of};
use crate::engine::oscillator::{Eval, Oscillator};
use crate::engine::period::detect_period;
use crate::engine::record::{CaseRecord, Class, Regime, Status};
use crate::engine::recorder::{Jet, Recorder};
use crate::engine::regime::{classify, regime};
use crate::engine::tableau::{DP5_STAGES, RK4_STAGES, dp5_step, error_norm, next_step, rk4_step};
use crate::lanes::{Mask, Real, Wide};

/// The stepping method of a run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "integrator", rename_all = "lowercase")]
pub enum Method {
    /// Adaptive Dormand–Prince 5(4).
    Dp54 { rtol: f64, atol: f64 },
    /// Classic RK4 with a fixed number of (even) steps per forcing period.
    Rk4 { steps_per_period: u32 },
}

/// A number of forcing periods, fixed or by MODEL.md's reference rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Periods {
    /// Transient `clip(3000/T, 20, 300)`, record `clip(2000/T, 64, 100)`.
    Auto,
    /// Exactly this many.
    #[serde(untagged)]
    Fixed(u32),
}

/// How each case is integrated and judged.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Settings {
    pub method: Method,
    /// Transient periods n_T (discarded).
    pub transient: Periods,
    /// Record periods n_S.
    pub record: Periods,
    /// Integrate the variational equation for both Lyapunov exponents.
    pub lyapunov: bool,
    /// Relative tolerance of period detection.
    pub period_rtol: f64,
    /// Largest period looked for.
    pub max_period: u32,
    /// |λ₁| below this is "zero" (quasi-periodic).
    pub lyap_tol: f64,
    /// |y| or |y′| above this many times (1 + |x_rest| + |x_start|) is
    /// divergence (x_rest: the model's rest state).
    pub diverge_limit: f64,
    /// Steps (accepted + rejected + retaken) after which a case is stalled.
    pub max_steps: u64,
    /// Crossing-aware DP5 for switching models ([`crate::engine::crossing`], the
    /// default): steps on one smooth branch of the dead zone and lands on
    /// each backlash-edge crossing. Off: plain DP5 across the kinks. RK4
    /// ignores it.
    #[serde(default)]
    pub crossings: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            method: Method::Dp54 {
                rtol: 1e-8,
                atol: 1e-8,
            },
            transient: Periods::Auto,
            record: Periods::Auto,
            lyapunov: true,
            period_rtol: 1e-5,
            max_period: 32,
            lyap_tol: 2e-3,
            diverge_limit: 1e3,
            max_steps: 50_000_000,
            crossings: true,
        }
    }
}

impl Settings {
    /// (n_T, n_S) for a case of frequency ω.
    pub fn periods(&self, omega: f64) -> (u32, u32) {
        let t = 2.0 * PI / omega;
        let auto = |c: f64, lo: f64, hi: f64| (c / t).round().clamp(lo, hi) as u32;
        let pick = |p: Periods, c, lo, hi| match p {
            Periods::Auto => auto(c, lo, hi),
            Periods::Fixed(n) => n,
        };
        (
            pick(self.transient, 3000.0, 20.0, 300.0),
            pick(self.record, 2000.0, 64.0, 100.0),
        )
    }
}

/// An ordered list of cases, each started from the final state of the one
/// before (the first from `start`, or the model's rest state).
#[derive(Clone, Debug)]
pub struct Chain<P> {
    pub id: u64,
    pub points: Vec<P>,
    /// Initial (x, x′) of the first case.
    pub start: Option<(f64, f64)>,
}

/// Run `chains` on `threads` threads (0: all cores) with the build's lane
/// width, handing every finished case to `sink` as it completes.
pub fn run<M: Oscillator>(
    model: &M,
    settings: &Settings,
    chains: &[Chain<M::Params>],
    threads: usize,
    sink: &(dyn Fn(CaseRecord<M::Params>) + Sync),
) {
    run_with::<Wide, M>(model, settings, chains, threads, sink)
}

/// [`run`] with an explicit lane type (`f64` for the scalar path).
pub fn run_with<R: Real, M: Oscillator>(
    model: &M,
    settings: &Settings,
    chains: &[Chain<M::Params>],
    threads: usize,
    sink: &(dyn Fn(CaseRecord<M::Params>) + Sync),
) {
    run_until::<R, M>(
        model,
        settings,
        chains,
        threads,
        sink,
        &AtomicBool::new(false),
    );
}

/// [`run_with`] that returns early, leaving chains unfinished, once `stop`
/// is set (checked every few thousand steps, so within milliseconds).
/// Returns false if it stopped early.
pub fn run_until<R: Real, M: Oscillator>(
    model: &M,
    settings: &Settings,
    chains: &[Chain<M::Params>],
    threads: usize,
    sink: &(dyn Fn(CaseRecord<M::Params>) + Sync),
    stop: &AtomicBool,
) -> bool {
    let next = AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a rayon pool of the requested size");
    let workers = pool.current_num_threads().min(chains.len()).max(1);
    // Two batches per worker. The first batches take the chains first, one
    // worker's share each, so that a few chains (a sweep of one line has
    // two) are spread over the workers; the second batches start with what
    // the first leave and otherwise wait idle (a batch without active lanes
    // never steps, so never takes a chain).
    let n = chains.len();
    let reserve = workers * R::LANES;
    let fill = (
        n.div_ceil(workers).min(R::LANES),
        n.saturating_sub(workers * R::LANES)
            .div_ceil(workers)
            .min(R::LANES),
    );
    let work = || {
        if settings.lyapunov {
            let new = || Batch::<R, M, 8>::new(model, settings, chains, &next, sink);
            let second = Batch { reserve, ..new() };
            Batch::run_pair(new(), second, fill, stop)
        } else {
            let new = || Batch::<R, M, 4>::new(model, settings, chains, &next, sink);
            let second = Batch { reserve, ..new() };
            Batch::run_pair(new(), second, fill, stop)
        }
    };
    pool.scope(|s| {
        for _ in 0..workers {
            s.spawn(|_| work());
        }
    });
    !stop.load(Ordering::Relaxed)
}

/// Run and collect the records in (chain, index) order.
pub fn collect<R: Real, M: Oscillator>(
    model: &M,
    settings: &Settings,
    chains: &[Chain<M::Params>],
    threads: usize,
) -> Vec<CaseRecord<M::Params>> {
    let out = std::sync::Mutex::new(Vec::new());
    run_with::<R, M>(model, settings, chains, threads, &|r| {
        out.lock()
            .expect("no panics while holding the lock")
            .push(r)
    });
    let mut v = out.into_inner().expect("no panics while holding the lock");
    v.sort_by_key(|r| (r.chain, r.index));
    v
}

/// Scalar bookkeeping of one lane: where it is in its chain and case.
struct Slot<P> {
    chain: usize,
    point: usize,
    params: Option<P>,
    period: u32,
    n_t: u32,
    n_s: u32,
    recording: bool,
    strobe: Vec<(f64, f64)>,
    /// (Q₁, Q₂, impacts) at the end of each recorded period, so statistics
    /// can be taken over a whole number of periods of a periodic orbit.
    sums: Vec<[f64; 3]>,
    lyap: [f64; 2],
    jump: Option<f64>,
    omega: f64,
}

struct Batch<'a, R: Real, M: Oscillator, const N: usize> {
    model: &'a M,
    s: &'a Settings,
    chains: &'a [Chain<M::Params>],
    next: &'a AtomicUsize,
    sink: &'a (dyn Fn(CaseRecord<M::Params>) + Sync),
    lanes: M::Lanes<R>,
    y: [R; N],
    k1: [R; N],
    jet: Jet<R>,
    tau: R,
    tau_end: R,
    h: R,
    half_t: R,
    h_max: R,
    h_min: R,
    /// Divergence bound on |y| and |y′|.
    limit: R,
    shift: R,
    active: R::Mask,
    rec: R::Mask,
    rejected: R::Mask,
    recorder: Recorder<R>,
    steps: R,
    rejects: R,
    /// Trial steps dropped for a crossing inside them (crossing-aware only).
    retakes: R,
    /// Right-hand-side evaluations outside steps (fresh derivatives).
    refreshes: R,
    /// Crossing-aware stepping is on for this run.
    cross: bool,
    /// Take a new chain only while more than this many are left: 0 for a
    /// worker's first batch; its second leaves the last chains to the first
    /// batches, so a run does not end with a tail of half-empty batch pairs.
    reserve: usize,
    /// Contact mode per lane (crossing-aware only).
    mode: R,
    /// Lanes whose next step is the retake ending on a crossing.
    retake: R::Mask,
    /// Lanes that switched mode at their current point without a step since.
    switched: R::Mask,
    /// The mode a retaking lane enters on landing.
    cross_to: R,
    /// The step size after the landing: the dropped trial step's suggestion.
    h_after: R,
    /// Overshoot beyond an edge still counted as inside (see [`crate::engine::crossing`]).
    band: R,
    slots: Vec<Slot<M::Params>>,
}

/// The integrated right-hand side: model, tangents, quadratures; with `C`,
/// on the smooth branch of each lane's contact `mode`.
#[inline(always)]
fn rhs<R: Real, M: Oscillator, const N: usize, const C: bool>(
    model: &M,
    lanes: &M::Lanes<R>,
    shift: R,
    mode: R,
    tau: R,
    s: &[R; N],
) -> ([R; N], Eval<R>) {
    let e = if C {
        model.eval_mode(lanes, tau, s[0], s[1], mode)
    } else {
        model.eval(lanes, tau, s[0], s[1])
    };
    let mut d = [R::splat(0.0); N];
    d[0] = s[1];
    d[1] = e.acc;
    if N == 8 {
        d[2] = s[3];
        d[3] = e.dacc_dy.mul_add(s[2], e.dacc_dv * s[3]);
        d[4] = s[5];
        d[5] = e.dacc_dy.mul_add(s[4], e.dacc_dv * s[5]);
    }
    let dx = e.x - shift;
    d[N - 2] = dx;
    d[N - 1] = dx * dx;
    (d, e)
}

fn set<R: Real>(r: &mut R, i: usize, v: f64) {
    *r = r.with_lane(i, v);
}

impl<'a, R: Real, M: Oscillator, const N: usize> Batch<'a, R, M, N> {
    fn new(
        model: &'a M,
        s: &'a Settings,
        chains: &'a [Chain<M::Params>],
        next: &'a AtomicUsize,
        sink: &'a (dyn Fn(CaseRecord<M::Params>) + Sync),
    ) -> Self {
        let z = R::splat(0.0);
        Batch {
            model,
            s,
            chains,
            next,
            sink,
            lanes: model.new_lanes(),
            y: [z; N],
            k1: [z; N],
            jet: Jet { x: z, v: z, a: z },
            tau: z,
            tau_end: z,
            h: z,
            half_t: R::splat(1.0),
            h_max: R::splat(1.0),
            h_min: z,
            limit: R::splat(f64::INFINITY),
            shift: z,
            active: R::none(),
            rec: R::none(),
            rejected: R::none(),
            recorder: Recorder::default(),
            steps: z,
            rejects: z,
            retakes: z,
            refreshes: z,
            cross: s.crossings && model.switching() && matches!(s.method, Method::Dp54 { .. }),
            reserve: 0,
            mode: z,
            retake: R::none(),
            switched: R::none(),
            cross_to: z,
            h_after: z,
            band: match s.method {
                // Far below the error a crossing makes (see crossing.rs) and
                // above the landing's miss, which is of the order of the tolerance.
                Method::Dp54 { rtol, atol } => R::splat(10.0 * (rtol + atol)),
                Method::Rk4 { .. } => z,
            },
            slots: (0..R::LANES)
                .map(|_| Slot {
                    chain: 0,
                    point: 0,
                    params: None,
                    period: 0,
                    n_t: 0,
                    n_s: 0,
                    recording: false,
                    strobe: Vec::new(),
                    sums: Vec::new(),
                    lyap: [0.0; 2],
                    jump: None,
                    omega: 1.0,
                })
                .collect(),
        }
    }

    /// Fill `fill` lanes (the rest start idle), then step until every chain
    /// this batch took is done.
    /// Take up to `fill` chains into the lanes and leave the rest idle.
    fn start(&mut self, fill: usize) {
        for i in 0..R::LANES {
            if i < fill {
                self.take_chain(i);
            } else {
                self.idle(i);
            }
        }
        self.refresh(self.active);
    }

    /// Step two batches alternately in one loop until both have run out of
    /// chains: two independent dependency chains in flight per thread hide
    /// the latency of one step's chain of operations (measured 1.2× in
    /// `benches/kernel.rs`, "f64x8 x2 alternate").
    fn run_pair(mut a: Self, mut b: Self, fill: (usize, usize), stop: &AtomicBool) {
        a.start(fill.0);
        b.start(fill.1);
        let mut n = 0u32;
        // One loop per stepper, so each compiles with its step inlined.
        macro_rules! pair_loop {
            ($step:ident) => {
                loop {
                    let (ra, rb) = (a.active.any(), b.active.any());
                    if !(ra || rb) {
                        return;
                    }
                    if ra {
                        a.$step();
                    }
                    if rb {
                        b.$step();
                    }
                    n = n.wrapping_add(1);
                    if n % 4096 == 0 && stop.load(Ordering::Relaxed) {
                        return;
                    }
                }
            };
        }
        if a.cross {
            pair_loop!(step_cross)
        } else {
            pair_loop!(step)
        }
    }

    /// One attempted step in every lane, then the lanes' events.
    #[inline(always)]
    fn step(&mut self) {
        let rem = self.tau_end - self.tau;
        let h_try = match self.s.method {
            Method::Dp54 { .. } => self.h,
            Method::Rk4 { .. } => self.h_max,
        };
        // Stretch a step that would leave a sliver before the landing time.
        let land = (h_try * R::splat(1.01)).ge(rem);
        let h = R::select(land, rem, h_try);
        let t_end = R::select(land, self.tau_end, self.tau + h);
        let (model, lanes, shift, mode) = (self.model, &self.lanes, self.shift, self.mode);
        let mut f = |t: R, s: &[R; N]| rhs::<R, M, N, false>(model, lanes, shift, mode, t, s);
        let (end, errn) = match self.s.method {
            Method::Dp54 { rtol, atol } => {
                let end = dp5_step(&mut f, self.tau, h, t_end, &self.y, &self.k1);
                // Tangents are error-controlled too: they are only C¹ where x crosses
                // the backlash edge, and leaving them out costs the exponents
                // (and, through coarser steps there, x_min/x_max) 2–3 digits.
                let m = N - 2;
                let errn = error_norm(&end.err, &self.y, &end.y, m, R::splat(rtol), R::splat(atol));
                (end, errn)
            }
            Method::Rk4 { .. } => (
                rk4_step(&mut f, self.tau, h, t_end, &self.y, &self.k1),
                R::splat(0.0),
            ),
        };
        let accept = errn.le(R::splat(1.0)) & self.active;
        let jet = Jet {
            x: end.aux.x,
            v: end.aux.xd,
            a: end.aux.xdd,
        };
        self.commit(accept, h, t_end, &end.y, &end.k, jet);
        let one = R::splat(1.0);
        let zero = R::splat(0.0);
        if let Method::Dp54 { .. } = self.s.method {
            let hn = next_step(h, errn, self.rejected);
            // A step shortened to land says nothing against the step before it.
            let hn = R::select(accept & land, hn.max(h_try), hn).min(self.h_max);
            self.h = R::select(self.active, hn, self.h);
            self.rejected = self.active & !accept;
        }
        self.steps += R::select(accept, one, zero);
        self.rejects += R::select(self.active & !accept, one, zero);
        let bad = self.bad(errn);
        let landed = accept & land & !bad;
        if (bad | landed).any() {
            self.events(landed, bad);
        }
    }

    /// [`Self::step`] for crossing-aware DP5: a step in each lane's contact
    /// mode; a trial that leaves its mode is dropped and taken again up to
    /// the crossing, where the lane enters the next mode.
    #[inline(always)]
    fn step_cross(&mut self) {
        let Method::Dp54 { rtol, atol } = self.s.method else {
            unreachable!("crossing-aware stepping is DP5 only")
        };
        let rem = self.tau_end - self.tau;
        let h_try = self.h;
        // A retake must end on its crossing, not be stretched to a landing.
        let land = (h_try * R::splat(1.01)).ge(rem) & !self.retake;
        let h = R::select(land, rem, h_try);
        let t_end = R::select(land, self.tau_end, self.tau + h);
        let (model, lanes, shift, mode) = (self.model, &self.lanes, self.shift, self.mode);
        let mut f = |t: R, s: &[R; N]| rhs::<R, M, N, true>(model, lanes, shift, mode, t, s);
        let end = dp5_step(&mut f, self.tau, h, t_end, &self.y, &self.k1);
        let m = N - 2;
        let errn = error_norm(&end.err, &self.y, &end.y, m, R::splat(rtol), R::splat(atol));
        let ok = errn.le(R::splat(1.0)) & self.active;
        let jet = Jet {
            x: end.aux.x,
            v: end.aux.xd,
            a: end.aux.xdd,
        };
        // A retake ends on its edge by construction: only fresh trials are tested.
        let exit = locate_exit(ok & !self.retake, h, &self.jet, &jet, self.mode, self.band);
        let accept = ok & !exit.mask;
        self.commit(accept, h, t_end, &end.y, &end.k, jet);
        let one = R::splat(1.0);
        let zero = R::splat(0.0);
        let suggested = next_step(h, errn, self.rejected).min(self.h_max);
        let hn = R::select(accept & land, suggested.max(h_try), suggested).min(self.h_max);
        let edge = accept & self.retake;
        // Switching back at the same point would never end (x′ = 0 on the
        // edge): take half the step in the mode instead, then switch.
        let stuck = exit.mask & exit.now & self.switched;
        let now = exit.mask & exit.now & !stuck;
        let later = exit.mask & !now;
        let theta = R::select(stuck, R::splat(0.5), exit.theta);
        self.switched = (self.switched & !accept) | now;
        let hn = R::select(edge, self.h_after, hn);
        let hn = R::select(now, h_try, hn);
        let hn = R::select(later, theta * h, hn);
        self.h_after = R::select(later, suggested, self.h_after);
        self.h = R::select(self.active, hn, self.h);
        self.rejected = self.active & !ok;
        self.mode = R::select(edge, self.cross_to, self.mode);
        self.mode = R::select(now, exit.to, self.mode);
        self.cross_to = R::select(later, exit.to, self.cross_to);
        self.retake = later;
        self.steps += R::select(accept, one, zero);
        self.rejects += R::select(self.active & !ok, one, zero);
        self.retakes += R::select(exit.mask, one, zero);
        let bad = self.bad(errn);
        // A new mode needs the derivative on its branch.
        let fresh = (edge | now) & !bad;
        if fresh.any() {
            self.refresh(fresh);
        }
        let landed = accept & land & !bad;
        if (bad | landed).any() {
            self.events(landed, bad);
        }
    }

    /// Take the trial's end (state, derivative, jet, time) in the lanes of
    /// `accept`, after the recorder has seen the step.
    #[inline(always)]
    fn commit(&mut self, accept: R::Mask, h: R, t_end: R, y: &[R; N], k: &[R; N], jet: Jet<R>) {
        self.recorder.step(accept & self.rec, h, &self.jet, &jet);
        for i in 0..N {
            self.y[i] = R::select(accept, y[i], self.y[i]);
            self.k1[i] = R::select(accept, k[i], self.k1[i]);
        }
        self.jet = Jet {
            x: R::select(accept, jet.x, self.jet.x),
            v: R::select(accept, jet.v, self.jet.v),
            a: R::select(accept, jet.a, self.jet.a),
        };
        self.tau = R::select(accept, t_end, self.tau);
    }

    /// Active lanes that diverged (non-finite or beyond the bound) or
    /// stalled (step below the floor, or out of attempts; retakes are 0
    /// for plain stepping).
    #[inline(always)]
    fn bad(&self, errn: R) -> R::Mask {
        let lim = self.limit;
        let tried = self.steps + self.rejects + self.retakes;
        self.active
            & (!errn.finite()
                | !self.y[0].finite()
                | !self.y[1].finite()
                | self.y[0].abs().gt(lim)
                | self.y[1].abs().gt(lim)
                | self.h.lt(self.h_min)
                | tried.gt(R::splat(self.s.max_steps as f64)))
    }

    fn events(&mut self, landed: R::Mask, bad: R::Mask) {
        let mut dirty = R::none();
        let (lb, bb) = (landed.bits(), bad.bits());
        for i in 0..R::LANES {
            if bb >> i & 1 == 1 {
                let tried = self.steps.lane(i) + self.rejects.lane(i) + self.retakes.lane(i);
                let stalled =
                    self.h.lane(i) < self.h_min.lane(i) || tried > self.s.max_steps as f64;
                let status = if stalled && self.y[0].lane(i).is_finite() {
                    Status::Stalled
                } else {
                    Status::Diverged
                };
                self.finish(i, status);
                dirty = R::mask_with(dirty, i, true);
            } else if lb >> i & 1 == 1 && self.landed(i) {
                dirty = R::mask_with(dirty, i, true);
            }
        }
        if dirty.any() {
            self.refresh(dirty);
        }
    }

    /// Lane `i` landed on τ = T/2 or τ = 0; true if its derivative must be
    /// evaluated again (the state was changed).
    fn landed(&mut self, i: usize) -> bool {
        let half = self.half_t.lane(i);
        if self.tau_end.lane(i) > 0.0 {
            set(&mut self.tau, i, -half);
            set(&mut self.tau_end, i, 0.0);
            return match self.slots[i].jump {
                Some(j) => {
                    let v = self.y[1].lane(i) + j;
                    set(&mut self.y[1], i, v);
                    true
                }
                // Smooth forcing: the derivative at −T/2 is the one at T/2.
                None => false,
            };
        }
        set(&mut self.tau_end, i, half);
        let slot = &mut self.slots[i];
        slot.period += 1;
        let mut dirty = false;
        if N == 8 {
            let r = self.orthonormalize(i);
            let slot = &mut self.slots[i];
            if slot.recording {
                slot.lyap[0] += r[0].ln();
                slot.lyap[1] += r[1].ln();
            }
            dirty = true;
        }
        let (x, v) = (self.jet.x.lane(i), self.jet.v.lane(i));
        let sums = [
            self.y[N - 2].lane(i),
            self.y[N - 1].lane(i),
            self.recorder.impacts.lane(i),
        ];
        let slot = &mut self.slots[i];
        if slot.recording {
            slot.strobe.push((x, v));
            slot.sums.push(sums);
            if slot.period == slot.n_t + slot.n_s {
                self.finish(i, Status::Ok);
                return true;
            }
        } else if slot.period == slot.n_t {
            self.start_record(i, x);
            return true;
        }
        dirty
    }

    /// Gram–Schmidt on lane `i`'s tangent vectors; returns (r₁₁, r₂₂).
    fn orthonormalize(&mut self, i: usize) -> [f64; 2] {
        let g = |k: usize, y: &[R; N]| y[k].lane(i);
        let (ax, av, bx, bv) = (g(2, &self.y), g(3, &self.y), g(4, &self.y), g(5, &self.y));
        let r1 = ax.hypot(av);
        let (qx, qv) = (ax / r1, av / r1);
        let d = bx * qx + bv * qv;
        let (cx, cv) = (bx - d * qx, bv - d * qv);
        let r2 = cx.hypot(cv);
        for (k, val) in [(2, qx), (3, qv), (4, cx / r2), (5, cv / r2)] {
            set(&mut self.y[k], i, val);
        }
        [r1, r2]
    }

    fn start_record(&mut self, i: usize, x: f64) {
        let slot = &mut self.slots[i];
        slot.recording = true;
        slot.strobe.clear();
        slot.sums.clear();
        slot.lyap = [0.0; 2];
        self.rec = R::mask_with(self.rec, i, true);
        set(&mut self.shift, i, x);
        set(&mut self.y[N - 2], i, 0.0);
        set(&mut self.y[N - 1], i, 0.0);
        self.recorder.reset_lane(i, x);
    }

    /// Emit lane `i`'s record, then move it to its chain's next case, the
    /// queue's next chain, or idleness.
    fn finish(&mut self, i: usize, status: Status) {
        let record = self.record(i, status);
        let (x, v) = (record.x_end, record.v_end);
        (self.sink)(record);
        let slot = &self.slots[i];
        let chain = &self.chains[slot.chain];
        if slot.point + 1 < chain.points.len() {
            let start = if status == Status::Ok {
                Some((x, v))
            } else {
                chain.start
            };
            let h = self.h.lane(i);
            self.load(i, slot.chain, slot.point + 1, start, Some(h));
        } else {
            self.take_chain(i);
        }
    }

    fn take_chain(&mut self, i: usize) {
        let left = self
            .chains
            .len()
            .saturating_sub(self.next.load(Ordering::Relaxed));
        if left <= self.reserve {
            self.idle(i);
            return;
        }
        let c = self.next.fetch_add(1, Ordering::Relaxed);
        if c < self.chains.len() && !self.chains[c].points.is_empty() {
            self.load(i, c, 0, self.chains[c].start, None);
        } else if c < self.chains.len() {
            self.take_chain(i);
        } else {
            self.idle(i);
        }
    }

    /// Idle: a zero step that never lands and never counts.
    fn idle(&mut self, i: usize) {
        {
            self.active = R::mask_with(self.active, i, false);
            self.rec = R::mask_with(self.rec, i, false);
            set(&mut self.h, i, 0.0);
            set(&mut self.tau_end, i, self.tau.lane(i));
            self.slots[i].params = None;
        }
    }

    fn load(
        &mut self,
        i: usize,
        chain: usize,
        point: usize,
        start: Option<(f64, f64)>,
        h: Option<f64>,
    ) {
        let p = &self.chains[chain].points[point];
        self.model.load(&mut self.lanes, i, p);
        let omega = self.model.omega(p);
        let t = 2.0 * PI / omega;
        let rest = self.model.rest(p);
        let (x, v) = start.unwrap_or(rest);
        let scale = 1.0 + rest.0.abs() + rest.1.abs() + x.abs() + v.abs();
        set(&mut self.limit, i, self.s.diverge_limit * scale);
        let (y0, y1) = self.model.to_state(p, x, v);
        let mut init = vec![y0, y1];
        if N == 8 {
            init.extend([1.0, 0.0, 0.0, 1.0]);
        }
        init.extend([0.0, 0.0]);
        for (k, val) in init.into_iter().enumerate() {
            set(&mut self.y[k], i, val);
        }
        let h_max = match self.s.method {
            Method::Dp54 { .. } => (t / 4.0).min(1.0),
            Method::Rk4 { steps_per_period } => t / steps_per_period as f64,
        };
        set(&mut self.tau, i, 0.0);
        set(&mut self.tau_end, i, 0.5 * t);
        set(&mut self.half_t, i, 0.5 * t);
        set(&mut self.h_max, i, h_max);
        set(&mut self.h_min, i, 1e-12 * t);
        set(&mut self.h, i, h.unwrap_or(1e-3).min(h_max));
        set(&mut self.steps, i, 0.0);
        set(&mut self.rejects, i, 0.0);
        set(&mut self.retakes, i, 0.0);
        set(&mut self.refreshes, i, 0.0);
        set(&mut self.mode, i, mode_of(x));
        self.retake = R::mask_with(self.retake, i, false);
        self.switched = R::mask_with(self.switched, i, false);
        self.active = R::mask_with(self.active, i, true);
        self.rec = R::mask_with(self.rec, i, false);
        self.rejected = R::mask_with(self.rejected, i, false);
        let (n_t, n_s) = self.s.periods(omega);
        let slot = &mut self.slots[i];
        *slot = Slot {
            chain,
            point,
            params: Some(p.clone()),
            period: 0,
            n_t,
            n_s,
            recording: false,
            strobe: std::mem::take(&mut slot.strobe),
            sums: std::mem::take(&mut slot.sums),
            lyap: [0.0; 2],
            jump: self.model.half_jump(p),
            omega,
        };
        if n_t == 0 {
            self.start_record(i, x);
        }
    }

    /// Evaluate the derivative (and jet) afresh in the lanes of `m`.
    fn refresh(&mut self, m: R::Mask) {
        let (model, lanes, shift, mode) = (self.model, &self.lanes, self.shift, self.mode);
        let (d, e) = if self.cross {
            rhs::<R, M, N, true>(model, lanes, shift, mode, self.tau, &self.y)
        } else {
            rhs::<R, M, N, false>(model, lanes, shift, mode, self.tau, &self.y)
        };
        self.refreshes += R::select(m, R::splat(1.0), R::splat(0.0));
        for (k1, d) in self.k1.iter_mut().zip(d) {
            *k1 = R::select(m, d, *k1);
        }
        self.jet = Jet {
            x: R::select(m, e.x, self.jet.x),
            v: R::select(m, e.xd, self.jet.v),
            a: R::select(m, e.xdd, self.jet.a),
        };
    }

    fn record(&mut self, i: usize, status: Status) -> CaseRecord<M::Params> {
        let slot = &mut self.slots[i];
        let p = slot.params.take().expect("a finishing lane holds a case");
        let t = 2.0 * PI / slot.omega;
        let recorded = slot.period.saturating_sub(slot.n_t);
        let ok = status == Status::Ok;
        let nan = f64::NAN;
        let (mut x_mean, mut x_rms, mut x_std, mut x_min, mut x_max, mut ipp) =
            (nan, nan, nan, nan, nan, nan);
        let (mut l1, mut l2, mut resid) = (nan, nan, nan);
        let (mut period, mut class, mut reg) = (0, Class::Unbounded, Regime::Unbounded);
        if ok {
            period = detect_period(&slot.strobe, self.s.max_period as usize, self.s.period_rtol);
            // Average over the last whole number of periods of the orbit.
            let n = slot.sums.len();
            let whole = if period > 0 {
                n - n % period as usize
            } else {
                n
            };
            let end = slot.sums[n - 1];
            let base = if whole < n {
                slot.sums[n - whole - 1]
            } else {
                [0.0; 3]
            };
            let tw = whole as f64 * t;
            let c = self.shift.lane(i);
            let m = (end[0] - base[0]) / tw;
            let q2 = (end[1] - base[1]) / tw;
            x_mean = c + m;
            x_std = (q2 - m * m).max(0.0).sqrt();
            x_rms = (q2 + c * (2.0 * m + c)).max(0.0).sqrt();
            ipp = (end[2] - base[2]) / whole as f64;
            let trec = n as f64 * t;
            x_min = self.recorder.x_min.lane(i);
            x_max = self.recorder.x_max.lane(i);
            if N == 8 {
                l1 = slot.lyap[0] / trec;
                l2 = slot.lyap[1] / trec;
                resid = l1 + l2 - self.model.mean_trace(&p);
            }
            class = classify(period, (N == 8).then_some(l1), self.s.lyap_tol);
            reg = regime(x_min, x_max);
        }
        let strobe = if ok {
            std::mem::take(&mut slot.strobe)
        } else {
            Vec::new()
        };
        CaseRecord {
            chain: self.chains[slot.chain].id,
            index: slot.point as u32,
            params: p,
            x_mean,
            x_rms,
            x_std,
            x_min,
            x_max,
            regime: reg,
            impacts_per_period: ipp,
            period,
            lyap_1: l1,
            lyap_2: l2,
            lyap_sum_residual: resid,
            class,
            status,
            transient: slot.period.min(slot.n_t),
            record: recorded,
            steps: self.steps.lane(i) as u64,
            rejected: self.rejects.lane(i) as u64,
            retaken: self.retakes.lane(i) as u64,
            evals: {
                let stages = match self.s.method {
                    Method::Dp54 { .. } => DP5_STAGES,
                    Method::Rk4 { .. } => RK4_STAGES,
                };
                let tried = self.steps.lane(i) + self.rejects.lane(i) + self.retakes.lane(i);
                stages * tried as u64 + self.refreshes.lane(i) as u64
            },
            x_end: if ok { self.jet.x.lane(i) } else { nan },
            v_end: if ok { self.jet.v.lane(i) } else { nan },
            strobe,
        }
    }
}
