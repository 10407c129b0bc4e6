//! What a run is asked to do: the stepping [`Method`], the transient and
//! record [`Periods`], the judging thresholds ([`Settings`]) and the
//! [`Chain`]s of cases the lane batches ([`crate::engine::batch`]) take.

use std::f64::consts::PI;

/// The stepping method of a run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "integrator", rename_all = "lowercase")]
pub enum Method {
    /// Adaptive Dormand–Prince 5(4).
    Dp54 { rtol: f64, atol: f64 },
    /// Adaptive Verner 7(6) ("most efficient" pair).
    Vern7 { rtol: f64, atol: f64 },
    /// Classic RK4 with a fixed number of (even) steps per forcing period.
    Rk4 { steps_per_period: u32 },
}

impl Method {
    /// (rtol, atol) of an adaptive method; `None` for fixed steps.
    pub fn tolerances(&self) -> Option<(f64, f64)> {
        match *self {
            Method::Dp54 { rtol, atol } | Method::Vern7 { rtol, atol } => Some((rtol, atol)),
            Method::Rk4 { .. } => None,
        }
    }

    /// The adaptive pair that `auto` picks for these tolerances.
    ///
    /// Verner 7(6) from rtol 1e-4 down, where its larger steps outweigh its
    /// 10 evaluations per step against DP5's 6 even at equal tolerance: on
    /// the work–precision benchmark (docs/PERFORMANCE.md) it is as fast as
    /// DP5 or faster at the same rtol there, with 20–80× smaller errors.
    /// DP5 above, where it is up to 8 % faster and as accurate as asked.
    pub fn auto(rtol: f64, atol: f64) -> Method {
        if rtol <= AUTO_VERN7_BELOW {
            Method::Vern7 { rtol, atol }
        } else {
            Method::Dp54 { rtol, atol }
        }
    }

    /// The same kind of method at other tolerances (fixed steps unchanged).
    pub fn with_tolerances(self, rtol: f64, atol: f64) -> Method {
        match self {
            Method::Dp54 { .. } => Method::Dp54 { rtol, atol },
            Method::Vern7 { .. } => Method::Vern7 { rtol, atol },
            m @ Method::Rk4 { .. } => m,
        }
    }

    /// The name a scenario file and `--integrator` use for it.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Dp54 { .. } => "dp54",
            Method::Vern7 { .. } => "vern7",
            Method::Rk4 { .. } => "rk4",
        }
    }
}

/// [`Method::auto`] picks Verner 7(6) at and below this rtol.
pub const AUTO_VERN7_BELOW: f64 = 1e-4;

/// A number of forcing periods, fixed or by MODEL.md's reference rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Periods {
    /// Transient `clip(3000/T, 20, 300)`, record `clip(2000/T, 64, 100)`.
    Auto,
    /// Exactly this many.
    #[serde(untagged)]
    Fixed(u32),
}

/// How each case is integrated and judged.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Settings {
    pub method: Method,
    /// Transient periods n_T (discarded).
    pub transient: Periods,
    /// Record periods n_S.
    pub record: Periods,
    /// Integrate the variational equation for both Lyapunov exponents.
    pub lyapunov: bool,
    /// Relative tolerance of period detection.
    pub period_rtol: f64,
    /// Largest period looked for.
    pub max_period: u32,
    /// |λ₁| below this is "zero" (quasi-periodic).
    pub lyap_tol: f64,
    /// |y| or |y′| above this many times (1 + |x_rest| + |x_start|) is
    /// divergence (x_rest: the model's rest state).
    pub diverge_limit: f64,
    /// Steps (accepted + rejected + retaken) after which a case is stalled.
    pub max_steps: u64,
    /// Crossing-aware DP5 for switching models ([`crate::engine::crossing`], the
    /// default): steps on one smooth branch of the dead zone and lands on
    /// each backlash-edge crossing. Off: plain DP5 across the kinks. RK4
    /// ignores it.
    #[serde(default)]
    pub crossings: bool,
    /// Records an unconverged case may add: a case that at the end of its
    /// record is not periodic and still contracting (λ₁ < −`lyap_tol`, the
    /// transient too short for it) counts that record as transient and
    /// records again, up to this many times, before it is reported
    /// unconverged (0: never). Needs the Lyapunov exponents.
    #[serde(default = "default_extend", skip_serializing_if = "is_default_extend")]
    pub extend: u32,
    /// The early transient's tolerance: every transient period but the last
    /// [`Settings::settle`] runs at it. The transient only has to reach the
    /// attractor; what it leaves of its larger error decays over the settle
    /// periods, at the method's tolerance, before the record starts.
    /// Scenarios from before this setting read as [`Coarse::Off`], and
    /// `Off` is left out of scenario.json, so their fingerprints hold.
    #[serde(default = "coarse_off", skip_serializing_if = "is_off")]
    pub coarse: Coarse,
    /// Transient periods before the record at the method's own tolerance
    /// (see [`Settings::coarse`]).
    #[serde(default = "default_settle", skip_serializing_if = "is_default_settle")]
    pub settle: u32,
}

