//! Flags into checked scenarios: the model is chosen here, once
//! ([`AnyScenario`]), and every command's flags are applied to the typed
//! [`Scenario`] of that model.

use gearscan::engine::batch::{Coarse, Method, Periods};
use gearscan::error::{Error, Result, exact};
use gearscan::io::scenario_file;
use gearscan::models::duffing::DuffingParams;
use gearscan::models::gear::{Form, Ste};
use gearscan::models::pendulum::PendulumParams;
use gearscan::models::{Fields, Model, ModelName, Named};
use gearscan::plan::range::{Axis, Direction, Range};
use gearscan::plan::scenario::{AnyScenario, Scenario, Sweep};
use gearscan::{jobs, with_scenario};

use super::args::{
    BasinArgs, BifurcationArgs, CaseArgs, ContinueArgs, GridArgs, Integrator, OnOff, PointArgs,
    ScanArgs, SweepArgs, SweepFlags, TraceArgs,
};

/// The scenario's sweep, or a new one in both directions over the model's
/// default ω range (refined to `refine`) when neither the preset nor the
/// flags give one.
fn sweep_of<M: Model>(s: &mut Scenario<M>, refine: Option<f64>) -> Result<Sweep> {
    if let Some(sw) = s.sweep.take() {
        return Ok(sw);
    }
    Ok(Sweep {
        omega: Range::parse("omega", M::SWEEP_OMEGA)?,
        line: None,
        direction: Direction::Both,
        refine,
    })
}

fn periods(name: &str, text: &str) -> Result<Periods> {
    if text == "auto" {
        return Ok(Periods::Auto);
    }
    text.parse().map(Periods::Fixed).map_err(|_| Error::Parse {
        name: name.into(),
        text: text.into(),
        why: "expected a whole number of periods or `auto`".into(),
    })
}

/// `NAME=start:stop:count` of `--axis`.
fn axis(text: &str) -> Result<(String, Range)> {
    let (n, r) = text.split_once('=').ok_or_else(|| Error::Parse {
        name: "--axis".into(),
        text: text.into(),
        why: "expected NAME=start:stop:count".into(),
    })?;
    let n = n.trim().to_string();
    let range = Range::parse(&n, r.trim())?;
    Ok((n, range))
}

/// `NAME=VALUE` of `--set`.
fn name_value(text: &str) -> Result<(String, f64)> {
    let err = |why: &str| Error::Parse {
        name: "--set".into(),
        text: text.into(),
        why: why.into(),
    };
    let (n, v) = text
        .split_once('=')
        .ok_or_else(|| err("expected NAME=VALUE"))?;
    let v: f64 = v
        .trim()
        .parse()
        .map_err(|_| err("the value is not a number"))?;
    Ok((n.trim().to_string(), v))
}

/// A gear-only flag given to another model.
fn gear_flag(flag: &str, model: &str) -> Error {
    Error::InvalidValue {
        name: flag.into(),
        value: model.into(),
        why: "a flag of the gear model; set this model's parameters with --set NAME=VALUE or \
              --axis NAME=RANGE"
            .into(),
    }
}

impl CaseArgs {
    /// The model `--model` names (the gear pair by default).
    fn model_name(&self) -> Result<ModelName> {
        self.model
            .as_deref()
            .map_or(Ok(ModelName::Gear), str::parse::<ModelName>)
    }

    /// The scenario these flags start from: `base` (a scenario file's), or
    /// for the gear model the preset (`default_preset` unless `--preset`),
    /// for the others the model's defaults.
    fn base(&self, base: Option<AnyScenario>, default_preset: &str) -> Result<AnyScenario> {
        let model = self.model_name()?;
        if let Some(b) = base {
            if self.model.is_some() && b.model_name() != model.to_string() {
                return Err(Error::InvalidValue {
                    name: "--model".into(),
                    value: model.to_string(),
                    why: format!("the scenario file is of the {} model", b.model_name()),
                });
            }
            return Ok(b);
        }
        Ok(match model {
            ModelName::Gear => AnyScenario::Gear(scenario_file::preset(
                self.preset.as_deref().unwrap_or(default_preset),
            )?),
            ModelName::Duffing => AnyScenario::Duffing(Scenario::new(
                "duffing",
                Default::default(),
                DuffingParams::defaults(),
            )),
            ModelName::Pendulum => AnyScenario::Pendulum(Scenario::new(
                "pendulum",
                Default::default(),
                PendulumParams::defaults(),
            )),
        })
    }

