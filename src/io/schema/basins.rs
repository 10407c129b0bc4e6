//! The `basins` table (one row per ω and initial condition) and the
//! `attractors` table (one row per ω and label) of `gearscan basin`.

use crate::analysis::basin::{Attractor, Basin, IcGrid, Settled};
use crate::engine::record::CaseRecord;
use crate::io::table::{Column, Values};

fn omega<P: Named>(p: &P) -> f64 {
    p.get("omega").expect("every model has ω")
}
use crate::models::Named;

fn f64s(name: &str, v: Vec<f64>) -> Column {
    Column {
        name: name.into(),
        values: Values::F64(v),
    }
}

fn u32s(name: &str, v: Vec<u32>) -> Column {
    Column {
        name: name.into(),
        values: Values::U32(v),
    }
}

fn strs(name: &str, v: Vec<String>) -> Column {
    Column {
        name: name.into(),
        values: Values::Str(v),
    }
}

/// A label column: signed, since −1 marks an unsettled case.
fn labels(name: &str, v: Vec<i64>) -> Column {
    Column {
        name: name.into(),
        values: Values::I64(v),
    }
}

/// Columns of the `basins` table (see `jobs::basin::job`).
pub fn basins_columns<P: Named>(grid: &IcGrid, basins: &[Basin<P>]) -> Vec<Column> {
    let pts = grid.points();
    let rows: Vec<(&Basin<P>, usize, &Settled)> = basins
        .iter()
        .flat_map(|b| b.outcomes.iter().enumerate().map(move |(i, o)| (b, i, o)))
        .collect();
    vec![
        f64s("omega", rows.iter().map(|r| omega(&r.0.params)).collect()),
        u32s("ix", rows.iter().map(|r| grid.cell(r.1).0 as u32).collect()),
        u32s("iv", rows.iter().map(|r| grid.cell(r.1).1 as u32).collect()),
        f64s("x0", rows.iter().map(|r| pts[r.1].0).collect()),
        f64s("v0", rows.iter().map(|r| pts[r.1].1).collect()),
        labels("label", rows.iter().map(|r| r.2.label).collect()),
        u32s("period", rows.iter().map(|r| r.2.period).collect()),
        strs(
            "class",
            rows.iter().map(|r| r.2.class.to_string()).collect(),
        ),
        f64s("x_rms", rows.iter().map(|r| r.2.x_rms).collect()),
        u32s("periods", rows.iter().map(|r| r.2.periods).collect()),
        u32s("rounds", rows.iter().map(|r| r.2.rounds).collect()),
    ]
}

/// Columns of the `attractors` table (see `jobs::basin::job`).
pub fn attractors_columns<P: Named>(grid: &IcGrid, basins: &[Basin<P>]) -> Vec<Column> {
    let pts = grid.points();
    let rows: Vec<(&Basin<P>, &Attractor<P>)> = basins
        .iter()
        .flat_map(|b| b.attractors.iter().map(move |a| (b, a)))
        .collect();
    let rec = |f: fn(&CaseRecord<P>) -> f64| rows.iter().map(|r| f(&r.1.record)).collect();
    let json = |f: fn(&(f64, f64)) -> f64| {
        rows.iter()
            .map(|r| {
                let v: Vec<f64> = r.1.orbit.iter().map(f).collect();
                serde_json::to_string(&v).expect("numbers serialize")
            })
            .collect()
    };
    vec![
        f64s("omega", rows.iter().map(|r| omega(&r.0.params)).collect()),
        labels("label", rows.iter().map(|r| r.1.label).collect()),
        u32s("period", rows.iter().map(|r| r.1.period).collect()),
        strs(
            "regime",
            rows.iter().map(|r| r.1.record.regime.to_string()).collect(),
        ),
        strs(
            "class",
            rows.iter().map(|r| r.1.record.class.to_string()).collect(),
        ),
        f64s("x_mean", rec(|r| r.x_mean)),
        f64s("x_rms", rec(|r| r.x_rms)),
        f64s("x_min", rec(|r| r.x_min)),
        f64s("x_max", rec(|r| r.x_max)),
        f64s("lyap_1", rec(|r| r.lyap_1)),
        f64s(
            "basin_fraction",
            rows.iter()
                .map(|r| r.1.count as f64 / r.0.outcomes.len().max(1) as f64)
                .collect(),
        ),
        Column {
            name: "count".into(),
            values: Values::U64(rows.iter().map(|r| r.1.count as u64).collect()),
        },
        f64s("x0", rows.iter().map(|r| pts[r.1.ic].0).collect()),
        f64s("v0", rows.iter().map(|r| pts[r.1.ic].1).collect()),
        strs("orbit_x", json(|p| p.0)),
        strs("orbit_v", json(|p| p.1)),
    ]
}
