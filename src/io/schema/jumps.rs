//! The `jumps` table: where a sweep's steady state changes
//! discontinuously, ω before and after (refined), what changed, and the
//! steady state on either side.

use super::{f64s, side_columns, strs};
use crate::analysis::sweep::JumpRow;
use crate::io::table::{Column, Values};

/// Name of the table.
pub const TABLE: &str = "jumps";

/// Columns of the `jumps` table; `line_param` names the line parameter.
/// With `explained` (orbits continued in the run), also the bifurcation
/// each jump falls off: `bifurcation_kind` (`fold`, `period_doubling`,
/// empty where none was found) and `bifurcation_omega` (NaN there).
pub fn jumps_columns(rows: &[JumpRow], line_param: &str, explained: bool) -> Vec<Column> {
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
    if explained {
        c.push(strs("bifurcation_kind", rows, |r| {
            r.bifurcation.map_or(String::new(), |b| b.0.to_string())
        }));
        c.push(f64s("bifurcation_omega", rows, |r| {
            r.bifurcation.map_or(f64::NAN, |b| b.1)
        }));
    }
    c
}