/// The tolerance of the early transient ([`Settings::coarse`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Coarse {
    /// The whole transient at the method's tolerance.
    Off,
    /// `min(COARSE_RATIO · rtol, m)`, where that is looser than rtol; m is
    /// [`COARSE_MAX_VERN7`] or [`COARSE_MAX_DP54`] by the pair.
    Auto,
    /// This relative tolerance, where looser than the method's.
    #[serde(untagged)]
    Tol(f64),
}

impl Coarse {
    /// `auto`, `off` or a tolerance, as `--coarse-transient` and scenario
    /// files give it (the value is checked with the scenario).
    pub fn parse(text: &str) -> Option<Coarse> {
        match text.trim() {
            "auto" => Some(Coarse::Auto),
            "off" => Some(Coarse::Off),
            t => t.parse().ok().map(Coarse::Tol),
        }
    }

    /// The text [`Coarse::parse`] reads back.
    pub fn text(&self) -> String {
        match self {
            Coarse::Auto => "auto".into(),
            Coarse::Off => "off".into(),
            Coarse::Tol(t) => format!("{t:e}"),
        }
    }
}

/// [`Coarse::Auto`]: the early transient at this many times rtol…
pub const COARSE_RATIO: f64 = 1e3;
/// …but no looser than this for Verner 7(6). Looser, more cases that
/// settle slowly are still settling when the record starts, and some
/// change class even with the records a closing-in case is given
/// ([`Settings::extend`]). At 3e-3, 3–4 of the work–precision grid's 2048
/// cases change class at rtol 1e-5 … 1e-4, against 1–2 with the whole
/// transient at rtol (docs/PERFORMANCE.md, section 16).
pub const COARSE_MAX_VERN7: f64 = 3e-3;
/// [`COARSE_MAX_VERN7`] for DP5(4), whose error on the work–precision grid
/// nears the period test's 1e-5 at this rtol (4e-5): no more leftover error
/// than the record itself would make.
pub const COARSE_MAX_DP54: f64 = 1e-5;
/// [`Settings::settle`] by default.
pub const SETTLE: u32 = 30;

fn coarse_off() -> Coarse {
    Coarse::Off
}

fn default_settle() -> u32 {
    SETTLE
}

fn is_off(c: &Coarse) -> bool {
    *c == Coarse::Off
}

fn is_default_settle(n: &u32) -> bool {
    *n == SETTLE
}

/// [`Settings::extend`] by default: up to 4 more records (400 periods at
/// the auto record).
pub const EXTEND: u32 = 4;

fn default_extend() -> u32 {
    EXTEND
}

// Left out of scenario.json at the default, so that the fingerprints of
// scenarios that do not set it stay those of older versions (whose
// results the version check on resume guards).
fn is_default_extend(e: &u32) -> bool {
    *e == EXTEND
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            method: Method::auto(1e-8, 1e-8),
            transient: Periods::Auto,
            record: Periods::Auto,
            lyapunov: true,
            period_rtol: 1e-5,
            max_period: 32,
            lyap_tol: 2e-3,
            diverge_limit: 1e3,
            max_steps: 50_000_000,
            crossings: true,
            extend: EXTEND,
            coarse: Coarse::Auto,
            settle: SETTLE,
        }
    }
}

