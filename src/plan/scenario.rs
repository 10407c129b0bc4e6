//! Validated input: a [`Scenario`] is built once at the edge (CLI flags, a
//! preset, later a TOML file) and checked there; the rest of the library only
//! sees checked values.

use serde::{Deserialize, Serialize};

use crate::engine::batch::{Coarse, Method, Periods, Settings};
use crate::error::{Error, Result, exact};
use crate::models::duffing::Duffing;
use crate::models::gear::{Form, Gear, GearSetup, Params, Ste};
use crate::models::pendulum::Pendulum;
use crate::models::{Model, Named};
use crate::plan::range::{Axis, Direction, Range};

/// Grids larger than this many cases need `--force`.
pub const MAX_CASES: usize = 5_000_000;
/// Ranges longer than this need `--force`.
pub const MAX_COUNT: usize = 1_000_000;
/// The most cases of one run, `--force` or not: beyond this, planning the
/// run (its chunks, the lines of a sweep map) outgrows memory. A dry run
/// still estimates such a scenario.
pub const MAX_RUN_CASES: usize = 1_000_000_000;
/// The most chunks of one run (each is listed in memory and in a manifest).
pub const MAX_CHUNKS: usize = 10_000_000;
/// The most memory the cases of a sweep map may take: all its lines are
/// built before it runs.
pub const MAX_SWEEP_BYTES: usize = 1 << 30;
/// The most memory the records a run holds at once may take: one chunk's
/// (with its starts), or every case's for a sweep printed without `--out`.
pub const MAX_HELD_BYTES: usize = 4 << 30;

/// The largest `--starts`: beyond this a basin map (`gearscan basin`) is
/// the better tool.
pub const MAX_STARTS: u32 = 4096;

/// A map of frequency sweeps: ω swept along each line, the lines across a
/// second parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// The swept frequencies (an up-sweep visits them in order).
    pub omega: Range,
    /// The parameter that differs between lines, and its values; `None`: one line.
    pub line: Option<Axis>,
    pub direction: Direction,
    /// Refine each jump by bisection to this width in ω; `None`: no refinement.
    pub refine: Option<f64>,
}

/// Everything a run needs, checked: a model `M` (the gear pair unless
/// said otherwise) with its setup and parameters, the integration, and the
/// grid or sweeps to run.
///
/// In JSON the model's setup sits in place (the gear model's `form` and
/// `ste`; `"model": "duffing"` for the others), so the fingerprints of gear
/// scenarios written before models were generic still hold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound(serialize = "", deserialize = ""))]
pub struct Scenario<M: Model = Gear> {
    /// The scenario's name (a preset's name, or the file's).
    pub name: String,
    /// Parameter preset the parameters started from (`paper`, `paper-light`;
    /// the model's name for the other models).
    pub preset: String,
    /// What the model fixes besides the parameters.
    #[serde(flatten)]
    pub model: M::Setup,
    /// Fixed parameters (axes override theirs).
    pub params: M::Params,
    pub settings: Settings,
    /// Initial (x, x′) of every case (or chain); `None`: the static deflection.
    pub start: Option<(f64, f64)>,
    /// Grid axes (empty for a single point).
    pub axes: Vec<Axis>,
    /// Sweeps (for `sweep` and `scan`).
    pub sweep: Option<Sweep>,
    /// Work per output chunk: lines of a sweep map, or cases of a grid
    /// (`None`: 1 line, or 256 cases, more above 2²⁰ cases:
    /// [`crate::plan::MAX_GRID_CHUNKS`]). Part of the fingerprint: chunk ids are a
    /// pure function of the scenario.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chunk_size: Option<usize>,
    /// Extra initial conditions per parameter point (multi-start, `--starts`);
    /// 0: none. Left out of the JSON when 0, so older fingerprints hold.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub starts: u32,
    /// Strobe samples kept per case in the `strobe` table (`--strobe N`,
    /// the file's `strobe`): a periodic case of period p keeps its last p
    /// samples (one whole orbit, whatever N), every other case its last N;
    /// `None`: all.
    /// Only the table is trimmed; every analysis sees all samples. Left out
    /// of the JSON when `None`, so older fingerprints hold, and part of the
    /// fingerprint otherwise, so a resume with another N is refused.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strobe: Option<u32>,
    /// Continue the periodic orbits of every line's sweeps in ω in the
    /// same run (a scan's `[continuation]` section); left out of the JSON
    /// when off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuation: Option<Continuation>,
    /// The adaptive pair is picked by the tolerance ([`Method::auto`]): the
    /// default, and `--integrator auto`. Not in the JSON: the method it
    /// picked is, and that is what a resume compares.
    #[serde(skip)]
    pub auto_pair: bool,
}

