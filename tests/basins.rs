//! Basins of attraction, label continuation, traces, and the `basin`,
//! `bifurcation` and `trace` commands.

use std::path::{Path, PathBuf};
use std::process::Command;

use assert_cmd::cargo::cargo_bin_cmd;
use gearscan::analysis::basin::{self, Basin, IcGrid, Options};
use gearscan::engine::batch::{Periods, Settings};
use gearscan::jobs::trace::Window;
use gearscan::models::duffing::{Duffing, DuffingParams};
use gearscan::models::gear::{Form, Gear, Params, Ste};
use gearscan::plan::range::Range;
use gearscan::plan::scenario::Scenario;

/// The hardening Duffing oscillator with a hysteresis window
/// ω ∈ (1.171, 1.263) by harmonic balance.
fn duffing(omega: f64) -> DuffingParams {
    DuffingParams {
        omega,
        delta: 0.1,
        alpha: 1.0,
        beta: 0.05,
        gamma: 0.5,
    }
}

fn grid(lo: f64, hi: f64, n: usize) -> IcGrid {
    let r = Range {
        start: lo,
        stop: hi,
        count: n,
    };
    IcGrid { x0: r, v0: r }
}

/// The attractors of a basin by descending x_rms, as (x_rms, fraction).
fn by_size<P>(b: &Basin<P>) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = b
        .attractors
        .iter()
        .map(|a| (a.record.x_rms, b.fraction(a.label)))
        .collect();
    v.sort_by(|a, b| b.0.total_cmp(&a.0));
    v
}

#[test]
fn duffing_window_has_two_attractors_with_stable_fractions() {
    let opts = Options::new(&Settings::default());
    let p = duffing(1.22);
    let fractions: Vec<Vec<(f64, f64)>> = [20, 40]
        .iter()
        .map(|&n| {
            let b = basin::basin(&Duffing, &opts, &p, &grid(-5.0, 5.0, n).points(), 0);
            assert_eq!(b.attractors.len(), 2, "{n}×{n}: {:?}", by_size(&b));
            assert_eq!(b.unsettled(), 0, "{n}×{n}");
            for a in &b.attractors {
                assert_eq!(a.period, 1, "{n}×{n}: label {}", a.label);
                assert_eq!(a.record.period, 1);
                assert!(a.record.lyap_1 < 0.0);
            }
            let labels: Vec<i64> = b.outcomes.iter().map(|o| o.label).collect();
            assert!(labels.iter().all(|&l| l == 1 || l == 2));
            // Labels are numbered by first appearance in start order.
            assert_eq!(labels[0], 1);
            by_size(&b)
        })
        .collect();
    let (coarse, fine) = (&fractions[0], &fractions[1]);
    // The two branches of the frequency response: large and small amplitude.
    assert!(coarse[0].0 > 2.0 * coarse[1].0, "{coarse:?}");
    for (c, f) in coarse.iter().zip(fine) {
        assert!((c.0 - f.0).abs() < 1e-6, "same attractor: {c:?} vs {f:?}");
        assert!((c.1 - f.1).abs() < 0.05, "fractions {coarse:?} vs {fine:?}");
        assert!(
            c.1 > 0.05 && c.1 < 0.95,
            "both basins are sizeable: {coarse:?}"
        );
    }
}

/// The paper-light preset with f_p = 1/7, where ω = 0.85 has a period-3 orbit.
fn period_3_case() -> Params {
    let mut p = Params::preset("paper-light").unwrap();
    p.set("f_p", 0.14285714285714285).unwrap();
    p.omega = 0.85;
    p
}

/// The orbit's three strobe points.
const P3: [(f64, f64); 3] = [
    (1.1370967675149, 0.3681936443524821),
    (-1.455896599601486, 0.7385656443068941),
    (-1.3455956718596613, 0.021484022016006476),
];

