//! Scenario files (TOML) and the built-in scenario presets.
//!
//! A file names a parameter preset, overrides any parameter, and describes a
//! map of sweeps and the integration. Every field is optional except
//! `sweep.omega` when a `[sweep]` table is given; unknown keys are errors
//! that name the nearest valid key. See the README for every field.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::engine::batch::{Coarse, Method, Periods, Settings};
use crate::error::{Error, Result, exact, nearest};
use crate::models::duffing::DuffingParams;
use crate::models::gear::Gear;
use crate::models::gear::Params;
use crate::models::pendulum::PendulumParams;
use crate::models::{Fields, Model, ModelName, Named};
use crate::plan::range::{Axis, Direction, Range};
use crate::plan::scenario::{AnyScenario, Scenario, Sweep};

/// A range in a file: `"start:stop:count"`, one number, or a table.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged)]
enum RangeValue {
    Num(f64),
    Text(String),
    /// `{ start = …, stop = …, count = … }`, its keys checked by [`range`].
    Table(toml::Table),
}

/// A number of periods or `"auto"`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged)]
enum PeriodsValue {
    Num(u32),
    Text(String),
}

/// `refine = true | false | width`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged)]
enum RefineValue {
    On(bool),
    Width(f64),
}

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    description: Option<String>,
    /// `gear` (the default), `duffing` or `pendulum`.
    #[serde(skip_serializing_if = "Option::is_none")]
    model: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    params: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    form: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ste: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    chunk_size: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    starts: Option<u32>,
    /// Strobe samples kept per case in the `strobe` table (all when left out).
    #[serde(skip_serializing_if = "Option::is_none")]
    strobe: Option<u32>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    set: BTreeMap<String, f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    start: Option<StartFile>,
    #[serde(skip_serializing_if = "Option::is_none")]
    sweep: Option<SweepFile>,
    #[serde(skip_serializing_if = "Option::is_none")]
    integration: Option<IntegrationFile>,
    #[serde(skip_serializing_if = "Option::is_none")]
    continuation: Option<crate::plan::scenario::Continuation>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StartFile {
    x0: f64,
    #[serde(default)]
    v0: f64,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    omega: RangeValue,
    #[serde(skip_serializing_if = "Option::is_none")]
    line: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    values: Option<RangeValue>,
    #[serde(skip_serializing_if = "Option::is_none")]
    direction: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    refine: Option<RefineValue>,
}

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct IntegrationFile {
    #[serde(skip_serializing_if = "Option::is_none")]
    integrator: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rtol: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    atol: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    steps_per_period: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    transient: Option<PeriodsValue>,
    #[serde(skip_serializing_if = "Option::is_none")]
    record: Option<PeriodsValue>,
    #[serde(skip_serializing_if = "Option::is_none")]
    lyapunov: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    period_tol: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_period: Option<u32>,
    /// Crossing-aware DP5 (see [`crate::engine::crossing`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    crossings: Option<bool>,
    /// Records an unconverged case may add ([`Settings::extend`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    extend: Option<u32>,
    /// The early transient's tolerance ([`Settings::coarse`]): `"auto"`,
    /// `"off"` or a number.
    #[serde(skip_serializing_if = "Option::is_none")]
    coarse_transient: Option<CoarseValue>,
    /// Transient periods at the full tolerance ([`Settings::settle`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    settle: Option<u32>,
}

/// `coarse_transient = "auto" | "off" | 1e-5`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(untagged)]
enum CoarseValue {
    Num(f64),
    Text(String),
}

/// Default refinement width of jumps in ω.
pub const REFINE_WIDTH: f64 = 1e-4;

fn range(name: &str, v: &RangeValue) -> Result<Range> {
    match v {
        RangeValue::Num(x) => {
            let r = Range::single(*x);
            r.check(name)?;
            Ok(r)
        }
        RangeValue::Text(t) => Range::parse(name, t),
        RangeValue::Table(t) => {
            let r = range_table(name, t)?;
            r.check(name)?;
            Ok(r)
        }
    }
}

