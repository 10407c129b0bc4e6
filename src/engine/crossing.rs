//! Backlash-edge crossings for mode-locked stepping, lane by lane.
//!
//! The dead zone makes the right-hand side non-smooth where the observed x
//! crosses ±1, and a Runge–Kutta step straddling such an edge loses its order:
//! the error control then rejects or shrinks steps until the kink is passed.
//! Crossing-aware stepping instead gives each lane a contact mode
//! m ∈ {−1, 0, +1} (x < −1, |x| ≤ 1, x > 1) and integrates a step with the
//! mode's smooth branch `f_m(x) = |m|·x − m` throughout (continued past the
//! edge). After a step, [`locate_exit`] tells whether x left the mode's region
//! inside it and, if so, at which fraction θ* of the step, from the quintic
//! Hermite interpolant of (x, x′, x″) at the step's ends; the step is then
//! taken again with `θ*·h`, and on landing the lane enters the next mode.
//!
//! The vector field is continuous across an edge (f is), so the state and the
//! tangent vectors pass unchanged: the saltation matrix is the identity.
//!
//! Overshoots within a small `band` beyond an edge count as still inside, and
//! a lane within `band` of the edge it leaves switches mode at once instead of
//! taking a sliver of a step: a landing a hair short of the edge, or a
//! velocity jump turning a lane round on the edge, never causes chattering.

use crate::engine::recorder::{Jet, extremum_at, hull, quintic};
use crate::lanes::{Mask, Real};

/// The contact mode of an observed displacement x: +1 above the backlash
/// (x > 1), −1 below it (x < −1), 0 inside.
#[inline(always)]
pub fn mode_of<R: Real>(x: R) -> R {
    let one = R::splat(1.0);
    let zero = R::splat(0.0);
    R::select(x.gt(one), one, R::select(x.lt(-one), -one, zero))
}

/// The lanes whose trial step left their mode, and where.
#[derive(Clone, Copy, Debug)]
pub struct Exit<R: Real> {
    /// Lanes that left their mode's region inside the step.
    pub mask: R::Mask,
    /// Of those, the lanes that start within `band` of the edge: switch mode
    /// at the step's start (θ* = 0).
    pub now: R::Mask,
    /// θ* ∈ (0, 1): the fraction of the step at which x reaches the edge.
    pub theta: R,
    /// The mode being entered.
    pub to: R,
}

