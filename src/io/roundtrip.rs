//! Round trips through the Parquet writer and reader: what is written is
//! read back, metadata included, and bad tables are refused.

use std::fs::{self, File};
use std::path::{Path, PathBuf};

use arrow_array::{Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array};
use arrow_schema::DataType;
use parquet::file::metadata::KeyValue;

use crate::engine::record::CaseRecord;
use crate::engine::record::{Class, Regime, Status};
use crate::error::Error;
use crate::io::parquet::*;
use crate::io::schema::cases::{write_cases, write_cases_with};
use crate::io::schema::strobe::write_strobe;
use crate::io::table::{Column, Metadata, Values};
use crate::models::gear::Params;
use crate::models::gear::{Form, Ste};
use arrow_array::Array;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh, empty folder under the system temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new() -> Self {
        static N: AtomicUsize = AtomicUsize::new(0);
        let name = format!(
            "gearscan-output-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        );
        let p = std::env::temp_dir().join(name);
        let _ = fs::remove_dir_all(&p);
        fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

fn meta(harmonics: usize) -> Metadata {
    Metadata {
        scenario_json: r#"{"name":"test","omega":[0.5,0.6]}"#.into(),
        harmonics,
        labels: vec![
            ("form", Form::Absolute.to_string()),
            ("ste", Ste::Sine.to_string()),
        ],
    }
}

/// A record whose numbers are all derived from `i`, so values can be checked.
fn record(i: u64) -> CaseRecord<Params> {
    let f = i as f64;
    let mut params = Params {
        omega: 0.5 + 0.1 * f,
        ..Params::paper()
    };
    params.set("k_a2", 0.25 * f).unwrap();
    CaseRecord {
        chain: 10 + i,
        index: i as u32,
        params,
        x_mean: 1.0 + f,
        x_rms: 2.0 + f,
        x_std: 3.0 + f,
        x_min: -4.0 - f,
        x_max: 5.0 + f,
        regime: [Regime::NoImpact, Regime::DoubleSided, Regime::Unbounded][i as usize % 3],
        impacts_per_period: 0.5 * f,
        period: i as u32 + 1,
        lyap_1: -0.01 * f,
        lyap_2: f64::NAN,
        lyap_sum_residual: 1e-9 * f,
        class: [Class::Periodic, Class::Chaotic, Class::Unbounded][i as usize % 3],
        status: [Status::Ok, Status::Ok, Status::Diverged][i as usize % 3],
        transient: 100 + i as u32,
        record: 64,
        steps: 1000 * (i + 1),
        rejected: 7 * i,
        retaken: 3 * i,
        evals: 6000 * (i + 1),
        x_end: 0.125 * f,
        v_end: -0.25 * f,
        tangent: [f64::NAN; 4],
        strobe: (0..i).map(|k| (k as f64, -(k as f64) - f)).collect(),
        reason: None,
    }
}

fn read(path: &Path) -> (RecordBatch, Vec<KeyValue>) {
    let b = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap()).unwrap();
    let kv = b
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned()
        .unwrap_or_default();
    let mut batches: Vec<RecordBatch> = b.build().unwrap().map(|b| b.unwrap()).collect();
    assert_eq!(batches.len(), 1, "small tables are one batch");
    (batches.remove(0), kv)
}

fn names(b: &RecordBatch) -> Vec<String> {
    b.schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect()
}

fn f64s(b: &RecordBatch, name: &str) -> Vec<f64> {
    let c = b
        .column_by_name(name)
        .unwrap_or_else(|| panic!("column {name}"));
    c.as_any()
        .downcast_ref::<Float64Array>()
        .unwrap()
        .values()
        .to_vec()
}

fn strs(b: &RecordBatch, name: &str) -> Vec<String> {
    let c = b.column_by_name(name).unwrap();
    let a = c.as_any().downcast_ref::<StringArray>().unwrap();
    (0..a.len()).map(|i| a.value(i).to_string()).collect()
}

fn u64s(b: &RecordBatch, name: &str) -> Vec<u64> {
    let c = b.column_by_name(name).unwrap();
    c.as_any()
        .downcast_ref::<UInt64Array>()
        .unwrap()
        .values()
        .to_vec()
}

fn u32s(b: &RecordBatch, name: &str) -> Vec<u32> {
    let c = b.column_by_name(name).unwrap();
    c.as_any()
        .downcast_ref::<UInt32Array>()
        .unwrap()
        .values()
        .to_vec()
}

#[test]
fn cases_round_trip() {
    let dir = TempDir::new();
    let recs: Vec<_> = (0..3).map(record).collect();
    let path = write_cases(&dir.0, "chunk-000", &recs, &meta(2)).unwrap();
    assert_eq!(path, dir.0.join("cases").join("chunk-000.parquet"));
    // Only the finished file is left in the table folder.
    let files: Vec<_> = fs::read_dir(dir.0.join("cases"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(files, ["chunk-000.parquet"]);

    let (b, kv) = read(&path);
    assert_eq!(b.num_rows(), 3);
    let tail = "x_mean x_rms x_std x_min x_max regime impacts_per_period period lyap_1 \
                lyap_2 lyap_sum_residual class reason status transient record steps rejected \
                retaken evals x_end v_end";
    let head = ["chain", "index", "form", "ste"].map(String::from);
    let want: Vec<String> = (head.into_iter())
        .chain(Params::names(2))
        .chain(tail.split_whitespace().map(String::from))
        .collect();
    assert_eq!(names(&b), want);
    let schema = b.schema();
    for f in schema.fields() {
        let want = match f.name().as_str() {
            "chain" | "steps" | "rejected" | "retaken" | "evals" => DataType::UInt64,
            "index" | "period" | "transient" | "record" => DataType::UInt32,
            "form" | "ste" | "regime" | "class" | "reason" | "status" => DataType::Utf8,
            _ => DataType::Float64,
        };
        assert_eq!(f.data_type(), &want, "{}", f.name());
    }

    assert_eq!(u64s(&b, "chain"), [10, 11, 12]);
    assert_eq!(u32s(&b, "index"), [0, 1, 2]);
    assert_eq!(strs(&b, "form"), ["absolute"; 3]);
    assert_eq!(strs(&b, "ste"), ["sine"; 3]);
    assert_eq!(f64s(&b, "omega"), [0.5, 0.6, 0.7]);
    assert_eq!(f64s(&b, "k_a2"), [0.0, 0.25, 0.5]);
    assert_eq!(f64s(&b, "phi_k1"), [Params::paper().k[0].phase; 3]);
    assert_eq!(f64s(&b, "n_p"), [10.0; 3]);
    assert_eq!(f64s(&b, "x_min"), [-4.0, -5.0, -6.0]);
    assert_eq!(
        strs(&b, "regime"),
        ["no_impact", "double_sided", "unbounded"]
    );
    assert_eq!(strs(&b, "class"), ["periodic", "chaotic", "unbounded"]);
    assert_eq!(strs(&b, "status"), ["ok", "ok", "diverged"]);
    assert_eq!(u32s(&b, "period"), [1, 2, 3]);
    assert!(f64s(&b, "lyap_2").iter().all(|v| v.is_nan()));
    assert_eq!(b.column_by_name("lyap_2").unwrap().null_count(), 0);
    assert_eq!(u64s(&b, "steps"), [1000, 2000, 3000]);
    assert_eq!(u64s(&b, "rejected"), [0, 7, 14]);
    assert_eq!(u64s(&b, "retaken"), [0, 3, 6]);
    assert_eq!(u64s(&b, "evals"), [6000, 12000, 18000]);
    assert_eq!(f64s(&b, "v_end"), [0.0, -0.25, -0.5]);

    let get = |k: &str| kv.iter().find(|e| e.key == k).and_then(|e| e.value.clone());
    assert_eq!(
        get("gearscan.scenario").as_deref(),
        Some(meta(2).scenario_json.as_str())
    );
    let json: serde_json::Value = serde_json::from_str(&get("gearscan.scenario").unwrap()).unwrap();
    assert_eq!(json["name"], "test");
    assert_eq!(
        get("gearscan.version").as_deref(),
        Some(env!("CARGO_PKG_VERSION"))
    );
    assert!(get("gearscan.commit").is_some());
    assert_eq!(
        get("gearscan.lane_width"),
        Some(crate::lanes::WIDTH.to_string())
    );
    assert_eq!(
        get("gearscan.kernel").as_deref(),
        Some(crate::lanes::KERNEL)
    );
}

#[test]
fn strobe_round_trip() {
    let dir = TempDir::new();
    let recs: Vec<_> = (0..4).map(record).collect();
    let path = write_strobe(&dir.0, "chunk-001", &recs, None, &meta(1)).unwrap();
    let (b, kv) = read(&path);
    // Records 0..4 hold 0, 1, 2, 3 samples.
    assert_eq!(b.num_rows(), 6);
    assert_eq!(names(&b), ["chain", "index", "omega", "k", "x", "v"]);
    assert_eq!(u64s(&b, "chain"), [11, 12, 12, 13, 13, 13]);
    assert_eq!(u32s(&b, "index"), [1, 2, 2, 3, 3, 3]);
    assert_eq!(u32s(&b, "k"), [0, 0, 1, 0, 1, 2]);
    assert_eq!(f64s(&b, "x"), [0.0, 0.0, 1.0, 0.0, 1.0, 2.0]);
    assert_eq!(f64s(&b, "v"), [-1.0, -2.0, -3.0, -3.0, -4.0, -5.0]);
    let omega = f64s(&b, "omega");
    assert!((omega[0] - 0.6).abs() < 1e-15 && (omega[5] - 0.8).abs() < 1e-15);
    assert!(kv.iter().any(|e| e.key == "gearscan.scenario"));
}

#[test]
fn a_trimmed_strobe_keeps_one_period_or_the_last_n_with_their_k() {
    use crate::io::schema::strobe::kept;
    // Ten samples each: period 3, not periodic, period 12 (longer than the record).
    let with = |i: u64, period: u32| CaseRecord {
        period,
        strobe: (0..10)
            .map(|k| (k as f64 + 100.0 * i as f64, 0.0))
            .collect(),
        ..record(i)
    };
    let recs = [with(0, 3), with(1, 0), with(2, 12)];
    let ranges = |keep| recs.iter().map(|r| kept(r, keep)).collect::<Vec<_>>();
    assert_eq!(ranges(None), [0..10, 0..10, 0..10]);
    assert_eq!(ranges(Some(4)), [7..10, 6..10, 0..10]);
    assert_eq!(ranges(Some(1)), [7..10, 9..10, 0..10]);
    assert_eq!(ranges(Some(50)), [7..10, 0..10, 0..10]);
    let dir = TempDir::new();
    let path = write_strobe(&dir.0, "p", &recs, Some(4), &meta(1)).unwrap();
    let (b, _) = read(&path);
    assert_eq!(b.num_rows(), 3 + 4 + 10);
    let mut k: Vec<u32> = vec![7, 8, 9, 6, 7, 8, 9];
    k.extend(0..10);
    assert_eq!(u32s(&b, "k"), k);
    // Each kept sample is the record's sample k.
    let x = f64s(&b, "x");
    let chain = u64s(&b, "chain");
    for ((x, k), c) in x.iter().zip(&k).zip(&chain) {
        assert_eq!(*x, *k as f64 + 100.0 * (c - 10) as f64);
    }
}

#[test]
fn encoded_len_is_the_written_file_size() {
    let dir = TempDir::new();
    let recs: Vec<_> = (0..4).map(record).collect();
    let cols = crate::io::schema::strobe::strobe_columns(&recs, None);
    let path = write_table(&dir.0, "strobe", "p", &cols, &meta(1)).unwrap();
    let len = encoded_len("strobe", &cols, &meta(1)).unwrap();
    assert_eq!(len as u64, fs::metadata(&path).unwrap().len());
}

#[test]
fn extra_columns_come_first() {
    let dir = TempDir::new();
    let recs: Vec<_> = (0..2).map(record).collect();
    let extra = vec![
        Column {
            name: "line".into(),
            values: Values::U64(vec![4, 5]),
        },
        Column {
            name: "direction".into(),
            values: Values::Str(vec!["up".into(), "down".into()]),
        },
    ];
    let path = write_cases_with(&dir.0, "p", extra.clone(), &recs, &meta(2)).unwrap();
    let (b, _) = read(&path);
    assert_eq!(names(&b)[..3], ["line", "direction", "chain"]);
    assert_eq!(u64s(&b, "line"), [4, 5]);
    assert_eq!(strs(&b, "direction"), ["up", "down"]);

    // One value short: refused, and nothing is left behind.
    let mut short = extra;
    short[0].values = Values::U64(vec![4]);
    let e = write_cases_with(&dir.0, "q", short, &recs, &meta(2)).unwrap_err();
    assert!(
        e.to_string().contains("`line` has 1 values for 2 cases"),
        "{e}"
    );
    assert!(!dir.0.join("cases/q.parquet").exists());
    let left = fs::read_dir(dir.0.join("cases")).map_or(0, |d| {
        d.flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(".q.parquet"))
            .count()
    });
    assert_eq!(left, 0, "no temporary left");
}

#[test]
fn refuses_bad_tables() {
    let dir = TempDir::new();
    let recs = [record(1)];
    for part in ["", ".hidden", "a/b", "..", "a\\b"] {
        assert!(
            write_cases(&dir.0, part, &recs, &meta(2)).is_err(),
            "{part:?}"
        );
    }
    // Harmonic 2 of k would be dropped by a table with one harmonic.
    let e = write_cases(&dir.0, "p", &recs, &meta(1)).unwrap_err();
    assert!(e.to_string().contains("2 harmonics"), "{e}");
    let x = Column {
        name: "x".into(),
        values: Values::F64(vec![1.0]),
    };
    let twice = [x.clone(), x];
    let e = write_table(&dir.0, "t", "p", &twice, &meta(1)).unwrap_err();
    assert!(e.to_string().contains("appears twice"), "{e}");
}

#[test]
fn rewriting_a_part_replaces_it() {
    let dir = TempDir::new();
    write_cases(&dir.0, "p", &[record(0), record(1)], &meta(2)).unwrap();
    let path = write_cases(&dir.0, "p", &[record(2)], &meta(2)).unwrap();
    let (b, _) = read(&path);
    assert_eq!(u64s(&b, "chain"), [12]);
}

#[test]
fn empty_tables_keep_their_schema() {
    let dir = TempDir::new();
    let path = write_strobe(&dir.0, "p", &[record(0)], None, &meta(1)).unwrap();
    let b = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap()).unwrap();
    assert_eq!(b.metadata().file_metadata().num_rows(), 0);
    assert_eq!(b.schema().fields().len(), 6);
}

#[test]
fn prepare_output_dir_creates_and_refuses() {
    let dir = TempDir::new();
    // Missing, with missing parents: created, and left empty.
    let fresh = dir.0.join("a/b/out");
    let lock = prepare_output_dir(&fresh).unwrap();
    assert!(fresh.is_dir());
    let names = |d: &Path| -> Vec<String> {
        fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect()
    };
    assert_eq!(names(&fresh), [crate::io::lock::DIR_LOCK]);
    // Held: a second writer is refused, naming the first.
    let e = prepare_output_dir(&fresh).unwrap_err();
    assert!(e.to_string().contains("in use by gearscan pid"), "{e}");
    drop(lock);
    // Existing and empty but for its lock file: accepted.
    drop(prepare_output_dir(&fresh).unwrap());
    // Any other entry, a hidden one too, is refused.
    fs::write(fresh.join(".env"), b"x").unwrap();
    let e = prepare_output_dir(&fresh).unwrap_err();
    assert!(e.to_string().contains("not empty"), "{e}");
    fs::remove_file(fresh.join(".env")).unwrap();

    fs::write(fresh.join("old.parquet"), b"x").unwrap();
    let e = prepare_output_dir(&fresh).unwrap_err();
    assert!(matches!(e, Error::OutputDir { .. }));
    assert!(e.to_string().contains("not empty"), "{e}");

    let file = dir.0.join("a/file");
    fs::write(&file, b"x").unwrap();
    let e = prepare_output_dir(&file).unwrap_err();
    assert!(e.to_string().contains("not a directory"), "{e}");
    let e = prepare_output_dir(&file.join("sub")).unwrap_err();
    assert!(matches!(e, Error::OutputDir { .. }), "{e}");
    assert!(!e.to_string().contains('\n'), "{e}");
}

/// Tables from one real tiny run, for trying `scripts/check_tables.py`:
/// `GEARSCAN_SAMPLE_OUT=/tmp/gs_check cargo test --release --lib
/// output::tests::sample_tables -- --ignored`.
#[test]
#[ignore = "writes sample tables for the Python scripts"]
fn sample_tables() {
    use crate::engine::batch::{Chain, Settings, collect};
    use crate::models::gear::Gear;
    let out = PathBuf::from(std::env::var("GEARSCAN_SAMPLE_OUT").unwrap_or("/tmp/gs_check".into()));
    let _lock = prepare_output_dir(&out).unwrap();
    let chains: Vec<_> = (0..6)
        .map(|i| Chain {
            id: i,
            points: vec![Params {
                omega: 0.4 + 0.05 * i as f64,
                ..Params::paper()
            }],
            start: None,
        })
        .collect();
    let model = Gear::new(
        Form::Relative,
        Ste::Sine,
        chains.iter().flat_map(|c| &c.points),
    );
    let recs = collect::<crate::lanes::Wide, _>(&model, &Settings::default(), &chains, 0);
    let m = Metadata {
        scenario_json: r#"{"name":"sample","omega":[0.4,0.65]}"#.into(),
        harmonics: model.harmonics,
        labels: vec![
            ("form", model.form.to_string()),
            ("ste", model.ste.to_string()),
        ],
    };
    for (part, rs) in [("part-0", &recs[..3]), ("part-1", &recs[3..])] {
        write_cases(&out, part, rs, &m).unwrap();
        write_strobe(&out, part, rs, None, &m).unwrap();
    }
}

/// A branch point whose numbers are all derived from `i`.
fn branch_point(i: u32) -> crate::analysis::continuation::BranchPoint<Params> {
    let f = f64::from(i);
    let mut params = Params {
        omega: 0.7 + 0.01 * f,
        ..Params::paper()
    };
    params.set("k_a2", 0.125 * f).unwrap();
    crate::analysis::continuation::BranchPoint {
        branch: i / 2,
        index: i % 2,
        arclength: 0.5 * f - 1.0,
        params,
        period: 1 + i,
        stable: i % 3 != 1,
        multipliers: [(0.9 - 0.1 * f, 0.25 * f), (-0.5, -0.25 * f)],
        det_residual: 1e-10 * f,
        newton_iterations: 3 + i,
        x_rms: 1.5 + f,
        x_min: -1.0 - f,
        x_max: 2.0 + f,
        regime: [Regime::NoImpact, Regime::SingleSided, Regime::DoubleSided][i as usize % 3],
        u0: (0.25 * f, -0.5 * f),
    }
}

/// A bifurcation whose numbers are all derived from `i`.
fn bifurcation(i: u32) -> crate::analysis::continuation::Bifurcation<Params> {
    use crate::analysis::continuation::{Bifurcation, BifurcationKind};
    let f = f64::from(i);
    let kind = [
        BifurcationKind::Fold,
        BifurcationKind::PeriodDoubling,
        BifurcationKind::Grazing,
    ][i as usize % 3];
    Bifurcation {
        branch: 5 + i,
        kind,
        params: Params {
            omega: 0.8 - 0.01 * f,
            f_p: 0.1 + 0.01 * f,
            ..Params::paper()
        },
        period: 1 << i,
        x_rms: 3.0 + f,
        x_min: -2.0 - f,
        x_max: 4.0 + f,
        multipliers: [(1.0, 0.0), (-1.0 + 0.5 * f, 0.125 * f)],
        u0: (-f, 2.0 * f),
        arclength: -0.75 * f,
        edge: if kind == BifurcationKind::Grazing {
            -1.0
        } else {
            f64::NAN
        },
        child: (kind == BifurcationKind::PeriodDoubling).then_some(9),
    }
}

/// The metadata value of `key` in the first file of `table`.
fn footer(dir: &Path, table: &str, key: &str) -> Option<String> {
    read_metadata(dir, table)
        .unwrap()
        .into_iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v)
}

