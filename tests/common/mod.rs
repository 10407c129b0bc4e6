//! Helpers shared by the integration tests: building cases and chains,
//! running them on a chosen lane type, comparing records bit for bit,
//! running the binary, and reading and checking its tables (Rust only).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use assert_cmd::cargo::cargo_bin_cmd;
use gearscan::engine::batch::{Chain, Method, Periods, Settings, collect};
use gearscan::engine::record::CaseRecord;
use gearscan::io::table::{Column, Values};
use gearscan::lanes::Real;
use gearscan::models::gear::{Form, Gear, Params, Ste};
use gearscan::plan::scenario::Scenario;

/// A record of the gear model.
pub type Record = CaseRecord<Params>;

/// A preset with some parameters overridden by their MODEL.md names.
pub fn params(preset: &str, set: &[(&str, f64)]) -> Params {
    let mut p = Params::preset(preset).expect("a built-in preset");
    for &(name, value) in set {
        p.set(name, value).expect("a valid parameter");
    }
    p
}

/// The always-in-contact linear case: no stiffness or radius fluctuation and
/// a load so large that x stays far above the backlash edge (x > 1).
pub fn linear(omega: f64) -> Params {
    params(
        "paper",
        &[
            ("omega", omega),
            ("f_p", 20.0),
            ("k_a1", 0.0),
            ("lambda_pa1", 0.0),
            ("lambda_ga1", 0.0),
        ],
    )
}

/// The default settings (DP5 at 1e-8, Lyapunov on) with fixed periods
/// (and so no extended records).
pub fn settings(transient: u32, record: u32) -> Settings {
    Settings {
        transient: Periods::Fixed(transient),
        record: Periods::Fixed(record),
        extend: 0,
        ..Settings::default()
    }
}

/// [`settings`] with DP5 at `rtol = atol = tol`.
pub fn settings_tol(transient: u32, record: u32, tol: f64) -> Settings {
    Settings {
        method: Method::Dp54 {
            rtol: tol,
            atol: tol,
        },
        ..settings(transient, record)
    }
}

/// A chain of one case.
pub fn single(id: u64, p: Params, start: Option<(f64, f64)>) -> Chain<Params> {
    Chain {
        id,
        points: vec![p],
        start,
    }
}

/// Run `chains` with lane type `R` on `threads` threads, the model built for
/// exactly these chains' cases.
pub fn run<R: Real>(
    form: Form,
    ste: Ste,
    s: &Settings,
    chains: &[Chain<Params>],
    threads: usize,
) -> Vec<Record> {
    let model = Gear::new(form, ste, chains.iter().flat_map(|c| &c.points));
    collect::<R, _>(&model, s, chains, threads)
}

/// [`run`] with the relative form and the sine STE.
pub fn run_rel<R: Real>(s: &Settings, chains: &[Chain<Params>], threads: usize) -> Vec<Record> {
    run::<R>(Form::Relative, Ste::Sine, s, chains, threads)
}

/// |a − b| / |b|.
pub fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Every numeric and categorical field of a record except its position
/// (chain id, index), as (name, bits): floats by `to_bits` (NaN-safe), the
/// strobe samples one by one.
pub fn fingerprint(r: &Record) -> Vec<(String, u64)> {
    let mut v: Vec<(String, u64)> = [
        ("x_mean", r.x_mean),
        ("x_rms", r.x_rms),
        ("x_std", r.x_std),
        ("x_min", r.x_min),
        ("x_max", r.x_max),
        ("impacts_per_period", r.impacts_per_period),
        ("lyap_1", r.lyap_1),
        ("lyap_2", r.lyap_2),
        ("lyap_sum_residual", r.lyap_sum_residual),
        ("x_end", r.x_end),
        ("v_end", r.v_end),
    ]
    .into_iter()
    .map(|(n, x)| (n.to_string(), x.to_bits()))
    .collect();
    v.extend([
        ("period".to_string(), r.period as u64),
        ("transient".to_string(), r.transient as u64),
        ("record".to_string(), r.record as u64),
        ("steps".to_string(), r.steps),
        ("rejected".to_string(), r.rejected),
        ("retaken".to_string(), r.retaken),
        ("evals".to_string(), r.evals),
        ("regime".to_string(), r.regime as u64),
        ("class".to_string(), r.class as u64),
        ("status".to_string(), r.status as u64),
        ("strobe.len".to_string(), r.strobe.len() as u64),
    ]);
    for (k, &(x, xd)) in r.strobe.iter().enumerate() {
        v.push((format!("strobe[{k}].x"), x.to_bits()));
        v.push((format!("strobe[{k}].v"), xd.to_bits()));
    }
    v
}

