//! Jumps: discontinuities of the steady state between neighbouring cases of
//! one sweep (docs/MODEL.md, "Sweeps").

use std::fmt;

use crate::engine::record::{CaseRecord, Class, Regime, Status};

/// What changed across a [`Jump`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Change {
    /// x_rms changed well beyond the local trend.
    Amplitude,
    /// The contact regime changed.
    Regime,
    /// The strobe period changed (including to or from "not periodic").
    Period,
    /// The classification changed.
    Class,
    /// The status changed (e.g. `ok` → `diverged`).
    Status,
}

impl Change {
    /// The name used in tables and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Change::Amplitude => "amplitude",
            Change::Regime => "regime",
            Change::Period => "period",
            Change::Class => "class",
            Change::Status => "status",
        }
    }

    /// The names of `changes` joined by `+`, e.g. `"amplitude+period"`;
    /// empty for no changes.
    pub fn join(changes: &[Change]) -> String {
        changes
            .iter()
            .map(|c| c.as_str())
            .collect::<Vec<_>>()
            .join("+")
    }
}

impl fmt::Display for Change {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A discontinuity between two neighbouring cases of a sweep.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Jump {
    /// Index (into the chain's record slice) of the case before the jump.
    pub before: usize,
    /// Index of the case after it (`before + 1`).
    pub after: usize,
    /// What changed, in the order of [`Change`]'s variants; never empty.
    pub changed: Vec<Change>,
}

impl Jump {
    /// `changed` as one label, e.g. `"amplitude+period"`.
    pub fn label(&self) -> String {
        Change::join(&self.changed)
    }

    /// (parameter before, parameter after) of the jump through the `omega`
    /// accessor, e.g. `|p: &Params| p.omega`: the jump lies between them.
    pub fn omegas<P>(&self, chain: &[CaseRecord<P>], omega: impl Fn(&P) -> f64) -> (f64, f64) {
        (
            omega(&chain[self.before].params),
            omega(&chain[self.after].params),
        )
    }
}

/// Thresholds of [`find_jumps`]' amplitude test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JumpTol {
    /// A change d of x_rms between neighbours must exceed `rel` times the
    /// larger x_std of the two (or a small floor).
    pub rel: f64,
    /// … and `factor` times the larger |change| of the neighbouring pairs.
    pub factor: f64,
}

impl Default for JumpTol {
    /// `rel = 0.2` (a fifth of the oscillation amplitude), `factor = 3`
    /// (three times the local trend).
    fn default() -> Self {
        JumpTol {
            rel: 0.2,
            factor: 3.0,
        }
    }
}

/// The x_std floor of the amplitude test, relative to max(1, |x_rms|): keeps
/// an almost static steady state from turning integration noise into jumps.
const STD_FLOOR: f64 = 1e-6;

/// The jumps along one sweep.
///
/// `chain` holds the records in sweep order (ω ascending for an up-sweep,
/// descending for a down-sweep), each case continued from the one before.
/// Returns one [`Jump`] per neighbouring pair `(k, k + 1)` whose steady
/// states are discontinuous, in chain order.
///
/// # Method
/// For each neighbouring pair a, b:
/// - Either not `ok`: a jump with [`Change::Status`] iff the statuses differ
///   (the regime and class of a diverged or stalled case are `unbounded` by
///   construction, so they are not reported separately); two diverged cases
///   in a row are no jump.
/// - Both `ok`: [`Change::Regime`], [`Change::Period`] and [`Change::Class`]
///   for each of those fields that differs, and [`Change::Amplitude`] when
///   `d_k = x_rms[k+1] − x_rms[k]` is well beyond the local trend:
///   `|d_k| > rel · max(x_std_a, x_std_b, 1e-6 · max(1, |x_rms_a|, |x_rms_b|))`
///   AND `|d_k| > factor · max(|d_{k−1}|, |d_{k+1}|)`, taking the
///   neighbouring differences that exist (both ends `ok` and finite); when
///   neither exists only the first condition applies. The amplitude test is
///   skipped when both cases are non-periodic (`period == 0`): the x_rms of
///   chaos fluctuates from point to point.
///
/// The first condition keeps a steep but continuous resonance flank from
/// counting (its per-step change is small against the oscillation itself);
/// the second keeps a large but steady trend from counting.
pub fn find_jumps<P>(chain: &[CaseRecord<P>], tol: JumpTol) -> Vec<Jump> {
    let ok = |r: &CaseRecord<P>| r.status == Status::Ok && r.x_rms.is_finite();
    // d[k] = x_rms[k+1] − x_rms[k] where both ends are usable.
    let d: Vec<Option<f64>> = chain
        .windows(2)
        .map(|w| (ok(&w[0]) && ok(&w[1])).then(|| w[1].x_rms - w[0].x_rms))
        .collect();
    let mut jumps = Vec::new();
    for (k, w) in chain.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        let mut changed = Vec::new();
        if a.status != Status::Ok || b.status != Status::Ok {
            if a.status != b.status {
                changed.push(Change::Status);
            }
        } else {
            if let Some(dk) = d[k].filter(|_| a.period > 0 || b.period > 0) {
                let floor = STD_FLOOR * a.x_rms.abs().max(b.x_rms.abs()).max(1.0);
                let spread = a.x_std.max(b.x_std).max(floor);
                let prev = k.checked_sub(1).and_then(|j| d[j]);
                let next = d.get(k + 1).copied().flatten();
                let trend = prev.into_iter().chain(next).map(f64::abs).reduce(f64::max);
                if dk.abs() > tol.rel * spread && trend.is_none_or(|t| dk.abs() > tol.factor * t) {
                    changed.push(Change::Amplitude);
                }
            }
            if a.regime != b.regime {
                changed.push(Change::Regime);
            }
            if a.period != b.period {
                changed.push(Change::Period);
            }
            if a.class != b.class {
                changed.push(Change::Class);
            }
        }
        if !changed.is_empty() {
            jumps.push(Jump {
                before: k,
                after: k + 1,
                changed,
            });
        }
    }
    jumps
}

