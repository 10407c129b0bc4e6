//! What the commands print: readable summaries and JSON.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use gearscan::engine::record::CaseRecord;
use gearscan::error::{escape_controls, exact};
use gearscan::jobs::Summary;
use gearscan::models::{Model, Named};
use gearscan::plan::scenario::Scenario;

/// A fresh output directory name: `gearscan-out/<what>-<UTC time>`.
pub fn default_out(what: &str) -> PathBuf {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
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

/// Print one case: a summary, or with `json` one JSON object (the
/// model's identifying labels, every parameter by name, the statistics).
pub fn point<M: Model>(
    s: &Scenario<M>,
    r: &CaseRecord<M::Params>,
    json: bool,
) -> anyhow::Result<()> {
    let p = &r.params;
    if json {
        let mut o = serde_json::Map::new();
        for name in M::headline() {
            o.insert(name.to_string(), p.get(name)?.into());
        }
        for (k, v) in M::labels(&s.model) {
            o.insert(k.into(), v.into());
        }
        let stats = serde_json::json!({
            "x_mean": r.x_mean, "x_rms": r.x_rms, "x_std": r.x_std,
            "x_min": r.x_min, "x_max": r.x_max,
            "regime": r.regime.as_str(), "impacts_per_period": r.impacts_per_period,
            "period": r.period, "lyap_1": r.lyap_1, "lyap_2": r.lyap_2,
            "lyap_sum_residual": r.lyap_sum_residual,
            "class": r.class.as_str(), "status": r.status.as_str(),
            "reason": r.reason.map(|w| w.as_str()),
            "steps": r.steps, "rejected": r.rejected,
            "retaken": r.retaken, "evals": r.evals,
            "transient": r.transient, "record": r.record,
            "x_end": r.x_end, "v_end": r.v_end,
            "strobe": r.strobe,
        });
        o.extend(stats.as_object().expect("an object").clone());
        for name in <M::Params as Named>::names(p.harmonics()) {
            if !o.contains_key(&name) {
                o.insert(name.clone(), p.get(&name)?.into());
            }
        }
        println!("{}", serde_json::Value::Object(o));
        return Ok(());
    }
    let shown: Vec<String> = M::headline()
        .iter()
        .map(|n| format!("{n} = {}", exact(p.get(n).unwrap_or(f64::NAN))))
        .collect();
    let labels: Vec<String> = M::labels(&s.model)
        .into_iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect();
    println!(
        "{}  ({}, preset {})",
        shown.join("  "),
        labels.join(", "),
        s.preset
    );
    record_lines(r);
    Ok(())
}

/// The steady-state lines of a point's summary, for any model.
fn record_lines<P>(r: &CaseRecord<P>) {
    println!(
        "status   {}   class {}{}   period {}",
        r.status,
        r.class,
        r.reason.map_or(String::new(), |w| format!(" ({w})")),
        r.period
    );
    println!(
        "regime   {}   impacts/period {:.4}",
        r.regime, r.impacts_per_period
    );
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
        "periods  {} transient + {} recorded   steps {} (+{} rejected, +{} retaken)   {} evaluations",
        r.transient, r.record, r.steps, r.rejected, r.retaken, r.evals
    );
}

