//! The `trace` table of `gearscan trace`: `t` (time since the window's
//! start), `period` (counted like the strobe samples from the end of the
//! transient), `phase` ∈ [0, 1), `x`, `xd` (x′), `y`, `yd` (y = x + e, the
//! absolute displacement, and y′), `e` (the STE) and `contact`
//! ([`contact`]).

use crate::engine::trace::TracePoint;
use crate::io::table::{Column, Values};

/// Name of the table.
pub const TABLE: &str = "trace";

/// Names of the contact states (backlash half-width 1): `back` for x ≤ −1,
/// `free` inside the backlash, `drive` for x ≥ 1.
pub fn contact(x: f64) -> &'static str {
    if x <= -1.0 {
        "back"
    } else if x >= 1.0 {
        "drive"
    } else {
        "free"
    }
}

/// The columns of `points`, periods counted from `first`, with the STE
/// (e, e′) at each point in `ste`.
pub fn columns(points: &[TracePoint], first: u32, ste: &[(f64, f64)]) -> Vec<Column> {
    let pts = points;
    let f64s = |name: &str, v: Vec<f64>| Column {
        name: name.into(),
        values: Values::F64(v),
    };
    vec![
        f64s("t", pts.iter().map(|q| q.t).collect()),
        Column {
            name: "period".into(),
            values: Values::U32(pts.iter().map(|q| q.period + first).collect()),
        },
        f64s("phase", pts.iter().map(|q| q.phase).collect()),
        f64s("x", pts.iter().map(|q| q.x).collect()),
        f64s("xd", pts.iter().map(|q| q.xd).collect()),
        f64s("y", pts.iter().zip(ste).map(|(q, e)| q.x + e.0).collect()),
        f64s("yd", pts.iter().zip(ste).map(|(q, e)| q.xd + e.1).collect()),
        f64s("e", ste.iter().map(|e| e.0).collect()),
        Column {
            name: "contact".into(),
            values: Values::Str(pts.iter().map(|q| contact(q.x).to_string()).collect()),
        },
    ]
}
