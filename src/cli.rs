//! Command-line flags (clap) and their conversion into a checked
//! [`Scenario`]: the only place that knows about flags.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use gearscan::error::{Error, Result};
use gearscan::model::{Form, Params, Ste};
use gearscan::run::{Method, Periods};
use gearscan::scenario::{Axis, Range, Scenario};

/// Parameter scans of nonlinear gear dynamics at SIMD speed.
#[derive(Parser, Debug)]
#[command(version, about, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Integrate one case and print its steady state.
    Point(PointArgs),
    /// Independent cases on a grid of up to three axes, written as Parquet.
    Grid(GridArgs),
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Integrator {
    /// Adaptive Dormand–Prince 5(4) (--rtol, --atol).
    Dp54,
    /// Classic RK4, fixed steps (--steps-per-period).
    Rk4,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum OnOff {
    On,
    Off,
}

/// Model and integration flags shared by every command.
#[derive(Args, Debug, Clone)]
pub struct CaseArgs {
    /// Parameter preset: paper (MODEL.md's defaults) or paper-light (f_p = 0.171).
    #[arg(long, default_value = "paper")]
    pub preset: String,
    /// Equation of motion.
    #[arg(long, default_value = "relative", value_parser = ["relative", "absolute"])]
    pub form: String,
    /// Static transmission error shape.
    #[arg(long, default_value = "sine", value_parser = ["sine", "parabolic"])]
    pub ste: String,
    /// Any model parameter by its MODEL.md name, e.g. --set k_a1=0.3 (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Initial x (relative displacement / half-backlash) [default: static deflection].
    #[arg(long, allow_hyphen_values = true)]
    pub x0: Option<f64>,
    /// Initial x′ [default: 0 with --x0, else at rest].
    #[arg(long, allow_hyphen_values = true)]
    pub v0: Option<f64>,
    /// Transient forcing periods n_T, or `auto` (clip(3000/T, 20, 300)).
    #[arg(long, default_value = "auto")]
    pub transient: String,
    /// Recorded forcing periods n_S, or `auto` (clip(2000/T, 64, 100)).
    #[arg(long, default_value = "auto")]
    pub record: String,
    /// Relative tolerance of the adaptive stepper.
    #[arg(long, default_value_t = 1e-8)]
    pub rtol: f64,
    /// Absolute tolerance of the adaptive stepper.
    #[arg(long, default_value_t = 1e-8)]
    pub atol: f64,
    /// Stepping method.
    #[arg(long, value_enum, default_value = "dp54")]
    pub integrator: Integrator,
    /// RK4 steps per forcing period (even).
    #[arg(long, default_value_t = 256)]
    pub steps_per_period: u32,
    /// Lyapunov exponents from the variational equation.
    #[arg(long, value_enum, default_value = "on")]
    pub lyapunov: OnOff,
    /// Relative tolerance of period detection.
    #[arg(long, default_value_t = 1e-5)]
    pub period_tol: f64,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

#[derive(Args, Debug)]
pub struct PointArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Mesh frequency ω / ω_n [default: the preset's, 0.5].
    #[arg(long)]
    pub omega: Option<f64>,
    /// Mean load f_p.
    #[arg(long, allow_hyphen_values = true)]
    pub fp: Option<f64>,
    /// Parabolic STE coefficient a.
    #[arg(long, allow_hyphen_values = true)]
    pub a: Option<f64>,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct GridArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// ω as start:stop:count or one value [default grid: 0.05:1:96].
    #[arg(long)]
    pub omega: Option<String>,
    /// f_p as start:stop:count or one value [default grid: 0.1:2:5].
    #[arg(long, allow_hyphen_values = true)]
    pub fp: Option<String>,
    /// a as start:stop:count or one value.
    #[arg(long, allow_hyphen_values = true)]
    pub a: Option<String>,
    /// Output directory (must not exist or be empty) [default: gearscan-out/grid-<time>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Allow grids beyond the size limits.
    #[arg(long)]
    pub force: bool,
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

/// `NAME=VALUE` of `--set`.
fn name_value(text: &str) -> Result<(String, f64)> {
    let err = |why: &str| Error::Parse {
        name: "--set".into(),
        text: text.into(),
        why: why.into(),
    };
    let (n, v) = text.split_once('=').ok_or_else(|| err("expected NAME=VALUE"))?;
    let v: f64 = v.trim().parse().map_err(|_| err("the value is not a number"))?;
    Ok((n.trim().to_string(), v))
}

impl CaseArgs {
    /// The scenario these flags describe, before axes are added.
    pub fn scenario(&self) -> Result<Scenario> {
        let mut s = Scenario::from_preset(&self.preset)?;
        s.form = self.form.parse::<Form>()?;
        s.ste = self.ste.parse::<Ste>()?;
        for kv in &self.set {
            let (n, v) = name_value(kv)?;
            s.params.set(&n, v)?;
        }
        s.settings.method = match self.integrator {
            Integrator::Dp54 => Method::Dp54 {
                rtol: self.rtol,
                atol: self.atol,
            },
            Integrator::Rk4 => Method::Rk4 {
                steps_per_period: self.steps_per_period,
            },
        };
        s.settings.transient = periods("transient", &self.transient)?;
        s.settings.record = periods("record", &self.record)?;
        s.settings.lyapunov = self.lyapunov == OnOff::On;
        s.settings.period_rtol = self.period_tol;
        s.start = match (self.x0, self.v0) {
            (None, None) => None,
            (x, v) => {
                let rest = gearscan::oscillator::Oscillator::rest(
                    &gearscan::model::Gear::new(s.form, s.ste, [&s.params]),
                    &s.params,
                );
                Some((x.unwrap_or(rest.0), v.unwrap_or(0.0)))
            }
        };
        Ok(s)
    }
}

fn set_value(p: &mut Params, name: &str, v: Option<f64>) -> Result<()> {
    v.map_or(Ok(()), |v| p.set(name, v))
}

impl PointArgs {
    /// The one-case scenario.
    pub fn scenario(&self) -> Result<Scenario> {
        let mut s = self.case.scenario()?;
        set_value(&mut s.params, "omega", self.omega)?;
        set_value(&mut s.params, "f_p", self.fp)?;
        set_value(&mut s.params, "a", self.a)?;
        s.validate(false)?;
        Ok(s)
    }
}

impl GridArgs {
    /// The grid scenario; with no axis given, the built-in default grid.
    pub fn scenario(&self) -> Result<Scenario> {
        let mut s = self.case.scenario()?;
        let given = [("omega", &self.omega), ("f_p", &self.fp), ("a", &self.a)];
        let default = given.iter().all(|(_, v)| v.is_none());
        for (name, text) in given {
            let text = match (text, default, name) {
                (Some(t), _, _) => t.as_str(),
                (None, true, "omega") => "0.05:1:96",
                (None, true, "f_p") => "0.1:2:5",
                _ => continue,
            };
            let range = Range::parse(name, text)?;
            s.axes.push(Axis {
                name: name.into(),
                range,
            });
        }
        s.validate(self.force)?;
        Ok(s)
    }
}
