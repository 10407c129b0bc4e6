//! `--strobe N` (issue 15): the `strobe` table keeps one period of each
//! periodic case and the last N samples of the others, `k` unchanged; every
//! other table is as without it; bad values, resume and `--dry-run`.

use std::collections::BTreeMap;
use std::path::Path;

use gearscan::io::parquet::read_table;
use gearscan::io::table::Column;

use crate::common::{assert_same_tables, floats, fresh, gearscan, strs, uints};

/// A small scan: three loads across the coexistence window and into the
/// chaotic band, so it has periodic cases and others.
const SCAN: [&str; 10] = [
    "scan",
    "--preset",
    "default",
    "--omega",
    "0.8:0.96:17",
    "--line",
    "f_p",
    "--values",
    "0.161:0.181:3",
    "--quiet",
];

fn scan(out: &Path, extra: &[&str]) -> std::process::Output {
    gearscan()
        .args(SCAN)
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .expect("runs")
}

fn scan_ok(out: &Path, extra: &[&str]) {
    let o = scan(out, extra);
    assert!(
        o.status.success(),
        "scan {extra:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Exit code 2 with one line on stderr, no panic.
fn refused(o: &std::process::Output, what: &str) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{what}: {err}");
    assert!(!err.contains("panicked"), "{what}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{what}: one line: {err}");
    err
}

/// The strobe samples of each case (chain, index): k → (x, v) bits.
type Samples = BTreeMap<(u64, u64), BTreeMap<u64, (u64, u64)>>;

fn samples(dir: &Path) -> Samples {
    let t: Vec<Column> = read_table(dir, "strobe").expect("a strobe table");
    let (chain, index, k) = (uints(&t, "chain"), uints(&t, "index"), uints(&t, "k"));
    let (x, v) = (floats(&t, "x"), floats(&t, "v"));
    let mut out = Samples::new();
    for i in 0..chain.len() {
        let prev = out
            .entry((chain[i], index[i]))
            .or_default()
            .insert(k[i], (x[i].to_bits(), v[i].to_bits()));
        assert!(prev.is_none(), "sample k = {} twice", k[i]);
    }
    out
}

#[test]
fn strobe_n_keeps_one_period_or_the_last_n_and_changes_no_other_table() {
    let d = fresh("strobe-trim");
    let (all, four) = (d.join("all"), d.join("four"));
    scan_ok(&all, &[]);
    scan_ok(&four, &["--strobe", "4"]);
    assert_same_tables(&all, &four, &["cases", "jumps", "windows"]);
    let (full, kept) = (samples(&all), samples(&four));
    let cases = read_table(&four, "cases").unwrap();
    let (chain, index, period) = (
        uints(&cases, "chain"),
        uints(&cases, "index"),
        uints(&cases, "period"),
    );
    let status = strs(&cases, "status");
    let (mut periodic, mut others, mut long) = (0, 0, 0);
    for i in 0..chain.len() {
        let key = (chain[i], index[i]);
        let f = full.get(&key).cloned().unwrap_or_default();
        let t = kept.get(&key).cloned().unwrap_or_default();
        if status[i] != "ok" {
            assert!(f.is_empty() && t.is_empty(), "case {key:?}");
            continue;
        }
        let want = if period[i] > 0 {
            periodic += 1;
            long += usize::from(period[i] > 4);
            period[i] as usize
        } else {
            others += 1;
            4
        };
        assert_eq!(
            t.len(),
            want.min(f.len()),
            "case {key:?}, period {}",
            period[i]
        );
        // The last samples of the record, with their own k and values.
        let last: BTreeMap<u64, (u64, u64)> = f
            .iter()
            .rev()
            .take(t.len())
            .map(|(&k, &s)| (k, s))
            .collect();
        assert_eq!(t, last, "case {key:?}");
        assert_eq!(t.keys().last(), f.keys().last(), "case {key:?}");
    }
    assert!(
        periodic > 0 && others > 0,
        "{periodic} periodic, {others} others"
    );
    let (rows_all, rows_four) = (
        full.values().map(BTreeMap::len).sum::<usize>(),
        kept.values().map(BTreeMap::len).sum::<usize>(),
    );
    assert!(
        rows_four * 4 < rows_all,
        "{rows_four} of {rows_all} rows kept"
    );
    eprintln!("{periodic} periodic ({long} of period > 4), {others} others");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_strobe_values_exit_2_with_one_line() {
    let d = fresh("strobe-bad");
    for v in ["0", "-1", "abc", "10000001", "1.5", ""] {
        let out = d.join("x");
        let err = refused(&scan(&out, &[&format!("--strobe={v}")]), v);
        assert!(err.contains("strobe"), "{v}: {err}");
        assert!(!out.exists(), "{v}: nothing written");
    }
    // grid and sweep take the flag, and check it alike.
    for cmd in [
        &["grid", "--omega", "0.5:0.6:2"][..],
        &["sweep", "--omega", "0.5:0.6:2"][..],
    ] {
        let o = gearscan()
            .args(cmd)
            .args(["--strobe", "0", "--out"])
            .arg(d.join("y"))
            .output()
            .unwrap();
        refused(&o, cmd[0]);
    }
    std::fs::create_dir_all(&d).unwrap();
    for (text, says) in [
        ("strobe = 0\n", "strobe"),
        ("strobe = \"all\"\n", "strobe"),
        ("[integration]\nstrobe = 4\n", "strobe"),
    ] {
        let file = d.join("s.toml");
        std::fs::write(&file, text).unwrap();
        let o = gearscan()
            .args(["scan", file.to_str().unwrap(), "--dry-run"])
            .output()
            .unwrap();
        let err = refused(&o, text);
        assert!(err.contains(says), "{text}: {err}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_resume_with_another_strobe_is_refused() {
    let d = fresh("strobe-resume");
    let out = d.join("run");
    let short = |extra: &[&str]| {
        gearscan()
            .args(["scan", "--quiet", "--omega", "0.8:0.84:3", "--out"])
            .arg(&out)
            .args(extra)
            .output()
            .unwrap()
    };
    let o = short(&["--strobe", "4"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json = std::fs::read_to_string(out.join("scenario.json")).unwrap();
    let json: String = json.split_whitespace().collect();
    assert!(json.contains(r#""strobe":4"#), "{json}");
    for other in [&["--strobe", "8"][..], &[][..]] {
        let o = short(&[other, &["--resume"]].concat());
        let err = refused(&o, &format!("{other:?}"));
        assert!(err.contains("different scenario"), "{other:?}: {err}");
    }
    // The same N resumes (nothing left to do).
    let o = short(&["--strobe", "4", "--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A scenario file's `strobe` is the flag's.
    let file = d.join("s.toml");
    std::fs::write(&file, "strobe = 4\n").unwrap();
    let text = gearscan()
        .args(["scan", file.to_str().unwrap(), "--dry-run"])
        .output()
        .unwrap();
    assert!(text.status.success());
    assert!(String::from_utf8_lossy(&text.stdout).contains("with strobe = 4"));
    std::fs::remove_dir_all(&d).unwrap();
}

/// The bytes per case of the strobe table `--dry-run` prints.
fn strobe_bytes(dry: &str) -> f64 {
    let line = dry
        .lines()
        .find(|l| l.starts_with("estimated size on disk: "))
        .unwrap_or_else(|| panic!("no size estimate in {dry}"));
    let after = line.split(", strobe ").nth(1).expect("strobe bytes");
    after.split(' ').next().unwrap().parse().expect("a number")
}

#[test]
fn a_dry_run_estimates_bytes_on_disk() {
    let dry = |extra: &[&str]| {
        let o = gearscan()
            .args(["scan", "--preset", "default", "--dry-run"])
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let all = dry(&[]);
    assert!(all.contains("estimated run time"), "{all}");
    assert!(all.contains(" bytes per case"), "{all}");
    let eight = dry(&["--strobe", "8"]);
    let (a, e) = (strobe_bytes(&all), strobe_bytes(&eight));
    // About 100 samples of 16 bytes each, against at most 32.
    assert!(a > 800.0 && e < a / 2.0, "strobe bytes per case {a} vs {e}");
}
