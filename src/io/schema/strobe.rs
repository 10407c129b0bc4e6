//! The `strobe` table: `chain, index, omega, k, x, v`, one row per
//! stroboscopic sample (x, x′) at the end of each recorded period. Sweeps
//! prepend `line` and `direction`. Bifurcation diagrams and Poincaré maps
//! are queries on it.
//!
//! A scenario's `strobe = N` (`--strobe N`) trims the table, and only the
//! table ([`kept`]): a periodic case keeps its last period, any other its
//! last N samples, each with its own `k`.

use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::engine::record::CaseRecord;
use crate::error::Result;
use crate::io::parquet::write_table;
use crate::io::table::{Column, Metadata, Values};
use crate::models::Named;

/// Name of the table with one row per stroboscopic sample.
pub const TABLE: &str = "strobe";

/// The samples of `r` the table keeps when at most `keep` are asked
/// (`None`: all): the last `r.period` of a periodic case (one whole orbit,
/// whatever `keep`), the last `keep` of any other; as indices into
/// `r.strobe`, which are the rows' `k`.
pub fn kept<P>(r: &CaseRecord<P>, keep: Option<u32>) -> Range<usize> {
    let n = r.strobe.len();
    let want = match keep {
        None => n,
        Some(_) if r.period > 0 => r.period as usize,
        Some(k) => k as usize,
    };
    n.saturating_sub(want)..n
}

/// The columns of the `strobe` table: one row per kept sample ([`kept`])
/// of each record, in record order, `k` the sample's number within its
/// record (from 0, so a trimmed record's rows keep their `k`).
pub fn strobe_columns<P: Named>(records: &[CaseRecord<P>], keep: Option<u32>) -> Vec<Column> {
    strobe_columns_by(records, keep, |p| {
        p.get("omega").expect("every model has ω")
    })
}

/// [`strobe_columns`] for the records of any model, `omega` giving a
/// case's forcing frequency.
pub fn strobe_columns_by<P>(
    records: &[CaseRecord<P>],
    keep: Option<u32>,
    omega: impl Fn(&P) -> f64,
) -> Vec<Column> {
    type Row<'a, P> = (&'a CaseRecord<P>, u32, (f64, f64));
    let rows: Vec<Row<P>> = records
        .iter()
        .flat_map(|r| {
            let ks = kept(r, keep);
            (ks.start as u32..)
                .zip(&r.strobe[ks])
                .map(move |(k, &s)| (r, k, s))
        })
        .collect();
    vec![
        Column::of("chain", &rows, |r: &Row<P>| r.0.chain, Values::U64),
        Column::of("index", &rows, |r: &Row<P>| r.0.index, Values::U32),
        Column::of("omega", &rows, |r: &Row<P>| omega(&r.0.params), Values::F64),
        Column::of("k", &rows, |r: &Row<P>| r.1, Values::U32),
        Column::of("x", &rows, |r: &Row<P>| r.2.0, Values::F64),
        Column::of("v", &rows, |r: &Row<P>| r.2.1, Values::F64),
    ]
}

/// Write the kept strobe samples ([`kept`]) of `records` as
/// `DIR/strobe/<part>.parquet`.
pub fn write_strobe<P: Named>(
    dir: &Path,
    part: &str,
    records: &[CaseRecord<P>],
    keep: Option<u32>,
    meta: &Metadata,
) -> Result<PathBuf> {
    write_table(dir, TABLE, part, &strobe_columns(records, keep), meta)
}

/// The strobe rows of one record's samples `samples`, numbered from `k0`
/// (a window of its record), at forcing frequency `omega`.
pub fn samples_columns<P>(
    r: &CaseRecord<P>,
    omega: f64,
    k0: u32,
    samples: &[(f64, f64)],
) -> Vec<Column> {
    let n = samples.len();
    let f64s = |name: &str, v: Vec<f64>| Column {
        name: name.into(),
        values: Values::F64(v),
    };
    vec![
        Column {
            name: "chain".into(),
            values: Values::U64(vec![r.chain; n]),
        },
        Column {
            name: "index".into(),
            values: Values::U32(vec![r.index; n]),
        },
        f64s("omega", vec![omega; n]),
        Column {
            name: "k".into(),
            values: Values::U32((k0..k0 + n as u32).collect()),
        },
        f64s("x", samples.iter().map(|q| q.0).collect()),
        f64s("v", samples.iter().map(|q| q.1).collect()),
    ]
}