/// An inline range table: exactly `start`, `stop` (numbers) and `count` (a
/// whole number); any other key is refused by name.
fn range_table(name: &str, t: &toml::Table) -> Result<Range> {
    const KEYS: [&str; 3] = ["start", "stop", "count"];
    let keys: Vec<&str> = t.keys().map(String::as_str).collect();
    let err = |why: String| Error::Parse {
        name: name.into(),
        text: format!("{{ {} }}", keys.join(", ")),
        why,
    };
    if let Some(k) = keys.iter().find(|k| !KEYS.contains(k)) {
        return Err(err(format!(
            "unknown key `{k}` in a range table (it takes start, stop, count){}",
            nearest(k, KEYS)
        )));
    }
    let number = |k: &str| -> Result<f64> {
        match t.get(k) {
            Some(toml::Value::Float(v)) => Ok(*v),
            Some(toml::Value::Integer(v)) => Ok(*v as f64),
            Some(_) => Err(err(format!("`{k}` must be a number"))),
            None => Err(err(format!("missing key `{k}`"))),
        }
    };
    let count = match t.get("count") {
        Some(toml::Value::Integer(v)) if *v >= 0 => {
            usize::try_from(*v).map_err(|_| err("`count` is too large".into()))?
        }
        Some(_) => return Err(err("`count` must be a whole number".into())),
        None => return Err(err("missing key `count`".into())),
    };
    Ok(Range {
        start: number("start")?,
        stop: number("stop")?,
        count,
    })
}

fn periods(name: &str, v: &PeriodsValue) -> Result<Periods> {
    match v {
        PeriodsValue::Num(n) => Ok(Periods::Fixed(*n)),
        PeriodsValue::Text(t) if t == "auto" => Ok(Periods::Auto),
        PeriodsValue::Text(t) => Err(Error::Parse {
            name: name.into(),
            text: t.clone(),
            why: "expected a whole number of periods or \"auto\"".into(),
        }),
    }
}

impl File {
    fn into_scenario(self) -> Result<AnyScenario> {
        let model = self
            .model
            .as_deref()
            .unwrap_or("gear")
            .parse::<ModelName>()?;
        if model != ModelName::Gear {
            for (key, given) in [
                ("params", self.params.is_some()),
                ("form", self.form.is_some()),
                ("ste", self.ste.is_some()),
            ] {
                if given {
                    return Err(Error::InvalidValue {
                        name: key.into(),
                        value: model.to_string(),
                        why: "a key of the gear model; set the model's parameters in [set]".into(),
                    });
                }
            }
        }
        Ok(match model {
            ModelName::Gear => {
                let mut s = Scenario::from_preset(self.params.as_deref().unwrap_or("paper"))?;
                if let Some(f) = &self.form {
                    s.model.form = f.parse()?;
                }
                if let Some(t) = &self.ste {
                    s.model.ste = t.parse()?;
                }
                AnyScenario::Gear(self.apply(s)?)
            }
            ModelName::Duffing => AnyScenario::Duffing(self.apply(Scenario::new(
                "duffing",
                Default::default(),
                DuffingParams::defaults(),
            ))?),
            ModelName::Pendulum => AnyScenario::Pendulum(self.apply(Scenario::new(
                "pendulum",
                Default::default(),
                PendulumParams::defaults(),
            ))?),
        })
    }