/// Panic with the first differing field unless `a` and `b` are bitwise equal
/// (positions aside) and hold the same parameters.
pub fn assert_bitwise(a: &Record, b: &Record, what: &str) {
    assert_eq!(a.params, b.params, "{what}: records of different cases");
    for ((name, x), (_, y)) in fingerprint(a).into_iter().zip(fingerprint(b)) {
        assert!(
            x == y,
            "{what}: {name} differs: {:e} vs {:e} (bits {x:#x} vs {y:#x}; ω = {})",
            f64::from_bits(x),
            f64::from_bits(y),
            a.params.omega
        );
    }
}

/// [`assert_bitwise`] over two lists in the same order.
pub fn assert_all_bitwise(a: &[Record], b: &[Record], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: record counts");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert_bitwise(x, y, &format!("{what} [{k}]"));
    }
}

/// Panic unless `a` and `b` agree: status, regime, class, period and impacts
/// exactly; x observables, end state and strobe samples within `x_tol` of
/// max(1, |x|); each exponent within `lyap_tol` and their sum within 1e-8.
/// Returns the largest difference of the x observables, scaled.
pub fn assert_close(a: &Record, b: &Record, x_tol: f64, lyap_tol: f64, what: &str) -> f64 {
    let w = format!("{what} (ω = {})", a.params.omega);
    assert_eq!(a.params, b.params, "{w}: records of different cases");
    assert_eq!(
        (a.status, a.regime, a.class, a.period),
        (b.status, b.regime, b.class, b.period),
        "{w}"
    );
    assert_eq!(a.impacts_per_period, b.impacts_per_period, "{w}");
    let scale = a.x_max.abs().max(a.x_min.abs()).max(1.0);
    let mut pairs = vec![
        ("x_mean", a.x_mean, b.x_mean),
        ("x_rms", a.x_rms, b.x_rms),
        ("x_std", a.x_std, b.x_std),
        ("x_min", a.x_min, b.x_min),
        ("x_max", a.x_max, b.x_max),
        ("x_end", a.x_end, b.x_end),
        ("v_end", a.v_end, b.v_end),
    ];
    assert_eq!(a.strobe.len(), b.strobe.len(), "{w}");
    for (p, q) in a.strobe.iter().zip(&b.strobe) {
        pairs.push(("strobe x", p.0, q.0));
        pairs.push(("strobe x′", p.1, q.1));
    }
    let mut worst = 0.0f64;
    for (name, x, y) in pairs {
        let d = (x - y).abs() / scale;
        worst = worst.max(d);
        assert!(d <= x_tol, "{w}: {name} {x} vs {y}: {d:.1e} > {x_tol:e}");
    }
    for (name, x, y) in [
        ("lyap_1", a.lyap_1, b.lyap_1),
        ("lyap_2", a.lyap_2, b.lyap_2),
    ] {
        assert!((x - y).abs() <= lyap_tol, "{w}: {name} {x} vs {y}");
    }
    let (sa, sb) = (a.lyap_1 + a.lyap_2, b.lyap_1 + b.lyap_2);
    assert!((sa - sb).abs() <= 1e-8, "{w}: λ₁ + λ₂ {sa} vs {sb}");
    worst
}

