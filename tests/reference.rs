//! Every point of `tests/data/points.json` (an independent hybrid DOPRI5 at
//! 1e-11) within the tolerances the file states, each started on its
//! attractor at (x0, v0) with no transient and the default DP5 at 1e-8.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use gearscan::engine::batch::{Periods, Settings};
use gearscan::lanes::Wide;
use gearscan::models::gear::{Form, Params, Ste};
use serde_json::Value;

use crate::common::{Record, run, single};

/// One point of the file.
struct Point {
    id: String,
    form: Form,
    ste: Ste,
    params: Params,
    start: (f64, f64),
    record_periods: u32,
    obs: Value,
}

/// The file's text with its bare `NaN` tokens (outside strings) made `null`.
fn json_text() -> String {
    let raw = include_str!("data/points.json");
    let mut out = String::with_capacity(raw.len());
    let (mut in_str, mut escaped) = (false, false);
    let mut rest = raw;
    while let Some(c) = rest.chars().next() {
        if !in_str && rest.starts_with("NaN") {
            out.push_str("null");
            rest = &rest[3..];
            continue;
        }
        if in_str {
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_str = false;
            }
        } else if c == '"' {
            in_str = true;
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}

fn points() -> Vec<Point> {
    let doc: Value = serde_json::from_str(&json_text()).expect("points.json parses");
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k} is a number"));
    doc["points"]
        .as_array()
        .expect("a list of points")
        .iter()
        .map(|p| {
            let mut params = Params::paper();
            for (k, v) in p["params"].as_object().expect("params") {
                params
                    .set(k, v.as_f64().expect("a number"))
                    .expect("a known parameter");
            }
            Point {
                id: p["id"].as_str().expect("id").to_string(),
                form: p["form"].as_str().expect("form").parse().expect("a form"),
                ste: p["ste"].as_str().expect("ste").parse().expect("an STE"),
                params,
                start: (f(p, "x0"), f(p, "v0")),
                record_periods: p["record_periods"].as_u64().expect("record_periods") as u32,
                obs: p["observables"].clone(),
            }
        })
        .collect()
}

/// Run all points: one batch of chains per (form, STE, record periods),
/// since the model is per form/STE and the record length per run.
fn run_points(pts: &[Point]) -> Vec<Record> {
    let mut groups: BTreeMap<(String, String, u32), Vec<usize>> = BTreeMap::new();
    for (i, p) in pts.iter().enumerate() {
        let key = (p.form.to_string(), p.ste.to_string(), p.record_periods);
        groups.entry(key).or_default().push(i);
    }
    let mut out: Vec<Option<Record>> = vec![None; pts.len()];
    for ((_, _, n_s), idx) in groups {
        let s = Settings {
            transient: Periods::Fixed(0),
            record: Periods::Fixed(n_s),
            ..Settings::default()
        };
        let chains: Vec<_> = idx
            .iter()
            .map(|&i| single(i as u64, pts[i].params.clone(), Some(pts[i].start)))
            .collect();
        let (form, ste) = (pts[idx[0]].form, pts[idx[0]].ste);
        for r in run::<Wide>(form, ste, &s, &chains, 0) {
            let i = r.chain as usize;
            out[i] = Some(r);
        }
    }
    out.into_iter()
        .map(|r| r.expect("one record per point"))
        .collect()
}

/// A table of failed checks: (point, quantity, got, want, allowed).
#[derive(Default)]
struct Checks {
    rows: Vec<(String, String, String, String, String)>,
    total: usize,
    /// Every numeric check's (|Δ| / allowed, point, quantity).
    margins: Vec<(f64, String, String)>,
}

impl Checks {
    fn num(&mut self, id: &str, what: &str, got: f64, want: f64, tol: f64, tol_text: &str) {
        self.total += 1;
        if tol > 0.0 {
            let ratio = (got - want).abs() / tol;
            self.margins.push((ratio, id.into(), what.into()));
        }
        // Written so that a NaN fails.
        let within = (got - want).abs() <= tol;
        if !within {
            self.rows.push((
                id.into(),
                what.into(),
                format!("{got:.10e}"),
                format!("{want:.10e}"),
                format!("{tol_text} (|Δ| = {:.2e})", (got - want).abs()),
            ));
        }
    }

    fn exact(&mut self, id: &str, what: &str, got: &str, want: &str) {
        self.total += 1;
        if got != want {
            self.rows.push((
                id.into(),
                what.into(),
                got.into(),
                want.into(),
                "exact".into(),
            ));
        }
    }

    fn report(&self) -> String {
        let mut m = self.margins.clone();
        m.sort_by(|a, b| b.0.total_cmp(&a.0));
        let closest: Vec<String> = m
            .iter()
            .take(4)
            .map(|(r, id, what)| format!("{id} {what} {r:.2}"))
            .collect();
        let mut t = format!(
            "{} of {} checks failed; closest to their limits (|Δ| / allowed): {}\n{:<5} {:<22} {:>18} {:>18}  allowed\n",
            self.rows.len(),
            self.total,
            closest.join(", "),
            "point",
            "quantity",
            "gearscan",
            "reference"
        );
        for (id, what, got, want, tol) in &self.rows {
            writeln!(t, "{id:<5} {what:<22} {got:>18} {want:>18}  {tol}").unwrap();
        }
        t
    }
}

