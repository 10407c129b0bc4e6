//! The integrated state of a lane and its right-hand side.
//!
//! The state is `[y, y′, (δy₁, δy₁′, δy₂, δy₂′), Q₁, Q₂]`: the model state,
//! two tangent vectors when Lyapunov exponents are on ([`WITH_TANGENTS`]
//! components, else [`WITHOUT_TANGENTS`]), and the quadratures
//! `Q₁ = ∫(x − c)`, `Q₂ = ∫(x − c)²` whose values at the end of the record
//! window give the exact time averages (c is x at the start of the record
//! window, which keeps the variance free of cancellation).

use crate::engine::oscillator::{Eval, Oscillator};
use crate::engine::tableau::Stages;
use crate::lanes::Real;

/// State size with the two tangent vectors (Lyapunov exponents on).
pub const WITH_TANGENTS: usize = 8;
/// State size without them.
pub const WITHOUT_TANGENTS: usize = 4;

/// True if a state of `n` components carries the tangent vectors.
#[inline(always)]
pub const fn has_tangents(n: usize) -> bool {
    n == WITH_TANGENTS
}

/// The state of observed (y, y′) = `(y0, y1)` at the start of a case:
/// orthonormal tangents, zero quadratures.
pub fn initial<const N: usize>(y0: f64, y1: f64) -> [f64; N] {
    let mut s = [0.0; N];
    s[0] = y0;
    s[1] = y1;
    if has_tangents(N) {
        s[2] = 1.0;
        s[5] = 1.0;
    }
    s
}

/// The integrated right-hand side: model, tangents, quadratures; with `C`,
/// on the smooth branch of each lane's contact `mode`.
#[inline(always)]
pub fn rhs<R: Real, M: Oscillator, const N: usize, const C: bool>(
    model: &M,
    lanes: &M::Lanes<R>,
    shift: R,
    mode: R,
    tau: R,
    s: &[R; N],
) -> ([R; N], Eval<R>) {
    rhs_at::<R, M, N, C>(model, lanes, shift, mode, &model.drive(lanes, tau), s)
}

/// [`rhs`] from the time-only part `drive` of the evaluation time
/// ([`Oscillator::drive`]).
#[inline(always)]
pub fn rhs_at<R: Real, M: Oscillator, const N: usize, const C: bool>(
    model: &M,
    lanes: &M::Lanes<R>,
    shift: R,
    mode: R,
    drive: &M::Drive<R>,
    s: &[R; N],
) -> ([R; N], Eval<R>) {
    let e = model.eval_at::<R, C>(lanes, drive, s[0], s[1], mode);
    let mut d = [R::splat(0.0); N];
    d[0] = s[1];
    d[1] = e.acc;
    if has_tangents(N) {
        d[2] = s[3];
        d[3] = e.dacc_dy.mul_add(s[2], e.dacc_dv * s[3]);
        d[4] = s[5];
        d[5] = e.dacc_dy.mul_add(s[4], e.dacc_dv * s[5]);
    }
    let dx = e.x - shift;
    d[N - 2] = dx;
    d[N - 1] = dx * dx;
    (d, e)
}

/// The integrated right-hand side as one step's stages call it
/// ([`Stages`]): stages at one time share the model's
/// [`Oscillator::drive`] there (one time-only part in five to ten saved,
/// results bit for bit).
pub struct StageRhs<'a, R: Real, M: Oscillator, const C: bool> {
    pub model: &'a M,
    pub lanes: &'a M::Lanes<R>,
    /// x at the start of the record window (the quadratures' offset).
    pub shift: R,
    /// Each lane's contact mode (with `C`).
    pub mode: R,
}

impl<R: Real, M: Oscillator, const N: usize, const C: bool> Stages<R, N> for StageRhs<'_, R, M, C> {
    type At = M::Drive<R>;
    type Aux = Eval<R>;
    #[inline(always)]
    fn at(&self, tau: R) -> M::Drive<R> {
        self.model.drive(self.lanes, tau)
    }
    #[inline(always)]
    fn eval(&mut self, at: &M::Drive<R>, s: &[R; N]) -> ([R; N], Eval<R>) {
        rhs_at::<R, M, N, C>(self.model, self.lanes, self.shift, self.mode, at, s)
    }
    type Base = (R, R);
    #[inline(always)]
    fn base(&self, tau: R) -> (R, R) {
        self.model.phase(self.lanes, tau)
    }
    #[inline(always)]
    fn at_near(&self, tau: R, base: &(R, R), dt: R) -> M::Drive<R> {
        self.model.drive_near(self.lanes, tau, *base, dt)
    }
}

/// Gram–Schmidt on lane `i`'s tangent vectors (once per period); returns
/// (r₁₁, r₂₂), whose logarithms sum to the Lyapunov exponents.
pub fn orthonormalize<R: Real, const N: usize>(y: &mut [R; N], i: usize) -> [f64; 2] {
    let (ax, av, bx, bv) = (y[2].lane(i), y[3].lane(i), y[4].lane(i), y[5].lane(i));
    let r1 = ax.hypot(av);
    let (qx, qv) = (ax / r1, av / r1);
    let d = bx * qx + bv * qv;
    let (cx, cv) = (bx - d * qx, bv - d * qv);
    let r2 = cx.hypot(cv);
    for (k, val) in [(2, qx), (3, qv), (4, cx / r2), (5, cv / r2)] {
        y[k] = y[k].with_lane(i, val);
    }
    [r1, r2]
}
