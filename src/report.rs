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

use gearscan::sweep::{JumpRow, SweepResult, WindowRow};

fn side(s: &gearscan::sweep::Side) -> String {
    format!("{:>9.4} {:>3} {:<12} {}", s.x_rms, s.period, s.regime, s.class)
}

fn line_label(param: &str, v: f64) -> String {
    if v.is_nan() { "-".into() } else { format!("{param}={v}") }
}

/// The jumps as a readable table.
pub fn jumps_table(param: &str, jumps: &[JumpRow]) {
    println!(
        "{:<4} {:<5} {:<12} {:>9} {:>9} {:>10}  {:<18} {:<34} after",
        "line", "dir", "", "ω before", "ω after", "ω jump", "changed", "before (x_rms period regime class)"
    );
    for j in jumps {
        println!(
            "{:<4} {:<5} {:<12} {:>9.4} {:>9.4} {:>10.5}  {:<18} {:<34} {}",
            j.line,
            j.direction,
            line_label(param, j.line_value),
            j.omega_before,
            j.omega_after,
            j.omega_jump,
            j.changed,
            side(&j.before),
            side(&j.after)
        );
    }
}

/// The coexistence windows as a readable table.
pub fn windows_table(param: &str, windows: &[WindowRow]) {
    println!(
        "{:<4} {:<12} {:>8} {:>8} {:>6}  {:<34} down (at the window's middle)",
        "line", "", "ω lo", "ω hi", "points", "up (x_rms period regime class)"
    );
    for w in windows {
        println!(
            "{:<4} {:<12} {:>8.4} {:>8.4} {:>6}  {:<34} {}",
            w.line,
            line_label(param, w.line_value),
            w.omega_lo,
            w.omega_hi,
            w.points,
            side(&w.up),
            side(&w.down)
        );
    }
}

/// Print a sweep's jumps and windows.
pub fn sweep(s: &Scenario, r: &SweepResult<Params>, summary: &Summary, out: Option<&Path>) {
    let param = s
        .sweep
        .as_ref()
        .and_then(|sw| sw.line.as_ref())
        .map_or("", |a| a.name.as_str());
    println!("jumps ({}):", r.jumps.len());
    jumps_table(param, &r.jumps);
    println!("\ncoexistence windows ({}):", r.windows.len());
    windows_table(param, &r.windows);
    println!(
        "\n{} cases (+{} to refine jumps) in {:.2} s ({:.0} cases/s)",
        summary.cases,
        r.refine_cases,
        summary.elapsed.as_secs_f64(),
        (summary.cases + r.refine_cases) as f64 / summary.elapsed.as_secs_f64().max(1e-9)
    );
    if let Some(dir) = out {
        println!("tables in {}", dir.display());
    }
}

/// The scan's jump and window counts.
pub fn scan(r: &SweepResult<Params>, _summary: &Summary) {
    println!(
        "jumps: {} ({} up, {} down)   coexistence windows: {}   refinement cases: {}",
        r.jumps.len(),
        r.jumps.iter().filter(|j| j.direction == "up").count(),
        r.jumps.iter().filter(|j| j.direction == "down").count(),
        r.windows.len(),
        r.refine_cases
    );
}

/// List the presets, or print one as TOML.
pub fn presets(name: Option<&str>) -> anyhow::Result<()> {
    use gearscan::scenario_file::{PRESETS, preset, to_toml};
    match name {
        None => {
            for (n, d) in PRESETS {
                println!("{n:<12} {d}");
            }
            println!("\n`gearscan presets NAME > my.toml` writes one to edit; run it with `gearscan scan my.toml`.");
        }
        Some(n) => {
            let s = preset(n)?;
            let d = PRESETS.iter().find(|p| p.0 == n).map(|p| p.1);
            print!("{}", to_toml(&s, d));
        }
    }
    Ok(())
}
