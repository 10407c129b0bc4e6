//! The table model every writer builds and every reader gets back: named
//! columns of one type each ([`Column`], [`Values`]) and the metadata every
//! file carries ([`Metadata`]). Nothing here names arrow or parquet.

use std::fmt::Debug;

/// What every file of a run carries, and what the `cases` rows share.
#[derive(Clone, Debug, PartialEq)]
pub struct Metadata {
    /// The run's scenario as JSON, stored under `gearscan.scenario`.
    pub scenario_json: String,
    /// Harmonics per family in the parameter columns (`k_a1` … `k_a{n}`).
    pub harmonics: usize,
    /// The string columns that identify every case's model, first after
    /// `chain, index` in the `cases` table ([`crate::models::Model::labels`]:
    /// `form` and `ste` for the gear model, `model` for the others).
    pub labels: Vec<(&'static str, String)>,
}

impl Metadata {
    /// The key-value pairs written into every file's footer.
    pub fn key_values(&self) -> Vec<(&'static str, String)> {
        vec![
            ("gearscan.scenario", self.scenario_json.clone()),
            ("gearscan.version", env!("CARGO_PKG_VERSION").to_string()),
            (
                "gearscan.commit",
                option_env!("GEARSCAN_COMMIT")
                    .unwrap_or("unknown")
                    .to_string(),
            ),
            ("gearscan.lane_width", crate::lanes::WIDTH.to_string()),
            ("gearscan.kernel", crate::lanes::KERNEL.to_string()),
        ]
    }
}

/// The values of one column, one per row.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    U32(Vec<u32>),
    U64(Vec<u64>),
    /// Signed integers, such as attractor labels (−1: unsettled).
    I64(Vec<i64>),
    F64(Vec<f64>),
    Str(Vec<String>),
    /// Flags, such as a branch point's stability.
    Bool(Vec<bool>),
}

impl Values {
    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            Values::U32(v) => v.len(),
            Values::U64(v) => v.len(),
            Values::I64(v) => v.len(),
            Values::F64(v) => v.len(),
            Values::Str(v) => v.len(),
            Values::Bool(v) => v.len(),
        }
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A named column of a table; a table is a `Vec<Column>` of equal lengths.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    pub name: String,
    pub values: Values,
}

impl Column {
    /// A column named `name` with one value per item of `items`.
    pub fn of<T, V>(
        name: &str,
        items: &[T],
        f: impl Fn(&T) -> V,
        wrap: fn(Vec<V>) -> Values,
    ) -> Self {
        Column {
            name: name.to_string(),
            values: wrap(items.iter().map(f).collect()),
        }
    }
}
