//! The lane batch's bookkeeping between steps, lane by lane: landings on
//! τ = T/2 and τ = 0 (wrap, velocity jump, period count, Gram–Schmidt,
//! strobe samples, record window), loading a chain's next case or the
//! queue's next chain, and the case's [`CaseRecord`] at its end.

use std::f64::consts::PI;
use std::sync::atomic::Ordering;

use crate::engine::crossing::mode_of;
use crate::engine::oscillator::Oscillator;
use crate::engine::period::{closing_in, detect_period};
use crate::engine::record::{CaseRecord, Class, Reason, Regime, Status};
use crate::engine::regime::{classify, regime};
use crate::engine::settings::{Method, Settings};
use crate::engine::state::{has_tangents, initial, orthonormalize};
use crate::engine::stepper::{Batch, Slot, set};
use crate::engine::tableau::{DP5_STAGES, RK4_STAGES, VERN7_STAGES};
use crate::lanes::{Mask, Real};

impl<R: Real, M: Oscillator, const N: usize> Batch<'_, R, M, N> {
    pub(crate) fn events(&mut self, landed: R::Mask, bad: R::Mask) {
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
            let dirty = match self.slots[i].jump {
                Some(j) => {
                    let v = self.y[1].lane(i) + j;
                    set(&mut self.y[1], i, v);
                    true
                }
                // Smooth forcing: the derivative at −T/2 is the one at T/2.
                None => false,
            };
            if self.slots[i].sampler.is_some() {
                let (x, v) = self.observed(i);
                let slot = &mut self.slots[i];
                let sampler = slot.sampler.as_mut().expect("checked");
                let at = sampler.wrapped(slot.period, x, v);
                set(&mut self.sample_at, i, at);
            }
            return dirty;
        }
        set(&mut self.tau_end, i, half);
        let slot = &mut self.slots[i];
        slot.period += 1;
        let mut dirty = false;
        if has_tangents(N) {
            self.slots[i].tangent = [2, 3, 4, 5].map(|k| self.y[k].lane(i));
            let r = orthonormalize(&mut self.y, i);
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
        if let Some(sampler) = slot.sampler.as_mut() {
            let at = sampler.period_start(slot.period, x, v);
            set(&mut self.sample_at, i, at);
        }
        let slot = &mut self.slots[i];
        if slot.recording {
            slot.strobe.push((x, v));
            slot.sums.push(sums);
            if slot.period == slot.n_t + slot.n_s {
                let contracting = if has_tangents(N) {
                    unsettled(slot, self.s) == Some(Reason::Contracting)
                } else {
                    // Without exponents the strobe samples tell.
                    let (n_max, rtol) = (self.s.max_period as usize, self.s.period_rtol);
                    detect_period(&slot.strobe, n_max, rtol) == 0
                        && closing_in(&slot.strobe, n_max, rtol)
                };
                if slot.extended < self.s.extend && slot.n_s >= 2 && contracting {
                    // The record just taken becomes transient.
                    let slot = &mut self.slots[i];
                    slot.n_t += slot.n_s;
                    slot.extended += 1;
                    self.start_record(i, x);
                } else {
                    self.finish(i, Status::Ok);
                }
                return true;
            }
        } else if slot.period == slot.n_t {
            self.start_record(i, x);
            return true;
        } else if slot.period + self.s.settle >= slot.n_t {
            // Settle at the method's tolerance from here.
            self.coarse = R::mask_with(self.coarse, i, false);
            dirty |= self.start_quadratures(i, x);
        }
        dirty
    }

    /// Put lane `i`'s record quadratures under error control, centred on
    /// `x`, if its pair controls them and they are not already: true if so
    /// (the centre changed, so the derivative must be evaluated again).
    fn start_quadratures(&mut self, i: usize, x: f64) -> bool {
        let on = self.quad.bits() >> i & 1 == 1;
        if on || !matches!(self.s.method, Method::Vern7 { .. }) {
            return false;
        }
        self.quad = R::mask_with(self.quad, i, true);
        set(&mut self.qscale, i, x.abs());
        set(&mut self.shift, i, x);
        true
    }

    /// Observed (x, x′) of lane `i` at its current state.
    pub(crate) fn observed(&self, i: usize) -> (f64, f64) {
        let e = self.model.eval(&self.lanes, self.tau, self.y[0], self.y[1]);
        (e.x.lane(i), e.xd.lane(i))
    }

    fn start_record(&mut self, i: usize, x: f64) {
        let slot = &mut self.slots[i];
        slot.recording = true;
        slot.strobe.clear();
        slot.sums.clear();
        slot.lyap = [0.0; 2];
        self.rec = R::mask_with(self.rec, i, true);
        self.coarse = R::mask_with(self.coarse, i, false);
        // Under error control since the settle, the quadratures keep their
        // centre: a new one would change the steps at the record's start.
        if self.quad.bits() >> i & 1 == 0 {
            set(&mut self.shift, i, x);
            self.start_quadratures(i, x);
        }
        set(&mut self.y[N - 2], i, 0.0);
        set(&mut self.y[N - 1], i, 0.0);
        self.recorder.reset_lane(i, x);
        for e in &mut self.ext {
            set(&mut e.dt, i, f64::NAN);
        }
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

    pub(crate) fn take_chain(&mut self, i: usize) {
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
    pub(crate) fn idle(&mut self, i: usize) {
        self.active = R::mask_with(self.active, i, false);
        self.rec = R::mask_with(self.rec, i, false);
        self.coarse = R::mask_with(self.coarse, i, false);
        self.quad = R::mask_with(self.quad, i, false);
        set(&mut self.h, i, 0.0);
        set(&mut self.tau_end, i, self.tau.lane(i));
        set(&mut self.sample_at, i, f64::INFINITY);
        self.slots[i].params = None;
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
        for (k, val) in initial::<N>(y0, y1).into_iter().enumerate() {
            set(&mut self.y[k], i, val);
        }
        let h_max = match self.s.method {
            Method::Dp54 { .. } => (t / 4.0).min(1.0),
            // Verner's steps are bounded by the record's quadratures instead
            // (`Pair::QUADRATURE`); T/4 keeps a step past T/2 in reach of
            // the phase reduction.
            Method::Vern7 { .. } => t / 4.0,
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
        set(&mut self.pending, i, f64::NAN);
        for r in self.recall.iter_mut().chain(&mut self.crossed_at) {
            set(r, i, f64::NAN);
        }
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
            extended: 0,
            recording: false,
            strobe: std::mem::take(&mut slot.strobe),
            sums: std::mem::take(&mut slot.sums),
            lyap: [0.0; 2],
            tangent: [f64::NAN; 4],
            jump: self.model.half_jump(p),
            omega,
            sampler: None,
        };
        set(&mut self.sample_at, i, f64::INFINITY);
        let coarse = n_t > self.s.settle && self.s.coarse_factor() > 1.0;
        self.coarse = R::mask_with(self.coarse, i, coarse);
        self.quad = R::mask_with(self.quad, i, false);
        if n_t <= self.s.settle {
            self.start_quadratures(i, x);
        }
        if n_t == 0 {
            self.start_record(i, x);
        }
    }

    fn record(&mut self, i: usize, status: Status) -> CaseRecord<M::Params> {
        let extremes = if status == Status::Ok {
            (self.extreme(i, 0), self.extreme(i, 1))
        } else {
            (f64::NAN, f64::NAN)
        };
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
        let mut reason = None;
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
            (x_min, x_max) = extremes;
            if has_tangents(N) {
                l1 = slot.lyap[0] / trec;
                l2 = slot.lyap[1] / trec;
                resid = l1 + l2 - self.model.mean_trace(&p);
            }
            class = classify(period, (has_tangents(N)).then_some(l1), self.s.lyap_tol);
            if class == Class::Unconverged {
                reason = unsettled(slot, self.s);
            }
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
                    Method::Vern7 { .. } => VERN7_STAGES,
                    Method::Rk4 { .. } => RK4_STAGES,
                };
                let tried = self.steps.lane(i) + self.rejects.lane(i) + self.retakes.lane(i);
                stages * tried as u64 + self.refreshes.lane(i) as u64
            },
            x_end: if ok { self.jet.x.lane(i) } else { nan },
            v_end: if ok { self.jet.v.lane(i) } else { nan },
            tangent: if ok { slot.tangent } else { [nan; 4] },
            strobe,
            reason,
        }
    }
}

/// Why a case, at the end of its record (`slot`), has not settled: `None`
/// if it is periodic or its λ₁ says chaotic or quasi-periodic (see
/// [`Reason`]). Needs the Lyapunov sums in `slot`.
fn unsettled<P>(slot: &Slot<P>, settings: &Settings) -> Option<Reason> {
    let s = &slot.strobe;
    let (n_max, rtol) = (settings.max_period as usize, settings.period_rtol);
    let t = 2.0 * PI / slot.omega;
    let l1 = slot.lyap[0] / (s.len() as f64 * t);
    if detect_period(s, n_max, rtol) > 0
        || classify(0, Some(l1), settings.lyap_tol) != Class::Unconverged
    {
        None
    } else if detect_period(s, s.len() / 2, rtol) > 0 {
        Some(Reason::PeriodAboveMax)
    } else {
        Some(Reason::Contracting)
    }
}