/// A scan's `[continuation]` section: the branches of every line's stable
/// periodic cases, continued over the sweep's ω range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Continuation {
    /// The longest orbit continued, in forcing periods: cases of longer
    /// period seed nothing, and period doublings switch onto the period-2n
    /// branch while 2n is at most this (1: period-1 orbits only).
    pub max_period: u32,
    /// Largest pseudo-arclength step.
    pub ds_max: f64,
}

impl Default for Continuation {
    fn default() -> Self {
        Continuation {
            max_period: 8,
            ds_max: 0.05,
        }
    }
}

impl Continuation {
    /// Check the section's values; `sweep`: the scenario has a `[sweep]`.
    pub fn check(&self, sweep: bool) -> Result<()> {
        let bad = |name: &str, value: String, why: &str| {
            Err(Error::InvalidValue {
                name: format!("continuation.{name}"),
                value,
                why: why.into(),
            })
        };
        if !sweep {
            return bad(
                "max_period",
                self.max_period.to_string(),
                "[continuation] continues a sweep's lines: the scenario needs a [sweep]",
            );
        }
        if !(1..=MAX_ORBIT_PERIOD).contains(&self.max_period) {
            return bad(
                "max_period",
                self.max_period.to_string(),
                "must be in 1..=64",
            );
        }
        if !(self.ds_max.is_finite() && self.ds_max > 0.0) {
            return bad(
                "ds_max",
                self.ds_max.to_string(),
                "must be a finite number > 0",
            );
        }
        Ok(())
    }
}

/// The largest `--strobe`: as many samples as the most recorded periods
/// (`--record`), beyond which every sample is kept anyway.
pub const MAX_STROBE: u32 = 10_000_000;

/// The longest orbit continuation follows: a Newton system of 2n + 1
/// unknowns per point, dense, stays small.
pub const MAX_ORBIT_PERIOD: u32 = 64;

fn is_zero(n: &u32) -> bool {
    *n == 0
}

impl Scenario<Gear> {
    /// A scenario on a preset's parameters with default settings.
    pub fn from_preset(preset: &str) -> Result<Self> {
        let setup = GearSetup {
            form: Form::Relative,
            ste: Ste::Sine,
        };
        Ok(Scenario {
            preset: preset.into(),
            ..Scenario::new(preset, setup, Params::preset(preset)?)
        })
    }
}

impl<M: Model> Scenario<M> {
    /// A scenario of model `M` named `name` on `params` with default
    /// settings and nothing to scan yet.
    pub fn new(name: &str, model: M::Setup, params: M::Params) -> Self {
        Scenario {
            name: name.into(),
            preset: M::NAME.into(),
            model,
            params,
            settings: Settings::default(),
            start: None,
            axes: Vec::new(),
            sweep: None,
            chunk_size: None,
            starts: 0,
            strobe: None,
            continuation: None,
            auto_pair: true,
        }
    }

