//! Reference models beside the gear pair, on the same [`Oscillator`]
//! interface: systems whose answers are known, for tests and benchmarks.

use serde::{Deserialize, Serialize};

use crate::lanes::Real;
use crate::oscillator::{Eval, Oscillator};

/// The forced Duffing oscillator `x″ + δx′ + αx + βx³ = γ cos ωt`.
///
/// With β > 0 (hardening) its frequency response bends to the right and,
/// for a large enough forcing, has a hysteresis window between two
/// saddle-node frequencies that harmonic balance predicts.
#[derive(Clone, Copy, Debug)]
pub struct Duffing;

/// One case of [`Duffing`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DuffingParams {
    pub omega: f64,
    pub delta: f64,
    pub alpha: f64,
    pub beta: f64,
    pub gamma: f64,
}

/// [`DuffingParams`] laid out per lane.
#[derive(Clone, Copy, Debug)]
pub struct DuffingLanes<R> {
    omega: R,
    delta: R,
    alpha: R,
    beta: R,
    gamma: R,
}

impl Oscillator for Duffing {
    type Params = DuffingParams;
    type Lanes<R: Real> = DuffingLanes<R>;

    fn new_lanes<R: Real>(&self) -> DuffingLanes<R> {
        DuffingLanes {
            omega: R::splat(1.0),
            delta: R::splat(0.1),
            alpha: R::splat(1.0),
            beta: R::splat(0.0),
            gamma: R::splat(0.0),
        }
    }

    fn load<R: Real>(&self, l: &mut DuffingLanes<R>, i: usize, p: &DuffingParams) {
        l.omega = l.omega.with_lane(i, p.omega);
        l.delta = l.delta.with_lane(i, p.delta);
        l.alpha = l.alpha.with_lane(i, p.alpha);
        l.beta = l.beta.with_lane(i, p.beta);
        l.gamma = l.gamma.with_lane(i, p.gamma);
    }

    #[inline(always)]
    fn eval<R: Real>(&self, l: &DuffingLanes<R>, tau: R, y: R, v: R) -> Eval<R> {
        let (_, c) = (l.omega * tau).sin_cos();
        let stiff = l.beta * y * y;
        let acc = l.gamma * c - l.delta * v - (l.alpha + stiff) * y;
        Eval {
            acc,
            dacc_dy: -(l.alpha + R::splat(3.0) * stiff),
            dacc_dv: -l.delta,
            x: y,
            xd: v,
            xdd: acc,
        }
    }

    fn omega(&self, p: &DuffingParams) -> f64 {
        p.omega
    }

    fn with_omega(&self, p: &DuffingParams, omega: f64) -> DuffingParams {
        DuffingParams { omega, ..*p }
    }

    fn rest(&self, _p: &DuffingParams) -> (f64, f64) {
        (0.0, 0.0)
    }

    fn mean_trace(&self, p: &DuffingParams) -> f64 {
        -p.delta
    }
}
