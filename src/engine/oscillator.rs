//! The interface between a periodically forced one-degree-of-freedom model and
//! the lane integrator.
//!
//! A model is a second-order equation `y'' = acc(τ, y, y')` forced with period
//! `T = 2π/ω`, written over [`Real`] so that one implementation serves the
//! scalar and the vector paths. The integrator keeps each lane's time as
//! (period index, in-period time τ ∈ [−T/2, T/2]) and lands exactly on τ = T/2
//! (where τ wraps to −T/2 and a model may apply a velocity jump) and on τ = 0
//! (the stroboscopic time). Besides the acceleration the model reports its
//! Jacobian (for the variational equation) and the *observed* displacement
//! x, x′, x″ (for statistics), which differ from the state in the gear
//! model's absolute form.

use crate::lanes::Real;

/// What one right-hand-side evaluation returns, lane by lane.
#[derive(Clone, Copy, Debug)]
pub struct Eval<R> {
    /// y″ at the evaluation point.
    pub acc: R,
    /// ∂y″/∂y (the stiffness term of the variational equation).
    pub dacc_dy: R,
    /// ∂y″/∂y′ (the damping term; its period mean is the Lyapunov sum).
    pub dacc_dv: R,
    /// The observed displacement x.
    pub x: R,
    /// x′.
    pub xd: R,
    /// x″.
    pub xdd: R,
}

/// A periodically forced second-order model the lane integrator can advance.
pub trait Oscillator: Sync + Send {
    /// One case's parameters (scalar).
    type Params: Clone + Send + Sync + std::fmt::Debug;
    /// The parameters of a batch of lanes, laid out for [`Oscillator::eval`].
    type Lanes<R: Real>: Clone + Send;

    /// Lane parameters holding a benign default in every lane.
    fn new_lanes<R: Real>(&self) -> Self::Lanes<R>;
    /// Put `p` into lane `i`.
    fn load<R: Real>(&self, lanes: &mut Self::Lanes<R>, i: usize, p: &Self::Params);
    /// Acceleration, Jacobian and observed displacement at in-period time `tau`.
    fn eval<R: Real>(&self, lanes: &Self::Lanes<R>, tau: R, y: R, v: R) -> Eval<R>;
    /// What an evaluation needs of the time alone (the gear's mesh
    /// coefficients and STE terms; `tau` itself for models that keep none),
    /// so that a step's evaluations at one time share it.
    type Drive<R: Real>: Copy;
    /// The time-only part of an evaluation at in-period time `tau`.
    fn drive<R: Real>(&self, lanes: &Self::Lanes<R>, tau: R) -> Self::Drive<R>;
    /// (sin ωτ, cos ωτ) for [`Oscillator::drive_near`]: the phase a drive is
    /// built from, where it has one.
    #[inline(always)]
    fn phase<R: Real>(&self, _lanes: &Self::Lanes<R>, _tau: R) -> (R, R) {
        (R::splat(0.0), R::splat(1.0))
    }
    /// The drive at `tau` = τ₀ + `dtau` from the [`Oscillator::phase`] at
    /// τ₀, with |ω dtau| ≤ π/4: the phase rotated by ω dtau, so that a
    /// step's stages share one full sin_cos. Equal to [`Oscillator::drive`]
    /// to rounding; by default it is that.
    #[inline(always)]
    fn drive_near<R: Real>(
        &self,
        lanes: &Self::Lanes<R>,
        tau: R,
        _from: (R, R),
        _dtau: R,
    ) -> Self::Drive<R> {
        self.drive(lanes, tau)
    }
    /// [`Oscillator::eval`] (without `C`) or [`Oscillator::eval_mode`] (with
    /// `C`) from the time-only part `drive` of the evaluation time, with the
    /// same results bit for bit.
    fn eval_at<R: Real, const C: bool>(
        &self,
        lanes: &Self::Lanes<R>,
        drive: &Self::Drive<R>,
        y: R,
        v: R,
        mode: R,
    ) -> Eval<R>;
    /// True if the right-hand side switches between smooth branches where the
    /// observed x crosses ±1 (a dead zone of half-width 1), so crossing-aware
    /// stepping ([`crate::engine::crossing`]) applies.
    fn switching(&self) -> bool {
        false
    }
    /// [`Oscillator::eval`] on the smooth branch of contact mode `mode`
    /// (−1, 0 or +1 per lane, see [`crate::engine::crossing::mode_of`]), continued
    /// beyond its edges; models without switching ignore the mode.
    #[inline(always)]
    fn eval_mode<R: Real>(&self, lanes: &Self::Lanes<R>, tau: R, y: R, v: R, _mode: R) -> Eval<R> {
        self.eval(lanes, tau, y, v)
    }
    /// Forcing frequency ω of a case.
    fn omega(&self, p: &Self::Params) -> f64;
    /// The case `p` at another forcing frequency (for sweeps and refinement).
    fn with_omega(&self, p: &Self::Params, omega: f64) -> Self::Params;
    /// Velocity jump applied to y′ where τ wraps from T/2 to −T/2, if any.
    fn half_jump(&self, _p: &Self::Params) -> Option<f64> {
        None
    }
    /// The right-hand side is smooth across τ = ±T/2 and its phase τ may run
    /// past T/2 (to be wrapped after the step), so a step need not land
    /// there. False where the forcing is defined on one period only (the
    /// parabolic STE: a kink and, relative, a jump at T/2).
    fn smooth_at_half(&self) -> bool {
        false
    }
    /// State (y, y′) at τ = 0 for the observed (x, x′).
    fn to_state(&self, _p: &Self::Params, x: f64, v: f64) -> (f64, f64) {
        (x, v)
    }
    /// The default initial (x, x′) of a case: the model's rest state.
    fn rest(&self, p: &Self::Params) -> (f64, f64);
    /// Period mean of ∂y″/∂y′: the exact sum of the two Lyapunov exponents.
    fn mean_trace(&self, p: &Self::Params) -> f64;
}

/// The [`Oscillator`] items for a model whose time-only part is the time
/// itself ([`Oscillator::Drive`] = τ): its stages share nothing but τ.
macro_rules! drive_is_time {
    () => {
        type Drive<R: $crate::lanes::Real> = R;
        #[inline(always)]
        fn drive<R: $crate::lanes::Real>(&self, _l: &Self::Lanes<R>, tau: R) -> R {
            tau
        }
        #[inline(always)]
        fn eval_at<R: $crate::lanes::Real, const C: bool>(
            &self,
            l: &Self::Lanes<R>,
            tau: &R,
            y: R,
            v: R,
            _mode: R,
        ) -> $crate::engine::oscillator::Eval<R> {
            self.eval(l, *tau, y, v)
        }
    };
}
pub(crate) use drive_is_time;