    /// Number of cases of the grid or of the sweeps (before refinement).
    pub fn cases(&self) -> usize {
        if let Some(sw) = &self.sweep {
            let lines = sw.line.as_ref().map_or(1, |a| a.range.count);
            let dirs = if sw.direction == Direction::Both {
                2
            } else {
                1
            };
            return sw.omega.count.saturating_mul(lines).saturating_mul(dirs);
        }
        self.axes
            .iter()
            .map(|a| a.range.count)
            .fold(1usize, |n, c| n.saturating_mul(c))
    }

    /// Check every value; `force` lifts the size limits.
    pub fn validate(&self, force: bool) -> Result<()> {
        self.params.validate()?;
        validate_settings(&self.settings)?;
        if let Some((x, v)) = self.start {
            for (name, val) in [("x0", x), ("v0", v)] {
                if !val.is_finite() {
                    return Err(Error::InvalidValue {
                        name: name.into(),
                        value: exact(val),
                        why: "the initial state must be finite".into(),
                    });
                }
            }
        }
        if self.starts > MAX_STARTS {
            return Err(Error::TooLarge {
                what: "starts per point".into(),
                size: self.starts as usize,
                limit: MAX_STARTS as usize,
            });
        }
        if let Some(n) = self.strobe
            && !(1..=MAX_STROBE).contains(&n)
        {
            return Err(Error::InvalidValue {
                name: "strobe".into(),
                value: n.to_string(),
                why: format!(
                    "keeps 1 to {MAX_STROBE} strobe samples per case (leave it out to keep all)"
                ),
            });
        }
        if self.chunk_size == Some(0) {
            return Err(Error::InvalidValue {
                name: "chunk_size".into(),
                value: "0".into(),
                why: "a chunk holds at least one line or case".into(),
            });
        }
        let mut axes = self.axes.clone();
        if let Some(sw) = &self.sweep {
            axes.push(Axis {
                name: "omega".into(),
                range: sw.omega,
            });
            axes.extend(sw.line.clone());
            if let Some(w) = sw.refine
                && !(w.is_finite() && w > 0.0)
            {
                return Err(Error::InvalidValue {
                    name: "refine".into(),
                    value: exact(w),
                    why: "the refinement width must be a number > 0".into(),
                });
            }
        }
        if let Some(c) = &self.continuation {
            c.check(self.sweep.is_some())?;
        }
        let mut seen = Vec::new();
        for a in &axes {
            a.range.check(&a.name)?;
            if seen.contains(&&a.name) {
                return Err(Error::InvalidValue {
                    name: a.name.clone(),
                    value: "twice".into(),
                    why: "an axis can be given only once".into(),
                });
            }
            seen.push(&a.name);
            if !force && a.range.count > MAX_COUNT {
                return Err(Error::TooLarge {
                    what: format!("the `{}` range", a.name),
                    size: a.range.count,
                    limit: MAX_COUNT,
                });
            }
            let mut p = self.params.clone();
            for v in [a.range.start, a.range.stop] {
                p.set(&a.name, v)?;
            }
        }
        if !force && self.cases() > MAX_CASES {
            return Err(Error::TooLarge {
                what: "the number of cases".into(),
                size: self.cases(),
                limit: MAX_CASES,
            });
        }
        let with_starts = self.cases().saturating_mul(1 + self.starts as usize);
        if !force && with_starts > MAX_CASES {
            return Err(Error::TooLarge {
                what: "the number of cases with their starts".into(),
                size: with_starts,
                limit: MAX_CASES,
            });
        }
        self.check_memory()
    }

    /// [`Scenario::validate`] without [`Scenario::check_memory`]: what a dry
    /// run needs, which counts the work without building it.
    pub fn validate_for_estimate(&self, force: bool) -> Result<()> {
        match self.validate(force) {
            Err(Error::Limit { .. }) => Ok(()),
            other => other,
        }
    }

