//! One schema per table: the columns each table has, built from the
//! records and rows of the engine and the analyses. Writers and readers of
//! the same table meet here; nothing below `io` builds a column.

pub mod basins;
pub mod bifurcations;
pub mod branches;
pub mod cases;
pub mod jumps;
pub mod starts;
pub mod strobe;
pub mod trace;
pub mod windows;

use std::path::PathBuf;

use crate::analysis::continuation::Multiplier;
use crate::analysis::sweep::Side;
use crate::engine::record::CaseRecord;
use crate::error::{Error, Result};
use crate::io::table::{Column, Metadata, Values};
use crate::models::Named;
use crate::plan::lines::{ChainId, direction_of};

/// A column of `f(row)` for every row.
pub(crate) fn f64s<T>(name: &str, rows: &[T], f: impl Fn(&T) -> f64) -> Column {
    Column {
        name: name.into(),
        values: Values::F64(rows.iter().map(f).collect()),
    }
}

/// A string column of `f(row)` for every row.
pub(crate) fn strs<T>(name: &str, rows: &[T], f: impl Fn(&T) -> String) -> Column {
    Column {
        name: name.into(),
        values: Values::Str(rows.iter().map(f).collect()),
    }
}

/// A `u32` column of `f(row)` for every row.
pub(crate) fn u32s<T>(name: &str, rows: &[T], f: impl Fn(&T) -> u32) -> Column {
    Column {
        name: name.into(),
        values: Values::U32(rows.iter().map(f).collect()),
    }
}

/// The model's identifying columns ([`Metadata::labels`]: `form, ste` for
/// the gear model, `model` for the others), the same value in all `n` rows.
pub(crate) fn label_columns(meta: &Metadata, n: usize) -> Vec<Column> {
    meta.labels
        .iter()
        .map(|(name, value)| Column {
            name: name.to_string(),
            values: Values::Str(vec![value.clone(); n]),
        })
        .collect()
}

/// One f64 column per parameter, by name ([`Named::names`] for
/// `meta.harmonics` harmonics), of `params(row)` for every row.
///
/// Returns an error for table `table` if a row has more harmonics than
/// `meta.harmonics`, whose parameters would otherwise be silently left out;
/// `which(row)` names the row in the message.
pub(crate) fn param_columns<T, P: Named>(
    table: &str,
    rows: &[T],
    params: impl Fn(&T) -> &P,
    which: impl Fn(&T) -> String,
    meta: &Metadata,
) -> Result<Vec<Column>> {
    if let Some(r) = rows
        .iter()
        .find(|r| params(r).harmonics() > meta.harmonics.max(1))
    {
        return Err(Error::Write {
            path: PathBuf::from(table),
            why: format!(
                "{} has {} harmonics but the table has columns for {}",
                which(r),
                params(r).harmonics(),
                meta.harmonics
            ),
        });
    }
    P::names(meta.harmonics)
        .into_iter()
        .map(|name| {
            let values = rows
                .iter()
                .map(|r| params(r).get(&name))
                .collect::<Result<_>>()?;
            Ok(Column {
                name,
                values: Values::F64(values),
            })
        })
        .collect()
}

/// `mu1_re, mu1_im, mu2_re, mu2_im`: the two Floquet multipliers of every
/// row, largest modulus first.
pub(crate) fn multiplier_columns<T>(rows: &[T], mu: impl Fn(&T) -> [Multiplier; 2]) -> Vec<Column> {
    vec![
        f64s("mu1_re", rows, |r| mu(r)[0].0),
        f64s("mu1_im", rows, |r| mu(r)[0].1),
        f64s("mu2_re", rows, |r| mu(r)[1].0),
        f64s("mu2_im", rows, |r| mu(r)[1].1),
    ]
}

/// The steady state on one side of a jump or window, columns suffixed `_prefix`.
pub(crate) fn side_columns<T>(prefix: &str, rows: &[T], side: impl Fn(&T) -> Side) -> Vec<Column> {
    vec![
        f64s(&format!("x_rms_{prefix}"), rows, |r| side(r).x_rms),
        f64s(&format!("x_mean_{prefix}"), rows, |r| side(r).x_mean),
        Column {
            name: format!("period_{prefix}"),
            values: Values::U32(rows.iter().map(|r| side(r).period).collect()),
        },
        strs(&format!("regime_{prefix}"), rows, |r| {
            side(r).regime.to_string()
        }),
        strs(&format!("class_{prefix}"), rows, |r| {
            side(r).class.to_string()
        }),
        strs(&format!("status_{prefix}"), rows, |r| {
            side(r).status.to_string()
        }),
    ]
}

/// `line` and `direction` columns of sweep records (from their chain ids),
/// `per(r)` rows for each record.
pub fn line_columns<P>(
    records: &[CaseRecord<P>],
    per: impl Fn(&CaseRecord<P>) -> usize,
) -> Vec<Column> {
    let rep = |f: &dyn Fn(&CaseRecord<P>) -> u64| -> Vec<u64> {
        records
            .iter()
            .flat_map(|r| std::iter::repeat_n(f(r), per(r)))
            .collect()
    };
    vec![
        Column {
            name: "line".into(),
            values: Values::U64(rep(&|r| ChainId(r.chain).line())),
        },
        Column {
            name: "direction".into(),
            values: Values::Str(
                records
                    .iter()
                    .flat_map(|r| std::iter::repeat_n(direction_of(r.chain).to_string(), per(r)))
                    .collect(),
            ),
        },
    ]
}
