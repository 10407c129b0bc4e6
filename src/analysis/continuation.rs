//! Periodic orbits continued in a parameter: pseudo-arclength continuation
//! of the fixed points of the n-th stroboscopic map by multiple shooting
//! ([`crate::analysis::shooting`]), with their Floquet multipliers
//! ([`crate::analysis::floquet`]), and the folds, period doublings and
//! grazings found and refined along each branch.
//!
//! Many branches advance side by side: every round, each branch asks for
//! the one-period segments its current Newton iterate needs, all of them
//! are integrated together in the engine's lane batches, and each branch
//! takes its own results. A branch's points depend only on its own
//! segments, never on the branches beside it.

use std::fmt;

use crate::engine::record::Regime;

/// What happens to a periodic orbit at a [`Bifurcation`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum BifurcationKind {
    /// A turning point: the branch folds back in the parameter, a real
    /// multiplier passes through +1, stable and unstable orbits meet.
    Fold,
    /// A real multiplier passes through −1: the period-2n orbit is born.
    PeriodDoubling,
    /// The orbit's x_min or x_max reaches a backlash edge ±1.
    Grazing,
}

impl BifurcationKind {
    /// The name used in tables and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            BifurcationKind::Fold => "fold",
            BifurcationKind::PeriodDoubling => "period_doubling",
            BifurcationKind::Grazing => "grazing",
        }
    }
}

impl fmt::Display for BifurcationKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A Floquet multiplier μ = re + i·im.
pub type Multiplier = (f64, f64);

/// One converged periodic orbit on a branch.
#[derive(Clone, Debug, PartialEq)]
pub struct BranchPoint<P> {
    /// The branch it lies on.
    pub branch: u32,
    /// Position along the branch, 0 at the branch's first point, in
    /// arclength order.
    pub index: u32,
    /// Signed pseudo-arclength from the branch's seed.
    pub arclength: f64,
    /// Every parameter, the continuation parameter at this point.
    pub params: P,
    /// Forcing periods of the orbit (shooting segments).
    pub period: u32,
    /// Both multipliers inside the unit circle.
    pub stable: bool,
    /// The multipliers, largest modulus first.
    pub multipliers: [Multiplier; 2],
    /// |det M − exp(∫₀^{nT} ∂y″/∂y′ dt)| / exp(…): zero up to integration
    /// error (the Lyapunov-sum identity).
    pub det_residual: f64,
    /// Newton iterations the corrector took.
    pub newton_iterations: u32,
    /// x_rms over the orbit.
    pub x_rms: f64,
    pub x_min: f64,
    pub x_max: f64,
    /// Contact regime of the orbit.
    pub regime: Regime,
    /// The strobe state (x, x′) at τ = 0 of the orbit's first period.
    pub u0: (f64, f64),
}

/// A bifurcation found along a branch, refined in the parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Bifurcation<P> {
    /// The branch it lies on.
    pub branch: u32,
    pub kind: BifurcationKind,
    /// Every parameter at the refined point.
    pub params: P,
    /// Forcing periods of the orbit.
    pub period: u32,
    /// x_rms, x_min, x_max of the orbit there.
    pub x_rms: f64,
    pub x_min: f64,
    pub x_max: f64,
    /// The multipliers there, largest modulus first.
    pub multipliers: [Multiplier; 2],
    /// The strobe state (x, x′) at τ = 0.
    pub u0: (f64, f64),
    /// Signed arclength along its branch.
    pub arclength: f64,
    /// Grazing: the edge reached (−1 or +1); NaN otherwise.
    pub edge: f64,
    /// Period doubling: the period-2n branch switched onto, if any.
    pub child: Option<u32>,
}
