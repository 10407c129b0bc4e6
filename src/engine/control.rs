//! The adaptive step controller shared by every stepper of the engine (the
//! lane batch's plain and crossing-aware DP5, the flow ensembles), lane by
//! lane: which step to try, whether it is accepted, and the next step size.
//!
//! A step within 1% of the remaining distance to a landing time (a period's
//! half or end, an ensemble's end time) is stretched or shrunk to land on it
//! exactly, with its last stage evaluated at the landing time itself, so no
//! sliver of a step is left. A landing step is shortened for the landing, not
//! for the error: after it is accepted the next step is not shrunk below the
//! one tried. Otherwise the next step follows [`next_step`] (no growth right
//! after a rejection), clamped to the stepper's largest step.

use crate::engine::tableau::{Pair, next_step};
use crate::lanes::Real;

/// The step to try in every lane.
#[derive(Clone, Copy, Debug)]
pub struct Trial<R: Real> {
    /// Lanes whose step lands on their target.
    pub land: R::Mask,
    /// Step size.
    pub h: R,
    /// Time at the step's end: exactly the target where landing.
    pub t_end: R,
}

/// The step from `t` of size `h_try`, landing on `target` where that is at
/// most 1% further, in the lanes of `may_land` (others step `h_try`).
#[inline(always)]
pub fn trial<R: Real>(t: R, target: R, h_try: R, may_land: R::Mask) -> Trial<R> {
    let rem = target - t;
    let land = (h_try * R::splat(1.01)).ge(rem) & may_land;
    let h = R::select(land, rem, h_try);
    Trial {
        land,
        h,
        t_end: R::select(land, target, t + h),
    }
}

/// The active lanes whose error norm passes (≤ 1).
#[inline(always)]
pub fn accepted<R: Real>(errn: R, active: R::Mask) -> R::Mask {
    errn.le(R::splat(1.0)) & active
}

/// The next step size after `trial` (tried as `h_try` before any landing)
/// with error norm `errn`, `landed` the lanes that accepted a landing and
/// `rejected_before` those whose previous step was rejected. Returns
/// (next step, the error's own suggestion): both at most `h_max`.
/// The step size grows by the pair's factor ([`Pair::growth`]).
#[inline(always)]
pub fn next_size<R: Real, P: Pair>(
    trial: &Trial<R>,
    h_try: R,
    errn: R,
    rejected_before: R::Mask,
    landed: R::Mask,
    h_max: R,
) -> (R, R) {
    let suggested = next_step::<R, P>(trial.h, errn, rejected_before).min(h_max);
    let hn = R::select(landed, suggested.max(h_try), suggested).min(h_max);
    (hn, suggested)
}
