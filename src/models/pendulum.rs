//! The driven damped pendulum: one model for the sweeps and scans
//! ([`Oscillator`]) and for the ensemble protocols ([`Flow`]).

use serde::{Deserialize, Serialize};

use crate::engine::flow::Flow;
use crate::engine::oscillator::{Eval, Oscillator};
use crate::lanes::{Real, reduce_angle, sin_any};
use crate::models::{Fields, Model, model_tag};

/// The driven damped pendulum `θ″ + δθ′ + k sin θ = τ + γ cos ωt`: a
/// constant torque τ and a periodic drive γ. With γ = 0 it is the
/// pendulum of basin-stability studies (δ = 0.1, k = 1, τ = 0.5: a stable
/// rest state and a rotating limit cycle coexist); with τ = 0 and γ > 0 the
/// classic forced pendulum with period doubling and chaos.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pendulum;

/// One case of [`Pendulum`]. The first-order form ([`Flow`], for the
/// ensemble protocols) integrates the undriven pendulum with constant torque
/// of the basin-stability studies, `θ′ = ω`, `ω′ = −δω + τ − k sin θ`, and
/// ignores `omega` and `gamma`; its angle is not wrapped (a rotating
/// solution's θ grows without bound, as in the published runs), and
/// [`sin_any`] reduces it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PendulumParams {
    pub omega: f64,
    pub delta: f64,
    pub k: f64,
    pub torque: f64,
    pub gamma: f64,
}

/// [`PendulumParams`] laid out per lane.
#[derive(Clone, Copy, Debug)]
pub struct PendulumLanes<R> {
    omega: R,
    delta: R,
    k: R,
    torque: R,
    gamma: R,
}

impl Oscillator for Pendulum {
    type Params = PendulumParams;
    type Lanes<R: Real> = PendulumLanes<R>;

    fn new_lanes<R: Real>(&self) -> PendulumLanes<R> {
        PendulumLanes {
            omega: R::splat(1.0),
            delta: R::splat(0.1),
            k: R::splat(1.0),
            torque: R::splat(0.0),
            gamma: R::splat(0.0),
        }
    }

    fn load<R: Real>(&self, l: &mut PendulumLanes<R>, i: usize, p: &PendulumParams) {
        l.omega = l.omega.with_lane(i, p.omega);
        l.delta = l.delta.with_lane(i, p.delta);
        l.k = l.k.with_lane(i, p.k);
        l.torque = l.torque.with_lane(i, p.torque);
        l.gamma = l.gamma.with_lane(i, p.gamma);
    }

    #[inline(always)]
    fn eval<R: Real>(&self, l: &PendulumLanes<R>, tau: R, y: R, v: R) -> Eval<R> {
        // Two sin_cos per evaluation: the drive's phase and the angle.
        let (_, c) = (l.omega * tau).sin_cos();
        let (s, cy) = reduce_angle(y).sin_cos();
        let acc = l.gamma.mul_add(c, l.torque) - l.delta * v - l.k * s;
        Eval {
            acc,
            dacc_dy: -(l.k * cy),
            dacc_dv: -l.delta,
            x: y,
            xd: v,
            xdd: acc,
        }
    }

    crate::engine::oscillator::drive_is_time!();

    fn omega(&self, p: &PendulumParams) -> f64 {
        p.omega
    }

    fn with_omega(&self, p: &PendulumParams, omega: f64) -> PendulumParams {
        PendulumParams { omega, ..*p }
    }

    fn rest(&self, p: &PendulumParams) -> (f64, f64) {
        // The stable equilibrium of the undriven pendulum, where it exists.
        let r = p.torque / p.k;
        (if r.abs() <= 1.0 { r.asin() } else { 0.0 }, 0.0)
    }

    fn mean_trace(&self, p: &PendulumParams) -> f64 {
        -p.delta
    }
}

impl PendulumParams {
    /// bSTAB's and pyBasin's case 1: δ = 0.1, τ = 0.5, k = 1, undriven.
    pub const BSTAB: PendulumParams = PendulumParams {
        omega: 1.0,
        delta: 0.1,
        k: 1.0,
        torque: 0.5,
        gamma: 0.0,
    };
}

impl Flow<2> for Pendulum {
    type Params = PendulumParams;
    /// δ, τ, k.
    type Lanes<R: Real> = [R; 3];

    fn new_lanes<R: Real>(&self) -> [R; 3] {
        let p = PendulumParams::BSTAB;
        [R::splat(p.delta), R::splat(p.torque), R::splat(p.k)]
    }
    fn load<R: Real>(&self, l: &mut [R; 3], i: usize, p: &PendulumParams) {
        l[0] = l[0].with_lane(i, p.delta);
        l[1] = l[1].with_lane(i, p.torque);
        l[2] = l[2].with_lane(i, p.k);
    }
    #[inline(always)]
    fn rhs<R: Real>(&self, l: &[R; 3], _t: R, y: &[R; 2]) -> [R; 2] {
        let [theta, omega] = *y;
        let [alpha, torque, k] = *l;
        [
            omega,
            (-alpha).mul_add(omega, (-k).mul_add(sin_any(theta), torque)),
        ]
    }
}

impl Fields for PendulumParams {
    const MODEL: &'static str = "pendulum";
    const NAMES: &'static [&'static str] = &["omega", "delta", "k", "torque", "gamma"];
    fn defaults() -> Self {
        // Baker and Gollub's chaotic pendulum (damping 1/q = 0.5, g = 1.5,
        // ω_D = 2/3).
        PendulumParams {
            omega: 2.0 / 3.0,
            delta: 0.5,
            k: 1.0,
            torque: 0.0,
            gamma: 1.5,
        }
    }
    fn field(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "omega" => &mut self.omega,
            "delta" => &mut self.delta,
            "k" => &mut self.k,
            "torque" => &mut self.torque,
            "gamma" => &mut self.gamma,
            _ => return None,
        })
    }
    fn problem(&self) -> Option<(&'static str, f64, &'static str)> {
        if self.omega <= 0.0 {
            return Some(("omega", self.omega, "ω must be > 0"));
        }
        (self.k <= 0.0).then_some(("k", self.k, "the restoring stiffness must be > 0"))
    }
}

model_tag!(PendulumTag, "pendulum");

impl Model for Pendulum {
    const NAME: &'static str = "pendulum";
    type Setup = Setup;
    fn build(_setup: &Setup, _harmonics: usize) -> Self {
        Pendulum
    }
    fn labels(_setup: &Setup) -> Vec<(&'static str, String)> {
        vec![("model", "pendulum".to_string())]
    }
    fn headline() -> &'static [&'static str] {
        <PendulumParams as Fields>::NAMES
    }
}
