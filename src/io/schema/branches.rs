//! The `branches` table: one row per converged periodic orbit of a
//! continued branch ([`BranchPoint`]), `branch, index, arclength`, the
//! model's identifying columns (`form, ste` for the gear model), every
//! parameter by name, then the orbit: its period, stability, Floquet
//! multipliers, the determinant check, the corrector's iterations, its
//! statistics and its strobe state.

use std::path::{Path, PathBuf};

use super::{f64s, label_columns, multiplier_columns, param_columns, strs, u32s};
use crate::analysis::continuation::BranchPoint;
use crate::error::Result;
use crate::io::parquet::write_table_with;
use crate::io::table::{Column, Metadata, Values};
use crate::models::Named;

/// Name of the table with one row per branch point.
pub const TABLE: &str = "branches";

/// Footer key naming the continuation parameter (a parameter column, such
/// as `omega` or `f_p`) in the files of the `branches` and `bifurcations`
/// tables written by [`write_branches`] and
/// [`super::bifurcations::write_bifurcations`].
pub const PARAMETER_KEY: &str = "gearscan.parameter";

/// The columns of the `branches` table for `rows`, in table order.
///
/// Returns an error if a point has more harmonics than `meta.harmonics`,
/// whose parameters would otherwise be silently left out.
pub fn branches_columns<P: Named>(rows: &[BranchPoint<P>], meta: &Metadata) -> Result<Vec<Column>> {
    let mut cols = vec![
        u32s("branch", rows, |r| r.branch),
        u32s("index", rows, |r| r.index),
        f64s("arclength", rows, |r| r.arclength),
    ];
    cols.extend(label_columns(meta, rows.len()));
    cols.extend(param_columns(
        TABLE,
        rows,
        |r| &r.params,
        |r| format!("point {} of branch {}", r.index, r.branch),
        meta,
    )?);
    cols.push(u32s("period", rows, |r| r.period));
    cols.push(Column {
        name: "stable".into(),
        values: Values::Bool(rows.iter().map(|r| r.stable).collect()),
    });
    cols.extend(multiplier_columns(rows, |r| r.multipliers));
    cols.extend([
        f64s("det_residual", rows, |r| r.det_residual),
        u32s("newton_iterations", rows, |r| r.newton_iterations),
        f64s("x_rms", rows, |r| r.x_rms),
        f64s("x_min", rows, |r| r.x_min),
        f64s("x_max", rows, |r| r.x_max),
        strs("regime", rows, |r| r.regime.as_str().to_string()),
        f64s("x0", rows, |r| r.u0.0),
        f64s("v0", rows, |r| r.u0.1),
    ]);
    Ok(cols)
}

/// Write `rows` as `DIR/branches/<part>.parquet`, naming the continuation
/// parameter `parameter` in the footer ([`PARAMETER_KEY`]); returns the
/// file's path.
pub fn write_branches<P: Named>(
    dir: &Path,
    part: &str,
    rows: &[BranchPoint<P>],
    meta: &Metadata,
    parameter: &str,
) -> Result<PathBuf> {
    let cols = branches_columns(rows, meta)?;
    write_table_with(
        dir,
        TABLE,
        part,
        &cols,
        meta,
        &[(PARAMETER_KEY, parameter.to_string())],
    )
}
