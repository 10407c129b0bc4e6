//! Contact regime and classification of a steady state.

use crate::engine::record::{Class, Regime};

/// Contact regime from the extremes of x (backlash half-width 1).
pub fn regime(x_min: f64, x_max: f64) -> Regime {
    if !(x_min.is_finite() && x_max.is_finite()) {
        Regime::Unbounded
    } else if x_min > 1.0 || x_max < -1.0 {
        Regime::NoImpact
    } else if x_min > -1.0 || x_max < 1.0 {
        Regime::SingleSided
    } else {
        Regime::DoubleSided
    }
}

/// Class of a bounded steady state from its period (0 = none) and largest
/// Lyapunov exponent (`None` when not computed).
///
/// Not periodic: chaotic when λ₁ > `tol`, quasi-periodic when |λ₁| ≤ `tol`,
/// unconverged when λ₁ < −`tol` (an attracting orbit the transient has not
/// yet reached to the period tolerance).
pub fn classify(period: u32, lyap_1: Option<f64>, tol: f64) -> Class {
    match (period, lyap_1) {
        (1.., _) => Class::Periodic,
        (0, None) => Class::Aperiodic,
        (0, Some(l)) if l > tol => Class::Chaotic,
        (0, Some(l)) if l >= -tol => Class::QuasiPeriodic,
        (0, Some(_)) => Class::Unconverged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regimes_and_classes() {
        assert_eq!(regime(3.3, 8.1), Regime::NoImpact);
        assert_eq!(regime(0.28, 8.2), Regime::SingleSided);
        assert_eq!(regime(-5.6, 15.9), Regime::DoubleSided);
        assert_eq!(regime(f64::NAN, 1.0), Regime::Unbounded);
        assert_eq!(classify(3, Some(0.1), 2e-3), Class::Periodic);
        assert_eq!(classify(0, Some(0.05), 2e-3), Class::Chaotic);
        assert_eq!(classify(0, Some(1e-4), 2e-3), Class::QuasiPeriodic);
        assert_eq!(classify(0, Some(-0.05), 2e-3), Class::Unconverged);
        assert_eq!(classify(0, None, 2e-3), Class::Aperiodic);
    }
}