    /// The keys every model shares, applied to `s`.
    fn apply<M: Model>(self, mut s: Scenario<M>) -> Result<Scenario<M>> {
        if let Some(n) = self.name {
            s.name = n;
        }
        s.chunk_size = self.chunk_size;
        s.starts = self.starts.unwrap_or(0);
        s.strobe = self.strobe;
        for (k, v) in &self.set {
            s.params.set(k, *v)?;
        }
        if let Some(st) = self.start {
            s.start = Some((st.x0, st.v0));
        }
        if let Some(i) = self.integration {
            let (rtol, atol) = s.settings.method.tolerances().unwrap_or((1e-8, 1e-8));
            let (rtol, atol) = (i.rtol.unwrap_or(rtol), i.atol.unwrap_or(atol));
            let name = i.integrator.as_deref().unwrap_or("auto");
            s.auto_pair = name == "auto";
            s.settings.method = match name {
                "auto" => Method::auto(rtol, atol),
                "dp54" => Method::Dp54 { rtol, atol },
                "vern7" => Method::Vern7 { rtol, atol },
                "rk4" => Method::Rk4 {
                    steps_per_period: i.steps_per_period.unwrap_or(256),
                },
                other => {
                    return Err(Error::Parse {
                        name: "integration.integrator".into(),
                        text: other.into(),
                        why: "expected auto, dp54, vern7 or rk4".into(),
                    });
                }
            };
            if let Some(p) = &i.transient {
                s.settings.transient = periods("integration.transient", p)?;
            }
            if let Some(p) = &i.record {
                s.settings.record = periods("integration.record", p)?;
            }
            if let Some(l) = i.lyapunov {
                s.settings.lyapunov = l;
            }
            if let Some(t) = i.period_tol {
                s.settings.period_rtol = t;
            }
            if let Some(m) = i.max_period {
                s.settings.max_period = m;
            }
            if let Some(c) = i.crossings {
                s.settings.crossings = c;
            }
            if let Some(e) = i.extend {
                s.settings.extend = e;
            }
            match &i.coarse_transient {
                Some(CoarseValue::Num(t)) => s.settings.coarse = Coarse::Tol(*t),
                Some(CoarseValue::Text(t)) => {
                    s.settings.coarse = Coarse::parse(t).ok_or_else(|| Error::Parse {
                        name: "integration.coarse_transient".into(),
                        text: t.clone(),
                        why: "expected \"auto\", \"off\" or a tolerance".into(),
                    })?;
                }
                None => {}
            }
            if let Some(n) = i.settle {
                s.settings.settle = n;
            }
        }
        if let Some(c) = self.continuation {
            if !(c.ds_max > 0.0 && c.ds_max.is_finite()) {
                return Err(Error::InvalidValue {
                    name: "continuation.ds_max".into(),
                    value: exact(c.ds_max),
                    why: "must be positive".into(),
                });
            }
            s.continuation = Some(c);
        }
        if let Some(sw) = self.sweep {
            let line = match (sw.line, sw.values) {
                (Some(name), Some(v)) => {
                    let r = range(&name, &v)?;
                    Some(Axis { name, range: r })
                }
                (None, None) => None,
                _ => {
                    return Err(Error::InvalidValue {
                        name: "sweep.line".into(),
                        value: "incomplete".into(),
                        why: "`line` (a parameter name) and `values` (its range) go together"
                            .into(),
                    });
                }
            };
            if let Some(a) = &line {
                if a.name == "omega" {
                    return Err(Error::InvalidValue {
                        name: "sweep.line".into(),
                        value: "omega".into(),
                        why: "ω is the swept parameter; lines run across another one".into(),
                    });
                }
                s.params.get(&a.name)?;
            }
            s.sweep = Some(Sweep {
                omega: range("sweep.omega", &sw.omega)?,
                line,
                direction: sw.direction.as_deref().unwrap_or("both").parse()?,
                refine: match sw.refine {
                    None | Some(RefineValue::On(true)) => Some(REFINE_WIDTH),
                    Some(RefineValue::On(false)) => None,
                    Some(RefineValue::Width(w)) => Some(w),
                },
            });
        }
        Ok(s)
    }