#[test]
fn period_3_orbit_phases_get_one_label() {
    let p = period_3_case();
    let model = Gear::new(Form::Relative, Ste::Sine, [&p]);
    let mut opts = Options::new(&Settings::default());
    opts.settings.transient = Periods::Fixed(0);
    let b = basin::basin(&model, &opts, &p, &P3, 0);
    let labels: Vec<i64> = b.outcomes.iter().map(|o| o.label).collect();
    assert_eq!(labels, [1, 1, 1], "{:?}", b.outcomes);
    assert_eq!(b.attractors.len(), 1);
    let a = &b.attractors[0];
    assert_eq!((a.period, a.count, a.ic), (3, 3, 0));
    assert_eq!(a.orbit.len(), 3);
    // The orbit is the three points, in some cyclic order.
    for q in P3 {
        let d = a
            .orbit
            .iter()
            .map(|o| (o.0 - q.0).abs().max((o.1 - q.1).abs()))
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-5, "{q:?} not on {:?}", a.orbit);
    }
}

#[test]
fn labels_do_not_depend_on_the_thread_count() {
    let mut p = Params::preset("paper-light").unwrap();
    p.omega = 0.78;
    let model = Gear::new(Form::Relative, Ste::Sine, [&p]);
    let opts = Options::new(&Settings::default());
    let g = IcGrid {
        x0: Range {
            start: -2.0,
            stop: 5.0,
            count: 14,
        },
        v0: Range {
            start: -3.0,
            stop: 3.0,
            count: 13,
        },
    };
    let one = basin::basin(&model, &opts, &p, &g.points(), 1);
    let two = basin::basin(&model, &opts, &p, &g.points(), 2);
    assert_eq!(one.outcomes, two.outcomes);
    assert_eq!(one.attractors.len(), 2, "upper period 1 and lower period 2");
    assert_eq!(one.attractors.len(), two.attractors.len());
    for (a, b) in one.attractors.iter().zip(&two.attractors) {
        assert_eq!(
            (a.label, a.period, a.count, a.ic),
            (b.label, b.period, b.count, b.ic)
        );
        assert_eq!(a.orbit, b.orbit);
        assert_eq!(a.record.x_rms.to_bits(), b.record.x_rms.to_bits());
    }
    let mut periods: Vec<u32> = one.attractors.iter().map(|a| a.period).collect();
    periods.sort();
    assert_eq!(periods, [1, 2]);
}

#[test]
fn continuation_keeps_the_label_of_each_branch() {
    let opts = Options::new(&Settings::default());
    let points: Vec<DuffingParams> = [1.19, 1.21, 1.23, 1.25].map(duffing).to_vec();
    let starts = grid(-5.0, 5.0, 16).points();
    let mut bs: Vec<Basin<DuffingParams>> = points
        .iter()
        .map(|p| basin::basin(&Duffing, &opts, p, &starts, 0))
        .collect();
    // Make the local labels disagree: swap 1 and 2 at every other ω.
    for b in bs.iter_mut().skip(1).step_by(2) {
        let swap = |l: i64| if l > 0 { 3 - l } else { l };
        b.outcomes.iter_mut().for_each(|o| o.label = swap(o.label));
        b.attractors
            .iter_mut()
            .for_each(|a| a.label = swap(a.label));
        b.attractors.sort_by_key(|a| a.label);
    }
    basin::continue_labels(&mut bs, opts.match_tol);
    let big = |b: &Basin<DuffingParams>| {
        let a = b
            .attractors
            .iter()
            .max_by(|a, c| a.record.x_rms.total_cmp(&c.record.x_rms))
            .unwrap();
        a.label
    };
    for b in &bs {
        assert_eq!(b.attractors.len(), 2, "ω = {}", b.params.omega);
        assert_eq!(
            big(b),
            big(&bs[0]),
            "large branch at ω = {}",
            b.params.omega
        );
        let labels: Vec<i64> = b.attractors.iter().map(|a| a.label).collect();
        assert_eq!(labels, [1, 2], "ω = {}", b.params.omega);
        // Outcomes follow their attractors.
        for a in &b.attractors {
            assert_eq!(b.outcomes[a.ic].label, a.label);
        }
    }
    // The same through the library call that runs all points together in
    // lanes: identical outcomes (and the same labels after continuation).
    let again = basin::basins(&Duffing, &opts, &points, &starts, 0);
    for (a, b) in again.iter().zip(&bs) {
        assert_eq!(a.outcomes, b.outcomes, "ω = {}", a.params.omega);
        assert_eq!(big(a), big(b));
    }
    // An attractor that continues none gets a fresh label, never reused.
    let mut far = bs[1].clone();
    for a in &mut far.attractors {
        a.orbit.iter_mut().for_each(|p| p.0 += 100.0);
    }
    let mut seq = vec![bs[0].clone(), far, bs[2].clone()];
    basin::continue_labels(&mut seq, opts.match_tol);
    let labels =
        |b: &Basin<DuffingParams>| b.attractors.iter().map(|a| a.label).collect::<Vec<_>>();
    assert_eq!(labels(&seq[1]), [3, 4]);
    assert_eq!(labels(&seq[2]), [5, 6]);
}

