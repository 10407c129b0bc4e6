//! The `windows` table: ω intervals of a line where attractors coexist,
//! found by the sweeps or by multi-start, with two attractors at the
//! window's middle and whether observing them again confirmed them.

use super::{f64s, side_columns, strs};
use crate::analysis::sweep::WindowRow;
use crate::io::table::{Column, Values};

/// Name of the table.
pub const TABLE: &str = "windows";

/// Columns of the `windows` table; `line_param` names the line parameter.
pub fn windows_columns(rows: &[WindowRow], line_param: &str) -> Vec<Column> {
    let mut c = vec![
        Column {
            name: "line".into(),
            values: Values::U64(rows.iter().map(|r| r.line).collect()),
        },
        strs("source", rows, |r| r.source.to_string()),
        strs("line_param", rows, |_| line_param.to_string()),
        f64s("line_value", rows, |r| r.line_value),
        f64s("omega_lo", rows, |r| r.omega_lo),
        f64s("omega_hi", rows, |r| r.omega_hi),
        Column {
            name: "points".into(),
            values: Values::U32(rows.iter().map(|r| r.points).collect()),
        },
        f64s("omega_mid", rows, |r| r.omega_mid),
    ];
    c.extend(side_columns("up", rows, |r| r.up));
    c.extend(side_columns("down", rows, |r| r.down));
    c.push(Column {
        name: "confirmed".into(),
        values: Values::Bool(rows.iter().map(|r| r.confirmed).collect()),
    });
    c
}