    fn from_scenario(s: &Scenario<Gear>, description: Option<&str>) -> File {
        let base = Params::preset(&s.preset).unwrap_or_else(|_| Params::paper());
        let set = Params::names(s.params.harmonics())
            .into_iter()
            .filter_map(|n| {
                let v = s.params.get(&n).ok()?;
                (base.get(&n).ok() != Some(v) || n == "omega").then_some((n, v))
            })
            .collect();
        let num = |p: Periods| match p {
            Periods::Auto => PeriodsValue::Text("auto".into()),
            Periods::Fixed(n) => PeriodsValue::Num(n),
        };
        let text = |r: &Range| RangeValue::Text(format!("{}:{}:{}", r.start, r.stop, r.count));
        let m = s.settings.method;
        let (rtol, atol) = m.tolerances().unzip();
        let spp = match m {
            Method::Rk4 { steps_per_period } => Some(steps_per_period),
            _ => None,
        };
        let integrator = if s.auto_pair && rtol.is_some() {
            "auto"
        } else {
            m.name()
        };
        File {
            name: Some(s.name.clone()),
            description: description.map(str::to_string),
            model: None,
            params: Some(s.preset.clone()),
            form: Some(s.model.form.to_string()),
            ste: Some(s.model.ste.to_string()),
            chunk_size: s.chunk_size,
            starts: (s.starts > 0).then_some(s.starts),
            strobe: s.strobe,
            set,
            start: s.start.map(|(x0, v0)| StartFile { x0, v0 }),
            sweep: s.sweep.as_ref().map(|sw| SweepFile {
                omega: text(&sw.omega),
                line: sw.line.as_ref().map(|a| a.name.clone()),
                values: sw.line.as_ref().map(|a| text(&a.range)),
                direction: Some(
                    match sw.direction {
                        Direction::Up => "up",
                        Direction::Down => "down",
                        Direction::Both => "both",
                    }
                    .into(),
                ),
                refine: Some(sw.refine.map_or(RefineValue::On(false), RefineValue::Width)),
            }),
            integration: Some(IntegrationFile {
                integrator: Some(integrator.into()),
                rtol,
                atol,
                steps_per_period: spp,
                transient: Some(num(s.settings.transient)),
                record: Some(num(s.settings.record)),
                lyapunov: Some(s.settings.lyapunov),
                period_tol: Some(s.settings.period_rtol),
                max_period: Some(s.settings.max_period),
                // Written only when not the default, so older files read alike.
                crossings: (s.settings.crossings != Settings::default().crossings)
                    .then_some(s.settings.crossings),
                extend: Some(s.settings.extend),
                coarse_transient: Some(match s.settings.coarse {
                    Coarse::Tol(t) => CoarseValue::Num(t),
                    c => CoarseValue::Text(c.text()),
                }),
                settle: Some(s.settings.settle),
            }),
            continuation: s.continuation.clone(),
        }
    }
}

/// One line from a TOML error: its message, its line number, and for an
/// unknown key the nearest valid one.
fn toml_error(text: &str, e: &toml::de::Error) -> String {
    let msg = e.message().trim().replace('\n', " ");
    let at = e
        .span()
        .map(|sp| {
            format!(
                "line {}: ",
                text[..sp.start.min(text.len())].lines().count().max(1)
            )
        })
        .unwrap_or_default();
    let hint = msg
        .strip_prefix("unknown field `")
        .and_then(|rest| rest.split_once('`'))
        .map(|(key, rest)| {
            let known: Vec<&str> = rest.split('`').skip(1).step_by(2).collect();
            nearest(key, known)
        })
        .unwrap_or_default();
    format!("{at}{msg}{hint}")
}

/// Read a scenario from TOML text (`path` names it in messages).
pub fn parse(text: &str, path: &Path) -> Result<AnyScenario> {
    let file: File = toml::from_str(text).map_err(|e| Error::Scenario {
        path: path.into(),
        why: toml_error(text, &e),
    })?;
    let named = file.name.is_some();
    let mut s = file.into_scenario().map_err(|e| Error::Scenario {
        path: path.into(),
        why: e.to_string(),
    })?;
    if !named {
        let name = path
            .file_stem()
            .map_or("scenario".into(), |n| n.to_string_lossy().into_owned());
        crate::with_scenario!(&mut s, |sc| sc.name = name);
    }
    Ok(s)
}

/// Read a scenario file.
pub fn load(path: &Path) -> Result<AnyScenario> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Scenario {
        path: path.into(),
        why: format!("cannot read: {e}"),
    })?;
    parse(&text, path)
}

