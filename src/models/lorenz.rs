//! The Lorenz system, a first-order [`Flow`] for the ensemble protocols.

use crate::engine::flow::Flow;
use crate::lanes::Real;

/// The Lorenz system `x′ = σ(y − x)`, `y′ = x(ρ − z) − y`, `z′ = xy − βz`
/// with σ and β shared and ρ per case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lorenz {
    pub sigma: f64,
    pub beta: f64,
}

impl Flow<3> for Lorenz {
    /// ρ.
    type Params = f64;
    type Lanes<R: Real> = R;

    fn new_lanes<R: Real>(&self) -> R {
        R::splat(0.0)
    }
    fn load<R: Real>(&self, lanes: &mut R, i: usize, rho: &f64) {
        *lanes = lanes.with_lane(i, *rho);
    }
    #[inline(always)]
    fn rhs<R: Real>(&self, rho: &R, _t: R, u: &[R; 3]) -> [R; 3] {
        let [x, y, z] = *u;
        [
            R::splat(self.sigma) * (y - x),
            x * (*rho - z) - y,
            z.mul_add(R::splat(-self.beta), x * y),
        ]
    }
}