/// The discrete signature compared by [`same_branch`].
fn signature<P>(r: &CaseRecord<P>) -> (Status, Regime, u32, Class) {
    (r.status, r.regime, r.period, r.class)
}

/// For bisection refinement of a jump between `before` and `after`: whether
/// `trial`, a case at an intermediate parameter continued from the final
/// state of `before`, is still on the `before` branch (`true`) or already on
/// the `after` one (`false`).
///
/// # Method
/// The discrete signature (status, regime, period, class) decides when it
/// tells the two sides apart: equal to `before`'s and not to `after`'s →
/// `true`; equal to `after`'s and not to `before`'s → `false`. Otherwise (a
/// pure amplitude jump, where both sides share one signature, or a trial
/// whose signature matches neither) x_rms closeness decides:
/// `|x_rms − before.x_rms| <= |x_rms − after.x_rms|` (ties go to `before`).
/// A NaN x_rms (a trial that did not end `ok`) makes that comparison false:
/// such a trial is not on a bounded `before` branch.
///
/// Letting the signature decide first is deliberate: near a period doubling
/// or a regime boundary x_rms is nearly continuous, and a trial with the
/// `before` signature can lie closer in x_rms to `after`.
pub fn same_branch<P>(
    trial: &CaseRecord<P>,
    before: &CaseRecord<P>,
    after: &CaseRecord<P>,
) -> bool {
    let (st, sb, sa) = (signature(trial), signature(before), signature(after));
    match (st == sb, st == sa) {
        (true, false) => true,
        (false, true) => false,
        _ => (trial.x_rms - before.x_rms).abs() <= (trial.x_rms - after.x_rms).abs(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic ok period-1 case at ω with the given x_rms and x_std.
    fn rec(omega: f64, x_rms: f64, x_std: f64) -> CaseRecord<f64> {
        let mut r = crate::analysis::attractors::tests::case(omega, 1, vec![(x_rms, 0.0); 4]);
        r.x_rms = x_rms;
        r.x_std = x_std;
        r
    }

    /// An up-sweep with x_std = `std_frac · x_rms` following `f` on
    /// `omega0 + k · step`.
    fn sweep(
        n: usize,
        omega0: f64,
        step: f64,
        std_frac: f64,
        f: impl Fn(f64) -> f64,
    ) -> Vec<CaseRecord<f64>> {
        (0..n)
            .map(|k| {
                let w = omega0 + k as f64 * step;
                let x = f(w);
                let mut r = rec(w, x, std_frac * x);
                r.index = k as u32;
                r
            })
            .collect()
    }

    #[test]
    fn change_names_and_join() {
        assert_eq!(Change::Amplitude.as_str(), "amplitude");
        assert_eq!(Change::Status.to_string(), "status");
        assert_eq!(
            Change::join(&[Change::Amplitude, Change::Period]),
            "amplitude+period"
        );
        assert_eq!(Change::join(&[]), "");
        let j = Jump {
            before: 2,
            after: 3,
            changed: vec![Change::Regime, Change::Class],
        };
        assert_eq!(j.label(), "regime+class");
    }

    #[test]
    fn hysteresis_drop_is_one_amplitude_jump() {
        // A hardening resonance branch climbing until ω = 0.90, then falling
        // off to the low branch.
        let chain = sweep(40, 0.7, 0.01, 0.9, |w| {
            if w < 0.905 {
                2.0 + 20.0 * (w - 0.7)
            } else {
                1.0 + 0.5 * (w - 0.9)
            }
        });
        let jumps = find_jumps(&chain, JumpTol::default());
        assert_eq!(jumps.len(), 1, "{jumps:?}");
        assert_eq!(jumps[0].before, 20);
        assert_eq!(jumps[0].after, 21);
        assert_eq!(jumps[0].changed, vec![Change::Amplitude]);
        let (w0, w1) = jumps[0].omegas(&chain, |w| *w);
        assert!((w0 - 0.90).abs() < 1e-12 && (w1 - 0.91).abs() < 1e-12);
    }

    #[test]
    fn steep_smooth_resonance_peak_is_no_jump() {
        let peak = |w: f64| 1.0 / ((1.0 - w * w).powi(2) + 0.01 * w * w).sqrt();
        // A lightly damped peak sampled every 0.005 across ω = 1.
        for std_frac in [0.7, 1e-9] {
            let chain = sweep(81, 0.8, 0.005, std_frac, peak);
            assert!(chain.iter().any(|r| r.x_rms > 9.5));
            let jumps = find_jumps(&chain, JumpTol::default());
            assert!(jumps.is_empty(), "x_std = {std_frac} x_rms: {jumps:?}");
        }
    }

    #[test]
    fn period_change_is_a_period_jump() {
        let mut chain = sweep(20, 0.5, 0.01, 0.5, |w| 1.0 + w);
        for r in &mut chain[12..] {
            r.period = 2;
        }
        let jumps = find_jumps(&chain, JumpTol::default());
        assert_eq!(jumps.len(), 1, "{jumps:?}");
        assert_eq!((jumps[0].before, jumps[0].after), (11, 12));
        assert_eq!(jumps[0].changed, vec![Change::Period]);
        // A period doubling with a drop in amplitude is both.
        chain[12..].iter_mut().for_each(|r| r.x_rms -= 1.0);
        let jumps = find_jumps(&chain, JumpTol::default());
        assert_eq!(jumps.len(), 1, "{jumps:?}");
        assert_eq!(jumps[0].label(), "amplitude+period");
    }

    #[test]
    fn chaotic_noise_is_no_jump() {
        let mut chain = sweep(12, 0.9, 0.01, 0.3, |w| 3.0 + w);
        // Chaos on 3..=8 with x_rms fluctuating by ±30 % from point to point.
        for (k, r) in chain.iter_mut().enumerate().take(9).skip(3) {
            r.period = 0;
            r.class = Class::Chaotic;
            r.x_rms *= 1.0 + 0.3 * if k % 2 == 0 { 1.0 } else { -1.0 };
        }
        let jumps = find_jumps(&chain, JumpTol::default());
        // Only the entry into and exit from chaos.
        let at: Vec<_> = jumps.iter().map(|j| j.before).collect();
        assert_eq!(at, vec![2, 8], "{jumps:?}");
        for j in &jumps {
            assert!(j.changed.contains(&Change::Period) && j.changed.contains(&Change::Class));
        }
    }

    #[test]
    fn divergence_is_a_status_jump() {
        let mut chain = sweep(10, 1.7, 0.01, 0.5, |w| 1.0 + w);
        for r in &mut chain[6..] {
            r.status = Status::Diverged;
            r.regime = Regime::Unbounded;
            r.class = Class::Unbounded;
            r.period = 0;
            r.x_rms = f64::NAN;
            r.x_std = f64::NAN;
        }
        chain[9].status = Status::Stalled;
        let jumps = find_jumps(&chain, JumpTol::default());
        let got: Vec<_> = jumps.iter().map(|j| (j.before, j.label())).collect();
        assert_eq!(got, vec![(5, "status".into()), (8, "status".into())]);
    }

    #[test]
    fn single_pair_uses_only_the_spread_test() {
        let chain = sweep(2, 0.5, 0.01, 0.5, |w| if w < 0.505 { 4.0 } else { 2.0 });
        assert_eq!(find_jumps(&chain, JumpTol::default()).len(), 1);
        let chain = sweep(2, 0.5, 0.01, 0.5, |w| if w < 0.505 { 4.0 } else { 3.9 });
        assert!(find_jumps(&chain, JumpTol::default()).is_empty());
        assert!(find_jumps(&chain[..1], JumpTol::default()).is_empty());
        assert!(find_jumps::<f64>(&[], JumpTol::default()).is_empty());
    }

    #[test]
    fn same_branch_by_signature_then_amplitude() {
        let before = rec(0.80, 5.0, 3.0);
        let after = rec(0.81, 1.0, 0.5);
        // Pure amplitude jump: x_rms closeness decides.
        assert!(same_branch(&rec(0.805, 4.5, 3.0), &before, &after));
        assert!(!same_branch(&rec(0.805, 1.2, 0.5), &before, &after));
        assert!(same_branch(&rec(0.805, 3.0, 1.0), &before, &after));
        // Period doubling: the signature decides even against x_rms.
        let mut p2 = rec(0.81, 4.9, 3.0);
        p2.period = 2;
        assert!(same_branch(&rec(0.805, 4.92, 3.0), &before, &p2));
        let mut t2 = rec(0.805, 4.99, 3.0);
        t2.period = 2;
        assert!(!same_branch(&t2, &before, &p2));
        // A signature matching neither side: x_rms again.
        let mut t4 = rec(0.805, 4.0, 3.0);
        t4.period = 4;
        assert!(same_branch(&t4, &before, &after));
        // A diverged trial is not on a bounded branch.
        let mut dv = rec(0.805, f64::NAN, f64::NAN);
        dv.status = Status::Diverged;
        assert!(!same_branch(&dv, &before, &after));
    }
}
