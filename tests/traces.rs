//! Traces: the dense time series of one case against the lane integrator's
//! strobe samples, its columns, and the `trace` command.

use std::collections::BTreeSet;

use gearscan::io::parquet::read_table;
use gearscan::jobs::trace::TraceWindow;
use gearscan::models::gear::{Form, Gear, Ste};
use gearscan::plan::scenario::Scenario;

use crate::common::{check_tables, floats, fresh, gearscan, scenario, stdout, strs, uints};

/// Every phase-0 row of the trace (after the first) against the lane
/// integrator's strobe sample at that time.
fn assert_trace_hits_strobe(s: &Scenario, window: TraceWindow, name: &str) {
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
    let w = |a, b, n| TraceWindow {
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
    s.model.ste = Ste::Parabolic;
    s.params.a = 10.1;
    assert_trace_hits_strobe(&s, w(1, 5, 40), "parabolic-relative");
    s.model.form = Form::Absolute;
    assert_trace_hits_strobe(&s, w(1, 5, 40), "parabolic-absolute");
    // Absolute form, sine STE: y = x + e is the integrated state.
    let mut s = scenario("paper", 0.55);
    s.model.form = Form::Absolute;
    assert_trace_hits_strobe(&s, w(2, 4, 64), "sine-absolute");
}

#[test]
fn trace_columns_are_consistent() {
    let mut s = scenario("paper", 0.6);
    s.model.ste = Ste::Parabolic;
    s.params.a = 10.1;
    let dir = fresh("columns");
    let w = TraceWindow {
        first: 1,
        end: 3,
        per_period: 8,
    };
    let r = gearscan::jobs::trace::job(&s, w, &dir).unwrap();
    let g = Gear::new(s.model.form, s.model.ste, [&s.params]);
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

#[test]
fn trace_command_writes_its_tables() {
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
    check_tables(&dir, &["trace", "strobe", "cases"], None);
    // (rows, first and last period, contact states) of the trace.
    let trace = read_table(&dir, "trace").unwrap();
    let period = uints(&trace, "period");
    let contacts: BTreeSet<&str> = strs(&trace, "contact").iter().map(|c| c.as_str()).collect();
    assert_eq!(
        (
            period.len(),
            period.iter().min().copied(),
            period.iter().max().copied(),
            contacts.len()
        ),
        (97, Some(2), Some(5), 3),
        "{contacts:?}"
    );
    // The Poincaré section of the trace is the strobe table: each phase-0
    // row of period p against the strobe sample k = p − 1.
    let strobe = read_table(&dir, "strobe").unwrap();
    let (k, sx) = (uints(&strobe, "k"), floats(&strobe, "x"));
    let (phase, tx) = (floats(&trace, "phase"), floats(&trace, "x"));
    let mut diffs = Vec::new();
    for i in (0..period.len()).filter(|&i| phase[i] == 0.0) {
        for j in (0..k.len()).filter(|&j| period[i] == k[j] + 1) {
            diffs.push((tx[i] - sx[j]).abs());
        }
    }
    assert!(
        !diffs.is_empty() && diffs.iter().all(|&e| e < 1e-6),
        "|trace x − strobe x|: {diffs:?}"
    );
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
    let (tr, st) = (
        read_table(&tdir, "trace").unwrap(),
        read_table(&gdir, "strobe").unwrap(),
    );
    let (period, phase) = (uints(&tr, "period"), floats(&tr, "phase"));
    let (tx, txd) = (floats(&tr, "x"), floats(&tr, "xd"));
    let (k, sx, sv) = (uints(&st, "k"), floats(&st, "x"), floats(&st, "v"));
    let mut worst = Vec::new();
    for i in (0..period.len()).filter(|&i| phase[i] == 0.0) {
        for j in (0..k.len()).filter(|&j| period[i] == k[j] + 1) {
            worst.push((tx[i] - sx[j]).abs().max((txd[i] - sv[j]).abs()));
        }
    }
    assert_eq!(worst.len(), 8);
    let max = worst.iter().copied().fold(0.0, f64::max);
    assert!(max < 1e-9, "trace vs grid at the strobe times: {max:e}");
    std::fs::remove_dir_all(&tdir).unwrap();
    std::fs::remove_dir_all(&gdir).unwrap();
}