    /// The scenario of `base` (or the preset or model defaults) with these
    /// flags applied, before axes are added.
    pub fn scenario(&self, base: Option<AnyScenario>, default_preset: &str) -> Result<AnyScenario> {
        let mut s = self.base(base, default_preset)?;
        match &mut s {
            AnyScenario::Gear(g) => {
                if let Some(f) = &self.form {
                    g.model.form = f.parse::<Form>()?;
                }
                if let Some(t) = &self.ste {
                    g.model.ste = t.parse::<Ste>()?;
                }
            }
            other => {
                for (flag, given) in [
                    ("--preset", self.preset.is_some()),
                    ("--form", self.form.is_some()),
                    ("--ste", self.ste.is_some()),
                ] {
                    if given {
                        return Err(gear_flag(flag, other.model_name()));
                    }
                }
            }
        }
        with_scenario!(&mut s, |sc| self.apply(sc))?;
        Ok(s)
    }

    /// The flags every model shares: parameters, integration, initial state.
    fn apply<M: Model>(&self, s: &mut Scenario<M>) -> Result<()> {
        for kv in &self.set {
            let (n, v) = name_value(kv)?;
            s.params.set(&n, v)?;
        }
        let (rtol, atol) = s.settings.method.tolerances().unwrap_or((1e-8, 1e-8));
        let (rtol, atol) = (self.rtol.unwrap_or(rtol), self.atol.unwrap_or(atol));
        let spp = match s.settings.method {
            Method::Rk4 { steps_per_period } => steps_per_period,
            _ => 256,
        };
        let rk4 = Method::Rk4 {
            steps_per_period: self.steps_per_period.unwrap_or(spp),
        };
        let kept = s.settings.method;
        s.settings.method = match self.integrator {
            Some(Integrator::Rk4) => rk4,
            Some(Integrator::Dp54) => Method::Dp54 { rtol, atol },
            Some(Integrator::Vern7) => Method::Vern7 { rtol, atol },
            Some(Integrator::Auto) => Method::auto(rtol, atol),
            None if kept.tolerances().is_none() => rk4,
            None if s.auto_pair => Method::auto(rtol, atol),
            None => kept.with_tolerances(rtol, atol),
        };
        if let Some(i) = self.integrator {
            s.auto_pair = matches!(i, Integrator::Auto);
        }
        if let Some(t) = &self.transient {
            s.settings.transient = periods("transient", t)?;
        }
        if let Some(r) = &self.record {
            s.settings.record = periods("record", r)?;
        }
        if let Some(l) = self.lyapunov {
            s.settings.lyapunov = l == OnOff::On;
        }
        if let Some(t) = self.period_tol {
            s.settings.period_rtol = t;
        }
        if let Some(c) = self.crossings {
            s.settings.crossings = c == OnOff::On;
        }
        if let Some(e) = self.extend {
            s.settings.extend = e;
        }
        if let Some(c) = &self.coarse_transient {
            s.settings.coarse = Coarse::parse(c).ok_or_else(|| Error::Parse {
                name: "--coarse-transient".into(),
                text: c.clone(),
                why: "expected `auto`, `off` or a tolerance".into(),
            })?;
        }
        if let Some(n) = self.settle {
            s.settings.settle = n;
        }
        if self.x0.is_some() || self.v0.is_some() {
            let rest = jobs::model(s).rest(&s.params);
            s.start = Some((self.x0.unwrap_or(rest.0), self.v0.unwrap_or(0.0)));
        }
        Ok(())
    }
}

/// Set `name` to `v` if given.
fn set_value<M: Model>(s: &mut Scenario<M>, name: &str, v: Option<f64>) -> Result<()> {
    v.map_or(Ok(()), |v| s.params.set(name, v))
}