#[test]
fn branches_round_trip() {
    use crate::io::schema::branches::{PARAMETER_KEY, branches_columns, write_branches};
    let dir = TempDir::new();
    let rows: Vec<_> = (0..4).map(branch_point).collect();
    let m = meta(2);
    let path = write_branches(&dir.0, "part-00000", &rows, &m, "omega").unwrap();
    assert_eq!(path, dir.0.join("branches").join("part-00000.parquet"));
    let (b, _) = read(&path);
    let head = ["branch", "index", "arclength", "form", "ste"].map(String::from);
    let tail = "period stable mu1_re mu1_im mu2_re mu2_im det_residual newton_iterations \
                x_rms x_min x_max regime x0 v0";
    let want: Vec<String> = (head.into_iter())
        .chain(Params::names(2))
        .chain(tail.split_whitespace().map(String::from))
        .collect();
    assert_eq!(names(&b), want);
    for f in b.schema().fields() {
        let want = match f.name().as_str() {
            "branch" | "index" | "period" | "newton_iterations" => DataType::UInt32,
            "stable" => DataType::Boolean,
            "form" | "ste" | "regime" => DataType::Utf8,
            _ => DataType::Float64,
        };
        assert_eq!(f.data_type(), &want, "{}", f.name());
    }

    // Read back through the crate's reader: the columns as written.
    let back = read_table(&dir.0, "branches").unwrap();
    assert_eq!(back, branches_columns(&rows, &m).unwrap());
    let col = |name: &str| &back.iter().find(|c| c.name == name).unwrap().values;
    assert_eq!(col("stable"), &Values::Bool(vec![true, false, true, true]));
    assert_eq!(col("branch"), &Values::U32(vec![0, 0, 1, 1]));
    assert_eq!(col("index"), &Values::U32(vec![0, 1, 0, 1]));
    assert_eq!(col("newton_iterations"), &Values::U32(vec![3, 4, 5, 6]));
    assert_eq!(col("mu1_im"), &Values::F64(vec![0.0, 0.25, 0.5, 0.75]));
    assert_eq!(col("mu2_re"), &Values::F64(vec![-0.5; 4]));
    assert_eq!(col("k_a2"), &Values::F64(vec![0.0, 0.125, 0.25, 0.375]));
    assert_eq!(col("v0"), &Values::F64(vec![0.0, -0.5, -1.0, -1.5]));
    assert_eq!(
        col("regime"),
        &Values::Str(
            ["no_impact", "single_sided", "double_sided", "no_impact"]
                .map(String::from)
                .to_vec()
        )
    );
    assert_eq!(col("form"), &Values::Str(vec!["absolute".into(); 4]));
    assert_eq!(
        footer(&dir.0, "branches", PARAMETER_KEY).as_deref(),
        Some("omega")
    );
    assert_eq!(
        footer(&dir.0, "branches", "gearscan.scenario"),
        Some(m.scenario_json.clone())
    );

    // A second file appends its rows, flags included.
    write_branches(&dir.0, "part-00001", &rows[..1], &m, "omega").unwrap();
    let both = read_table(&dir.0, "branches").unwrap();
    let stable = &both.iter().find(|c| c.name == "stable").unwrap().values;
    assert_eq!(stable, &Values::Bool(vec![true, false, true, true, true]));

    // Harmonic 2 would be dropped by a table with one harmonic.
    let e = branches_columns(&rows, &meta(1)).unwrap_err();
    assert!(
        e.to_string()
            .contains("point 0 of branch 0 has 2 harmonics"),
        "{e}"
    );
}

