//! The forced Duffing oscillator, a reference model whose frequency
//! response and hysteresis are known (harmonic balance).

use serde::{Deserialize, Serialize};

use crate::engine::oscillator::{Eval, Oscillator};
use crate::lanes::Real;
use crate::models::{Fields, Model, model_tag};

/// The forced Duffing oscillator `x″ + δx′ + αx + βx³ = γ cos ωt`.
///
/// With β > 0 (hardening) its frequency response bends to the right and,
/// for a large enough forcing, has a hysteresis window between two
/// saddle-node frequencies that harmonic balance predicts.
#[derive(Clone, Copy, Debug, PartialEq)]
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

    crate::engine::oscillator::drive_is_time!();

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

impl Fields for DuffingParams {
    const MODEL: &'static str = "duffing";
    const NAMES: &'static [&'static str] = &["omega", "delta", "alpha", "beta", "gamma"];
    fn defaults() -> Self {
        // Inside the hysteresis window of the tests' oscillator.
        DuffingParams {
            omega: 1.2,
            delta: 0.1,
            alpha: 1.0,
            beta: 0.05,
            gamma: 0.5,
        }
    }
    fn field(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "omega" => &mut self.omega,
            "delta" => &mut self.delta,
            "alpha" => &mut self.alpha,
            "beta" => &mut self.beta,
            "gamma" => &mut self.gamma,
            _ => return None,
        })
    }
    fn problem(&self) -> Option<(&'static str, f64, &'static str)> {
        (self.omega <= 0.0).then_some(("omega", self.omega, "ω must be > 0"))
    }
}

model_tag!(DuffingTag, "duffing");

impl Model for Duffing {
    const NAME: &'static str = "duffing";
    type Setup = Setup;
    fn build(_setup: &Setup, _harmonics: usize) -> Self {
        Duffing
    }
    fn labels(_setup: &Setup) -> Vec<(&'static str, String)> {
        vec![("model", "duffing".to_string())]
    }
    fn headline() -> &'static [&'static str] {
        <DuffingParams as Fields>::NAMES
    }
}