/// The rows of table `table` in `dir` as comparable keys (f64 by their
/// bits, NaN equal to NaN), sorted: two runs agree when they wrote the same
/// rows, whatever the chunking of the files. `None` if the table has no
/// files.
pub fn table_rows(dir: &Path, table: &str) -> Option<(Vec<String>, Vec<Vec<u64>>)> {
    if gearscan::io::parquet::table_files(dir, table)
        .ok()?
        .is_empty()
    {
        return None;
    }
    let cols = gearscan::io::parquet::read_table(dir, table).expect("a readable table");
    let names = cols.iter().map(|c| c.name.clone()).collect();
    let n = cols.first().map_or(0, |c| c.values.len());
    let hash = |s: &str| {
        s.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        })
    };
    let mut rows: Vec<Vec<u64>> = (0..n)
        .map(|i| {
            cols.iter()
                .map(|c| match &c.values {
                    Values::U32(v) => u64::from(v[i]),
                    Values::U64(v) => v[i],
                    Values::I64(v) => v[i] as u64,
                    Values::F64(v) if v[i].is_nan() => f64::NAN.to_bits(),
                    Values::F64(v) => v[i].to_bits(),
                    Values::Str(v) => hash(&v[i]),
                    Values::Bool(v) => u64::from(v[i]),
                })
                .collect()
        })
        .collect();
    rows.sort();
    Some((names, rows))
}

/// Assert that `a` and `b` hold the same rows in each of `tables` (see
/// [`table_rows`]).
pub fn assert_same_tables(a: &Path, b: &Path, tables: &[&str]) {
    for t in tables {
        let (ra, rb) = (table_rows(a, t), table_rows(b, t));
        assert_eq!(
            ra.is_some(),
            rb.is_some(),
            "table {t} in only one of {a:?}, {b:?}"
        );
        if let (Some((na, ra)), Some((nb, rb))) = (ra, rb) {
            assert_eq!(na, nb, "columns of {t}");
            assert_eq!(ra.len(), rb.len(), "rows of {t}");
            if let Some(i) = (0..ra.len()).find(|&i| ra[i] != rb[i]) {
                panic!("{t}: sorted row {i} differs between {a:?} and {b:?}");
            }
        }
    }
}

/// A built-in preset's scenario at one ω, without its sweep.
pub fn scenario(preset: &str, omega: f64) -> Scenario {
    let mut s = gearscan::io::scenario_file::preset(preset).expect("a built-in preset");
    s.sweep = None;
    s.params.omega = omega;
    s
}

/// The gearscan binary of this build, to add arguments to.
pub fn gearscan() -> assert_cmd::Command {
    cargo_bin_cmd!("gearscan")
}

/// Run gearscan with `args`; panics with its stderr unless it succeeds;
/// returns its stdout.
pub fn stdout(args: &[&str]) -> String {
    let out = gearscan().args(args).output().expect("runs");
    assert!(
        out.status.success(),
        "gearscan {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

/// A fresh, not yet existing directory under the system temp dir, named
/// after `name`, this process and a counter: no two calls of one test run
/// get the same directory, whichever test file they are in.
pub fn fresh(name: &str) -> PathBuf {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!("gearscan-test-{}-{n}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The values of column `name` of `table` (as [`read_table`] gives it).
///
/// [`read_table`]: gearscan::io::parquet::read_table
pub fn column<'a>(table: &'a [Column], name: &str) -> &'a Values {
    &table
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no column `{name}`"))
        .values
}

/// Column `name` of `table` as floats; panics unless it is `F64`.
pub fn floats<'a>(table: &'a [Column], name: &str) -> &'a [f64] {
    match column(table, name) {
        Values::F64(v) => v,
        other => panic!("`{name}` is not F64: {other:?}"),
    }
}

/// Column `name` of `table` as unsigned integers (`U32` or `U64`).
pub fn uints(table: &[Column], name: &str) -> Vec<u64> {
    match column(table, name) {
        Values::U32(v) => v.iter().map(|&x| u64::from(x)).collect(),
        Values::U64(v) => v.clone(),
        other => panic!("`{name}` is not unsigned: {other:?}"),
    }
}

/// Column `name` of `table` as signed integers; panics unless it is `I64`.
pub fn ints<'a>(table: &'a [Column], name: &str) -> &'a [i64] {
    match column(table, name) {
        Values::I64(v) => v,
        other => panic!("`{name}` is not I64: {other:?}"),
    }
}

