//! Code moves change no result: the current binary, run with the arguments of
//! `tests/data/reference/<name>/`, writes the same tables bit for bit as the
//! binary from before the restructuring wrote there (commit fa29319; the
//! commands are in `tests/data/reference/README.md`), and, for the gear runs,
//! the same scenario metadata, fingerprint and manifests, on which `--resume`
//! of a directory written by the older binary depends. Rust only: the
//! tables are read with the crate's own Parquet reader.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gearscan::io::parquet::{read_metadata, read_table};
use gearscan::io::table::{Column, Values};

use crate::common::{fresh, gearscan};

/// Columns added to the tables after the reference was written, as
/// (table, column): `windows.confirmed` (windows observed again) and
/// `cases.reason` (why a case stayed unconverged). Every other column must
/// still be the same bit for bit.
const ADDED: [(&str, &str); 3] = [
    ("windows", "confirmed"),
    ("cases", "reason"),
    ("starts", "reason"),
];

/// The integrator of the reference runs: DP5 was the default then (now
/// `auto`, which picks Verner 7(6) at these tolerances), and the whole
/// transient ran at the tolerance (now its early part runs looser). `off`
/// is left out of scenario.json, so the fingerprints stay the reference's.
const THEN: [&str; 4] = ["--integrator", "dp54", "--coarse-transient", "off"];

/// Drop `settings.extend` from a scenario's JSON: the reference predates
/// extended records, so its gear runs are repeated with `--extend 0` (the
/// behaviour then), which the scenario then records. At the default the
/// key is not written, so fingerprints of older directories hold.
fn without_extend(v: &mut serde_json::Value) {
    if let serde_json::Value::Object(m) = v {
        if let Some(serde_json::Value::Object(settings)) = m.get_mut("settings") {
            settings.remove("extend");
        }
        for x in m.values_mut() {
            without_extend(x);
        }
    }
}

/// The committed reference directory `name`.
fn reference(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/reference")
        .join(name)
}

