//! The lane batch: `R::LANES` cases advanced side by side, each lane with its
//! own clock, step size, contact mode and position in its chain, and its
//! two steppers (plain DP5/RK4 and crossing-aware DP5).
//!
//! A case's result depends only on its own lane: masks select per lane,
//! nothing reduces across lanes except the "does any lane need this?" tests
//! that skip rare work. The lanes' bookkeeping between steps (landings,
//! loading the next case, records) is in [`crate::engine::cases`]; the pool
//! that hands chains to batches in [`crate::engine::batch`].
//!
//! Time runs as (period index, in-period time τ ∈ [−T/2, T/2]): each lane
//! lands exactly on τ = T/2 (wrapping to −T/2, where a model may apply a
//! velocity jump) and on τ = 0, the strobe time. A traced lane
//! ([`crate::engine::trace`]) also takes dense samples: a side step from the
//! start of each accepted step to every sample time inside it, which leaves
//! the lane's own trajectory exactly as in an untraced run.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::engine::control::{accepted, next_size, trial};
use crate::engine::crossing::locate_exit;
use crate::engine::oscillator::Oscillator;
use crate::engine::record::CaseRecord;
use crate::engine::recorder::{Jet, Recorder};
use crate::engine::sample::Sampler;
use crate::engine::settings::{Chain, Method, Settings};
use crate::engine::state::rhs;
use crate::engine::tableau::{dp5_step, error_norm, rk4_step};
use crate::lanes::{Mask, Real};

/// Scalar bookkeeping of one lane: where it is in its chain and case.
pub(crate) struct Slot<P> {
    pub(crate) chain: usize,
    pub(crate) point: usize,
    pub(crate) params: Option<P>,
    /// Periods completed since the case's start.
    pub(crate) period: u32,
    pub(crate) n_t: u32,
    pub(crate) n_s: u32,
    /// Records this case added as an unconverged case ([`Settings::extend`]).
    pub(crate) extended: u32,
    pub(crate) recording: bool,
    pub(crate) strobe: Vec<(f64, f64)>,
    /// (Q₁, Q₂, impacts) at the end of each recorded period, so statistics
    /// can be taken over a whole number of periods of a periodic orbit.
    pub(crate) sums: Vec<[f64; 3]>,
    pub(crate) lyap: [f64; 2],
    /// The tangent vectors at the last τ = 0 landing, before Gram–Schmidt.
    pub(crate) tangent: [f64; 4],
    pub(crate) jump: Option<f64>,
    pub(crate) omega: f64,
    /// Dense samples, for a traced lane.
    pub(crate) sampler: Option<Sampler>,
}

/// A batch of `R::LANES` lanes over a state of `N` components
/// ([`crate::engine::state`]).
pub(crate) struct Batch<'a, R: Real, M: Oscillator, const N: usize> {
    pub(crate) model: &'a M,
    pub(crate) s: &'a Settings,
    pub(crate) chains: &'a [Chain<M::Params>],
    pub(crate) next: &'a AtomicUsize,
    pub(crate) sink: &'a (dyn Fn(CaseRecord<M::Params>) + Sync),
    pub(crate) lanes: M::Lanes<R>,
    pub(crate) y: [R; N],
    pub(crate) k1: [R; N],
    pub(crate) jet: Jet<R>,
    pub(crate) tau: R,
    pub(crate) tau_end: R,
    pub(crate) h: R,
    pub(crate) half_t: R,
    pub(crate) h_max: R,
    pub(crate) h_min: R,
    /// Divergence bound on |y| and |y′|.
    pub(crate) limit: R,
    pub(crate) shift: R,
    pub(crate) active: R::Mask,
    pub(crate) rec: R::Mask,
    pub(crate) rejected: R::Mask,
    pub(crate) recorder: Recorder<R>,
    pub(crate) steps: R,
    pub(crate) rejects: R,
    /// Trial steps dropped for a crossing inside them (crossing-aware only).
    pub(crate) retakes: R,
    /// Right-hand-side evaluations outside steps (fresh derivatives).
    pub(crate) refreshes: R,
    /// Crossing-aware stepping is on for this run.
    pub(crate) cross: bool,
    /// Take a new chain only while more than this many are left: 0 for a
    /// worker's first batch; its second leaves the last chains to the first
    /// batches, so a run does not end with a tail of half-empty batch pairs.
    pub(crate) reserve: usize,
    /// Contact mode per lane (crossing-aware only).
    pub(crate) mode: R,
    /// Lanes whose next step is the retake ending on a crossing.
    pub(crate) retake: R::Mask,
    /// Lanes that switched mode at their current point without a step since.
    pub(crate) switched: R::Mask,
    /// The mode a retaking lane enters on landing.
    pub(crate) cross_to: R,
    /// The step size after the landing: the dropped trial step's suggestion.
    pub(crate) h_after: R,
    /// Overshoot beyond an edge still counted as inside (see [`crate::engine::crossing`]).
    pub(crate) band: R,
    /// τ of each traced lane's next side sample (+∞: none in this half).
    pub(crate) sample_at: R,
    pub(crate) slots: Vec<Slot<M::Params>>,
}

