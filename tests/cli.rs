//! The command line as a user runs it: outputs, tables, and bad input.

use std::path::Path;

use crate::common::{check_tables, column, fresh, gearscan, stdout};

#[test]
fn point_json_has_the_documented_fields() {
    let text = stdout(&["point", "--omega", "0.55", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&text).expect("one JSON object");
    for k in [
        "omega",
        "f_p",
        "a",
        "form",
        "ste",
        "x_mean",
        "x_rms",
        "x_std",
        "x_min",
        "x_max",
        "regime",
        "impacts_per_period",
        "period",
        "lyap_1",
        "lyap_2",
        "lyap_sum_residual",
        "class",
        "status",
        "steps",
        "rejected",
        "k_a1",
        "phi_k1",
        "n_p",
    ] {
        assert!(v.get(k).is_some(), "missing `{k}` in {text}");
    }
    assert_eq!(v["regime"], "single_sided");
    assert_eq!(v["period"], 1);
    assert_eq!(v["status"], "ok");
    assert!((v["lyap_sum_residual"].as_f64().unwrap()).abs() < 1e-6);
}

#[test]
fn point_summary_and_flags() {
    let text = stdout(&[
        "point",
        "--omega",
        "1.9",
        "--fp",
        "2",
        "--transient",
        "0",
        "--record",
        "50",
    ]);
    assert!(text.contains("diverged"), "{text}");
    let text = stdout(&[
        "point",
        "--preset",
        "paper-light",
        "--omega",
        "0.85",
        "--set",
        "f_p=0.14285714285714285",
        "--x0",
        "1.1370967675149",
        "--v0",
        "0.3681936443524821",
        "--transient",
        "0",
        "--integrator",
        "rk4",
        "--steps-per-period",
        "512",
        "--lyapunov",
        "off",
    ]);
    assert!(text.contains("period 3"), "{text}");
    let json = stdout(&[
        "point",
        "--omega",
        "0.6",
        "--ste",
        "parabolic",
        "--form",
        "absolute",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(
        (v["ste"].as_str(), v["form"].as_str()),
        (Some("parabolic"), Some("absolute"))
    );
}

#[test]
fn grid_writes_whole_tables_and_refuses_a_used_directory() {
    let dir = fresh("grid");
    let d = dir.to_str().unwrap();
    let text = stdout(&[
        "grid",
        "--omega",
        "0.3:0.9:4",
        "--fp",
        "1:2:2",
        "--record",
        "64",
        "--out",
        d,
    ]);
    assert!(text.contains("8 cases"), "{text}");
    check_tables(&dir, &["cases", "strobe"], Some(8));
    // An existing non-empty directory is refused and left as it was.
    let before = std::fs::read_dir(dir.join("cases")).unwrap().count();
    let out = gearscan()
        .args(["grid", "--omega", "0.5", "--out", d])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        std::fs::read_dir(dir.join("cases")).unwrap().count(),
        before
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sweep_and_scan_write_jumps_and_windows() {
    let dir = fresh("scan");
    let d = dir.to_str().unwrap();
    let text = stdout(&[
        "scan",
        "--omega",
        "0.7:0.86:17",
        "--line",
        "f_p",
        "--values",
        "0.161:0.181:2",
        "--out",
        d,
    ]);
    assert!(
        text.contains("jumps:") && text.contains("coexistence windows:"),
        "{text}"
    );
    check_tables(&dir, &["cases", "strobe", "jumps", "windows"], Some(68));
    std::fs::remove_dir_all(&dir).unwrap();
    let text = stdout(&[
        "sweep",
        "--preset",
        "paper-light",
        "--omega",
        "0.7:0.86:17",
        "--refine",
        "off",
    ]);
    assert!(text.contains("coexistence windows (1)"), "{text}");
}

#[test]
fn presets_list_and_print_scenarios_that_run() {
    let list = stdout(&["presets"]);
    for p in [
        "default",
        "paper",
        "paper-light",
        "fig4a",
        "fig4b",
        "fig5",
        "fig6",
        "fig7",
    ] {
        assert!(list.contains(p), "{p} missing from {list}");
    }
    let toml = stdout(&["presets", "fig5"]);
    let dir = fresh("preset");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("fig5.toml");
    // Shrink the preset so the test stays quick, editing it as a user would.
    std::fs::write(&file, toml.replace("0.01:1:199", "0.5:0.6:3")).unwrap();
    let out = dir.join("out");
    stdout(&[
        "scan",
        file.to_str().unwrap(),
        "--refine",
        "off",
        "--out",
        out.to_str().unwrap(),
    ]);
    check_tables(&out, &["cases", "jumps", "windows"], Some(12));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Each bad input exits with 2 and one line on stderr, writes nothing.
#[test]
fn starts_count_attractors_in_scans_and_grids() {
    let dir = fresh("starts");
    let d = dir.to_str().unwrap();
    // Only the up-sweep: the lower branch of the window comes from the starts.
    let text = stdout(&[
        "scan",
        "--omega",
        "0.72:0.82:6",
        "--direction",
        "up",
        "--refine",
        "off",
        "--starts",
        "6",
        "--out",
        d,
    ]);
    assert!(text.contains("(+288 from starts)"), "{text}");
    check_tables(
        &dir,
        &["cases", "strobe", "jumps", "windows", "starts"],
        Some(48),
    );
    let cases = gearscan::io::parquet::read_table(&dir, "cases").unwrap();
    let col = |t: &[gearscan::io::table::Column], n: &str| column(t, n).clone();
    let gearscan::io::table::Values::U32(attractors) = col(&cases, "attractors") else {
        panic!("attractors is u32")
    };
    assert!(
        attractors.iter().filter(|&&a| a >= 2).count() >= 24,
        "inside the window (0.72, 0.835) every load has two attractors: {attractors:?}"
    );
    let windows = gearscan::io::parquet::read_table(&dir, "windows").unwrap();
    let gearscan::io::table::Values::Str(source) = col(&windows, "source") else {
        panic!("source is text")
    };
    assert!(
        !source.is_empty() && source.iter().all(|s| s == "starts"),
        "{source:?}"
    );
    let starts = gearscan::io::parquet::read_table(&dir, "starts").unwrap();
    let gearscan::io::table::Values::I64(labels) = col(&starts, "label") else {
        panic!("label is i64")
    };
    assert_eq!(labels.len(), 288);
    assert!(labels.contains(&2), "{labels:?}");
    // Resuming a finished run redoes nothing; the starts table counts.
    let text = stdout(&[
        "scan",
        "--omega",
        "0.72:0.82:6",
        "--direction",
        "up",
        "--refine",
        "off",
        "--starts",
        "6",
        "--out",
        d,
        "--resume",
    ]);
    assert!(
        text.contains("0 written now, 8 of 8 finished") || text.contains("0 cases"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();

    // A grid: one row per case with its attractor count; TOML-free flag.
    let text = stdout(&[
        "grid",
        "--preset",
        "paper-light",
        "--omega",
        "0.78",
        "--fp",
        "0.171",
        "--starts",
        "12",
        "--out",
        d,
    ]);
    assert!(text.contains("(+12 from starts)"), "{text}");
    check_tables(&dir, &["cases", "strobe", "starts"], Some(1));
    let cases = gearscan::io::parquet::read_table(&dir, "cases").unwrap();
    assert_eq!(
        col(&cases, "attractors"),
        gearscan::io::table::Values::U32(vec![2])
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn zoo_models_run_through_point_grid_and_sweep() {
    use gearscan::models::duffing::{Duffing, DuffingParams};
    use gearscan::models::{Fields, Named};
    use gearscan::plan::scenario::Scenario;
    // point --model duffing equals the library's run of the same case.
    let text = stdout(&[
        "point",
        "--model",
        "duffing",
        "--omega",
        "1.0",
        "--set",
        "gamma=0.3",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut p = DuffingParams::defaults();
    p.set("omega", 1.0).unwrap();
    p.set("gamma", 0.3).unwrap();
    let s = Scenario::<Duffing>::new("duffing", Default::default(), p);
    let r = gearscan::jobs::point(&s);
    assert_eq!(v["model"], "duffing");
    assert_eq!(v["gamma"], 0.3);
    assert_eq!(v["x_rms"].as_f64().unwrap(), r.x_rms);
    assert_eq!(v["period"], 1);
    // sweep --model duffing: the hysteresis window of the Duffing tests.
    let text = stdout(&[
        "sweep",
        "--model",
        "duffing",
        "--omega",
        "0.9:1.5:61",
        "--refine",
        "off",
    ]);
    assert!(text.contains("coexistence windows (1)"), "{text}");
    // grid --model pendulum with --axis: whole tables with the model's columns.
    let dir = fresh("zoo-grid");
    let d = dir.to_str().unwrap();
    let text = stdout(&[
        "grid",
        "--model",
        "pendulum",
        "--omega",
        "0.6:0.7:3",
        "--axis",
        "gamma=1:1.5:2",
        "--record",
        "32",
        "--out",
        d,
    ]);
    assert!(text.contains("6 cases"), "{text}");
    check_tables(&dir, &["cases", "strobe"], Some(6));
    let cases = gearscan::io::parquet::read_table(&dir, "cases").unwrap();
    assert!(cases.iter().any(|c| c.name == "gamma") && !cases.iter().any(|c| c.name == "f_p"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_is_refused_with_one_line() {
    let dir = fresh("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let foreign = dir.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let file_as_dir = dir.join("plain-file");
    std::fs::write(&file_as_dir, "x").unwrap();
    let toml = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let out = dir.join("new").to_str().unwrap().to_string();
    let cases: Vec<Vec<String>> = vec![
        vec!["point", "--omega", "NaN"],
        vec!["point", "--omega", "inf"],
        vec!["point", "--omega", "0"],
        vec!["point", "--omega", "-1"],
        vec!["point", "--set", "xi=-0.1"],
        vec!["point", "--record", "0"],
        vec!["point", "--record", "many"],
        vec!["point", "--preset", "nope"],
        vec!["point", "--set", "k_b1=0.3"],
        vec!["point", "--set", "k_a1"],
        vec!["point", "--set", "k_a1=abc"],
        vec!["point", "--rtol", "0"],
        vec!["point", "--integrator", "rk4", "--steps-per-period", "7"],
        vec!["point", "--x0", "nan"],
        vec!["point", "--coarse-transient", "loose"],
        vec!["point", "--coarse-transient", "0"],
        vec!["point", "--coarse-transient", "nan"],
        vec!["point", "--coarse-transient", "2"],
        vec!["point", "--settle", "-1"],
        vec!["point", "--settle", "20000000"],
        vec!["point", "--omega", "abc"],
        vec!["grid", "--omega", "0.1:0.5:0", "--out", &out],
        vec!["grid", "--omega", "0.5:0.1:3", "--out", &out],
        vec!["grid", "--omega", "0.1:0.5", "--out", &out],
        vec![
            "grid",
            "--omega",
            "0.1:0.5:3",
            "--fp",
            "1:nan:2",
            "--out",
            &out,
        ],
        vec![
            "grid",
            "--omega",
            "0.1:0.5:3000",
            "--fp",
            "0:1:3000",
            "--out",
            &out,
        ],
        vec!["grid", "--omega", "0.5", "--out", foreign.to_str().unwrap()],
        vec![
            "grid",
            "--omega",
            "0.5",
            "--out",
            file_as_dir.to_str().unwrap(),
        ],
        vec![
            "grid",
            "--omega",
            "0.5",
            "--out",
            "/proc/gearscan-unwritable",
        ],
        vec![
            "sweep",
            "--omega",
            "0.5:0.6:3",
            "--line",
            "omega",
            "--values",
            "1:2:2",
        ],
        vec!["sweep", "--omega", "0.5:0.6:3", "--direction", "sideways"],
        vec!["scan", &toml("bad1.toml", "this is not toml")],
        vec!["scan", &toml("bad2.toml", "[integration]\nrtoll = 1e-6\n")],
        vec!["scan", &toml("bad3.toml", "form = 3\n")],
        vec![
            "scan",
            &toml("bad4.toml", "[sweep]\nomega = \"0.1:0.5:0\"\n"),
        ],
        vec!["scan", &toml("bad5.toml", "params = \"nope\"\n")],
        vec![
            "scan",
            &toml("bad6.toml", "[set]\nomega = nan\n[sweep]\nomega = 0.5\n"),
        ],
        vec!["scan", dir.join("missing.toml").to_str().unwrap()],
        vec!["point", "--model", "lorenz"],
        vec!["point", "--model", "duffing", "--set", "gama=1"],
        vec!["point", "--model", "duffing", "--omega", "-1"],
        vec!["point", "--model", "pendulum", "--preset", "paper"],
        vec![
            "scan", "--model", "duffing", "--line", "f_p", "--values", "1:2:2",
        ],
        vec![
            "scan",
            &toml(
                "zoo-form.toml",
                "model = \"duffing\"\nform = \"absolute\"\n",
            ),
        ],
        vec!["scan", "--model", "duffing", "--preset", "default"],
        vec![
            "grid", "--model", "pendulum", "--fp", "1:2:2", "--out", &out,
        ],
        vec![
            "grid", "--model", "pendulum", "--axis", "gamma", "--out", &out,
        ],
        vec!["sweep", "--model", "duffing", "--omega", "1:0.5:3"],
        vec!["sweep", "--omega", "0.5:0.6:3", "--starts", "-1"],
        vec!["sweep", "--omega", "0.5:0.6:3", "--starts", "many"],
        vec!["sweep", "--omega", "0.5:0.6:3", "--starts", "100000"],
        vec!["scan", &toml("bad7.toml", "starts = -2\n")],
        vec![
            "scan",
            &toml("bad8.toml", "[integration]\ncoarse_transient = \"soon\"\n"),
        ],
        vec![
            "scan",
            &toml("bad9.toml", "[integration]\ncoarse_transient = -1e-5\n"),
        ],
        vec![
            "grid",
            "--omega",
            "0.1:0.5:3000",
            "--fp",
            "0:1:300",
            "--starts",
            "8",
            "--out",
            &out,
        ],
    ]
    .into_iter()
    .map(|v| v.into_iter().map(String::from).collect())
    .collect();
    assert!(cases.len() >= 30);
    for args in &cases {
        let o = gearscan().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{args:?} should say one line: {err}"
        );
    }
    assert!(!Path::new(&out).exists(), "nothing written");
    assert_eq!(
        std::fs::read_to_string(foreign.join("notes.txt")).unwrap(),
        "mine"
    );
    assert_eq!(std::fs::read_dir(&foreign).unwrap().count(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The Rust table check finds what it is there to find: a table folder
/// missing, a file that is not Parquet, the wrong number of cases.
#[test]
fn check_tables_refuses_missing_and_broken_tables() {
    let dir = fresh("check");
    let d = dir.to_str().unwrap();
    stdout(&["grid", "--omega", "0.5:0.6:2", "--record", "16", "--out", d]);
    check_tables(&dir, &["cases", "strobe"], Some(2));
    let fails = |tables: &[&str], expect: Option<usize>| {
        let r = std::panic::catch_unwind(|| check_tables(&dir, tables, expect));
        let e = r.expect_err("check_tables should fail");
        e.downcast_ref::<String>().cloned().unwrap_or_default()
    };
    assert!(fails(&["cases"], Some(3)).contains("2 rows, expected 3"));
    assert!(fails(&["cases", "jumps"], None).contains("jumps: no folder"));
    std::fs::write(dir.join("strobe/part-99999.parquet"), "not parquet").unwrap();
    let err = fails(&["cases", "strobe"], None);
    assert!(
        err.contains("strobe") && err.contains("part-99999"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
