//! Per-step observation of the observed displacement x: extremes located on
//! the dense output and entries into the backlash, lane by lane.
//!
//! Time averages (mean, RMS) are not sampled here: they are integrated with
//! the solution as two extra state components (see [`crate::engine::batch`]).

use crate::lanes::{Mask, Real};

/// x, x′, x″ at one end of a step.
#[derive(Clone, Copy, Debug)]
pub struct Jet<R> {
    pub x: R,
    pub v: R,
    pub a: R,
}

/// Running extremes and impact count of the lanes in their record window.
#[derive(Clone, Copy, Debug)]
pub struct Recorder<R> {
    pub x_min: R,
    pub x_max: R,
    /// Entries into |x| < 1 (from either side).
    pub impacts: R,
}

impl<R: Real> Default for Recorder<R> {
    fn default() -> Self {
        Recorder {
            x_min: R::splat(f64::INFINITY),
            x_max: R::splat(f64::NEG_INFINITY),
            impacts: R::splat(0.0),
        }
    }
}

/// Power-basis coefficients of the quintic Hermite interpolant of x on
/// τ ∈ [0, 1] over a step of size `h` (exact for quintics, fifth order).
#[inline(always)]
pub(crate) fn quintic<R: Real>(h: R, s: &Jet<R>, e: &Jet<R>) -> [R; 6] {
    let c = R::splat;
    let (hv0, hv1) = (h * s.v, h * e.v);
    let (ha0, ha1) = (h * h * s.a, h * h * e.a);
    let dx = e.x - s.x;
    [
        s.x,
        hv0,
        c(0.5) * ha0,
        c(10.0) * dx - c(6.0) * hv0 - c(4.0) * hv1 - c(1.5) * ha0 + c(0.5) * ha1,
        c(-15.0) * dx + c(8.0) * hv0 + c(7.0) * hv1 + c(1.5) * ha0 - ha1,
        c(6.0) * dx - c(3.0) * hv0 - c(3.0) * hv1 - c(0.5) * ha0 + c(0.5) * ha1,
    ]
}

/// Bounds (lo, hi) of the quintic Hermite interpolant of x over the step:
/// the extremes of its Bernstein coefficients, whose convex hull holds the
/// curve. A few operations, so a caller can skip [`extremum_at`] where no
/// extremum could matter.
#[inline(always)]
pub(crate) fn hull<R: Real>(h: R, s: &Jet<R>, e: &Jet<R>) -> (R, R) {
    let c = R::splat;
    let (hv0, hv1) = (h * s.v, h * e.v);
    let (ha0, ha1) = (h * h * s.a, h * h * e.a);
    let b1 = c(0.2).mul_add(hv0, s.x);
    let b2 = c(0.05).mul_add(ha0, c(0.4).mul_add(hv0, s.x));
    let b3 = c(0.05).mul_add(ha1, c(-0.4).mul_add(hv1, e.x));
    let b4 = c(-0.2).mul_add(hv1, e.x);
    let (lo, hi) = (s.x.min(e.x), s.x.max(e.x));
    (
        lo.min(b1.min(b2)).min(b3.min(b4)),
        hi.max(b1.max(b2)).max(b3.max(b4)),
    )
}

/// Lanes where x′ changes sign inside the step, the extremum's place
/// θ ∈ [0, 1] in the step and x there (Newton on the interpolant's
/// derivative, started from the secant root).
#[inline(always)]
pub(crate) fn extremum_at<R: Real>(h: R, s: &Jet<R>, e: &Jet<R>) -> (R::Mask, R, R) {
    let zero = R::splat(0.0);
    let one = R::splat(1.0);
    let has = (s.v * e.v).lt(zero);
    let p = quintic(h, s, e);
    let dv = s.v - e.v;
    let safe = R::select(has, dv, one);
    let mut t = (s.v / safe).max(zero).min(one);
    let c = R::splat;
    for _ in 0..6 {
        let d1 = p[1]
            + t * (c(2.0) * p[2] + t * (c(3.0) * p[3] + t * (c(4.0) * p[4] + t * c(5.0) * p[5])));
        let d2 = c(2.0) * p[2] + t * (c(6.0) * p[3] + t * (c(12.0) * p[4] + t * c(20.0) * p[5]));
        let d2 = R::select(d2.abs().gt(c(1e-300)), d2, one);
        t = (t - d1 / d2).max(zero).min(one);
    }
    let x = p[0] + t * (p[1] + t * (p[2] + t * (p[3] + t * (p[4] + t * p[5]))));
    (has, t, x)
}

/// Where a step moved the running extremes: to a point inside it (located
/// on the interpolant, at fraction `theta` of the step) or to its end.
#[derive(Clone, Copy, Debug)]
pub struct Moved<R: Real> {
    pub min_inside: R::Mask,
    pub max_inside: R::Mask,
    pub min_end: R::Mask,
    pub max_end: R::Mask,
    pub theta: R,
}