#[test]
fn bifurcations_round_trip() {
    use crate::io::schema::bifurcations::{bifurcations_columns, write_bifurcations};
    use crate::io::schema::branches::PARAMETER_KEY;
    let dir = TempDir::new();
    let rows: Vec<_> = (0..3).map(bifurcation).collect();
    let m = meta(1);
    let path = write_bifurcations(&dir.0, "part-00000", &rows, &m, "f_p").unwrap();
    let (b, _) = read(&path);
    let tail = "period x_rms x_min x_max mu1_re mu1_im mu2_re mu2_im x0 v0 arclength edge child";
    let want: Vec<String> = (["branch", "kind", "form", "ste"]
        .map(String::from)
        .into_iter())
    .chain(Params::names(1))
    .chain(tail.split_whitespace().map(String::from))
    .collect();
    assert_eq!(names(&b), want);
    for f in b.schema().fields() {
        let want = match f.name().as_str() {
            "branch" | "period" => DataType::UInt32,
            "child" => DataType::Int64,
            "kind" | "form" | "ste" => DataType::Utf8,
            _ => DataType::Float64,
        };
        assert_eq!(f.data_type(), &want, "{}", f.name());
    }
    let back = read_table(&dir.0, "bifurcations").unwrap();
    let col = |name: &str| &back.iter().find(|c| c.name == name).unwrap().values;
    assert_eq!(
        col("kind"),
        &Values::Str(
            ["fold", "period_doubling", "grazing"]
                .map(String::from)
                .to_vec()
        )
    );
    assert_eq!(col("child"), &Values::I64(vec![-1, 9, -1]));
    assert_eq!(col("period"), &Values::U32(vec![1, 2, 4]));
    assert_eq!(col("branch"), &Values::U32(vec![5, 6, 7]));
    assert_eq!(col("f_p"), &Values::F64(vec![0.1, 0.1 + 0.01, 0.1 + 0.02]));
    assert_eq!(col("mu2_im"), &Values::F64(vec![0.0, 0.125, 0.25]));
    let Values::F64(edge) = col("edge") else {
        panic!("edge is f64")
    };
    assert!(
        edge[0].is_nan() && edge[1].is_nan() && edge[2] == -1.0,
        "{edge:?}"
    );
    // Equal up to the NaNs of `edge`, which compare unequal.
    let written = bifurcations_columns(&rows, &m).unwrap();
    assert_eq!(written.len(), back.len());
    for (w, r) in written.iter().zip(&back) {
        assert_eq!(w.name, r.name);
        if w.name != "edge" {
            assert_eq!(w.values, r.values, "{}", w.name);
        }
    }
    assert_eq!(
        footer(&dir.0, "bifurcations", PARAMETER_KEY).as_deref(),
        Some("f_p")
    );
    // An empty table keeps its columns.
    let empty = TempDir::new();
    write_bifurcations::<Params>(&empty.0, "p", &[], &m, "omega").unwrap();
    let cols = read_table(&empty.0, "bifurcations").unwrap();
    assert_eq!(cols.len(), want.len());
    assert!(cols.iter().all(|c| c.values.is_empty()));
}

#[test]
fn extra_footer_keys_are_written_once() {
    let dir = TempDir::new();
    let x = [Column {
        name: "x".into(),
        values: Values::Bool(vec![false, true]),
    }];
    write_table_with(&dir.0, "t", "p", &x, &meta(1), &[("k", "v".into())]).unwrap();
    assert_eq!(footer(&dir.0, "t", "k").as_deref(), Some("v"));
    assert_eq!(read_table(&dir.0, "t").unwrap(), x);
    let e = write_table_with(
        &dir.0,
        "t",
        "q",
        &x,
        &meta(1),
        &[("gearscan.version", "0".into())],
    )
    .unwrap_err();
    assert!(e.to_string().contains("appears twice"), "{e}");
    assert!(!dir.0.join("t/q.parquet").exists());
}
