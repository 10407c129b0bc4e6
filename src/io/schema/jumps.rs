//! The `jumps` table: where a sweep's steady state changes
//! discontinuously, ω before and after (refined), what changed, and the
//! steady state on either side.

use super::{f64s, side_columns, strs};
use crate::analysis::sweep::JumpRow;
use crate::io::table::{Column, Values};

/// Name of the table.
pub const TABLE: &str = "jumps";

/// Columns of the `jumps` table; `line_param` names the line parameter.
pub fn jumps_columns(rows: &[JumpRow], line_param: &str) -> Vec<Column> {
    let mut c = vec![
        Column {
            name: "line".into(),
            values: Values::U64(rows.iter().map(|r| r.line).collect()),
        },
        strs("direction", rows, |r| r.direction.to_string()),
        strs("line_param", rows, |_| line_param.to_string()),
        f64s("line_value", rows, |r| r.line_value),
        f64s("omega_before", rows, |r| r.omega_before),
        f64s("omega_after", rows, |r| r.omega_after),
        f64s("omega_jump", rows, |r| r.omega_jump),
        f64s("omega_width", rows, |r| r.omega_width),
        strs("changed", rows, |r| r.changed.clone()),
    ];
    c.extend(side_columns("before", rows, |r| r.before));
    c.extend(side_columns("after", rows, |r| r.after));
    c
}