impl<R: Real> Recorder<R> {
    /// Take one accepted step from `s` to `e` into account, in lanes `on`,
    /// and say where the running extremes moved. With `by_x` the impacts
    /// are counted here, from x at the step's ends and extremum; without,
    /// the stepper counts them at its mode switches ([`Self::impact`]).
    #[inline(always)]
    pub fn step(&mut self, on: R::Mask, h: R, s: &Jet<R>, e: &Jet<R>, by_x: bool) -> Moved<R> {
        let one = R::splat(1.0);
        let out0 = s.x.abs().ge(one);
        let out1 = e.x.abs().ge(one);
        let mut count = on & out0 & !out1;
        let mut lo = e.x;
        let mut hi = e.x;
        // Extremes between the step ends are rare: skip the root solve when
        // no lane has one.
        let mut moved = Moved {
            min_inside: R::none(),
            max_inside: R::none(),
            min_end: on & e.x.lt(self.x_min),
            max_end: on & e.x.gt(self.x_max),
            theta: R::splat(f64::NAN),
        };
        if (on & (s.v * e.v).lt(R::splat(0.0))).any() {
            let (has, theta, xe) = extremum_at(h, s, e);
            let has = has & on;
            moved.min_inside = has & xe.lt(self.x_min.min(e.x));
            moved.max_inside = has & xe.gt(self.x_max.max(e.x));
            moved.min_end = moved.min_end & !moved.min_inside;
            moved.max_end = moved.max_end & !moved.max_inside;
            moved.theta = theta;
            lo = R::select(has, xe.min(lo), lo);
            hi = R::select(has, xe.max(hi), hi);
            let ine = xe.abs().lt(one);
            // Dipped into the backlash and out again, or out of it and back.
            count = count | (has & out0 & out1 & ine) | (has & !out0 & !out1 & !ine);
        }
        self.x_min = R::select(on, self.x_min.min(lo), self.x_min);
        self.x_max = R::select(on, self.x_max.max(hi), self.x_max);
        if by_x {
            self.impacts += R::select(count, one, R::splat(0.0));
        }
        moved
    }

    /// Count an impact (x leaving contact) in the lanes of `on`.
    #[inline(always)]
    pub fn impact(&mut self, on: R::Mask) {
        self.impacts += R::select(on, R::splat(1.0), R::splat(0.0));
    }

    /// Restart lane `i` at x.
    pub fn reset_lane(&mut self, i: usize, x: f64) {
        self.x_min = self.x_min.with_lane(i, x);
        self.x_max = self.x_max.with_lane(i, x);
        self.impacts = self.impacts.with_lane(i, 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locates_the_maximum_of_a_cosine() {
        // x = cos t over [−0.3, 0.2]: maximum 1 at t = 0.
        let jet = |t: f64| Jet {
            x: t.cos(),
            v: -t.sin(),
            a: -t.cos(),
        };
        // Quintic Hermite error ≤ max|x⁽⁶⁾| (h/2)⁶ / 6!: 3.4e-7 at h = 0.5,
        // 2.2e-11 at h = 0.1.
        let (has, _, x) = extremum_at(0.5, &jet(-0.3), &jet(0.2));
        assert!(has);
        assert!((x - 1.0).abs() < 3.5e-7, "{x}");
        let (has, _, x) = extremum_at(0.1, &jet(-0.06), &jet(0.04));
        assert!(has);
        assert!((x - 1.0).abs() < 3e-11, "{x}");
        let mut r = Recorder::<f64>::default();
        r.reset_lane(0, jet(-0.3).x);
        r.step(true, 0.5, &jet(-0.3), &jet(0.2), true);
        assert!((r.x_max - 1.0).abs() < 3.5e-7);
        assert_eq!(r.impacts, 0.0);
    }

    #[test]
    fn the_hull_holds_the_interpolant_and_its_ends() {
        for k in 0..64 {
            let f = k as f64 * 0.37;
            let s = Jet {
                x: 3.0 * f.sin(),
                v: 2.0 * (1.3 * f).cos(),
                a: -5.0 * (0.7 * f).sin(),
            };
            let e = Jet {
                x: 2.0 * (0.9 * f).cos(),
                v: -1.5 * (1.7 * f).sin(),
                a: 4.0 * (0.3 * f).cos(),
            };
            let h = 0.1 + (k % 7) as f64 * 0.3;
            let p = quintic(h, &s, &e);
            let (lo, hi) = hull(h, &s, &e);
            let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
            for i in 0..=400 {
                let t = i as f64 / 400.0;
                let x = p[0] + t * (p[1] + t * (p[2] + t * (p[3] + t * (p[4] + t * p[5]))));
                (min, max) = (min.min(x), max.max(x));
            }
            assert!(
                lo <= min + 1e-12 && max <= hi + 1e-12,
                "{k}: {lo} {min} {max} {hi}"
            );
            // The ends are coefficients, so the hull is never narrower than them.
            assert!(lo <= s.x.min(e.x) && hi >= s.x.max(e.x));
        }
    }

    #[test]
    fn counts_a_dip_into_the_backlash_inside_one_step() {
        // x = 1.05 − t² + … dips below 1 inside the step? No: x = 0.95 + t²
        // over [−0.5, 0.5] starts and ends outside (1.2) with minimum 0.95.
        let jet = |t: f64| Jet {
            x: 0.95 + t * t,
            v: 2.0 * t,
            a: 2.0,
        };
        let mut r = Recorder::<f64>::default();
        r.step(true, 1.0, &jet(-0.5), &jet(0.5), true);
        assert_eq!(r.impacts, 1.0);
        assert!((r.x_min - 0.95).abs() < 1e-12);
    }
}