/// Run the current binary with `args` plus `--out out --quiet`.
fn run(args: &[&str], out: &Path) -> String {
    let o = gearscan()
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .output()
        .expect("gearscan runs");
    assert!(
        o.status.success(),
        "gearscan {args:?} --out {} failed:\n{}",
        out.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The tables of a result directory: its sub-folders holding Parquet files.
fn tables(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .flatten()
        .filter(|e| e.path().is_dir())
        .filter(|e| {
            std::fs::read_dir(e.path())
                .map(|mut files| {
                    files.any(|f| {
                        f.is_ok_and(|f| f.file_name().to_string_lossy().ends_with(".parquet"))
                    })
                })
                .unwrap_or(false)
        })
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn kind(v: &Values) -> &'static str {
    match v {
        Values::U32(_) => "u32",
        Values::U64(_) => "u64",
        Values::I64(_) => "i64",
        Values::F64(_) => "f64",
        Values::Str(_) => "text",
        Values::Bool(_) => "bool",
    }
}

/// The first row where `a` and `b` differ, both values as text; floats by
/// their bits (NaN equals NaN only with the same bits).
fn first_difference(a: &Values, b: &Values) -> Option<(usize, String, String)> {
    fn first<T: PartialEq + std::fmt::Debug>(
        a: &[T],
        b: &[T],
        same: impl Fn(&T, &T) -> bool,
    ) -> Option<(usize, String, String)> {
        a.iter()
            .zip(b)
            .position(|(x, y)| !same(x, y))
            .map(|k| (k, format!("{:?}", a[k]), format!("{:?}", b[k])))
    }
    match (a, b) {
        (Values::U32(a), Values::U32(b)) => first(a, b, |x, y| x == y),
        (Values::U64(a), Values::U64(b)) => first(a, b, |x, y| x == y),
        (Values::I64(a), Values::I64(b)) => first(a, b, |x, y| x == y),
        (Values::Str(a), Values::Str(b)) => first(a, b, |x, y| x == y),
        (Values::Bool(a), Values::Bool(b)) => first(a, b, |x, y| x == y),
        (Values::F64(a), Values::F64(b)) => {
            first(a, b, |x, y| x.to_bits() == y.to_bits()).map(|(k, x, y)| {
                (
                    k,
                    format!("{x} (bits {:#018x})", a[k].to_bits()),
                    format!("{y} (bits {:#018x})", b[k].to_bits()),
                )
            })
        }
        _ => unreachable!("types are compared first"),
    }
}

/// Panic, naming the table, column and first differing row, unless table
/// `table` of `got` equals that of `want`: the same columns in the same
/// order with the same types, the same rows in file order, bit for bit.
fn assert_same_table(want: &Path, got: &Path, table: &str, what: &str) {
    let read = |dir: &Path| -> Vec<Column> {
        read_table(dir, table)
            .unwrap_or_else(|e| panic!("{what}: table {table} of {}: {e}", dir.display()))
    };
    let (a, mut b) = (read(want), read(got));
    // Columns added since, by design, are compared by their own tests.
    b.retain(|c| !ADDED.contains(&(table, c.name.as_str())));
    let names = |t: &[Column]| t.iter().map(|c| c.name.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&a),
        names(&b),
        "{what}: table {table}: column names (reference, then now)"
    );
    for (x, y) in a.iter().zip(&b) {
        let c = &x.name;
        assert_eq!(
            kind(&x.values),
            kind(&y.values),
            "{what}: table {table}, column {c}: type (reference, then now)"
        );
        assert_eq!(
            x.values.len(),
            y.values.len(),
            "{what}: table {table}, column {c}: row count (reference, then now)"
        );
        if let Some((row, was, now)) = first_difference(&x.values, &y.values) {
            panic!("{what}: table {table}, column {c}, row {row}: reference {was}, now {now}");
        }
    }
}

/// The `gearscan.scenario` metadata of table `table` in `dir`.
fn scenario_metadata(dir: &Path, table: &str) -> String {
    read_metadata(dir, table)
        .unwrap_or_else(|e| panic!("metadata of {table} in {}: {e}", dir.display()))
        .into_iter()
        .find(|(k, _)| k == "gearscan.scenario")
        .unwrap_or_else(|| panic!("no gearscan.scenario in {table} of {}", dir.display()))
        .1
}

/// Panic, showing where, unless the two texts are equal byte for byte.
fn assert_same_text(want: &str, got: &str, what: &str) {
    if want == got {
        return;
    }
    let at = want
        .bytes()
        .zip(got.bytes())
        .position(|(x, y)| x != y)
        .unwrap_or(want.len().min(got.len()));
    let around = |s: &str| {
        let b = s.as_bytes();
        String::from_utf8_lossy(&b[at.saturating_sub(60).min(b.len())..(at + 60).min(b.len())])
            .into_owned()
    };
    panic!(
        "{what} differs from byte {at} on:\n  reference …{}…\n  now       …{}…",
        around(want),
        around(got)
    );
}

/// The JSON files directly in `dir` (scenario.json, the shard manifests), by name.
fn json_files(dir: &Path) -> BTreeMap<String, serde_json::Value> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_file() && e.file_name().to_string_lossy().ends_with(".json"))
        .map(|e| {
            let text = std::fs::read_to_string(e.path()).unwrap();
            let v = serde_json::from_str(&text)
                .unwrap_or_else(|err| panic!("{}: {err}", e.path().display()));
            (e.file_name().to_string_lossy().into_owned(), v)
        })
        .collect()
}

