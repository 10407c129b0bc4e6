//! The lane batch: `R::LANES` cases advanced side by side, each lane with its
//! own clock, step size, contact mode and position in its chain, and its
//! two steppers (plain and crossing-aware), each over the run's embedded
//! pair ([`Pair`]: DP5 or Verner 7(6)); plain stepping also runs RK4.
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
use crate::engine::oscillator::Eval;
use crate::engine::oscillator::Oscillator;
use crate::engine::record::CaseRecord;
use crate::engine::recorder::{Jet, Recorder};
use crate::engine::sample::Sampler;
use crate::engine::settings::{Chain, Method, Settings};
use crate::engine::state::{StageRhs, has_tangents, rhs};
use crate::engine::tableau::{Pair, error_norm, quadrature_norm, rk4_step};
use crate::lanes::{Mask, Real};

/// Expand `$body!(stepper, Pair)` for the run's stepper (`step_cross` where
/// `$cross`, else `step`) and the pair of `$method` (Verner 7(6), else
/// DP5; an RK4 run steps plain and ignores the pair), so that each of the
/// four compiles with its step inlined.
macro_rules! with_pair {
    ($cross:expr, $method:expr, $body:ident) => {
        match ($cross, $method) {
            (true, $crate::engine::settings::Method::Vern7 { .. }) => {
                $body!(step_cross, $crate::engine::tableau::Vern7)
            }
            (true, _) => $body!(step_cross, $crate::engine::tableau::Dp5),
            (false, $crate::engine::settings::Method::Vern7 { .. }) => {
                $body!(step, $crate::engine::tableau::Vern7)
            }
            (false, _) => $body!(step, $crate::engine::tableau::Dp5),
        }
    };
}
pub(crate) use with_pair;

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
    /// Lanes in the early transient, whose error norm counts [`Self::loosen`]
    /// of itself ([`Settings::coarse`]).
    pub(crate) coarse: R::Mask,
    /// 1 / [`Settings::coarse_factor`].
    pub(crate) loosen: R,
    /// Lanes whose record quadratures are error-controlled (a pair with
    /// [`Pair::QUADRATURE`]): from the settle periods on, so that the steps
    /// do not change where the record starts and the record begins on the
    /// discrete orbit the settle has converged to.
    pub(crate) quad: R::Mask,
    /// The size of x for the quadratures' norm: the largest |x| at a step's
    /// end since [`Self::quad`] was set.
    pub(crate) qscale: R,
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
    /// Per lane, the step size that worked at each recurring place of its
    /// orbit: after entering contact mode −1, 0, +1 and after the strobe
    /// landing (slots 0–3); NaN where not seen in this case. See [`Self::recall`].
    pub(crate) recall: [R; 4],
    /// The slot whose step is still to be learnt (NaN: none).
    pub(crate) pending: R,
    /// Per lane, the phase τ at which it last crossed each edge: leaving
    /// mode 0 upward, 0 downward, +1 and −1 (slots 0–3); NaN where not seen
    /// in this case. See [`Self::aim`].
    pub(crate) crossed_at: [R; 4],
    /// Overshoot beyond an edge still counted as inside (see [`crate::engine::crossing`]).
    pub(crate) band: R,
    /// The model is smooth across τ = T/2 ([`Oscillator::smooth_at_half`]):
    /// with [`Pair::GLIDE`] the lanes step over T/2 and wrap τ after the
    /// step instead of landing on it.
    pub(crate) glide: bool,
    /// τ of each traced lane's next side sample (+∞: none in this half).
    pub(crate) sample_at: R,
    /// The steps holding each lane's running minimum (0) and maximum (1) of
    /// x, where it lies inside a step, for [`Self::extreme`].
    pub(crate) ext: [Inside<R, N>; 2],
    pub(crate) slots: Vec<Slot<M::Params>>,
}

/// An accepted step that holds a running extreme of x strictly inside it.
#[derive(Clone, Copy)]
pub(crate) struct Inside<R: Real, const N: usize> {
    /// State, time and contact mode at the step's start.
    pub(crate) y: [R; N],
    pub(crate) tau: R,
    pub(crate) mode: R,
    /// Time from the step's start to the extreme, on the interpolant; NaN
    /// where the extreme is a step's end (exact already) or not seen yet.
    pub(crate) dt: R,
}