/// A scenario as an editable TOML file.
pub fn to_toml(s: &Scenario<Gear>, description: Option<&str>) -> String {
    let body = toml::to_string_pretty(&File::from_scenario(s, description))
        .expect("a scenario file serializes");
    // `strobe` is written only when set; otherwise a commented line among
    // the top-level keys (before the first table) says it exists.
    let body = match s.strobe {
        Some(_) => body,
        None => {
            let at = body.find("\n[").map_or(body.len(), |i| i + 1);
            format!("{}{STROBE_HINT}{}", &body[..at], &body[at..])
        }
    };
    format!("# gearscan scenario: edit and run with `gearscan scan FILE`.\n{body}")
}

/// The commented `strobe` line of a scenario file that keeps every sample.
const STROBE_HINT: &str = "# strobe = 8  # keep at most 8 strobe samples per case (a periodic case: \
                           its last period); all when left out\n";

/// The built-in scenario presets: (name, description).
pub const PRESETS: [(&str, &str); 8] = [
    (
        "default",
        "paper-light; ω ∈ [0.6, 1] across the coexistence window and the chaotic band, eight loads f_p = 0.141 … 0.211 around 0.171, both directions",
    ),
    (
        "paper",
        "docs/MODEL.md's defaults (f_p = 2), one sweep over ω ∈ [0.01, 1]",
    ),
    (
        "paper-light",
        "paper with f_p = 0.171 (mean load 0.3), one sweep over ω ∈ [0.01, 1]",
    ),
    (
        "fig4a",
        "seed paper Fig. 4(a): relative form, sine STE, f_p = 2, ω ∈ [0.01, 1]",
    ),
    (
        "fig4b",
        "seed paper Fig. 4(b): the same in the absolute form",
    ),
    (
        "fig5",
        "seed paper Fig. 5: loads f_p = 1 and 3, ω ∈ [0.01, 1]",
    ),
    (
        "fig6",
        "seed paper Fig. 6: parabolic STE (a = 10.1, the sine STE's peak-to-peak), absolute form, ω ∈ [0.01, 2]",
    ),
    (
        "fig7",
        "seed paper Fig. 7: bifurcation diagram at f_p = 1 (the strobe table), ω ∈ [0.01, 1]",
    ),
];

