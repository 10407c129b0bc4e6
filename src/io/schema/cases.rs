//! The `cases` table: one row per case, `chain, index`, the model's
//! identifying columns (`form, ste` for the gear model), every parameter by
//! name, then the statistics ([`stat_columns`]). Columns that only some runs
//! have (a sweep's `line` and `direction`, multi-start's `attractors` and
//! `label`) are placed first ([`write_cases_with`]).

use std::path::{Path, PathBuf};

use crate::engine::record::CaseRecord;
use crate::error::{Error, Result};
use crate::io::parquet::write_table;
use crate::io::table::{Column, Metadata, Values};
use crate::models::Named;

/// Name of the table with one row per case.
pub const TABLE: &str = "cases";

/// The columns of the `cases` table for `records`, in table order.
///
/// Returns an error if a record has more harmonics than `meta.harmonics`,
/// whose parameters would otherwise be silently left out.
pub fn cases_columns<P: Named>(records: &[CaseRecord<P>], meta: &Metadata) -> Result<Vec<Column>> {
    type R<P> = CaseRecord<P>;
    if let Some(r) = records
        .iter()
        .find(|r| r.params.harmonics() > meta.harmonics.max(1))
    {
        return Err(Error::Write {
            path: PathBuf::from(TABLE),
            why: format!(
                "case {} has {} harmonics but the table has columns for {}",
                r.chain,
                r.params.harmonics(),
                meta.harmonics
            ),
        });
    }
    let u64s = |name, f: fn(&R<P>) -> u64| Column::of(name, records, f, Values::U64);
    let u32s = |name, f: fn(&R<P>) -> u32| Column::of(name, records, f, Values::U32);
    let mut cols = vec![u64s("chain", |r| r.chain), u32s("index", |r| r.index)];
    for (name, value) in &meta.labels {
        cols.push(Column {
            name: name.to_string(),
            values: Values::Str(vec![value.clone(); records.len()]),
        });
    }
    for name in P::names(meta.harmonics) {
        let values = records
            .iter()
            .map(|r| r.params.get(&name))
            .collect::<Result<_>>()?;
        cols.push(Column {
            name,
            values: Values::F64(values),
        });
    }
    cols.extend(stat_columns(records));
    Ok(cols)
}

/// The columns of a case table after its parameters (statistics, status,
/// steps, final state), for the records of any model.
pub fn stat_columns<P>(records: &[CaseRecord<P>]) -> Vec<Column> {
    let u64s = |name, f: fn(&CaseRecord<P>) -> u64| Column::of(name, records, f, Values::U64);
    let u32s = |name, f: fn(&CaseRecord<P>) -> u32| Column::of(name, records, f, Values::U32);
    let f64s = |name, f: fn(&CaseRecord<P>) -> f64| Column::of(name, records, f, Values::F64);
    let strs = |name, f: fn(&CaseRecord<P>) -> &'static str| {
        Column::of(name, records, |r| f(r).to_string(), Values::Str)
    };
    vec![
        f64s("x_mean", |r| r.x_mean),
        f64s("x_rms", |r| r.x_rms),
        f64s("x_std", |r| r.x_std),
        f64s("x_min", |r| r.x_min),
        f64s("x_max", |r| r.x_max),
        strs("regime", |r| r.regime.as_str()),
        f64s("impacts_per_period", |r| r.impacts_per_period),
        u32s("period", |r| r.period),
        f64s("lyap_1", |r| r.lyap_1),
        f64s("lyap_2", |r| r.lyap_2),
        f64s("lyap_sum_residual", |r| r.lyap_sum_residual),
        strs("class", |r| r.class.as_str()),
        strs("reason", |r| r.reason.map_or("", |w| w.as_str())),
        strs("status", |r| r.status.as_str()),
        u32s("transient", |r| r.transient),
        u32s("record", |r| r.record),
        u64s("steps", |r| r.steps),
        u64s("rejected", |r| r.rejected),
        u64s("retaken", |r| r.retaken),
        u64s("evals", |r| r.evals),
        f64s("x_end", |r| r.x_end),
        f64s("v_end", |r| r.v_end),
    ]
}

/// Write `records` as `DIR/cases/<part>.parquet`; returns the file's path.
pub fn write_cases<P: Named>(
    dir: &Path,
    part: &str,
    records: &[CaseRecord<P>],
    meta: &Metadata,
) -> Result<PathBuf> {
    write_cases_with(dir, part, Vec::new(), records, meta)
}

/// [`write_cases`] with `extra` columns (one value per record) placed first,
/// such as a sweep's `line` and `direction`.
pub fn write_cases_with<P: Named>(
    dir: &Path,
    part: &str,
    mut extra: Vec<Column>,
    records: &[CaseRecord<P>],
    meta: &Metadata,
) -> Result<PathBuf> {
    if let Some(c) = extra.iter().find(|c| c.values.len() != records.len()) {
        return Err(Error::Write {
            path: dir.join(TABLE).join(format!("{part}.parquet")),
            why: format!(
                "column `{}` has {} values for {} cases",
                c.name,
                c.values.len(),
                records.len()
            ),
        });
    }
    extra.extend(cases_columns(records, meta)?);
    write_table(dir, TABLE, part, &extra, meta)
}