/// Column `name` of `table` as text; panics unless it is `Str`.
pub fn strs<'a>(table: &'a [Column], name: &str) -> &'a [String] {
    match column(table, name) {
        Values::Str(v) => v,
        other => panic!("`{name}` is not Str: {other:?}"),
    }
}

/// The kind of a column [`check_tables`] requires.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// `U32` or `U64` (any unsigned Parquet integer per file).
    Uint,
    /// `I64` (any signed Parquet integer per file).
    Int,
    /// `F64` (any Parquet float per file).
    Float,
    /// `Str` (UTF-8).
    Str,
    /// `Bool` (Boolean).
    Bool,
}

impl Kind {
    fn fits(self, v: &Values) -> bool {
        matches!(
            (self, v),
            (Kind::Uint, Values::U32(_) | Values::U64(_))
                | (Kind::Int, Values::I64(_))
                | (Kind::Float, Values::F64(_))
                | (Kind::Str, Values::Str(_))
                | (Kind::Bool, Values::Bool(_))
        )
    }

    fn fits_arrow(self, t: &arrow_schema::DataType) -> bool {
        use arrow_schema::DataType as D;
        match self {
            Kind::Uint => matches!(t, D::UInt8 | D::UInt16 | D::UInt32 | D::UInt64),
            Kind::Int => matches!(t, D::Int8 | D::Int16 | D::Int32 | D::Int64),
            Kind::Float => matches!(t, D::Float16 | D::Float32 | D::Float64),
            Kind::Str => matches!(t, D::Utf8 | D::LargeUtf8),
            Kind::Bool => matches!(t, D::Boolean),
        }
    }
}

/// The name of `v`'s variant.
fn variant(v: &Values) -> &'static str {
    match v {
        Values::U32(_) => "U32",
        Values::U64(_) => "U64",
        Values::I64(_) => "I64",
        Values::F64(_) => "F64",
        Values::Str(_) => "Str",
        Values::Bool(_) => "Bool",
    }
}

/// The gear model's own columns, which a zoo model's tables (with a `model`
/// column naming it) have instead of its parameters.
const GEAR_ONLY: [&str; 16] = [
    "form",
    "ste",
    "xi",
    "eta",
    "f_p",
    "e_0",
    "a",
    "n_p",
    "lambda_pa1",
    "phi_p1",
    "lambda_ga1",
    "phi_g1",
    "k_a1",
    "phi_k1",
    "e_r1",
    "phi_r1",
];