fn scenario(preset: &str, omega: f64) -> Scenario {
    let mut s = gearscan::io::scenario_file::preset(preset).unwrap();
    s.sweep = None;
    s.params.omega = omega;
    s
}

/// A fresh, not yet existing directory under the system temp dir.
fn fresh(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearscan-basins-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Every phase-0 row of the trace (after the first) against the lane
/// integrator's strobe sample at that time.
fn assert_trace_hits_strobe(s: &Scenario, window: Window, name: &str) {
    let dir = fresh(name);
    let r = gearscan::jobs::trace::job(s, window, &dir).unwrap();
    assert_eq!(r.case.status, gearscan::engine::record::Status::Ok);
    assert_eq!(r.trace.status, gearscan::engine::record::Status::Ok);
    let n = window.periods() as usize * window.per_period as usize + 1;
    assert_eq!(r.trace.points.len(), n);
    let mut hits = 0;
    for q in r
        .trace
        .points
        .iter()
        .filter(|q| q.phase == 0.0 && q.period > 0)
    {
        let k = (q.period + window.first) as usize - 1;
        let (x, v) = r.case.strobe[k];
        let tol = 1e-6 * x.abs().max(v.abs()).max(1.0);
        assert!(
            (q.x - x).abs() < tol && (q.xd - v).abs() < tol,
            "{name}: strobe {k}: trace ({}, {}) vs ({x}, {v})",
            q.x,
            q.xd
        );
        hits += 1;
    }
    assert_eq!(hits, window.periods() as usize);
    let last = r.trace.points.last().unwrap();
    assert_eq!((last.period, last.phase), (window.periods(), 0.0));
    let t_per = 2.0 * std::f64::consts::PI / s.params.omega;
    assert!((last.t - window.periods() as f64 * t_per).abs() < 1e-9);
    for t in ["trace", "strobe", "cases"] {
        assert!(dir.join(t).join("part-00000.parquet").is_file(), "{t}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn trace_at_the_strobe_times_equals_the_strobe_samples() {
    let w = |a, b, n| Window {
        first: a,
        end: b,
        per_period: n,
    };
    // Lower period-2 branch of the light load, from rest.
    assert_trace_hits_strobe(&scenario("paper-light", 0.78), w(3, 9, 50), "light");
    // From the end of the transient (the second lane run), odd resolution.
    assert_trace_hits_strobe(&scenario("paper-light", 0.78), w(0, 4, 33), "light0");
    // The parabolic STE in the relative form: x′ jumps at every τ = T/2.
    let mut s = scenario("paper", 0.6);
    s.ste = Ste::Parabolic;
    s.params.a = 10.1;
    assert_trace_hits_strobe(&s, w(1, 5, 40), "parabolic-relative");
    s.form = Form::Absolute;
    assert_trace_hits_strobe(&s, w(1, 5, 40), "parabolic-absolute");
    // Absolute form, sine STE: y = x + e is the integrated state.
    let mut s = scenario("paper", 0.55);
    s.form = Form::Absolute;
    assert_trace_hits_strobe(&s, w(2, 4, 64), "sine-absolute");
}

#[test]
fn trace_columns_are_consistent() {
    let mut s = scenario("paper", 0.6);
    s.ste = Ste::Parabolic;
    s.params.a = 10.1;
    let dir = fresh("columns");
    let w = Window {
        first: 1,
        end: 3,
        per_period: 8,
    };
    let r = gearscan::jobs::trace::job(&s, w, &dir).unwrap();
    let g = Gear::new(s.form, s.ste, [&s.params]);
    let t_per = 2.0 * std::f64::consts::PI / s.params.omega;
    for (i, q) in r.trace.points.iter().enumerate() {
        // Eight samples a period at phases j/8, phase ½ after the wrap.
        assert!((q.t - i as f64 * t_per / 8.0).abs() < 1e-9, "row {i}");
        let want_tau = if q.phase < 0.5 {
            q.phase * t_per
        } else {
            (q.phase - 1.0) * t_per
        };
        assert!((q.tau - want_tau).abs() < 1e-12, "row {i}");
        let (e, _) = g.ste_value(&s.params, q.tau);
        // e = −a s², s = ωτ/N_p ∈ [−π/N_p, π/N_p).
        let sv = s.params.omega * q.tau / s.params.n_p;
        assert!((e + s.params.a * sv * sv).abs() < 1e-12);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn gearscan() -> assert_cmd::Command {
    cargo_bin_cmd!("gearscan")
}

fn stdout(args: &[&str]) -> String {
    let out = gearscan().args(args).output().expect("runs");
    assert!(
        out.status.success(),
        "gearscan {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

/// `scripts/check_tables.py` on `tables` of `dir`; returns its stdout.
fn check_tables(dir: &Path, tables: &[&str]) -> String {
    let out = Command::new("python3")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/check_tables.py"
        ))
        .arg(dir)
        .arg("--tables")
        .args(tables)
        .output()
        .expect("python3 runs (see the README's set-up)");
    assert!(
        out.status.success(),
        "check_tables.py failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// One DuckDB query's rows, as text.
fn duckdb(sql: &str) -> String {
    let out = Command::new("python3")
        .args([
            "-c",
            &format!("import duckdb; print(duckdb.sql({sql:?}).fetchall())"),
        ])
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

#[test]
fn basin_command_writes_basins_and_attractors() {
    let dir = fresh("cli-basin");
    let d = dir.to_str().unwrap();
    let text = stdout(&[
        "basin",
        "--preset",
        "paper-light",
        "--omega",
        "0.78",
        "--x0",
        "-2:5:9",
        "--v0",
        "-3:3:8",
        "--out",
        d,
    ]);
    assert!(text.contains("72 initial conditions"), "{text}");
    assert!(text.contains("cases/s"), "{text}");
    check_tables(&dir, &["basins", "attractors"]);
    let q = format!(
        "select count(*), count(distinct label), min(label) > 0 from '{d}/basins/*.parquet'"
    );
    assert_eq!(duckdb(&q), "[(72, 2, True)]");
    let q = format!(
        "select period, round(x_rms, 2), count from '{d}/attractors/*.parquet' order by period"
    );
    let rows = duckdb(&q);
    assert!(
        rows.starts_with("[(1, 3.16, ") && rows.contains("(2, 1.08, "),
        "{rows}"
    );
    let q = format!(
        "select round(sum(basin_fraction), 9), sum(count), bool_and(len(orbit_x::JSON::DOUBLE[]) = period) \
         from '{d}/attractors/*.parquet'"
    );
    assert_eq!(duckdb(&q), "[(1.0, 72, True)]");
    // The default grid is sized to the response; the directory must be new.
    let out = gearscan()
        .args(["basin", "--omega", "0.78", "--out", d])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn basin_command_across_omega_continues_labels() {
    let dir = fresh("cli-basin-range");
    let d = dir.to_str().unwrap();
    stdout(&[
        "basin",
        "--preset",
        "paper-light",
        "--omega",
        "0.77:0.79:3",
        "--x0",
        "-2:5:8",
        "--v0",
        "-3:3:6",
        "--out",
        d,
    ]);
    check_tables(&dir, &["basins", "attractors"]);
    // The upper period-1 branch keeps one label across ω, as does the lower one.
    let q = format!(
        "select period = 1, count(distinct label), count(*) from '{d}/attractors/*.parquet' \
         group by all order by all"
    );
    assert_eq!(duckdb(&q), "[(False, 1, 3), (True, 1, 3)]");
    let q = format!("select count(*), count(distinct omega) from '{d}/basins/*.parquet'");
    assert_eq!(duckdb(&q), "[(144, 3)]");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bifurcation_and_trace_commands_write_their_tables() {
    let dir = fresh("cli-bif");
    let d = dir.to_str().unwrap();
    let text = stdout(&[
        "bifurcation",
        "--preset",
        "paper-light",
        "--omega",
        "0.76:0.82:7",
        "--samples",
        "24",
        "--out",
        d,
    ]);
    assert!(text.contains("period changes"), "{text}");
    // The lower branch doubles on the down-sweep side before chaos.
    assert!(text.contains("2 → 4") || text.contains("4 → 2"), "{text}");
    check_tables(&dir, &["cases", "strobe", "jumps", "windows"]);
    let q = format!("select count(*), count(distinct omega) from '{d}/strobe/*.parquet'");
    assert_eq!(duckdb(&q), "[(336, 7)]");
    std::fs::remove_dir_all(&dir).unwrap();

    let dir = fresh("cli-trace");
    let d = dir.to_str().unwrap();
    let text = stdout(&[
        "trace",
        "--preset",
        "paper-light",
        "--omega",
        "0.78",
        "--periods",
        "2:5",
        "--per-period",
        "32",
        "--out",
        d,
    ]);
    assert!(text.contains("97 rows"), "{text}");
    check_tables(&dir, &["trace", "strobe", "cases"]);
    let q = format!(
        "select count(*), min(period), max(period), count(distinct contact) from '{d}/trace/*.parquet'"
    );
    assert_eq!(duckdb(&q), "[(97, 2, 5, 3)]");
    // The Poincaré section of the trace is the strobe table.
    let q = format!(
        "select max(abs(t.x - s.x)) < 1e-6 from '{d}/trace/*.parquet' t join '{d}/strobe/*.parquet' s \
         on t.period = s.k + 1 and t.phase = 0"
    );
    assert_eq!(duckdb(&q), "[(True,)]");
    for bad in [["--periods", "5:2"], ["--per-period", "0"]] {
        let o = gearscan()
            .args(["trace", "--out", &format!("{d}-bad")])
            .args(bad)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn trace_and_grid_agree_at_the_strobe_times() {
    // The same case (preset, ω, default settings: crossings on) traced and
    // run as a one-point grid: the trace's phase-0 rows are the grid case's
    // strobe samples (k = first + period − 1).
    let (tdir, gdir) = (fresh("agree-trace"), fresh("agree-grid"));
    let (t, g) = (tdir.to_str().unwrap(), gdir.to_str().unwrap());
    let common = ["--preset", "paper-light", "--omega", "0.78"];
    let trace = [&common[..], &["--periods", "2:9", "--per-period", "20"]].concat();
    stdout(&[&["trace"], &trace[..], &["--out", t]].concat());
    stdout(&[&["grid"], &common[..], &["--quiet", "--out", g]].concat());
    let q = format!(
        "select count(*), max(greatest(abs(t.x - s.x), abs(t.xd - s.v))) < 1e-9 \
         from '{t}/trace/*.parquet' t join '{g}/strobe/*.parquet' s \
         on t.period + 1 = s.k and t.phase = 0"
    );
    assert_eq!(duckdb(&q), "[(8, True)]");
    std::fs::remove_dir_all(&tdir).unwrap();
    std::fs::remove_dir_all(&gdir).unwrap();
}

#[test]
fn diverging_starts_are_unsettled_and_nothing_aborts() {
    // ω = 2 lies in the parametric instability of the paper preset: every
    // start grows without bound, including the one that sizes the grid.
    let mut s = scenario("paper", 2.0);
    s.settings.transient = Periods::Fixed(20);
    s.settings.record = Periods::Fixed(8);
    let mut spec = gearscan::jobs::basin::Spec::new(Range::single(2.0));
    spec.x0 = Some(Range::parse("x0", "-3:3:4").unwrap());
    spec.rounds = 2;
    let dir = fresh("diverging");
    let r = gearscan::jobs::basin::job(&s, &spec, &dir, 0).unwrap();
    // The v0 axis fell back to [−4, 4] (no response to size it by).
    assert_eq!(
        (r.grid.v0.start, r.grid.v0.stop, r.grid.v0.count),
        (-4.0, 4.0, 4)
    );
    let b = &r.basins[0];
    assert_eq!(b.outcomes.len(), 16);
    assert!(b.attractors.is_empty());
    assert_eq!(b.unsettled(), 16);
    // Growing cases either diverge or, still bounded after two rounds, look
    // chaotic until their observation diverges and drops the label.
    assert!(
        b.outcomes
            .iter()
            .all(|o| o.label == gearscan::analysis::labels::UNSETTLED),
        "{:?}",
        b.outcomes
    );
    check_tables(&dir, &["basins", "attractors"]);
    std::fs::remove_dir_all(&dir).unwrap();
}