/// Refuse the gear's own axis flags (`--fp`, `--a`) for other models.
fn gear_axes(s: &AnyScenario, flags: [(&str, bool); 2]) -> Result<()> {
    if !matches!(s, AnyScenario::Gear(_))
        && let Some((flag, _)) = flags.iter().find(|f| f.1)
    {
        return Err(gear_flag(flag, s.model_name()));
    }
    Ok(())
}

impl PointArgs {
    /// The one-case scenario.
    pub fn scenario(&self) -> Result<AnyScenario> {
        let mut s = self.case.scenario(None, "paper")?;
        gear_axes(&s, [("--fp", self.fp.is_some()), ("--a", self.a.is_some())])?;
        with_scenario!(&mut s, |sc| {
            sc.sweep = None;
            set_value(sc, "omega", self.omega)?;
            set_value(sc, "f_p", self.fp)?;
            set_value(sc, "a", self.a)?;
            sc.validate(false)
        })?;
        Ok(s)
    }
}

impl GridArgs {
    /// The grid scenario; with none of --omega, --fp, --a given, the
    /// model's default axes ([`Model::GRID_AXES`]) before any --axis.
    pub fn scenario(&self) -> Result<AnyScenario> {
        let mut s = self.case.scenario(None, "paper")?;
        gear_axes(&s, [("--fp", self.fp.is_some()), ("--a", self.a.is_some())])?;
        with_scenario!(&mut s, |sc| self.apply(sc))?;
        Ok(s)
    }

    fn apply<M: Model>(&self, s: &mut Scenario<M>) -> Result<()> {
        s.sweep = None;
        let given = [("omega", &self.omega), ("f_p", &self.fp), ("a", &self.a)];
        let defaults: &[(&str, &str)] = if given.iter().all(|(_, v)| v.is_none()) {
            M::GRID_AXES
        } else {
            &[]
        };
        let flags = given
            .iter()
            .filter_map(|(n, v)| v.as_deref().map(|t| (*n, t)));
        for (name, text) in flags.chain(defaults.iter().copied()) {
            let range = Range::parse(name, text)?;
            s.axes.push(Axis {
                name: name.into(),
                range,
            });
        }
        for a in &self.axis {
            let (name, range) = axis(a)?;
            s.params.get(&name)?;
            s.axes.push(Axis { name, range });
        }
        if let Some(n) = self.starts {
            s.starts = n;
        }
        self.run.apply(s);
        if self.run.dry_run {
            s.validate_for_estimate(self.force)
        } else {
            s.validate(self.force)
        }
    }
}

/// The limits `--force` does not lift, unless this is a dry run (which
/// estimates without building the plan).
fn check_memory(s: &AnyScenario, dry_run: bool) -> Result<()> {
    if dry_run {
        return Ok(());
    }
    with_scenario!(s, |sc| sc.check_memory())
}

impl SweepFlags {
    /// The refinement width these flags leave of `current`.
    pub fn refine_width(&self, current: Option<f64>) -> Option<f64> {
        match (self.refine, self.refine_width) {
            (Some(OnOff::Off), _) => None,
            (_, Some(w)) => Some(w),
            (Some(OnOff::On), None) => current.or(Some(scenario_file::REFINE_WIDTH)),
            (None, None) => current,
        }
    }

    /// Apply the flags to `s` (which may already have a sweep) and check it.
    pub fn apply(&self, s: &mut AnyScenario) -> Result<()> {
        with_scenario!(s, |sc| self.apply_to(sc))
    }

    fn apply_to<M: Model>(&self, s: &mut Scenario<M>) -> Result<()> {
        let mut sw = sweep_of(s, Some(scenario_file::REFINE_WIDTH))?;
        if let Some(o) = &self.omega {
            sw.omega = Range::parse("omega", o)?;
        }
        if let (Some(name), Some(v)) = (&self.line, &self.values) {
            if name == "omega" {
                return Err(Error::InvalidValue {
                    name: "--line".into(),
                    value: name.clone(),
                    why: "ω is the swept parameter; lines run across another one".into(),
                });
            }
            s.params.get(name)?;
            sw.line = Some(Axis {
                name: name.clone(),
                range: Range::parse(name, v)?,
            });
        }
        if let Some(d) = &self.direction {
            sw.direction = d.parse()?;
        }
        sw.refine = self.refine_width(sw.refine);
        s.sweep = Some(sw);
        if let Some(n) = self.starts {
            s.starts = n;
        }
        // The memory limits are checked by the caller, which knows whether
        // this is a dry run.
        s.validate_for_estimate(self.force)
    }
}

