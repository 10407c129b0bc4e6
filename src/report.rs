//! What the commands print: readable summaries and JSON.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use gearscan::job::Summary;
use gearscan::model::Params;
use gearscan::record::CaseRecord;
use gearscan::scenario::Scenario;

/// A fresh output directory name: `gearscan-out/<what>-<UTC time>`.
pub fn default_out(what: &str) -> PathBuf {
    let secs = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    PathBuf::from("gearscan-out").join(format!(
        "{what}-{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    ))
}

/// Print one case: a summary, or with `json` one JSON object.
pub fn point(s: &Scenario, r: &CaseRecord<Params>, json: bool) -> anyhow::Result<()> {
    let p = &r.params;
    if json {
        let mut o = serde_json::json!({
            "omega": p.omega, "f_p": p.f_p, "a": p.a,
            "form": s.form.to_string(), "ste": s.ste.to_string(),
            "x_mean": r.x_mean, "x_rms": r.x_rms, "x_std": r.x_std,
            "x_min": r.x_min, "x_max": r.x_max,
            "regime": r.regime.as_str(), "impacts_per_period": r.impacts_per_period,
            "period": r.period, "lyap_1": r.lyap_1, "lyap_2": r.lyap_2,
            "lyap_sum_residual": r.lyap_sum_residual,
            "class": r.class.as_str(), "status": r.status.as_str(),
            "steps": r.steps, "rejected": r.rejected,
            "transient": r.transient, "record": r.record,
            "x_end": r.x_end, "v_end": r.v_end,
            "strobe": r.strobe,
        });
        let params = o.as_object_mut().expect("an object");
        for name in Params::names(p.harmonics()) {
            params.entry(name.clone()).or_insert(p.get(&name)?.into());
        }
        println!("{}", serde_json::to_string(&o)?);
        return Ok(());
    }
    println!(
        "ω = {}  f_p = {}  a = {}  ({} form, {} STE, preset {})",
        p.omega, p.f_p, p.a, s.form, s.ste, s.preset
    );
    println!("status   {}   class {}   period {}", r.status, r.class, r.period);
    println!("regime   {}   impacts/period {:.4}", r.regime, r.impacts_per_period);
    println!(
        "x        mean {:.8}  rms {:.8}  std {:.8}",
        r.x_mean, r.x_rms, r.x_std
    );
    println!("         min {:.8}  max {:.8}", r.x_min, r.x_max);
    println!(
        "lyapunov λ₁ {:.6}  λ₂ {:.6}  sum residual {:.1e}",
        r.lyap_1, r.lyap_2, r.lyap_sum_residual
    );
    println!(
        "periods  {} transient + {} recorded   steps {} (+{} rejected)",
        r.transient, r.record, r.steps, r.rejected
    );
    Ok(())
}

fn counts(m: &std::collections::BTreeMap<&'static str, usize>) -> String {
    m.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", ")
}

/// Print the summary of a grid or scan.
pub fn summary(what: &str, s: &Summary, out: &Path) {
    println!(
        "{what}: {} cases in {:.2} s ({:.0} cases/s), {} steps (+{} rejected)",
        s.cases,
        s.elapsed.as_secs_f64(),
        s.rate(),
        s.steps,
        s.rejected
    );
    println!("status:  {}", counts(&s.by_status));
    println!("class:   {}", counts(&s.by_class));
    println!("regime:  {}", counts(&s.by_regime));
    println!("tables in {}:", out.display());
    for f in &s.files {
        println!("  {}", f.display());
    }
}