/// The columns every file of `table` has, by kind (`scripts/check_tables.py`'s
/// `REQUIRED`); empty for tables checked for readability and metadata only.
fn required(table: &str) -> Vec<(&'static str, Kind)> {
    use Kind::*;
    let v: &[(&str, Kind)] = match table {
        "cases" => &[
            ("chain", Uint),
            ("index", Uint),
            ("form", Str),
            ("ste", Str),
            ("omega", Float),
            ("xi", Float),
            ("eta", Float),
            ("f_p", Float),
            ("e_0", Float),
            ("a", Float),
            ("n_p", Float),
            ("lambda_pa1", Float),
            ("phi_p1", Float),
            ("lambda_ga1", Float),
            ("phi_g1", Float),
            ("k_a1", Float),
            ("phi_k1", Float),
            ("e_r1", Float),
            ("phi_r1", Float),
            ("x_mean", Float),
            ("x_rms", Float),
            ("x_std", Float),
            ("x_min", Float),
            ("x_max", Float),
            ("regime", Str),
            ("impacts_per_period", Float),
            ("period", Uint),
            ("lyap_1", Float),
            ("lyap_2", Float),
            ("lyap_sum_residual", Float),
            ("class", Str),
            ("status", Str),
            ("transient", Uint),
            ("record", Uint),
            ("steps", Uint),
            ("rejected", Uint),
            ("x_end", Float),
            ("v_end", Float),
        ],
        "strobe" => &[
            ("chain", Uint),
            ("index", Uint),
            ("omega", Float),
            ("k", Uint),
            ("x", Float),
            ("v", Float),
        ],
        "basins" => &[
            ("omega", Float),
            ("ix", Uint),
            ("iv", Uint),
            ("x0", Float),
            ("v0", Float),
            ("label", Int),
            ("period", Uint),
            ("class", Str),
            ("x_rms", Float),
            ("periods", Uint),
            ("rounds", Uint),
        ],
        "attractors" => &[
            ("omega", Float),
            ("label", Int),
            ("period", Uint),
            ("regime", Str),
            ("class", Str),
            ("x_mean", Float),
            ("x_rms", Float),
            ("x_min", Float),
            ("x_max", Float),
            ("lyap_1", Float),
            ("basin_fraction", Float),
            ("count", Uint),
            ("x0", Float),
            ("v0", Float),
            ("orbit_x", Str),
            ("orbit_v", Str),
        ],
        "windows" => &[
            ("line", Uint),
            ("source", Str),
            ("omega_lo", Float),
            ("omega_hi", Float),
            ("points", Uint),
            ("confirmed", Bool),
        ],
        "starts" => &[
            ("start", Uint),
            ("x0", Float),
            ("v0", Float),
            ("label", Int),
            ("omega", Float),
            ("x_rms", Float),
            ("period", Uint),
            ("status", Str),
        ],
        "branches" => &[
            ("branch", Uint),
            ("index", Uint),
            ("arclength", Float),
            ("omega", Float),
            ("period", Uint),
            ("stable", Bool),
            ("mu1_re", Float),
            ("mu1_im", Float),
            ("mu2_re", Float),
            ("mu2_im", Float),
            ("det_residual", Float),
            ("newton_iterations", Uint),
            ("x_rms", Float),
            ("x_min", Float),
            ("x_max", Float),
            ("regime", Str),
            ("x0", Float),
            ("v0", Float),
        ],
        "bifurcations" => &[
            ("branch", Uint),
            ("kind", Str),
            ("omega", Float),
            ("period", Uint),
            ("x_rms", Float),
            ("x_min", Float),
            ("x_max", Float),
            ("mu1_re", Float),
            ("mu1_im", Float),
            ("mu2_re", Float),
            ("mu2_im", Float),
            ("x0", Float),
            ("v0", Float),
            ("arclength", Float),
            ("edge", Float),
            ("child", Int),
        ],
        "trace" => &[
            ("t", Float),
            ("period", Uint),
            ("phase", Float),
            ("x", Float),
            ("xd", Float),
            ("y", Float),
            ("yd", Float),
            ("e", Float),
            ("contact", Str),
        ],
        _ => &[],
    };
    v.to_vec()
}

/// The names gearscan writes into its text columns.
const KNOWN_VALUES: [(&str, &[&str]); 8] = [
    ("form", &["relative", "absolute"]),
    ("ste", &["sine", "parabolic"]),
    (
        "regime",
        &["no_impact", "single_sided", "double_sided", "unbounded"],
    ),
    (
        "class",
        &[
            "periodic",
            "quasi_periodic",
            "chaotic",
            "unconverged",
            "aperiodic",
            "unbounded",
        ],
    ),
    ("status", &["ok", "diverged", "stalled"]),
    ("contact", &["back", "free", "drive"]),
    ("source", &["sweeps", "starts"]),
    ("kind", &["fold", "period_doubling", "grazing"]),
];

/// The metadata keys every file carries.
const META_KEYS: [&str; 5] = [
    "gearscan.scenario",
    "gearscan.version",
    "gearscan.commit",
    "gearscan.lane_width",
    "gearscan.kernel",
];