    /// The limits `--force` does not lift: a run whose plan (its chunks, a
    /// sweep map's lines of cases) would not fit in memory is refused
    /// ([`Error::Limit`]) before anything is allocated.
    pub fn check_memory(&self) -> Result<()> {
        let limit = |what: &str, size: usize, limit: usize| {
            Err(Error::Limit {
                what: what.into(),
                size,
                limit,
                why: "a run plans all of it in memory, even with --force; split it into \
                      several scenarios"
                    .into(),
            })
        };
        if self.cases() > MAX_RUN_CASES {
            return limit("the number of cases", self.cases(), MAX_RUN_CASES);
        }
        let chunks = crate::plan::chunk_count(self);
        if chunks > MAX_CHUNKS {
            return limit("the number of chunks", chunks, MAX_CHUNKS);
        }
        let chunk_cases = match &self.sweep {
            Some(sw) => {
                let lines = sw.line.as_ref().map_or(1, |a| a.range.count);
                let points = sw.omega.count.saturating_mul(lines);
                let most = MAX_SWEEP_BYTES / std::mem::size_of::<M::Params>().max(1);
                if points > most {
                    return limit(
                        "the number of sweep points (ω values × lines)",
                        points,
                        most,
                    );
                }
                let dirs = if sw.direction == Direction::Both {
                    2
                } else {
                    1
                };
                sw.omega
                    .count
                    .saturating_mul(dirs)
                    .saturating_mul(self.chunk_size.unwrap_or(1).min(lines))
            }
            None => self.cases().min(self.chunk_size.unwrap_or(256)),
        };
        self.check_held("the number of cases of one chunk", chunk_cases)
    }

    /// [`Scenario::check_memory`] for a job that holds every case's record
    /// at once (a sweep printed without `--out`, a bifurcation diagram).
    pub fn check_memory_whole(&self) -> Result<()> {
        self.check_memory()?;
        self.check_held("the number of cases", self.cases())
    }

    /// `cases` records (with their starts) held at once must fit in
    /// [`MAX_HELD_BYTES`].
    fn check_held(&self, what: &str, cases: usize) -> Result<()> {
        let (most, record) = self.held();
        if cases > most {
            return Err(Error::Limit {
                what: what.into(),
                size: cases,
                limit: most,
                why: format!(
                    "their records, {record} bytes each with the recorded periods, are held in \
                     memory at once, even with --force"
                ),
            });
        }
        Ok(())
    }

    /// How many cases' records (with their starts) fit in [`MAX_HELD_BYTES`]
    /// at once: what bounds a streamed grid's wave ([`crate::jobs::scan`]).
    pub fn held_cases(&self) -> usize {
        self.held().0
    }

    /// ([`Scenario::held_cases`], the bytes of one record).
    fn held(&self) -> (usize, usize) {
        let periods = match self.settings.record {
            Periods::Fixed(n) => n as usize,
            // `auto` records at most 100 periods.
            Periods::Auto => 100,
        };
        let record = std::mem::size_of::<crate::engine::record::CaseRecord<M::Params>>()
            + periods * std::mem::size_of::<(f64, f64)>();
        (MAX_HELD_BYTES / record / (1 + self.starts as usize), record)
    }

    /// The scenario as JSON, for file metadata.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a scenario serializes")
    }
}

/// A scenario of any model: what the edge (flags, a scenario file, a
/// directory's `scenario.json`) produces, so that the model is chosen once
/// and every job then runs monomorphized for it ([`with_scenario!`](crate::with_scenario)).
#[derive(Clone, Debug, PartialEq)]
pub enum AnyScenario {
    Gear(Scenario<Gear>),
    Duffing(Scenario<Duffing>),
    Pendulum(Scenario<Pendulum>),
}

/// `with_scenario!(any, |s| body)`: `body` with `s` bound to the typed
/// scenario inside an [`AnyScenario`] (or a reference to one), for each
/// model in turn.
#[macro_export]
macro_rules! with_scenario {
    ($any:expr, |$s:ident| $body:expr) => {
        match $any {
            $crate::plan::scenario::AnyScenario::Gear($s) => $body,
            $crate::plan::scenario::AnyScenario::Duffing($s) => $body,
            $crate::plan::scenario::AnyScenario::Pendulum($s) => $body,
        }
    };
}