impl Settings {
    /// The factor (≥ 1) by which the early transient's rtol and atol exceed
    /// the method's ([`Settings::coarse`]); 1 for fixed steps.
    pub fn coarse_factor(&self) -> f64 {
        let (rtol, most) = match self.method {
            Method::Dp54 { rtol, .. } => (rtol, COARSE_MAX_DP54),
            Method::Vern7 { rtol, .. } => (rtol, COARSE_MAX_VERN7),
            Method::Rk4 { .. } => return 1.0,
        };
        let tol = match self.coarse {
            Coarse::Off => return 1.0,
            Coarse::Auto => (COARSE_RATIO * rtol).min(most),
            Coarse::Tol(t) => t,
        };
        (tol / rtol).max(1.0)
    }

    /// (n_T, n_S) for a case of frequency ω.
    pub fn periods(&self, omega: f64) -> (u32, u32) {
        let t = 2.0 * PI / omega;
        let auto = |c: f64, lo: f64, hi: f64| (c / t).round().clamp(lo, hi) as u32;
        let pick = |p: Periods, c, lo, hi| match p {
            Periods::Auto => auto(c, lo, hi),
            Periods::Fixed(n) => n,
        };
        (
            pick(self.transient, 3000.0, 20.0, 300.0),
            pick(self.record, 2000.0, 64.0, 100.0),
        )
    }
}

/// An ordered list of cases, each started from the final state of the one
/// before (the first from `start`, or the model's rest state).
#[derive(Clone, Debug)]
pub struct Chain<P> {
    pub id: u64,
    pub points: Vec<P>,
    /// Initial (x, x′) of the first case.
    pub start: Option<(f64, f64)>,
}

impl<P> Chain<P> {
    /// A chain of one case: a grid case, a start, a refinement probe.
    pub fn single(id: u64, p: P, start: Option<(f64, f64)>) -> Self {
        Chain {
            id,
            points: vec![p],
            start,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_coarse_factor_follows_the_rule() {
        let at = |coarse, rtol| Settings {
            method: Method::Vern7 { rtol, atol: rtol },
            coarse,
            ..Settings::default()
        };
        let close = |a: f64, b: f64| (a / b - 1.0).abs() < 1e-12;
        assert!(close(at(Coarse::Auto, 1e-8).coarse_factor(), 1e3));
        assert!(close(at(Coarse::Auto, 1e-6).coarse_factor(), 1e3));
        assert!(close(at(Coarse::Auto, 1e-4).coarse_factor(), 30.0));
        assert_eq!(at(Coarse::Auto, 3e-3).coarse_factor(), 1.0);
        assert!(close(at(Coarse::Tol(1e-6), 1e-8).coarse_factor(), 1e2));
        assert_eq!(at(Coarse::Tol(1e-9), 1e-8).coarse_factor(), 1.0);
        assert_eq!(at(Coarse::Off, 1e-8).coarse_factor(), 1.0);
        let rk4 = Settings {
            method: Method::Rk4 {
                steps_per_period: 64,
            },
            ..Settings::default()
        };
        assert_eq!(rk4.coarse_factor(), 1.0);
        let dp = Settings {
            method: Method::Dp54 {
                rtol: 1e-7,
                atol: 1e-7,
            },
            ..Settings::default()
        };
        assert!(close(dp.coarse_factor(), 1e2));
    }

    #[test]
    fn older_settings_read_as_a_full_transient_and_off_is_not_written() {
        let off = Settings {
            coarse: Coarse::Off,
            ..Settings::default()
        };
        let json = serde_json::to_value(&off).unwrap();
        assert!(
            json.get("coarse").is_none() && json.get("settle").is_none(),
            "{json}"
        );
        assert_eq!(serde_json::from_value::<Settings>(json).unwrap(), off);
        let on = serde_json::to_value(Settings::default()).unwrap();
        assert_eq!(on["coarse"], "auto");
        let tol = serde_json::to_value(Settings {
            coarse: Coarse::Tol(1e-6),
            ..Settings::default()
        })
        .unwrap();
        assert_eq!(
            serde_json::from_value::<Settings>(tol).unwrap().coarse,
            Coarse::Tol(1e-6)
        );
    }
}
