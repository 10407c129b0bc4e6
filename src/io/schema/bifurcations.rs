//! The `bifurcations` table: one row per fold, period doubling or grazing
//! found and refined along a continued branch ([`Bifurcation`]), `branch,
//! kind`, the model's identifying columns, every parameter by name at the
//! refined point, then the orbit there.

use std::path::{Path, PathBuf};

use super::branches::PARAMETER_KEY;
use super::{f64s, label_columns, multiplier_columns, param_columns, strs, u32s};
use crate::analysis::continuation::Bifurcation;
use crate::error::Result;
use crate::io::parquet::write_table_with;
use crate::io::table::{Column, Metadata, Values};
use crate::models::Named;

/// Name of the table with one row per bifurcation.
pub const TABLE: &str = "bifurcations";

/// The columns of the `bifurcations` table for `rows`, in table order.
///
/// Returns an error if a row has more harmonics than `meta.harmonics`,
/// whose parameters would otherwise be silently left out.
pub fn bifurcations_columns<P: Named>(
    rows: &[Bifurcation<P>],
    meta: &Metadata,
) -> Result<Vec<Column>> {
    let mut cols = vec![
        u32s("branch", rows, |r| r.branch),
        strs("kind", rows, |r| r.kind.as_str().to_string()),
    ];
    cols.extend(label_columns(meta, rows.len()));
    cols.extend(param_columns(
        TABLE,
        rows,
        |r| &r.params,
        |r| format!("the {} on branch {}", r.kind, r.branch),
        meta,
    )?);
    cols.extend([
        u32s("period", rows, |r| r.period),
        f64s("x_rms", rows, |r| r.x_rms),
        f64s("x_min", rows, |r| r.x_min),
        f64s("x_max", rows, |r| r.x_max),
    ]);
    cols.extend(multiplier_columns(rows, |r| r.multipliers));
    cols.extend([
        f64s("x0", rows, |r| r.u0.0),
        f64s("v0", rows, |r| r.u0.1),
        f64s("arclength", rows, |r| r.arclength),
        f64s("edge", rows, |r| r.edge),
        Column {
            name: "child".into(),
            values: Values::I64(rows.iter().map(|r| r.child.map_or(-1, i64::from)).collect()),
        },
    ]);
    Ok(cols)
}

/// Write `rows` as `DIR/bifurcations/<part>.parquet`, naming the
/// continuation parameter `parameter` in the footer ([`PARAMETER_KEY`]);
/// returns the file's path.
pub fn write_bifurcations<P: Named>(
    dir: &Path,
    part: &str,
    rows: &[Bifurcation<P>],
    meta: &Metadata,
    parameter: &str,
) -> Result<PathBuf> {
    let cols = bifurcations_columns(rows, meta)?;
    write_table_with(
        dir,
        TABLE,
        part,
        &cols,
        meta,
        &[(PARAMETER_KEY, parameter.to_string())],
    )
}