impl SweepArgs {
    /// The sweep scenario: the preset (default `paper`) or the model's
    /// defaults, with the flags applied.
    pub fn scenario(&self) -> Result<AnyScenario> {
        let mut s = self.case.scenario(None, "paper")?;
        with_scenario!(&mut s, |sc| self.run.apply(sc));
        self.sweep.apply(&mut s)?;
        match &self.out {
            // Without --out every record is held until the sweep is printed.
            None => with_scenario!(&s, |sc| sc.check_memory_whole())?,
            Some(_) => check_memory(&s, self.run.dry_run)?,
        }
        Ok(s)
    }
}

impl ScanArgs {
    /// The scan scenario: the file, else the preset (default `default`) or
    /// the model's defaults, with the flags applied.
    pub fn scenario(&self) -> Result<AnyScenario> {
        let base = match (&self.file, &self.case.preset) {
            (Some(f), None) => Some(scenario_file::load(f)?),
            (Some(_), Some(_)) => {
                return Err(Error::InvalidValue {
                    name: "--preset".into(),
                    value: "with a file".into(),
                    why: "give a scenario file or a preset, not both".into(),
                });
            }
            (None, _) => None,
        };
        let mut s = self.case.scenario(base, "default")?;
        with_scenario!(&mut s, |sc| self.run.apply(sc));
        self.sweep.apply(&mut s)?;
        check_memory(&s, self.run.dry_run)?;
        Ok(s)
    }
}

impl BasinArgs {
    /// The scenario (one settling round in its settings: --transient and
    /// --record default to 50 and 32 here) and what to compute.
    pub fn scenario(&self) -> Result<(AnyScenario, gearscan::jobs::basin::Spec)> {
        let mut s = self.case.scenario(None, "paper")?;
        let spec = with_scenario!(&mut s, |sc| self.apply(sc))?;
        Ok((s, spec))
    }

    fn apply<M: Model>(&self, s: &mut Scenario<M>) -> Result<gearscan::jobs::basin::Spec> {
        use gearscan::analysis::basin;
        s.sweep = None;
        if self.case.transient.is_none() {
            s.settings.transient = Periods::Fixed(basin::TRANSIENT);
        }
        if self.case.record.is_none() {
            s.settings.record = Periods::Fixed(basin::RECORD);
        }
        let omega = match &self.omega {
            Some(text) => Range::parse("omega", text)?,
            None => Range::single(s.params.get("omega")?),
        };
        s.params.set("omega", omega.start)?;
        s.validate(false)?;
        let grid = |name: &str, text: &Option<String>| {
            text.as_deref().map(|t| Range::parse(name, t)).transpose()
        };
        let spec = gearscan::jobs::basin::Spec {
            omega,
            x0: grid("x0", &self.x0)?,
            v0: grid("v0", &self.v0)?,
            rounds: self.rounds.unwrap_or(basin::ROUNDS),
            tol: self.tol.unwrap_or(gearscan::analysis::labels::TOL),
            match_tol: self.match_tol.unwrap_or(basin::MATCH_TOL),
        };
        spec.validate(s, self.force)?;
        Ok(spec)
    }
}

impl BifurcationArgs {
    /// One line of sweeps in ω, no jump refinement, --samples recorded periods.
    pub fn scenario(&self) -> Result<AnyScenario> {
        let mut s = self.case.scenario(None, "paper")?;
        with_scenario!(&mut s, |sc| self.apply(sc))?;
        Ok(s)
    }

    fn apply<M: Model>(&self, s: &mut Scenario<M>) -> Result<()> {
        let mut sw = sweep_of(s, None)?;
        if let Some(o) = &self.omega {
            sw.omega = Range::parse("omega", o)?;
        }
        sw.line = None;
        sw.refine = None;
        sw.direction = match &self.direction {
            Some(d) => d.parse()?,
            None => Direction::Both,
        };
        s.sweep = Some(sw);
        if let Some(n) = self.samples {
            s.settings.record = Periods::Fixed(n);
        }
        s.validate(self.force)?;
        s.check_memory_whole()
    }
}