/// Where x, interpolated over an (error-accepted) step of size `h` from `s` to
/// `e` taken in mode `mode`, first leaves the mode's region, in lanes `on`.
///
/// A lane has left when its end point, or an interior extremum of x (x dipping
/// across an edge and back within the step), lies more than `band` beyond an
/// edge of the region. θ* is the first root of x(θ) = edge before that point,
/// by safeguarded Newton on the interpolant (bisection when Newton leaves the
/// bracket), each lane frozen once converged. A lane starting on the edge
/// (within `band`) leaves at once if it moves outward, and after its turn
/// inside the step if it first moves inward (θ* at the turn for a graze).
#[inline(always)]
pub fn locate_exit<R: Real>(
    on: R::Mask,
    h: R,
    s: &Jet<R>,
    e: &Jet<R>,
    mode: R,
    band: R,
) -> Exit<R> {
    let one = R::splat(1.0);
    let zero = R::splat(0.0);
    let inf = R::splat(f64::INFINITY);
    let (up_m, dn_m) = (mode.gt(R::splat(0.5)), mode.lt(R::splat(-0.5)));
    // The mode's region lo ≤ x ≤ hi.
    let lo = R::select(up_m, one, R::select(dn_m, -inf, -one));
    let hi = R::select(dn_m, -one, R::select(up_m, inf, one));
    let (lo_b, hi_b) = (lo - band, hi + band);
    let end_up = on & e.x.gt(hi_b);
    let end = on & (end_up | e.x.lt(lo_b));
    let turns = on & (s.v * e.v).lt(zero);
    let (mut has, mut ext, mut ext_up, mut te) = (R::none(), R::none(), R::none(), one);
    // Most turns lie far from an edge: where the interpolant's hull stays
    // inside the region and no end left it, the result is "no exit" without
    // locating the extremum.
    let near = || {
        let (b_lo, b_hi) = hull(h, s, e);
        // The margin covers the rounding of hull and interpolant alike.
        let m = R::splat(1e-9);
        (turns & (b_hi.gt(hi_b - m) | b_lo.lt(lo_b + m))).any()
    };
    if turns.any() && (end.any() || near()) {
        let (h_, t, xe) = extremum_at(h, s, e);
        has = on & h_;
        ext_up = has & xe.gt(hi_b);
        ext = ext_up | (has & xe.lt(lo_b));
        te = t;
    }
    let mask = end | ext;
    let none = Exit {
        mask: R::none(),
        now: R::none(),
        theta: zero,
        to: mode,
    };
    if !mask.any() {
        return none;
    }
    // An excursion inside the step comes first: its edge, up to its extremum.
    let up = ext_up | (!ext & end_up);
    let sign = R::select(up, one, -one);
    let edge = R::select(up, hi, lo);
    let hi_t = R::select(ext, te, one);
    let to = mode + sign;
    // g > 0 inside the region, < 0 beyond the edge being crossed.
    let p = quintic(h, s, e);
    let g = |t: R| {
        let x = p[0] + t * (p[1] + t * (p[2] + t * (p[3] + t * (p[4] + t * p[5]))));
        let c = R::splat;
        let dx = p[1]
            + t * (c(2.0) * p[2] + t * (c(3.0) * p[3] + t * (c(4.0) * p[4] + t * c(5.0) * p[5])));
        (sign * (edge - x), -(sign * dx))
    };
    let g0 = sign * (edge - s.x);
    // Starting on the edge but moving inward, x turns inside the step and
    // leaves after the turn: the root lies beyond the extremum. If the turn
    // stays within the band (a graze), land on the turn instead.
    let inward = (sign * s.v).lt(zero);
    let turn = end & !ext & has & inward & g0.le(band);
    let a0 = R::select(turn, te, zero);
    let g_turn = g(te).0;
    let ga = R::select(turn, g_turn, g0);
    let graze = turn & g_turn.le(band);
    let now = mask & !turn & g0.le(band);
    let solve = mask & !now & !graze;
    let (mut a, mut c) = (a0, hi_t);
    let gc = g(hi_t).0;
    // Secant start; the bracket keeps g(a) > 0 > g(c).
    let safe = R::select(solve, ga - gc, one);
    let t0 = (c - a).mul_add(ga / safe, a).max(a).min(c);
    let mut t = R::select(solve, t0, zero);
    let mut done = !solve;
    for _ in 0..60 {
        let (gt, dg) = g(t);
        let conv = gt.abs().le(R::splat(1e-15)) | (c - a).le(R::splat(1e-15));
        done = done | conv;
        if !(!done).any() {
            break;
        }
        let pos = gt.gt(zero);
        a = R::select(!done & pos, t, a);
        c = R::select(!done & !pos, t, c);
        let tn = t - gt / R::select(dg.abs().gt(R::splat(1e-300)), dg, one);
        let inside = tn.gt(a) & tn.lt(c);
        let tn = R::select(inside, tn, R::splat(0.5) * (a + c));
        t = R::select(done, t, tn);
    }
    Exit {
        mask,
        now,
        theta: R::select(solve, t, R::select(graze, te, zero)),
        to: R::select(mask, to, mode),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jet(x: f64, v: f64, a: f64) -> Jet<f64> {
        Jet { x, v, a }
    }

    #[test]
    fn modes_of_displacements() {
        assert_eq!(mode_of(1.5), 1.0);
        assert_eq!(mode_of(1.0), 0.0);
        assert_eq!(mode_of(-0.3), 0.0);
        assert_eq!(mode_of(-1.0 - 1e-12), -1.0);
    }

    #[test]
    fn finds_the_edge_of_a_parabola() {
        // x = 2 − 3t² over t ∈ [0, 1] (h = 1) leaves mode +1 at t = 1/√3.
        let x = |t: f64| (2.0 - 3.0 * t * t, -6.0 * t, -6.0);
        let (s, e) = (x(0.0), x(1.0));
        let ex = locate_exit(
            true,
            1.0,
            &jet(s.0, s.1, s.2),
            &jet(e.0, e.1, e.2),
            1.0,
            1e-9,
        );
        assert!(ex.mask && !ex.now);
        assert!((ex.theta - 1.0 / 3f64.sqrt()).abs() < 1e-14, "{}", ex.theta);
        assert_eq!(ex.to, 0.0);
        // The same curve seen from inside the backlash, starting at 0.5.
        let ex = locate_exit(
            true,
            1.0,
            &jet(0.5, 0.0, 0.0),
            &jet(0.5, 0.0, 0.0),
            0.0,
            1e-9,
        );
        assert!(!ex.mask);
    }

    #[test]
    fn finds_a_dip_across_the_edge_and_back() {
        // x = 1.2 − t + t² over [0, 1]: both ends at 1.2, minimum 0.95 at 1/2;
        // the first root of x = 1 is t = (1 − √0.2)/2.
        let x = |t: f64| jet(1.2 - t + t * t, -1.0 + 2.0 * t, 2.0);
        let ex = locate_exit(true, 1.0, &x(0.0), &x(1.0), 1.0, 1e-9);
        assert!(ex.mask && !ex.now);
        let want = (1.0 - 0.2f64.sqrt()) / 2.0;
        assert!((ex.theta - want).abs() < 1e-14, "{} vs {want}", ex.theta);
        // Going up from inside: mode 0 leaves through +1 into +1.
        let x = |t: f64| jet(0.2 + 1.8 * t, 1.8, 0.0);
        let ex = locate_exit(true, 1.0, &x(0.0), &x(1.0), 0.0, 1e-9);
        assert!(ex.mask && (ex.theta - 0.8 / 1.8).abs() < 1e-14 && ex.to == 1.0);
    }

    #[test]
    fn switches_at_once_on_the_edge_and_ignores_tiny_overshoots() {
        // Starting a hair short of the edge it leaves: switch now.
        let x = |t: f64| jet(1.0 + 1e-12 - t, -1.0, 0.0);
        let ex = locate_exit(true, 0.5, &x(0.0), &x(0.5), 1.0, 1e-9);
        assert!(ex.mask && ex.now && ex.to == 0.0);
        // Ending within the band beyond the edge: still in the mode.
        let x = |t: f64| jet(1.5 - t, -1.0, 0.0);
        let ex = locate_exit(true, 0.5, &x(0.0), &x(0.5 + 1e-10), 1.0, 1e-9);
        assert!(!ex.mask);
    }
}