/// Run `args` into a fresh directory and compare it with reference `name`:
/// the same tables, each bitwise; with `gear`, also the scenario metadata of
/// every table, scenario.json (version aside) and the manifests, and a
/// `--resume` of a copy of the reference directory, which must be accepted
/// as finished and leave its tables as they were.
fn check(name: &str, args: &[&str], gear: bool) {
    let want = reference(name);
    let got = fresh(name);
    let args = [args, &THEN[..]].concat();
    let args = &args[..];
    let mut then = args.to_vec();
    if gear {
        then.extend(["--extend", "0"]);
    }
    run(&then, &got);
    let what = format!("reference `{name}` (gearscan {})", args.join(" "));
    let names = tables(&want);
    assert!(!names.is_empty(), "{what}: no tables in {}", want.display());
    assert_eq!(names, tables(&got), "{what}: tables (reference, then now)");
    for t in &names {
        assert_same_table(&want, &got, t, &what);
    }
    if gear {
        for t in &names {
            let json = |dir: &Path| -> serde_json::Value {
                let mut v = serde_json::from_str(&scenario_metadata(dir, t)).expect("JSON");
                without_extend(&mut v);
                v
            };
            assert_same_text(
                &json(&want).to_string(),
                &json(&got).to_string(),
                &format!("{what}: gearscan.scenario metadata of table {t}"),
            );
        }
        let (mut a, mut b) = (json_files(&want), json_files(&got));
        for files in [&mut a, &mut b] {
            if let Some(serde_json::Value::Object(info)) = files.get_mut("scenario.json") {
                info.remove("gearscan");
            }
            for v in files.values_mut() {
                without_extend(v);
                // Fingerprints of the `--extend 0` run differ; the resume
                // below shows that the default's are the reference's.
                if let serde_json::Value::Object(m) = v {
                    m.remove("fingerprint");
                }
            }
            // The files' sums are newer than the reference; its manifests
            // without them resume below.
            for (name, v) in files.iter_mut() {
                if let (true, serde_json::Value::Object(m)) = (name.starts_with("manifest-"), v) {
                    m.remove("files");
                }
            }
        }
        assert!(a.contains_key("scenario.json"), "{what}: no scenario.json");
        assert_eq!(
            a.keys().collect::<Vec<_>>(),
            b.keys().collect::<Vec<_>>(),
            "{what}: JSON files (reference, then now)"
        );
        for (file, v) in &a {
            assert_eq!(v, &b[file], "{what}: {file} (reference, then now)");
        }
        // The older binary's directory resumes: nothing to redo, nothing changed.
        let copy = fresh(&format!("{name}-resume"));
        copy_dir(&want, &copy);
        let o = resume(args, &copy);
        assert!(
            o.status.success(),
            "{what}: --resume of the reference directory refused:\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        for t in &names {
            assert_same_table(&want, &copy, t, &format!("{what} --resume"));
        }
        // Without `--coarse-transient off` it is another scenario, and the
        // refusal says which flag resumes it.
        let o = resume(&args[..args.len() - 2], &copy);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains("add --coarse-transient off"), "{what}: {err}");
        for t in &names {
            assert_same_table(&want, &copy, t, &format!("{what} refused --resume"));
        }
        std::fs::remove_dir_all(&copy).unwrap();
    }
    std::fs::remove_dir_all(&got).unwrap();
}

/// `gearscan ARGS --out dir --quiet --resume`.
fn resume(args: &[&str], dir: &Path) -> std::process::Output {
    gearscan()
        .args(args)
        .arg("--out")
        .arg(dir)
        .args(["--quiet", "--resume"])
        .output()
        .expect("gearscan runs")
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let target = to.join(e.file_name());
        if e.path().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), &target).unwrap();
        }
    }
}

#[test]
fn sweep_scan_tables_are_unchanged() {
    check(
        "scan",
        &[
            "scan",
            "--preset",
            "default",
            "--omega",
            "0.7:0.9:11",
            "--values",
            "0.161:0.181:2",
            "--line",
            "f_p",
        ],
        true,
    );
}

#[test]
fn grid_with_starts_tables_are_unchanged() {
    check(
        "grid-starts",
        &[
            "grid",
            "--preset",
            "paper-light",
            "--omega",
            "0.3:1.2:8",
            "--fp",
            "0.15:0.2:2",
            "--starts",
            "2",
        ],
        true,
    );
}

/// The Duffing sweep's metadata may change by design (the zoo models'
/// scenario), so only its tables are compared.
#[test]
fn duffing_sweep_tables_are_unchanged() {
    check(
        "duffing-sweep",
        &["sweep", "--model", "duffing", "--omega", "0.9:1.5:16"],
        false,
    );
}