/// What `scripts/check_tables.py` checks with DuckDB and pandas, in Rust:
/// each of `tables` in `dir` is a folder with at least one `*.parquet`
/// file; the table reads whole with [`read_table`] and each file reads on
/// its own (the parquet crate); the columns every such table has
/// ([`required`]; a zoo model's tables, with a `model` column, without the
/// gear model's own) are there with the right [`Values`] variant in the
/// table and type in every file; the text columns hold known names; every
/// file's metadata has the [`META_KEYS`], `gearscan.scenario` as JSON, the
/// same scenario in every file of every table ([`read_metadata`] agreeing
/// for the first file); and the `cases` table has `expect_cases` rows when
/// given. Panics naming every problem found.
///
/// [`read_table`]: gearscan::io::parquet::read_table
/// [`read_metadata`]: gearscan::io::parquet::read_metadata
pub fn check_tables(dir: &Path, tables: &[&str], expect_cases: Option<usize>) {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let mut problems: Vec<String> = Vec::new();
    let mut scenarios: Vec<String> = Vec::new();
    if expect_cases.is_some() && !tables.contains(&"cases") {
        problems.push("expect_cases needs the cases table".into());
    }
    for &table in tables {
        let folder = dir.join(table);
        if !folder.is_dir() {
            problems.push(format!("{table}: no folder {}", folder.display()));
            continue;
        }
        let files = match gearscan::io::parquet::table_files(dir, table) {
            Ok(f) if f.is_empty() => {
                problems.push(format!(
                    "{table}: no *.parquet files in {}",
                    folder.display()
                ));
                continue;
            }
            Ok(f) => f,
            Err(e) => {
                problems.push(format!("{table}: {e}"));
                continue;
            }
        };
        let cols = match gearscan::io::parquet::read_table(dir, table) {
            Ok(c) => c,
            Err(e) => {
                problems.push(format!("{table}: does not read as a table: {e}"));
                continue;
            }
        };
        let rows = cols.first().map_or(0, |c| c.values.len());
        if let Some(c) = cols.iter().find(|c| c.values.len() != rows) {
            problems.push(format!(
                "{table}: column `{}` has {} rows, not {rows}",
                c.name,
                c.values.len()
            ));
        }
        match expect_cases {
            Some(n) if table == "cases" && rows != n => {
                problems.push(format!("cases: {rows} rows, expected {n}"));
            }
            _ => {}
        }
        let zoo = cols.iter().any(|c| c.name == "model");
        let required: Vec<(&str, Kind)> = required(table)
            .into_iter()
            .filter(|(c, _)| !(zoo && GEAR_ONLY.contains(c)))
            .collect();
        for &(name, kind) in &required {
            match cols.iter().find(|c| c.name == name) {
                None => problems.push(format!("{table}: column `{name}` is missing")),
                Some(c) if !kind.fits(&c.values) => problems.push(format!(
                    "{table}: column `{name}` reads as {}, expected {kind:?}",
                    variant(&c.values)
                )),
                Some(_) => {}
            }
        }
        for (name, known) in KNOWN_VALUES {
            if !required.iter().any(|&(c, _)| c == name) {
                continue;
            }
            if let Some(Values::Str(v)) = cols.iter().find(|c| c.name == name).map(|c| &c.values) {
                let mut unknown: Vec<&String> =
                    v.iter().filter(|s| !known.contains(&s.as_str())).collect();
                unknown.sort();
                unknown.dedup();
                if !unknown.is_empty() {
                    problems.push(format!(
                        "{table}: column `{name}` holds unknown values {unknown:?}"
                    ));
                }
            }
        }
        // Every file on its own: its schema, its rows, its footer.
        let mut file_rows = 0;
        let mut first_kv: Option<Vec<(String, String)>> = None;
        for f in &files {
            let name = f.file_name().unwrap_or_default().to_string_lossy();
            let builder = match std::fs::File::open(f)
                .map_err(|e| e.to_string())
                .and_then(|file| {
                    ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| e.to_string())
                }) {
                Ok(b) => b,
                Err(e) => {
                    problems.push(format!("{table}: {name} does not read: {e}"));
                    continue;
                }
            };
            let schema = builder.schema().clone();
            for &(column, kind) in &required {
                match schema.field_with_name(column) {
                    Err(_) => problems.push(format!("{table}: {name} lacks column `{column}`")),
                    Ok(field) if !kind.fits_arrow(field.data_type()) => problems.push(format!(
                        "{table}: {name}: column `{column}` is {}, expected {kind:?}",
                        field.data_type()
                    )),
                    Ok(_) => {}
                }
            }
            let kv: Vec<(String, String)> = builder
                .metadata()
                .file_metadata()
                .key_value_metadata()
                .cloned()
                .unwrap_or_default()
                .into_iter()
                .map(|e| (e.key, e.value.unwrap_or_default()))
                .collect();
            let get = |k: &str| kv.iter().find(|(key, _)| key == k).map(|(_, v)| v.clone());
            let missing: Vec<&str> = META_KEYS.into_iter().filter(|k| get(k).is_none()).collect();
            if !missing.is_empty() {
                problems.push(format!("{table}: {name} lacks metadata {missing:?}"));
            } else {
                let json = get("gearscan.scenario").unwrap_or_default();
                match serde_json::from_str::<serde_json::Value>(&json) {
                    Ok(_) => {
                        if !scenarios.contains(&json) {
                            scenarios.push(json);
                        }
                    }
                    Err(e) => problems.push(format!(
                        "{table}: {name}: gearscan.scenario is not JSON ({e})"
                    )),
                }
            }
            match builder.build() {
                Ok(reader) => {
                    for batch in reader {
                        match batch {
                            Ok(b) => file_rows += b.num_rows(),
                            Err(e) => problems.push(format!("{table}: {name}: {e}")),
                        }
                    }
                }
                Err(e) => problems.push(format!("{table}: {name}: {e}")),
            }
            first_kv.get_or_insert(kv);
        }
        if file_rows != rows {
            problems.push(format!(
                "{table}: its files hold {file_rows} rows, the table {rows}"
            ));
        }
        match gearscan::io::parquet::read_metadata(dir, table) {
            Ok(kv) if Some(&kv) != first_kv.as_ref() => problems.push(format!(
                "{table}: read_metadata differs from the first file's footer"
            )),
            Ok(_) => {}
            Err(e) => problems.push(format!("{table}: read_metadata: {e}")),
        }
    }
    if scenarios.len() > 1 {
        problems.push(format!(
            "the files carry {} different scenarios",
            scenarios.len()
        ));
    }
    assert!(
        problems.is_empty(),
        "check_tables({}, {tables:?}): {} problem(s):\n  - {}",
        dir.display(),
        problems.len(),
        problems.join("\n  - ")
    );
}

