//! The `starts` table of multi-start (`--starts N`): one row per start,
//! its point, initial state and label, then the `cases` columns of its run.

use crate::analysis::starts::StartRow;
use crate::io::table::{Column, Values};

/// Name of the table.
pub const TABLE: &str = "starts";

/// The key columns of the `starts` table: `group_name` (`line` or `case`),
/// `point` (for sweeps), `start`, `x0`, `v0`, `label`.
pub fn key_columns<P>(rows: &[StartRow<P>], group_name: &str, with_point: bool) -> Vec<Column> {
    let mut cols = vec![Column {
        name: group_name.into(),
        values: Values::U64(rows.iter().map(|r| r.group).collect()),
    }];
    if with_point {
        cols.push(Column {
            name: "point".into(),
            values: Values::U32(rows.iter().map(|r| r.point).collect()),
        });
    }
    cols.extend([
        Column {
            name: "start".into(),
            values: Values::U32(rows.iter().map(|r| r.start).collect()),
        },
        Column {
            name: "x0".into(),
            values: Values::F64(rows.iter().map(|r| r.found.x0).collect()),
        },
        Column {
            name: "v0".into(),
            values: Values::F64(rows.iter().map(|r| r.found.v0).collect()),
        },
        Column {
            name: "label".into(),
            values: Values::I64(rows.iter().map(|r| r.found.label).collect()),
        },
    ]);
    cols
}