impl AnyScenario {
    /// The model's name.
    pub fn model_name(&self) -> &'static str {
        fn name<M: Model>(_: &Scenario<M>) -> &'static str {
            M::NAME
        }
        crate::with_scenario!(self, |s| name(s))
    }
}

/// Check integration settings.
pub fn validate_settings(s: &Settings) -> Result<()> {
    let bad = |name: &str, value: String, why: &str| {
        Err(Error::InvalidValue {
            name: name.into(),
            value,
            why: why.into(),
        })
    };
    match s.method {
        Method::Dp54 { rtol, atol } | Method::Vern7 { rtol, atol } => {
            for (name, v) in [("rtol", rtol), ("atol", atol)] {
                if !(v.is_finite() && v > 0.0 && v < 1.0) {
                    return bad(name, exact(v), "a tolerance must be in (0, 1)");
                }
            }
            if rtol < 1e-14 {
                return bad("rtol", exact(rtol), "below 1e-14 the step size underflows");
            }
        }
        Method::Rk4 { steps_per_period } => {
            if steps_per_period < 4 || steps_per_period % 2 == 1 || steps_per_period > 10_000_000 {
                return bad(
                    "steps-per-period",
                    steps_per_period.to_string(),
                    "must be even, at least 4 and at most 1e7 (each half period is stepped alike)",
                );
            }
        }
    }
    if s.record == Periods::Fixed(0) {
        return bad("record", "0".into(), "at least one period must be recorded");
    }
    for (name, p) in [("transient", s.transient), ("record", s.record)] {
        if let Periods::Fixed(n) = p
            && n > 10_000_000
        {
            return bad(name, n.to_string(), "at most 1e7 periods");
        }
    }
    if s.extend > 100 {
        return bad("extend", s.extend.to_string(), "at most 100 more records");
    }
    if let Coarse::Tol(t) = s.coarse
        && !(t > 0.0 && t <= 0.1)
    {
        return bad(
            "coarse-transient",
            exact(t),
            "a tolerance in (0, 0.1], `auto` or `off`",
        );
    }
    if s.settle > 10_000_000 {
        return bad("settle", s.settle.to_string(), "at most 1e7 periods");
    }
    if s.max_period == 0 || s.max_period > 1000 {
        return bad(
            "max-period",
            s.max_period.to_string(),
            "must be in 1..=1000",
        );
    }
    for (name, v) in [
        ("period-tol", s.period_rtol),
        ("lyap-tol", s.lyap_tol),
        ("diverge-limit", s.diverge_limit),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return bad(name, exact(v), "must be a finite number > 0");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenario_validation() {
        let mut s = Scenario::from_preset("paper").unwrap();
        assert!(s.validate(false).is_ok());
        s.axes.push(Axis {
            name: "omega".into(),
            range: Range {
                start: -1.0,
                stop: 1.0,
                count: 3,
            },
        });
        assert!(s.validate(false).is_err());
        s.axes[0].range.start = 0.1;
        assert!(s.validate(false).is_ok());
        s.axes.push(Axis {
            name: "f_p".into(),
            range: Range {
                start: 0.0,
                stop: 1.0,
                count: MAX_CASES,
            },
        });
        assert!(matches!(s.validate(false), Err(Error::TooLarge { .. })));
        assert!(s.validate(true).is_ok());
        s.axes[1].range.count = MAX_RUN_CASES;
        assert!(matches!(s.validate(true), Err(Error::Limit { .. })));
        assert!(s.validate_for_estimate(true).is_ok());
        s.axes[1].range.count = MAX_CASES;
        s.settings.record = Periods::Fixed(0);
        assert!(s.validate(true).is_err());
        assert!(Scenario::from_preset("nope").is_err());
    }
}