/// How many times gearscan run with `args` makes each syscall of `calls`
/// (counted by `strace -f`); the run must succeed. For fault injection
/// with [`killed_at`].
pub fn count_syscalls(calls: &[&'static str], args: &[String]) -> Vec<(&'static str, usize)> {
    assert!(
        std::process::Command::new("strace")
            .arg("-V")
            .output()
            .is_ok(),
        "strace is needed (scripts/setup.sh installs it)"
    );
    let log = fresh("strace.log");
    let o = std::process::Command::new("strace")
        .args(["-f", "-qq", "-o"])
        .arg(&log)
        .arg(format!("-etrace={}", calls.join(",")))
        .arg(env!("CARGO_BIN_EXE_gearscan"))
        .args(args)
        .output()
        .expect("strace runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&log).expect("the strace log");
    std::fs::remove_file(&log).expect("the strace log is removed");
    calls
        .iter()
        .map(|&call| {
            // A call strace split around another counts once.
            let n = text
                .lines()
                .filter(|l| {
                    !l.contains("resumed")
                        && l.split_whitespace()
                            .nth(1)
                            .is_some_and(|c| c.starts_with(&format!("{call}(")))
                })
                .count();
            (call, n)
        })
        .collect()
}

/// Run gearscan with `args`, killed (SIGKILL, by strace's fault injection)
/// at its `when`-th call of syscall `call`; panics unless it was killed.
pub fn killed_at(call: &str, when: usize, args: &[String]) {
    let o = std::process::Command::new("strace")
        .args(["-f", "-qq", "-o", "/dev/null"])
        .arg(format!("-einject={call}:signal=KILL:when={when}"))
        .arg(env!("CARGO_BIN_EXE_gearscan"))
        .args(args)
        .output()
        .expect("strace runs");
    // strace reports the tracee's death by its signal.
    assert!(
        !o.status.success(),
        "{call} #{when}: the run was not killed"
    );
}
