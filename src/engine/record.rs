//! What one case reports: the row of the `cases` table and its strobe samples.

use serde::Serialize;
use std::fmt;

/// How a case ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Integrated over its whole record window.
    Ok,
    /// The state stopped being finite or grew past the divergence limit.
    Diverged,
    /// The step size collapsed or the case hit its step limit.
    Stalled,
}

/// Contact regime over the record window (MODEL.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Regime {
    /// The teeth never separate (x stays on one side of the backlash).
    NoImpact,
    /// x enters the backlash but never reaches the other side.
    SingleSided,
    /// x reaches both sides: back-side impacts, rattle.
    DoubleSided,
    /// No steady state (diverged or stalled).
    Unbounded,
}

/// Classification of the steady state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// Strobe samples repeat with period n ≤ n_max.
    Periodic,
    /// Not periodic, largest exponent ≈ 0.
    QuasiPeriodic,
    /// Not periodic, largest exponent clearly positive.
    Chaotic,
    /// Not periodic and still contracting: the transient was too short.
    Unconverged,
    /// Not periodic and no Lyapunov exponents to tell why (`lyapunov off`).
    Aperiodic,
    /// Diverged or stalled.
    Unbounded,
}

/// Why a case stayed [`Class::Unconverged`], even after the extra records
/// [`crate::engine::settings::Settings::extend`] allows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// Still contracting towards an orbit it has not reached to the period
    /// tolerance: a slow transient (λ₁ just below zero, next to a
    /// bifurcation); a longer `--transient` or more `--extend` would settle it.
    Contracting,
    /// The samples repeat, but with a period above `max_period`: a stable
    /// long orbit; a larger `--max-period` reports it as periodic.
    PeriodAboveMax,
}

macro_rules! names {
    ($t:ty, $($v:ident => $s:expr),+) => {
        impl $t {
            /// The name used in tables and JSON.
            pub fn as_str(self) -> &'static str { match self { $(Self::$v => $s),+ } }
        }
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result { f.write_str(self.as_str()) }
        }
    };
}
names!(Status, Ok => "ok", Diverged => "diverged", Stalled => "stalled");
names!(Regime, NoImpact => "no_impact", SingleSided => "single_sided",
    DoubleSided => "double_sided", Unbounded => "unbounded");
names!(Reason, Contracting => "contracting", PeriodAboveMax => "period_above_max");
names!(Class, Periodic => "periodic", QuasiPeriodic => "quasi_periodic", Chaotic => "chaotic",
    Unconverged => "unconverged", Aperiodic => "aperiodic", Unbounded => "unbounded");

/// One case's steady state: the observables of MODEL.md and how it was reached.
///
/// Statistics are NaN when the case did not end `ok`; Lyapunov exponents are
/// NaN when they were not computed.
#[derive(Clone, Debug, Serialize)]
pub struct CaseRecord<P> {
    /// The chain this case belongs to (for a grid: the case's index).
    pub chain: u64,
    /// Position of the case in its chain.
    pub index: u32,
    /// The case's parameters.
    pub params: P,
    pub x_mean: f64,
    pub x_rms: f64,
    pub x_std: f64,
    pub x_min: f64,
    pub x_max: f64,
    pub regime: Regime,
    pub impacts_per_period: f64,
    /// Smallest n ≤ n_max with the strobe samples repeating; 0 if none.
    pub period: u32,
    pub lyap_1: f64,
    pub lyap_2: f64,
    /// λ₁ + λ₂ − mean(∂y″/∂y′): zero up to integration error.
    pub lyap_sum_residual: f64,
    pub class: Class,
    pub status: Status,
    /// Transient periods integrated, with the records an unconverged case
    /// added and counted as transient ([`crate::engine::settings::Settings::extend`]).
    pub transient: u32,
    /// Record periods integrated.
    pub record: u32,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Trial steps taken again up to a backlash-edge crossing inside them
    /// (crossing-aware stepping only).
    pub retaken: u64,
    /// Right-hand-side evaluations: stages of every step tried, and fresh
    /// derivatives at case starts, state changes and mode switches.
    pub evals: u64,
    /// Final (x, x′) at phase 0, where the next case of the chain starts.
    pub x_end: f64,
    pub v_end: f64,
    /// The tangent vectors (δy₁, δy₁′, δy₂, δy₂′) at the end of the last
    /// period, before their Gram–Schmidt (NaN without Lyapunov exponents).
    /// A case of one period from the identity carries the Jacobian of the
    /// stroboscopic map, [[δy₁, δy₂], [δy₁′, δy₂′]]: the saltation matrices
    /// of the dead zone and of the STE's velocity jump are the identity.
    #[serde(skip)]
    pub tangent: [f64; 4],
    /// Stroboscopic samples (x, x′) at the end of each recorded period.
    #[serde(skip)]
    pub strobe: Vec<(f64, f64)>,
    /// Why an unconverged case stayed so; `None` for every other case.
    pub reason: Option<Reason>,
}