pub(crate) fn set<R: Real>(r: &mut R, i: usize, v: f64) {
    *r = r.with_lane(i, v);
}

impl<'a, R: Real, M: Oscillator, const N: usize> Batch<'a, R, M, N> {
    pub(crate) fn new(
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
            sample_at: R::splat(f64::INFINITY),
            slots: (0..R::LANES)
                .map(|_| Slot {
                    chain: 0,
                    point: 0,
                    params: None,
                    period: 0,
                    n_t: 0,
                    n_s: 0,
                    extended: 0,
                    recording: false,
                    strobe: Vec::new(),
                    sums: Vec::new(),
                    lyap: [0.0; 2],
                    tangent: [f64::NAN; 4],
                    jump: None,
                    omega: 1.0,
                    sampler: None,
                })
                .collect(),
        }
    }

    /// Take up to `fill` chains into the lanes and leave the rest idle.
    pub(crate) fn start(&mut self, fill: usize) {
        for i in 0..R::LANES {
            if i < fill {
                self.take_chain(i);
            } else {
                self.idle(i);
            }
        }
        self.refresh(self.active);
    }

    /// One attempted step of the run's stepper in every lane (`S`: with the
    /// traced lanes' side samples).
    #[inline(always)]
    pub(crate) fn step_any<const S: bool>(&mut self) {
        if self.cross {
            self.step_cross::<S>()
        } else {
            self.step::<S>()
        }
    }

    /// Step two batches alternately in one loop until both have run out of
    /// chains: two independent dependency chains in flight per thread, to
    /// hide the latency of one step's chain of operations (1.2× on the
    /// kernel replica of 2026-12-13; the real batch in `benches/kernel.rs`,
    /// "f64x8 x2 alternate", measures 0.98–1.04× of one batch).
    pub(crate) fn run_pair(mut a: Self, mut b: Self, fill: (usize, usize), stop: &AtomicBool) {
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
                        a.$step::<false>();
                    }
                    if rb {
                        b.$step::<false>();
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

    /// One attempted plain DP5 or RK4 step in every lane, then the lanes'
    /// events.
    #[inline(always)]
    pub(crate) fn step<const S: bool>(&mut self) {
        let h_try = match self.s.method {
            Method::Dp54 { .. } => self.h,
            Method::Rk4 { .. } => self.h_max,
        };
        let tr = trial(self.tau, self.tau_end, h_try, !R::none());
        let (h, t_end) = (tr.h, tr.t_end);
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
        let accept = accepted(errn, self.active);
        if S {
            self.side_samples::<false>(accept, t_end);
        }
        let jet = Jet {
            x: end.aux.x,
            v: end.aux.xd,
            a: end.aux.xdd,
        };
        self.commit(accept, h, t_end, &end.y, &end.k, jet);
        let one = R::splat(1.0);
        let zero = R::splat(0.0);
        if let Method::Dp54 { .. } = self.s.method {
            let landed = accept & tr.land;
            let (hn, _) = next_size(&tr, h_try, errn, self.rejected, landed, self.h_max);
            self.h = R::select(self.active, hn, self.h);
            self.rejected = self.active & !accept;
        }
        self.steps += R::select(accept, one, zero);
        self.rejects += R::select(self.active & !accept, one, zero);
        let bad = self.bad(errn);
        let landed = accept & tr.land & !bad;
        if (bad | landed).any() {
            self.events(landed, bad);
        }
    }

    /// [`Self::step`] for crossing-aware DP5: a step in each lane's contact
    /// mode; a trial that leaves its mode is dropped and taken again up to
    /// the crossing, where the lane enters the next mode.
    #[inline(always)]
    pub(crate) fn step_cross<const S: bool>(&mut self) {
        let Method::Dp54 { rtol, atol } = self.s.method else {
            unreachable!("crossing-aware stepping is DP5 only")
        };
        let h_try = self.h;
        // A retake must end on its crossing, not be stretched to a landing.
        let tr = trial(self.tau, self.tau_end, h_try, !self.retake);
        let (h, t_end) = (tr.h, tr.t_end);
        let (model, lanes, shift, mode) = (self.model, &self.lanes, self.shift, self.mode);
        let mut f = |t: R, s: &[R; N]| rhs::<R, M, N, true>(model, lanes, shift, mode, t, s);
        let end = dp5_step(&mut f, self.tau, h, t_end, &self.y, &self.k1);
        let m = N - 2;
        let errn = error_norm(&end.err, &self.y, &end.y, m, R::splat(rtol), R::splat(atol));
        let ok = accepted(errn, self.active);
        let jet = Jet {
            x: end.aux.x,
            v: end.aux.xd,
            a: end.aux.xdd,
        };
        // A retake ends on its edge by construction: only fresh trials are tested.
        let exit = locate_exit(ok & !self.retake, h, &self.jet, &jet, self.mode, self.band);
        let accept = ok & !exit.mask;
        if S {
            self.side_samples::<true>(accept, t_end);
        }
        self.commit(accept, h, t_end, &end.y, &end.k, jet);
        let one = R::splat(1.0);
        let zero = R::splat(0.0);
        let land = tr.land;
        let (hn, suggested) = next_size(&tr, h_try, errn, self.rejected, accept & land, self.h_max);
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

    /// The traced lanes' samples inside the step about to be committed in
    /// the lanes of `accept` (ending at `t_end`): one side step of the run's
    /// method from the step's start to each sample time, in the lane's
    /// mode (`C`: crossing-aware), without touching the lane's state.
    #[inline(never)]
    fn side_samples<const C: bool>(&mut self, accept: R::Mask, t_end: R) {
        loop {
            let due = accept & self.sample_at.le(t_end);
            if !due.any() {
                return;
            }
            let ts = R::select(due, self.sample_at, self.tau);
            let h = ts - self.tau;
            let (model, lanes, shift, mode) = (self.model, &self.lanes, self.shift, self.mode);
            let mut f = |t: R, s: &[R; N]| rhs::<R, M, N, C>(model, lanes, shift, mode, t, s);
            let end = match self.s.method {
                Method::Dp54 { .. } => dp5_step(&mut f, self.tau, h, ts, &self.y, &self.k1),
                Method::Rk4 { .. } => rk4_step(&mut f, self.tau, h, ts, &self.y, &self.k1),
            };
            let bits = due.bits();
            for i in (0..R::LANES).filter(|i| bits >> i & 1 == 1) {
                let slot = &mut self.slots[i];
                let sampler = slot.sampler.as_mut().expect("a sampling lane is traced");
                let at = sampler.sampled(slot.period, end.aux.x.lane(i), end.aux.xd.lane(i));
                set(&mut self.sample_at, i, at);
            }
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

    /// Evaluate the derivative (and jet) afresh in the lanes of `m`.
    pub(crate) fn refresh(&mut self, m: R::Mask) {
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
}