fn counts(m: &std::collections::BTreeMap<&'static str, usize>) -> String {
    m.iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Print the summary of a grid or scan.
pub fn summary(what: &str, s: &Summary, out: &Path) {
    println!(
        "{what}: {} cases{} in {:.2} s ({:.0} cases/s), {} steps (+{} rejected)",
        s.cases,
        starts_note(s),
        s.elapsed.as_secs_f64(),
        s.rate(),
        s.steps,
        s.rejected
    );
    println!("status:  {}", counts(&s.by_status));
    println!("class:   {}", counts(&s.by_class));
    println!("regime:  {}", counts(&s.by_regime));
    let mut tables: Vec<String> = s
        .files
        .iter()
        .filter_map(|f| {
            f.parent()?
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
        })
        .collect();
    tables.sort();
    tables.dedup();
    println!(
        "tables in {}: {} ({} files written)",
        out.display(),
        tables.join(", "),
        s.files.len()
    );
}

use gearscan::analysis::sweep::{JumpRow, WindowRow};

fn side(s: &gearscan::analysis::sweep::Side) -> String {
    format!(
        "{:>9.4} {:>3} {:<12} {}",
        s.x_rms, s.period, s.regime, s.class
    )
}

fn line_label(param: &str, v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else {
        format!("{param}={v}")
    }
}

/// The jumps as a readable table.
pub fn jumps_table(param: &str, jumps: &[JumpRow]) {
    println!(
        "{:<4} {:<5} {:<12} {:>9} {:>9} {:>10}  {:<18} {:<34} after",
        "line",
        "dir",
        "",
        "ω before",
        "ω after",
        "ω jump",
        "changed",
        "before (x_rms period regime class)"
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

/// " (+N from starts)" when the run had starts.
fn starts_note(s: &Summary) -> String {
    if s.starts > 0 {
        format!(" (+{} from starts)", s.starts)
    } else {
        String::new()
    }
}

/// The number of confirmed windows, and the unconfirmed ones beside it:
/// "3" or "3 (+2 unconfirmed)".
pub fn window_count(windows: &[WindowRow]) -> String {
    let yes = windows.iter().filter(|w| w.confirmed).count();
    match windows.len() - yes {
        0 => yes.to_string(),
        no => format!("{yes} (+{no} unconfirmed)"),
    }
}

/// The coexistence windows as a readable table.
pub fn windows_table(param: &str, windows: &[WindowRow]) {
    println!(
        "{:<4} {:<12} {:<6} {:>8} {:>8} {:>6} {:<9}  {:<34} down / other (at the window's middle)",
        "line",
        "",
        "from",
        "ω lo",
        "ω hi",
        "points",
        "confirmed",
        "up / first (x_rms period regime class)"
    );
    for w in windows {
        println!(
            "{:<4} {:<12} {:<6} {:>8.4} {:>8.4} {:>6} {:<9}  {:<34} {}",
            w.line,
            line_label(param, w.line_value),
            w.source,
            w.omega_lo,
            w.omega_hi,
            w.points,
            if w.confirmed { "yes" } else { "no" },
            side(&w.up),
            side(&w.down)
        );
    }
}

/// Print a sweep's jumps and windows.
pub fn sweep(
    param: &str,
    jumps: &[JumpRow],
    windows: &[WindowRow],
    summary: &Summary,
    refine_cases: usize,
    out: Option<&Path>,
) {
    println!("jumps ({}):", jumps.len());
    jumps_table(param, jumps);
    println!("\ncoexistence windows ({}):", window_count(windows));
    windows_table(param, windows);
    println!(
        "\n{} cases{} (+{} to refine jumps) in {:.2} s ({:.0} cases/s)",
        summary.cases,
        starts_note(summary),
        refine_cases,
        summary.elapsed.as_secs_f64(),
        (summary.cases + summary.starts + refine_cases) as f64
            / summary.elapsed.as_secs_f64().max(1e-9)
    );
    if let Some(dir) = out {
        println!("tables in {}", dir.display());
    }
}

/// The name of a sweep scenario's line parameter ("" for one line).
pub fn line_param<M: Model>(s: &Scenario<M>) -> &str {
    s.sweep
        .as_ref()
        .and_then(|sw| sw.line.as_ref())
        .map_or("", |a| a.name.as_str())
}

/// The command that resumes a run into `out`, quoted for a POSIX shell so
/// that it pastes back as it was typed (`--out "my out"`).
pub fn resume_command(out: &Path, (i, n): (usize, usize)) -> String {
    let args: Vec<String> = std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    let mut cmd: Vec<String> = args.iter().filter(|a| *a != "--resume").cloned().collect();
    if !args.iter().any(|a| a == "--out" || a.starts_with("--out=")) {
        cmd.push("--out".into());
        cmd.push(out.display().to_string());
    }
    if n > 1 && !args.iter().any(|a| a.starts_with("--shard")) {
        cmd.push("--shard".into());
        cmd.push(format!("{i}/{n}"));
    }
    cmd.push("--resume".into());
    cmd.iter()
        .map(|a| shell_quote(a))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `arg` as one word of a POSIX shell: as it is when it holds only
/// characters no shell treats specially, else in single quotes (a `'` as
/// `'\''`); with control characters, as bash's `$'…'` with escapes, so the
/// word stays on one line.
pub fn shell_quote(arg: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "_-+=/.,:@%".contains(c);
    if !arg.is_empty() && arg.chars().all(plain) {
        return arg.to_string();
    }
    if arg.chars().any(char::is_control) {
        let mut s = String::from("$'");
        for c in arg.chars() {
            match c {
                '\\' => s.push_str("\\\\"),
                '\'' => s.push_str("\\'"),
                '\n' => s.push_str("\\n"),
                '\t' => s.push_str("\\t"),
                '\r' => s.push_str("\\r"),
                c if c.is_control() => {
                    let mut buf = [0u8; 4];
                    for b in c.encode_utf8(&mut buf).bytes() {
                        s.push_str(&format!("\\x{b:02x}"));
                    }
                }
                c => s.push(c),
            }
        }
        s.push('\'');
        return s;
    }
    format!("'{}'", arg.replace('\'', "'\\''"))
}

/// Print what a run into a directory did.
pub fn outcome<M: Model>(
    what: &str,
    s: &Scenario<M>,
    o: &gearscan::jobs::scan::RunReport,
    out: &Path,
    shard: (usize, usize),
) {
    for r in &o.redone {
        println!("redone, found damaged: {}", escape_controls(r));
    }
    if o.interrupted {
        println!(
            "chunks: {} written now, {} of {} finished",
            o.chunks_written, o.chunks_finished, o.chunks_total
        );
        return;
    }
    if what == "sweep" {
        sweep(
            line_param(s),
            &o.jumps,
            &o.windows,
            &o.summary,
            o.refine_cases,
            Some(out),
        );
        return;
    }
    if s.sweep.is_some() {
        println!(
            "jumps: {} ({} up, {} down)   coexistence windows: {}   refinement cases: {}",
            o.jumps.len(),
            o.jumps.iter().filter(|j| j.direction == "up").count(),
            o.jumps.iter().filter(|j| j.direction == "down").count(),
            window_count(&o.windows),
            o.refine_cases
        );
    }
    summary(what, &o.summary, out);
    let shard_note = if shard.1 > 1 {
        format!(" (this was shard {}/{})", shard.0, shard.1)
    } else {
        String::new()
    };
    println!(
        "chunks: {} written now, {} of {} finished{shard_note}",
        o.chunks_written, o.chunks_finished, o.chunks_total
    );
    match &o.compacted {
        Some(gearscan::jobs::scan::Compaction::Done(r, t)) => compaction(r, *t),
        Some(gearscan::jobs::scan::Compaction::Left(why)) => {
            println!("compaction left to the last shard to finish ({why})")
        }
        None => {}
    }
}

/// What a compaction did, in two lines (or one when there was nothing to
/// merge).
pub fn compaction(r: &gearscan::io::compact::Report, t: std::time::Duration) {
    for s in &r.settled {
        println!("settled: {s}");
    }
    if r.groups == 0 {
        println!(
            "compaction: nothing to merge ({} finished chunks stay in their own files)",
            r.loose
        );
        return;
    }
    let mb = |b: u64| b as f64 / 1e6;
    println!(
        "compaction: {} chunks merged into {} file{} per table (at least {} cases each) in {:.1} s; {} files ({:.1} MB) became {} ({:.1} MB){}",
        r.chunks,
        r.groups,
        if r.groups == 1 { "" } else { "s" },
        r.min_cases,
        t.as_secs_f64(),
        r.files_before,
        mb(r.bytes_before),
        r.files_after,
        mb(r.bytes_after),
        if r.loose > 0 {
            format!("; {} finished chunks stay in their own files", r.loose)
        } else {
            String::new()
        }
    );
}

/// `gearscan status DIR`; a directory with damaged manifests is reported
/// and is an error (exit code 2).
pub fn status(dir: &Path, verify: bool) -> anyhow::Result<()> {
    let mut st = gearscan::io::manifest::status(dir)?;
    if verify {
        // Every finished chunk's files against its manifest's sums (merged
        // chunks against their group's, below).
        let bad: Vec<(usize, String)> = st
            .finished
            .iter()
            .filter(|&&c| st.compacted.group_of(c).is_none())
            .filter_map(|&c| {
                gearscan::io::manifest::chunk_damage(dir, &st.manifests, c).map(|why| (c, why))
            })
            .collect();
        for (c, why) in bad {
            st.finished.remove(&c);
            st.damage.push(format!("chunk {c}: {why}"));
        }
    }
    // An interrupted compaction is named on every status; damaged merged
    // files are found with --verify.
    let unsettled = gearscan::io::manifest::unsettled(dir, &st.compacted, verify);
    for chunks in unsettled.iter().filter_map(|u| u.damaged.clone()) {
        for c in chunks {
            st.finished.remove(&c);
        }
    }
    let settle_note = !unsettled.is_empty();
    st.damage.extend(unsettled.into_iter().map(|u| u.why));
    let total = st.info.chunks;
    println!(
        "scan `{}` (fingerprint {}), {} cases in {} chunks",
        escape_controls(st.info.name()),
        st.info.fingerprint,
        st.info.cases,
        total
    );
    for m in &st.manifests {
        let mine = gearscan::jobs::scan::shard_chunk_count(total, (m.shard, m.shards));
        println!(
            "  shard {}/{}: {} of {} chunks finished",
            m.shard,
            m.shards,
            m.finished.len(),
            mine
        );
    }
    if !st.compacted.groups.is_empty() {
        println!(
            "  merged: {} chunks in {} file{} per table (chunk-AAAAAA-BBBBBB.parquet)",
            st.compacted.chunks().count(),
            st.compacted.groups.len(),
            if st.compacted.groups.len() == 1 {
                ""
            } else {
                "s"
            }
        );
    }
    for d in &st.damage {
        println!("  damaged: {d}");
    }
    let pct = 100.0 * st.finished.len() as f64 / total.max(1) as f64;
    println!(
        "finished: {} of {} chunks ({pct:.1}%){}",
        st.finished.len(),
        total,
        if st.finished.len() == total && st.damage.is_empty() {
            ": complete"
        } else {
            ""
        }
    );
    if !st.damage.is_empty() {
        return Err(gearscan::error::Error::OutputDir {
            path: dir.into(),
            why: format!(
                "is damaged: {} problem(s) listed above, not counted; {}",
                st.damage.len(),
                if settle_note {
                    "`gearscan compact` settles an interrupted compaction, `--resume` redoes damaged chunks"
                } else {
                    "`--resume` redoes damaged chunks"
                }
            ),
        }
        .into());
    }
    Ok(())
}

/// `--dry-run`: the plan, and an estimated run time and size on disk from
/// a short calibration ([`gearscan::jobs::estimate_disk`]).
pub fn dry_run<M: Model>(
    s: &Scenario<M>,
    shard: (usize, usize),
    threads: usize,
) -> anyhow::Result<()> {
    // Counted, not built: a grid of 1e12 cases is estimated in no memory.
    let chunks = gearscan::plan::chunk_count(s);
    let mine = gearscan::jobs::scan::shard_chunk_count(chunks, shard);
    let cases = s.cases();
    let my_cases = (cases as f64 * mine as f64 / chunks.max(1) as f64).round() as usize;
    let cal = gearscan::jobs::calibrate(s, threads);
    let (n, secs) = (cal.cases, cal.secs);
    let rate = n as f64 / secs.max(1e-9);
    let disk = gearscan::jobs::estimate_disk(s, &cal.records)?;
    println!(
        "scenario `{}`: {cases} cases in {chunks} chunks",
        escape_controls(&s.name),
    );
    if shard.1 > 1 {
        println!(
            "shard {}/{}: {mine} chunks, about {my_cases} cases",
            shard.0, shard.1
        );
    }
    println!(
        "calibration: {n} cases in {secs:.2} s ({rate:.0} cases/s); estimated run time {} (plus jump refinement)",
        human(my_cases as f64 / rate)
    );
    let kept = match s.strobe {
        Some(k) => format!(" with strobe = {k}"),
        None => String::new(),
    };
    let starts = if s.starts > 0 {
        format!(", starts {:.0}", disk.starts_per_case)
    } else {
        String::new()
    };
    println!(
        "estimated size on disk: {}, {:.0} bytes per case (cases {:.0}, strobe {:.0} for {:.1} rows{kept}{starts}) \
         plus {} per chunk; from the {n} calibration cases' tables encoded in memory",
        human_bytes(disk.bytes(my_cases, mine)),
        disk.per_case(),
        disk.cases_per_case,
        disk.strobe_per_case,
        disk.strobe_rows_per_case,
        human_bytes(disk.per_chunk),
    );
    if let Err(e) = s.check_memory() {
        println!("note: a run would be refused: {e}");
    }
    Ok(())
}

/// Bytes in B, kB, MB, GB, TB (powers of 1000, as `du --si`).
fn human_bytes(bytes: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB"];
    let mut v = bytes;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{v:.0} B")
    } else {
        format!("{v:.1} {}", units[u])
    }
}

fn human(secs: f64) -> String {
    let years = secs / (365.25 * 86_400.0);
    if years >= 1e4 {
        format!("{years:.1e} years")
    } else if years >= 2.0 {
        format!("{years:.0} years")
    } else if secs >= 172_800.0 {
        format!("{:.1} days", secs / 86_400.0)
    } else if secs < 120.0 {
        format!("{secs:.0} s")
    } else if secs < 7200.0 {
        format!("{:.0} min", secs / 60.0)
    } else {
        format!("{:.1} h", secs / 3600.0)
    }
}

/// List the presets, or print one as TOML.
pub fn presets(name: Option<&str>) -> anyhow::Result<()> {
    use gearscan::io::scenario_file::{PRESETS, preset, to_toml};
    match name {
        None => {
            for (n, d) in PRESETS {
                println!("{n:<12} {d}");
            }
            println!(
                "\n`gearscan presets NAME > my.toml` writes one to edit; run it with `gearscan scan my.toml`."
            );
        }
        Some(n) => {
            let s = preset(n)?;
            let d = PRESETS.iter().find(|p| p.0 == n).map(|p| p.1);
            print!("{}", to_toml(&s, d));
        }
    }
    Ok(())
}

/// The line `gearscan basin` prints before it starts.
pub fn basin_start(spec: &gearscan::jobs::basin::Spec, out: &Path) {
    let (nx, nv) = spec.counts();
    let omega = if spec.omega.count == 1 {
        format!("ω = {}", spec.omega.start)
    } else {
        format!(
            "ω = {}:{}:{}",
            spec.omega.start, spec.omega.stop, spec.omega.count
        )
    };
    let sized = if spec.x0.is_some() && spec.v0.is_some() {
        ""
    } else {
        " (sized to the response)"
    };
    eprintln!(
        "gearscan basin: {omega}, {nx} × {nv} initial conditions{sized} → {}",
        out.display()
    );
}

/// The attractors of a basin run with their basin fractions, and timing.
pub fn basin<P: Named>(r: &gearscan::jobs::basin::BasinResult<P>, out: &Path) {
    let secs = r.elapsed.as_secs_f64().max(1e-9);
    let g = &r.grid;
    println!(
        "basin: {} initial conditions ({} cases with settling rounds and representatives) in {:.2} s \
         ({:.0} initial conditions/s, {:.0} cases/s)",
        r.ics(),
        r.cases(),
        secs,
        r.ics() as f64 / secs,
        r.cases() as f64 / secs
    );
    println!(
        "grid: x0 ∈ [{:.4}, {:.4}] × {}, v0 ∈ [{:.4}, {:.4}] × {}",
        g.x0.start, g.x0.stop, g.x0.count, g.v0.start, g.v0.stop, g.v0.count
    );
    println!(
        "{:>8} {:>5} {:>6} {:<14} {:<13} {:>9} {:>9} {:>9} {:>8}",
        "ω", "label", "period", "class", "regime", "x_rms", "lyap_1", "fraction", "count"
    );
    for b in &r.basins {
        for a in &b.attractors {
            println!(
                "{:>8.4} {:>5} {:>6} {:<14} {:<13} {:>9.4} {:>9.4} {:>9.4} {:>8}",
                b.params.get("omega").unwrap_or(f64::NAN),
                a.label,
                a.period,
                a.record.class.as_str(),
                a.record.regime.as_str(),
                a.record.x_rms,
                a.record.lyap_1,
                b.fraction(a.label),
                a.count
            );
        }
        let u = b.unsettled();
        if u > 0 {
            println!(
                "{:>8.4} {:>5} {:>6} {:<14} {:<13} {:>9} {:>9} {:>9.4} {:>8}",
                b.params.get("omega").unwrap_or(f64::NAN),
                -1,
                "",
                "(not settled)",
                "",
                "",
                "",
                b.fraction(-1),
                u
            );
        }
    }
    println!("tables in {}:", out.display());
    for f in &r.files {
        println!("  {}", f.display());
    }
}

/// Where the period (or class) changes along each sweep of a bifurcation
/// map, then its size and timing.
pub fn bifurcation<P: Named>(
    r: &gearscan::analysis::sweep::SweepResult<P>,
    summary: &Summary,
    files: &[PathBuf],
) {
    use gearscan::analysis::labels::{TOL, period_of};
    println!("period changes along the sweeps:");
    println!(
        "{:<5} {:>9}   {:>9}  {:>8}  class",
        "dir", "ω before", "ω after", "period"
    );
    let mut changes = 0;
    for chain in r.records.chunk_by(|a, b| a.chain == b.chain) {
        for w in chain.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            let (pa, pb) = (period_of(a, TOL), period_of(b, TOL));
            if pa != pb || a.class != b.class || a.status != b.status {
                changes += 1;
                println!(
                    "{:<5} {:>9.4} → {:>9.4}  {:>3} → {:<3} {} → {}",
                    gearscan::plan::lines::direction_of(a.chain),
                    a.params.get("omega").unwrap_or(f64::NAN),
                    b.params.get("omega").unwrap_or(f64::NAN),
                    pa,
                    pb,
                    a.class.as_str(),
                    b.class.as_str()
                );
            }
        }
    }
    if changes == 0 {
        println!("(none)");
    }
    println!(
        "\nbifurcation: {} cases in {:.2} s ({:.0} cases/s); jumps {}, coexistence windows {}",
        summary.cases,
        summary.elapsed.as_secs_f64(),
        summary.rate(),
        r.jumps.len(),
        window_count(&r.windows)
    );
    println!("class:   {}", counts(&summary.by_class));
    println!("tables (the strobe table is the diagram):");
    for f in files {
        println!("  {}", f.display());
    }
}

/// One traced case: its steady state, the window, and the files.
pub fn trace<P: Named>(r: &gearscan::jobs::trace::TraceResult<P>, out: &Path) {
    let c = &r.case;
    let w = &r.window;
    println!(
        "ω = {}  status {}  class {}  period {}  x_rms {:.6}  regime {}",
        c.params.get("omega").unwrap_or(f64::NAN),
        c.status,
        c.class,
        c.period,
        c.x_rms,
        c.regime
    );
    println!(
        "trace: periods {}..{} ({} samples per period), {} rows, {} steps (+{} rejected), {} in {:.3} s",
        w.first,
        w.end,
        w.per_period,
        r.trace.points.len(),
        r.trace.steps,
        r.trace.rejected,
        r.trace.status,
        r.elapsed.as_secs_f64()
    );
    println!("tables in {}:", out.display());
    for f in &r.files {
        println!("  {}", f.display());
    }
}

/// The figures `gearscan plot` wrote.
pub fn plot(p: &gearscan::plot::Plotted) {
    println!(
        "plot: {} figures from tables {} → {}",
        p.figures.len(),
        p.tables.join(", "),
        p.out.display()
    );
    for f in &p.figures {
        let name = f
            .path
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned());
        println!("  {name:<28} {}", f.what);
    }
}

/// What `gearscan continue` prints: one line per branch, one per
/// bifurcation (or one JSON object).
pub fn continued<P: gearscan::models::Named>(
    c: &gearscan::analysis::continuation::Continued<P>,
    param: &str,
    elapsed: std::time::Duration,
    files: &[std::path::PathBuf],
    json: bool,
) -> anyhow::Result<()> {
    let value = |p: &P| p.get(param).unwrap_or(f64::NAN);
    if json {
        let branches: Vec<_> = c
            .branches
            .iter()
            .map(|b| {
                serde_json::json!({
                    "branch": b.branch, "parent": b.parent, "period": b.period,
                    "points": b.points, "ends": b.ends,
                    "stable_points": c.points.iter().filter(|q| q.branch == b.branch && q.stable).count(),
                })
            })
            .collect();
        let bifs: Vec<_> = c
            .bifurcations
            .iter()
            .map(|b| {
                serde_json::json!({
                    "branch": b.branch, "kind": b.kind.as_str(), param: value(&b.params),
                    "period": b.period, "x_rms": b.x_rms, "x_min": b.x_min, "x_max": b.x_max,
                    "mu": [[b.multipliers[0].0, b.multipliers[0].1], [b.multipliers[1].0, b.multipliers[1].1]],
                    "edge": if b.edge.is_finite() { Some(b.edge) } else { None },
                    "child": b.child,
                })
            })
            .collect();
        let o = serde_json::json!({
            "parameter": param, "branches": branches, "bifurcations": bifs,
            "points": c.points.len(), "failed_seeds": c.failed_seeds,
            "seconds": elapsed.as_secs_f64(),
            "files": files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
        });
        println!("{o}");
        return Ok(());
    }
    println!(
        "{} branches, {} points, {} bifurcations in {:.2} s",
        c.branches.len(),
        c.points.len(),
        c.bifurcations.len(),
        elapsed.as_secs_f64()
    );
    for b in &c.branches {
        let pts: Vec<_> = c.points.iter().filter(|q| q.branch == b.branch).collect();
        let (lo, hi) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), q| {
                (l.min(value(&q.params)), h.max(value(&q.params)))
            });
        let stable = pts.iter().filter(|q| q.stable).count();
        let from = b
            .parent
            .map(|p| format!(", from branch {p}"))
            .unwrap_or_default();
        println!(
            "  branch {}: period {}, {} points ({} stable), {param} {:.6} … {:.6}{from}; ends: {}",
            b.branch,
            b.period,
            b.points,
            stable,
            lo,
            hi,
            b.ends.join(", ")
        );
    }
    for b in &c.bifurcations {
        let extra = match b.kind {
            gearscan::analysis::continuation::BifurcationKind::Grazing => {
                format!("  edge {:+}", b.edge)
            }
            gearscan::analysis::continuation::BifurcationKind::PeriodDoubling => b
                .child
                .map(|c| format!("  → branch {c}"))
                .unwrap_or_default(),
            _ => String::new(),
        };
        println!(
            "  {:<15} {param} = {:.8}  period {}  x_rms {:.6}  branch {}{extra}",
            b.kind.as_str(),
            value(&b.params),
            b.period,
            b.x_rms,
            b.branch
        );
    }
    for i in &c.failed_seeds {
        println!("  seed {i}: Newton did not converge");
    }
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}