/// The larger of the two exponents (the file's `lyap_max`).
fn lyap_max(a: f64, b: f64) -> f64 {
    a.max(b)
}

fn check_point(c: &mut Checks, p: &Point, r: &Record) {
    let id = p.id.as_str();
    let o = &p.obs;
    let want = |k: &str| o[k].as_f64().unwrap_or(f64::NAN);
    let want_str = |k: &str| o[k].as_str().unwrap_or("?").to_string();
    if o["status"].as_str() == Some("diverged") {
        c.exact(id, "status", r.status.as_str(), "diverged");
        c.exact(id, "regime", r.regime.as_str(), &want_str("regime"));
        c.exact(id, "class", r.class.as_str(), &want_str("class"));
        return;
    }
    c.exact(id, "status", r.status.as_str(), "ok");
    c.exact(id, "regime", r.regime.as_str(), &want_str("regime"));
    c.exact(id, "class", r.class.as_str(), &want_str("class"));
    c.exact(
        id,
        "period",
        &r.period.to_string(),
        &o["period"].to_string(),
    );
    let sum = r.lyap_sum_residual;
    c.num(id, "lyap_sum_residual", sum, 0.0, 1e-6, "abs 1e-6");
    let (lm, lm_ref) = (
        lyap_max(r.lyap_1, r.lyap_2),
        lyap_max(want("lyap_1"), want("lyap_2")),
    );
    if want_str("class") == "chaotic" {
        // Finite-record statistics of a chaotic attractor (1000 periods).
        let rel = |c: &mut Checks, k: &str, got: f64, f: f64| {
            c.num(id, k, got, want(k), f * want(k).abs(), &format!("rel {f}"))
        };
        rel(c, "x_rms", r.x_rms, 0.03);
        rel(c, "x_std", r.x_std, 0.03);
        c.num(id, "x_mean", r.x_mean, want("x_mean"), 0.05, "abs 0.05");
        let span = want("x_max") - want("x_min");
        c.num(
            id,
            "x_min",
            r.x_min,
            want("x_min"),
            0.1 * span,
            "abs 0.1 span",
        );
        c.num(
            id,
            "x_max",
            r.x_max,
            want("x_max"),
            0.1 * span,
            "abs 0.1 span",
        );
        c.num(id, "lyap_max > 0", lm.min(0.0), 0.0, 0.0, "positive");
        rel(c, "lyap_1", lm, 0.25);
        return;
    }
    let rel = |c: &mut Checks, k: &str, got: f64, f: f64| {
        c.num(
            id,
            k,
            got,
            want(k),
            f * want(k).abs(),
            &format!("rel {f:e}"),
        )
    };
    rel(c, "x_mean", r.x_mean, 1e-5);
    rel(c, "x_rms", r.x_rms, 1e-5);
    if want("x_std") < 0.01 {
        c.num(id, "x_std", r.x_std, want("x_std"), 1e-6, "abs 1e-6");
    } else {
        rel(c, "x_std", r.x_std, 1e-4);
    }
    c.num(id, "x_min", r.x_min, want("x_min"), 1e-4, "abs 1e-4");
    c.num(id, "x_max", r.x_max, want("x_max"), 1e-4, "abs 1e-4");
    // A count per period over whole periods of the orbit: exact up to the
    // rounding of one division.
    let ipp = want("impacts_per_period");
    c.num(
        id,
        "impacts_per_period",
        r.impacts_per_period,
        ipp,
        1e-12,
        "exact",
    );
    c.num(id, "lyap_max", lm, lm_ref, 2e-3, "abs 2e-3");
}

#[test]
fn points_match_the_independent_implementation() {
    let pts = points();
    assert!(pts.len() >= 10, "the file holds the reference points");
    let recs = run_points(&pts);
    let mut c = Checks::default();
    for (p, r) in pts.iter().zip(&recs) {
        assert_eq!(r.params, p.params);
        check_point(&mut c, p, r);
    }
    // GEARSCAN_SHOW=1 prints the table of a passing run too.
    if !c.rows.is_empty() || std::env::var_os("GEARSCAN_SHOW").is_some() {
        let mut t = c.report();
        writeln!(t, "\nall points (gearscan):").unwrap();
        writeln!(
            t,
            "{:<5} {:>8} {:>14} {:>14} {:>14} {:>10} {:>10} {:>3} {:>5} {:>10} {:>9}  status/regime/class",
            "point", "omega", "x_mean", "x_rms", "x_std", "x_min", "x_max", "n", "ipp", "lyap_1", "resid"
        )
        .unwrap();
        for (p, r) in pts.iter().zip(&recs) {
            writeln!(
                t,
                "{:<5} {:>8} {:>14.8} {:>14.8} {:>14.8} {:>10.5} {:>10.5} {:>3} {:>5.3} {:>10.6} {:>9.1e}  {}/{}/{}",
                p.id,
                p.params.omega,
                r.x_mean,
                r.x_rms,
                r.x_std,
                r.x_min,
                r.x_max,
                r.period,
                r.impacts_per_period,
                r.lyap_1,
                r.lyap_sum_residual,
                r.status,
                r.regime,
                r.class
            )
            .unwrap();
        }
        assert!(c.rows.is_empty(), "{t}");
        eprintln!("{t}");
    }
}