impl TraceArgs {
    /// The one-case scenario and the window.
    pub fn scenario(&self) -> Result<(AnyScenario, gearscan::jobs::trace::TraceWindow)> {
        let mut s = self.case.scenario(None, "paper")?;
        with_scenario!(&mut s, |sc| {
            sc.sweep = None;
            set_value(sc, "omega", self.omega)?;
            sc.validate(false)
        })?;
        let w = gearscan::jobs::trace::TraceWindow::parse(&self.periods, self.per_period)?;
        Ok((s, w))
    }
}

/// `LO:HI`, both finite, LO < HI.
fn span(flag: &str, text: &str) -> Result<(f64, f64)> {
    let bad = |why: &str| Error::Parse {
        name: flag.into(),
        text: text.into(),
        why: why.into(),
    };
    let (a, b) = text.split_once(':').ok_or_else(|| bad("expected LO:HI"))?;
    let (lo, hi): (f64, f64) = (
        a.trim().parse().map_err(|_| bad("LO is not a number"))?,
        b.trim().parse().map_err(|_| bad("HI is not a number"))?,
    );
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(bad("expected finite LO < HI"));
    }
    Ok((lo, hi))
}

impl ContinueArgs {
    /// The case scenario (every parameter but the continued one) and the
    /// continuation options.
    pub fn scenario(&self) -> Result<(AnyScenario, gearscan::analysis::continuation::Options)> {
        let mut s = self.case.scenario(None, "paper")?;
        let mut o = gearscan::analysis::continuation::Options {
            param: self.param.clone(),
            threads: self.case.threads,
            ..Default::default()
        };
        let (range_flag, range) = if self.param == "omega" {
            if self.range.is_some() {
                return Err(Error::InvalidValue {
                    name: "--range".into(),
                    value: self.range.clone().unwrap_or_default(),
                    why: "ω's range is --omega LO:HI".into(),
                });
            }
            ("--omega", self.omega.as_deref())
        } else {
            if let Some(w) = &self.omega {
                let w: f64 = w.parse().map_err(|_| Error::Parse {
                    name: "--omega".into(),
                    text: w.clone(),
                    why: format!("with --param {} it is ω's value", self.param),
                })?;
                with_scenario!(&mut s, |sc| sc.params.set("omega", w))?;
            }
            ("--range", self.range.as_deref())
        };
        let text = range.ok_or_else(|| Error::InvalidValue {
            name: range_flag.into(),
            value: String::new(),
            why: format!("the range LO:HI of {} is required", self.param),
        })?;
        (o.lo, o.hi) = span(range_flag, text)?;
        if let Some(d) = self.ds_max {
            if !(d > 0.0 && d.is_finite()) {
                return Err(Error::InvalidValue {
                    name: "--ds-max".into(),
                    value: exact(d),
                    why: "must be positive".into(),
                });
            }
            o.ds_max = d;
            o.ds = o.ds.min(d);
        }
        if let Some(m) = self.max_period {
            let most = gearscan::plan::scenario::MAX_ORBIT_PERIOD;
            if !(1..=most).contains(&m) {
                return Err(Error::InvalidValue {
                    name: "--max-period".into(),
                    value: m.to_string(),
                    why: format!("must be in 1..={most}"),
                });
            }
            o.max_period = m;
        }
        if self.seed.is_empty() && self.from.is_none() {
            return Err(Error::InvalidValue {
                name: "--seed".into(),
                value: String::new(),
                why: "give --seed VALUE or --from DIR".into(),
            });
        }
        for &v in &self.seed {
            if !(o.lo..=o.hi).contains(&v) {
                return Err(Error::InvalidValue {
                    name: "--seed".into(),
                    value: exact(v),
                    why: format!("outside {range_flag} {text}"),
                });
            }
        }
        with_scenario!(&mut s, |sc| {
            sc.sweep = None;
            sc.params.get(&self.param)?;
            sc.validate(false)
        })?;
        Ok((s, o))
    }
}