/// A built-in scenario by name (see [`PRESETS`]).
pub fn preset(name: &str) -> Result<Scenario<Gear>> {
    let sweep = |omega: &str, line: Option<(&str, &str)>| -> Result<Sweep> {
        Ok(Sweep {
            omega: Range::parse("omega", omega)?,
            line: match line {
                Some((n, r)) => Some(Axis {
                    name: n.into(),
                    range: Range::parse(n, r)?,
                }),
                None => None,
            },
            direction: Direction::Both,
            refine: Some(REFINE_WIDTH),
        })
    };
    let full = "0.01:1:199";
    let (params, s) = match name {
        "default" => (
            "paper-light",
            sweep("0.6:1:401", Some(("f_p", "0.141:0.211:8")))?,
        ),
        "paper" | "fig4a" | "fig4b" => ("paper", sweep(full, None)?),
        "paper-light" => ("paper-light", sweep(full, None)?),
        "fig5" => ("paper", sweep(full, Some(("f_p", "1:3:2")))?),
        "fig6" => ("paper", sweep("0.01:2:399", None)?),
        "fig7" => ("paper", sweep(full, None)?),
        _ => {
            return Err(Error::UnknownPreset {
                name: name.into(),
                known: PRESETS.map(|p| p.0).join(", "),
            });
        }
    };
    let mut sc = Scenario::from_preset(params)?;
    sc.name = name.into();
    sc.sweep = Some(s);
    match name {
        "fig4b" => sc.model.form = crate::models::gear::Form::Absolute,
        "fig6" => {
            sc.model.ste = crate::models::gear::Ste::Parabolic;
            sc.model.form = crate::models::gear::Form::Absolute;
            sc.params.a = 10.1;
        }
        "fig7" => sc.params.f_p = 1.0,
        _ => {}
    }
    Ok(sc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_round_trips_through_toml() {
        for (name, desc) in PRESETS {
            let s = preset(name).unwrap();
            s.validate(false).unwrap();
            let text = to_toml(&s, Some(desc));
            let back = parse(&text, Path::new("x.toml")).unwrap();
            assert_eq!(back, AnyScenario::Gear(s), "{name}:\n{text}");
        }
    }

    #[test]
    fn the_coarse_transient_is_read_and_written() {
        for (text, want) in [
            ("\"auto\"", Coarse::Auto),
            ("\"off\"", Coarse::Off),
            ("1e-6", Coarse::Tol(1e-6)),
            ("\"1e-6\"", Coarse::Tol(1e-6)),
        ] {
            let file = format!("[integration]\ncoarse_transient = {text}\nsettle = 12\n");
            let AnyScenario::Gear(g) = parse(&file, Path::new("s.toml")).unwrap() else {
                panic!("a gear scenario")
            };
            assert_eq!((g.settings.coarse, g.settings.settle), (want, 12), "{text}");
            let back = parse(&to_toml(&g, None), Path::new("x.toml")).unwrap();
            assert_eq!(back, AnyScenario::Gear(g), "{text}");
        }
        let AnyScenario::Gear(g) = parse("", Path::new("s.toml")).unwrap() else {
            panic!("a gear scenario")
        };
        assert_eq!((g.settings.coarse, g.settings.settle), (Coarse::Auto, 30));
    }

    #[test]
    fn strobe_is_read_written_and_hinted() {
        let AnyScenario::Gear(g) = parse("strobe = 4\n", Path::new("s.toml")).unwrap() else {
            panic!("a gear scenario")
        };
        assert_eq!(g.strobe, Some(4));
        let text = to_toml(&g, None);
        assert!(
            text.contains("\nstrobe = 4\n") && !text.contains(STROBE_HINT),
            "{text}"
        );
        assert_eq!(
            parse(&text, Path::new("x.toml")).unwrap(),
            AnyScenario::Gear(g)
        );
        let text = to_toml(&preset("default").unwrap(), None);
        let hint = text.find(STROBE_HINT).expect("the hint");
        assert!(
            hint < text.find("\n[").unwrap(),
            "among the top-level keys:\n{text}"
        );
        // Uncommented, it is a top-level key of the file.
        let on = text.replace("# strobe = 8  #", "strobe = 8  #");
        let AnyScenario::Gear(g) = parse(&on, Path::new("x.toml")).unwrap() else {
            panic!("a gear scenario")
        };
        assert_eq!(g.strobe, Some(8));
    }

    #[test]
    fn unknown_keys_name_the_nearest() {
        let e = parse("[integration]\nrtoll = 1e-6\n", Path::new("s.toml")).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("did you mean `rtol`"), "{m}");
        assert!(!m.contains('\n'), "{m}");
        let e = parse("[sweep]\nomega = \"0.1:0.5:0\"\n", Path::new("s.toml")).unwrap_err();
        assert!(e.to_string().contains("at least one point"), "{e}");
        assert!(parse("[set]\nk_b1 = 1\n", Path::new("s.toml")).is_err());
        assert!(parse("form = 3\n", Path::new("s.toml")).is_err());
    }

    #[test]
    fn range_tables_take_exactly_their_keys() {
        let ok = parse(
            "[sweep]\nomega = { start = 0.5, stop = 1, count = 3 }\n",
            Path::new("s.toml"),
        )
        .unwrap();
        let AnyScenario::Gear(g) = ok else {
            panic!("a gear scenario")
        };
        let r = g.sweep.unwrap().omega;
        assert_eq!((r.start, r.stop, r.count), (0.5, 1.0, 3));
        for (text, says) in [
            (
                "{ start = 0.5, stop = 1, count = 3, step = 1 }",
                "unknown key `step`",
            ),
            ("{ lo = 0.5, hi = 1, count = 3 }", "unknown key `hi`"),
            ("{ start = 0.5, stop = 1 }", "missing key `count`"),
            ("{ start = 0.5, stop = 1, count = 2.5 }", "whole number"),
        ] {
            let e = parse(&format!("[sweep]\nomega = {text}\n"), Path::new("s.toml"))
                .unwrap_err()
                .to_string();
            assert!(e.contains(says) && !e.contains('\n'), "{text}: {e}");
        }
    }
}
