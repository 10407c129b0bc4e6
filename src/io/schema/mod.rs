//! One schema per table: the columns each table has, built from the
//! records and rows of the engine and the analyses. Writers and readers of
//! the same table meet here; nothing below `io` builds a column.

pub mod basins;
pub mod cases;
pub mod jumps;
pub mod starts;
pub mod strobe;
pub mod trace;
pub mod windows;

use crate::analysis::sweep::Side;
use crate::engine::record::CaseRecord;
use crate::io::table::{Column, Values};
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
