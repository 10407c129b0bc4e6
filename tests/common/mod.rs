//! Helpers shared by the integration tests: building cases and chains,
//! running them on a chosen lane type, and comparing records bit for bit.

use gearscan::engine::batch::{Chain, Method, Periods, Settings, collect};
use gearscan::engine::record::CaseRecord;
use gearscan::lanes::Real;
use gearscan::models::gear::{Form, Gear, Params, Ste};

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

/// The default settings (DP5 at 1e-8, Lyapunov on) with fixed periods.
pub fn settings(transient: u32, record: u32) -> Settings {
    Settings {
        transient: Periods::Fixed(transient),
        record: Periods::Fixed(record),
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
pub fn table_rows(dir: &std::path::Path, table: &str) -> Option<(Vec<String>, Vec<Vec<u64>>)> {
    use gearscan::io::table::Values;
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
                })
                .collect()
        })
        .collect();
    rows.sort();
    Some((names, rows))
}

/// Assert that `a` and `b` hold the same rows in each of `tables` (see
/// [`table_rows`]).
pub fn assert_same_tables(a: &std::path::Path, b: &std::path::Path, tables: &[&str]) {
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