/// The edge x = ±1 between contact modes `from` and `to` (adjacent), and
/// the direction (±1) in which x crosses it going from one to the other.
#[inline(always)]
fn edge_of<R: Real>(from: R, to: R) -> (R, R) {
    let dir = to - from;
    let edge = R::select(from.abs().gt(R::splat(0.5)), from, to);
    (edge, dir)
}

/// Lanes whose `slot` (a small whole number held as f64) is `k`.
#[inline(always)]
fn in_slot<R: Real>(slot: R, k: usize) -> R::Mask {
    let k = R::splat(k as f64);
    slot.le(k) & slot.ge(k)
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
            coarse: R::none(),
            loosen: R::splat(1.0 / s.coarse_factor()),
            quad: R::none(),
            qscale: z,
            rejected: R::none(),
            recorder: Recorder::default(),
            steps: z,
            rejects: z,
            retakes: z,
            refreshes: z,
            cross: s.crossings && model.switching() && s.method.tolerances().is_some(),
            reserve: 0,
            mode: z,
            retake: R::none(),
            switched: R::none(),
            cross_to: z,
            h_after: z,
            recall: [R::splat(f64::NAN); 4],
            pending: R::splat(f64::NAN),
            crossed_at: [R::splat(f64::NAN); 4],
            glide: model.smooth_at_half(),
            band: match s.method.tolerances() {
                // Far below the error a crossing makes (see crossing.rs) and
                // above the landing's miss, which is of the order of the tolerance.
                Some((rtol, atol)) => R::splat(10.0 * (rtol + atol)),
                None => z,
            },
            sample_at: R::splat(f64::INFINITY),
            ext: [Inside {
                y: [z; N],
                tau: z,
                mode: z,
                dt: R::splat(f64::NAN),
            }; 2],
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
        let b = self;
        macro_rules! go {
            ($step:ident, $pair:ty) => {
                b.$step::<S, $pair>()
            };
        }
        with_pair!(b.cross, b.s.method, go)
    }

    /// Step two batches alternately in one loop until both have run out of
    /// chains: two independent dependency chains in flight per thread, to
    /// hide the latency of one step's chain of operations (1.2× on the
    /// kernel replica of 2026-12-13; the real batch in `benches/kernel.rs`,
    /// "f64x8 x2 alternate", measures 0.98–1.04× of one batch).
    /// Both batches have taken their first chains ([`Self::start`]).
    pub(crate) fn run_pair(mut a: Self, mut b: Self, stop: &AtomicBool) {
        let mut n = 0u32;
        // One loop per stepper and pair, so each compiles with its step inlined.
        macro_rules! pair_loop {
            ($step:ident, $pair:ty) => {
                loop {
                    let (ra, rb) = (a.active.any(), b.active.any());
                    if !(ra || rb) {
                        return;
                    }
                    if ra {
                        a.$step::<false, $pair>();
                    }
                    if rb {
                        b.$step::<false, $pair>();
                    }
                    n = n.wrapping_add(1);
                    if n % 4096 == 0 && stop.load(Ordering::Relaxed) {
                        return;
                    }
                }
            };
        }
        with_pair!(a.cross, a.s.method, pair_loop)
    }

    /// The right-hand side as this step's stages call it (with `C`, on each
    /// lane's contact mode).
    #[inline(always)]
    fn stage_rhs<const C: bool>(&self) -> StageRhs<'_, R, M, C> {
        StageRhs {
            model: self.model,
            lanes: &self.lanes,
            shift: self.shift,
            mode: self.mode,
        }
    }

    /// One attempted plain step of the pair `P` (or, for an RK4 run, of
    /// RK4) in every lane, then the lanes' events.
    #[inline(always)]
    pub(crate) fn step<const S: bool, P: Pair>(&mut self) {
        let tol = self.s.method.tolerances();
        let h_try = match tol {
            Some(_) => self.h,
            None => self.h_max,
        };
        let tr = trial(self.tau, self.tau_end, h_try, !R::none());
        let (h, t_end) = (tr.h, tr.t_end);
        let mut f = self.stage_rhs::<false>();
        let (end, errn) = match tol {
            Some((rtol, atol)) => {
                let end = P::step(&mut f, self.tau, h, t_end, &self.y, &self.k1);
                let errn = self.error::<P>(&end.err, &end.y, h, end.aux.x, rtol, atol);
                (end, errn)
            }
            None => (
                rk4_step(&mut f, self.tau, h, t_end, &self.y, &self.k1),
                R::splat(0.0),
            ),
        };
        let accept = accepted(errn, self.active);
        if S {
            self.side_samples::<false, P>(accept, t_end);
        }
        let jet = Jet {
            x: end.aux.x,
            v: end.aux.xd,
            a: end.aux.xdd,
        };
        self.commit::<P>(accept, h, t_end, &end.y, &end.k, jet);
        let one = R::splat(1.0);
        let zero = R::splat(0.0);
        if tol.is_some() {
            let landed = accept & tr.land;
            let (hn, suggested) =
                next_size::<R, P>(&tr, h_try, errn, self.rejected, landed, self.h_max);
            let full = accept & !tr.land;
            let hn = if P::RECALL {
                let strobe = landed & self.tau_end.le(R::splat(0.0));
                self.recall(strobe, R::splat(3.0), full, suggested, hn)
            } else {
                hn
            };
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

    /// [`Self::step`] for crossing-aware stepping: a step in each lane's
    /// contact mode; a trial that leaves its mode is dropped and taken again
    /// up to the crossing, where the lane enters the next mode.
    #[inline(always)]
    pub(crate) fn step_cross<const S: bool, P: Pair>(&mut self) {
        let Some((rtol, atol)) = self.s.method.tolerances() else {
            unreachable!("crossing-aware stepping is adaptive only")
        };
        let h_try = self.h;
        let fresh = !self.retake;
        let (h_aim, aimed, aim_to) = if P::RECALL {
            self.aim(h_try, fresh)
        } else {
            (h_try, R::none(), self.mode)
        };
        // T/2 is only a wrap of τ for smooth forcing; traced runs sample there.
        let glide = if P::GLIDE && !S && self.glide {
            self.tau_end.gt(R::splat(0.0))
        } else {
            R::none()
        };
        // A retake must end on its crossing, not be stretched to a landing.
        let tr = trial(self.tau, self.tau_end, h_aim, fresh & !glide);
        let aimed = aimed & !tr.land;
        let (h, t_end) = (tr.h, tr.t_end);
        let mut f = self.stage_rhs::<true>();
        let end = P::step(&mut f, self.tau, h, t_end, &self.y, &self.k1);
        let jet = Jet {
            x: end.aux.x,
            v: end.aux.xd,
            a: end.aux.xdd,
        };
        let errn = self.error::<P>(&end.err, &end.y, h, jet.x, rtol, atol);
        let ok = accepted(errn, self.active);
        // A retake ends on its edge by construction: only fresh trials are tested.
        let exit = locate_exit(ok & !self.retake, h, &self.jet, &jet, self.mode, self.band);
        let accept = ok & !exit.mask;
        // An aimed step that ended on its edge, moving out: it crosses there.
        let hit = if P::RECALL {
            let (edge_x, out) = edge_of(self.mode, aim_to);
            aimed & accept & (jet.x - edge_x).abs().le(self.band) & (out * jet.v).gt(R::splat(0.0))
        } else {
            R::none()
        };
        let (from, t0, s0) = (self.mode, self.tau, self.jet);
        if S {
            self.side_samples::<true, P>(accept, t_end);
        }
        self.commit::<P>(accept, h, t_end, &end.y, &end.k, jet);
        let one = R::splat(1.0);
        let zero = R::splat(0.0);
        let land = tr.land;
        let landed = accept & land;
        let (hn, suggested) =
            next_size::<R, P>(&tr, h_try, errn, self.rejected, landed, self.h_max);
        let retaken = accept & self.retake;
        let edge = retaken | hit;
        let missed = aimed & accept & !hit;
        self.cross_to = R::select(hit, aim_to, self.cross_to);
        // Switching back at the same point would never end (x′ = 0 on the
        // edge): take half the step in the mode instead, then switch.
        let stuck = exit.mask & exit.now & self.switched;
        let now = exit.mask & exit.now & !stuck;
        let later = exit.mask & !now;
        let theta = R::select(stuck, R::splat(0.5), exit.theta);
        self.switched = (self.switched & !accept) | now;
        let hn = R::select(retaken, self.h_after, hn);
        // An aimed step was cut short for the crossing, not for the error.
        let hn = R::select(missed, suggested.min(h_try), hn);
        let hn = R::select(now, h_try, hn);
        let hn = R::select(later, theta * h, hn);
        let hn = if P::RECALL {
            let strobe = landed & self.tau_end.le(zero);
            let into = R::select(edge, self.cross_to, exit.to) + one;
            let slot = R::select(strobe, R::splat(3.0), into);
            let full = accept & !land & !self.retake & !aimed;
            self.recall(edge | now | strobe, slot, full, suggested, hn)
        } else {
            hn
        };
        self.h_after = R::select(later, suggested, self.h_after);
        self.h = R::select(self.active, hn, self.h);
        self.rejected = self.active & !ok;
        if P::RECALL {
            // Where each crossing really was, and where a missed aim's will be.
            self.remember(edge, (from, self.cross_to), (t_end, &jet), h, false);
            self.remember(now, (from, exit.to), (t0, &s0), h, false);
            self.remember(missed, (from, aim_to), (t_end, &jet), h, true);
        }
        self.mode = R::select(edge, self.cross_to, self.mode);
        self.mode = R::select(now, exit.to, self.mode);
        if P::RECALL {
            // Leaving contact is an impact.
            let left = (edge | now) & self.rec & from.abs().gt(R::splat(0.5));
            self.recorder
                .impact(left & self.mode.abs().lt(R::splat(0.5)));
        }
        self.cross_to = R::select(later, exit.to, self.cross_to);
        self.retake = later;
        self.steps += R::select(accept, one, zero);
        self.rejects += R::select(self.active & !ok, one, zero);
        self.retakes += R::select(exit.mask, one, zero);
        let bad = self.bad(errn);
        // A new mode needs the derivative on its branch.
        let fresh = (edge | now) & !bad;
        if fresh.any() {
            let new = self.refresh(fresh);
            if P::REFINE && has_tangents(N) {
                self.correct_tangents(edge & !bad, &end.aux, &new, h);
            }
        }
        if P::GLIDE && !S && self.glide {
            let wrap = accept & glide & self.tau.ge(self.half_t);
            if wrap.any() {
                let period = self.half_t + self.half_t;
                self.tau = R::select(wrap, self.tau - period, self.tau);
                self.tau_end = R::select(wrap, zero, self.tau_end);
            }
        }
        let landed = accept & land & !bad;
        if (bad | landed).any() {
            self.events(landed, bad);
        }
    }

    /// The step to try in each fresh lane (`fresh`: not a retake) and the
    /// lanes aimed: `h_try`, or shorter to end where the lane crossed an
    /// edge of its mode the last time ([`Self::crossed_at`]) if that lies
    /// within it; and the mode each aimed lane would enter there.
    ///
    /// On a periodic orbit each crossing recurs at the same phase, so the
    /// aimed step ends on the edge (within `band`) and the lane switches
    /// mode there: no trial is dropped for the crossing. Without the aim
    /// each crossing costs a trial step that leaves the mode, dropped,
    /// and the retake up to the crossing.
    #[inline(always)]
    fn aim(&self, h_try: R, fresh: R::Mask) -> (R, R::Mask, R) {
        let (zero, one, half) = (R::splat(0.0), R::splat(1.0), R::splat(0.5));
        let a = &self.crossed_at;
        let inner = self.mode.abs().lt(half);
        // Inside the backlash both edges are ahead; in contact only one.
        let c1 = R::select(inner, a[0], R::select(self.mode.gt(half), a[2], a[3]));
        let c2 = R::select(inner, a[1], R::splat(f64::NAN));
        // A crossing just past a wrap of τ (see `glide`) is a period on.
        let period = self.half_t + self.half_t;
        let ahead = |c: R| {
            let d = c - self.tau;
            R::select(d.lt(zero), d + period, d)
        };
        let (d1, d2) = (ahead(c1), ahead(c2));
        let v1 = d1.gt(zero) & d1.lt(h_try);
        let v2 = d2.gt(zero) & d2.lt(h_try);
        let second = v2 & (!v1 | d2.lt(d1));
        let aimed = fresh & (v1 | v2);
        let to = R::select(second, -one, R::select(inner, one, zero));
        let dt = R::select(second, d2, d1);
        (R::select(aimed, dt, h_try), aimed, to)
    }

    /// The error norm of a trial step of size `h` to `yn` (x = `x1` there)
    /// with error estimate `err`: the solution's components; for a pair
    /// with [`Pair::QUADRATURE`] in the lanes of [`Self::quad`] (the settle
    /// periods and the record) also the record's quadratures
    /// ([`quadrature_norm`]), against [`Self::qscale`] and the step's ends
    /// (not the ends alone: x may pass through 0 there).
    #[inline(always)]
    fn error<P: Pair>(&self, err: &[R; N], yn: &[R; N], h: R, x1: R, rtol: f64, atol: f64) -> R {
        let (rtol, atol) = (R::splat(rtol), R::splat(atol));
        // Tangents are error-controlled too: they are only C¹ where x crosses
        // the backlash edge, and leaving them out costs the exponents
        // (and, through coarser steps there, x_min/x_max) 2–3 digits.
        let errn = error_norm(err, &self.y, yn, N - 2, rtol, atol);
        // The same norm against tolerances coarse_factor() times looser.
        let errn = if self.coarse.any() {
            R::select(self.coarse, errn * self.loosen, errn)
        } else {
            errn
        };
        if P::QUADRATURE && self.quad.any() {
            let ax = self.qscale.max(self.jet.x.abs()).max(x1.abs());
            let q = quadrature_norm(err, h, ax, rtol, atol);
            R::select(self.quad, errn.max(q), errn)
        } else {
            errn
        }
    }

    /// Remember in the lanes of `on`, which leave mode `from` for `to`, the
    /// phase at which x reaches the edge between them, from the point
    /// (`t`, `s`) near it: t + (edge − x)/x′. A crossing's own point is kept
    /// where that step is not small (a graze); with `ahead` (an aimed step
    /// that stopped short) only a later phase is kept, else none.
    #[inline(always)]
    fn remember(
        &mut self,
        on: R::Mask,
        (from, to): (R, R),
        (t, s): (R, &Jet<R>),
        h: R,
        ahead: bool,
    ) {
        if !on.any() {
            return;
        }
        let (zero, half) = (R::splat(0.0), R::splat(0.5));
        let (edge_x, _) = edge_of(from, to);
        let dt = (edge_x - s.x) / s.v;
        let small = dt.finite() & dt.abs().le(R::splat(0.25) * h);
        let tc = if ahead {
            R::select(small & dt.gt(zero), t + dt, R::splat(f64::NAN))
        } else {
            R::select(small, t + dt, t)
        };
        // Phases are kept in [−T/2, T/2), where τ runs.
        let tc = R::select(tc.ge(self.half_t), tc - (self.half_t + self.half_t), tc);
        let inner = from.abs().lt(half);
        let slot = R::select(
            inner,
            R::select(to.gt(zero), zero, R::splat(1.0)),
            R::select(from.gt(zero), R::splat(2.0), R::splat(3.0)),
        );
        for (k, c) in self.crossed_at.iter_mut().enumerate() {
            let here = on & in_slot(slot, k);
            *c = R::select(here, tc, *c);
        }
    }

    /// The next step size where a lane arrives (`arrived`) at a recurring
    /// place of its orbit (`slot`: a contact mode entered, or the strobe):
    /// the step the controller suggested after the first full step (`full`:
    /// accepted, neither a landing nor a retake) the last time it arrived
    /// there, instead of `hn`. Learns that step on the lanes' first full
    /// step after arriving, from `suggested`.
    ///
    /// The controller's own suggestion there comes from a step unlike the
    /// next one: the trial dropped for the crossing, made across the edge,
    /// or the landing step, shortened to land. Verner's error estimate is
    /// steep in h, and in the default scan 49 % of the steps after a
    /// crossing were rejected, 19 % after the strobe (71 % with Lyapunov
    /// off). On a periodic orbit the place recurs every period, so the step
    /// that worked there last period is the better guess: 4.5 % and 11 %.
    #[inline(always)]
    fn recall(&mut self, arrived: R::Mask, slot: R, full: R::Mask, suggested: R, hn: R) -> R {
        let learn = full & self.pending.finite();
        if learn.any() {
            for (k, r) in self.recall.iter_mut().enumerate() {
                let here = learn & in_slot(self.pending, k);
                *r = R::select(here, suggested, *r);
            }
        }
        let nan = R::splat(f64::NAN);
        self.pending = R::select(arrived, slot, R::select(full, nan, self.pending));
        let mut guess = nan;
        if arrived.any() {
            for (k, r) in self.recall.iter().enumerate() {
                let here = in_slot(slot, k);
                guess = R::select(here, *r, guess);
            }
        }
        R::select(arrived & guess.finite(), guess, hn)
    }

    /// The traced lanes' samples inside the step about to be committed in
    /// the lanes of `accept` (ending at `t_end`): one side step of the run's
    /// method from the step's start to each sample time, in the lane's
    /// mode (`C`: crossing-aware), without touching the lane's state.
    #[inline(never)]
    fn side_samples<const C: bool, P: Pair>(&mut self, accept: R::Mask, t_end: R) {
        loop {
            let due = accept & self.sample_at.le(t_end);
            if !due.any() {
                return;
            }
            let ts = R::select(due, self.sample_at, self.tau);
            let h = ts - self.tau;
            let mut f = self.stage_rhs::<C>();
            let end = match self.s.method {
                Method::Rk4 { .. } => rk4_step(&mut f, self.tau, h, ts, &self.y, &self.k1),
                _ => P::step(&mut f, self.tau, h, ts, &self.y, &self.k1),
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
    fn commit<P: Pair>(
        &mut self,
        accept: R::Mask,
        h: R,
        t_end: R,
        y: &[R; N],
        k: &[R; N],
        jet: Jet<R>,
    ) {
        // Verner's crossing-aware steps end within `band` of an edge on
        // either side, so x at a step's end no longer tells the mode: its
        // impacts are counted at the mode switches (in `step_cross`).
        let by_x = !(P::RECALL && self.cross);
        if P::QUADRATURE {
            let on = accept & self.quad;
            self.qscale = R::select(on, self.qscale.max(jet.x.abs()), self.qscale);
        }
        let moved = self
            .recorder
            .step(accept & self.rec, h, &self.jet, &jet, by_x);
        if P::REFINE {
            let [lo, hi] = &mut self.ext;
            for (e, inside, end) in [
                (lo, moved.min_inside, moved.min_end),
                (hi, moved.max_inside, moved.max_end),
            ] {
                e.dt = R::select(end, R::splat(f64::NAN), e.dt);
                if inside.any() {
                    e.dt = R::select(inside, moved.theta * h, e.dt);
                    e.tau = R::select(inside, self.tau, e.tau);
                    e.mode = R::select(inside, self.mode, e.mode);
                    for (s, y) in e.y.iter_mut().zip(&self.y) {
                        *s = R::select(inside, *y, *s);
                    }
                }
            }
        }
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

    /// Lane `i`'s running minimum (`k` = 0) or maximum (1) of x in its
    /// record. One located inside a step on the quintic interpolant is only
    /// fifth-order accurate, which Verner's larger steps would show: for
    /// such a pair ([`Pair::REFINE`]) it is refined by side steps
    /// of the pair from the step's start to the extreme (Newton on x′ = 0,
    /// two iterations), once per case.
    pub(crate) fn extreme(&self, i: usize, k: usize) -> f64 {
        let interp = [self.recorder.x_min, self.recorder.x_max][k].lane(i);
        if !self.ext[k].dt.lane(i).is_finite() {
            return interp;
        }
        macro_rules! refined {
            ($step:ident, $pair:ty) => {
                if <$pair>::REFINE {
                    self.refine::<$pair>(k).lane(i)
                } else {
                    return interp;
                }
            };
        }
        let x = with_pair!(self.cross, self.s.method, refined);
        // A refinement far from the interpolant would be a failed Newton
        // (no such case seen); the interpolant is then the better value.
        if x.is_finite() && (x - interp).abs() <= 1e-3 * (1.0 + interp.abs()) {
            x
        } else {
            interp
        }
    }

    /// x at the extreme held in `self.ext[k]`, all lanes (see [`Self::extreme`]).
    fn refine<P: Pair>(&self, k: usize) -> R {
        let e = &self.ext[k];
        let (model, lanes, shift, mode, cross) =
            (self.model, &self.lanes, self.shift, e.mode, self.cross);
        let mut f = |t: R, s: &[R; N]| {
            if cross {
                rhs::<R, M, N, true>(model, lanes, shift, mode, t, s)
            } else {
                rhs::<R, M, N, false>(model, lanes, shift, mode, t, s)
            }
        };
        let (k1, _) = f(e.tau, &e.y);
        let mut dt = e.dt;
        let mut x = R::splat(f64::NAN);
        for _ in 0..2 {
            let end = P::step(&mut f, e.tau, dt, e.tau + dt, &e.y, &k1);
            let (xs, v, a) = (end.aux.x, end.aux.xd, end.aux.xdd);
            let d = -v / a;
            // x at the root of the local parabola's slope.
            x = (R::splat(0.5) * v).mul_add(d, xs);
            dt += d;
        }
        x
    }

    /// Evaluate the derivative (and jet) afresh in the lanes of `m`; returns
    /// the evaluation (all lanes).
    pub(crate) fn refresh(&mut self, m: R::Mask) -> Eval<R> {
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
        e
    }

    /// Correct the tangents of lanes `on`, which just entered a new mode at
    /// the end of a retake, for where the crossing really was.
    ///
    /// The retake ends where the quintic interpolant put the crossing; x
    /// there misses the edge by δx, so the true crossing was δt = δx/x′
    /// before the step's end. The state's error from switching δt late is
    /// second order in δt (the field is continuous), but the tangents' is
    /// first order: ∂y″/∂y jumps by Δ at the edge, so each tangent's
    /// velocity is short by Δ·δt·δy. Verner's steps are long enough for that
    /// to show in the Lyapunov exponents; it is added here (`old`: the
    /// evaluation in the mode left, `new`: in the mode entered, both at the
    /// lane's point). The tangents' derivatives follow from `new` as
    /// [`rhs`] computes them, so no evaluation is needed for them.
    fn correct_tangents(&mut self, on: R::Mask, old: &Eval<R>, new: &Eval<R>, h: R) {
        let one = R::splat(1.0);
        let edge = R::select(old.x.gt(R::splat(0.0)), one, -one);
        let dt = (old.x - edge) / old.xd;
        // Near a graze (x′ → 0) δt is no longer small: leave those lanes.
        let on = on & dt.finite() & dt.abs().le(R::splat(1e-2) * h);
        if on.any() {
            let dk = (new.dacc_dy - old.dacc_dy) * dt;
            for j in [2, 4] {
                let (p, q) = (self.y[j], dk.mul_add(self.y[j], self.y[j + 1]));
                self.y[j + 1] = R::select(on, q, self.y[j + 1]);
                self.k1[j] = R::select(on, q, self.k1[j]);
                let dq = new.dacc_dy.mul_add(p, new.dacc_dv * q);
                self.k1[j + 1] = R::select(on, dq, self.k1[j + 1]);
            }
        }
    }
}
