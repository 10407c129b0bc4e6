//! `gearscan basin`: the basins of a scenario's parameters over a grid of
//! initial conditions, at one ω or along a range of ω, written as the
//! tables `basins` and `attractors`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::analysis::basin::{
    Basin, BasinOptions, GRID_POINTS, IcGrid, MATCH_TOL, OBSERVE_RECORD, RANGE_GRID_POINTS, ROUNDS,
    basins,
};
use crate::analysis::labels::TOL;
use crate::analysis::response::response_grid;
use crate::error::{Error, Result};
use crate::io::parquet;
use crate::io::schema::basins::{attractors_columns, basins_columns};
use crate::jobs;
use crate::models::{Model, Named};
use crate::plan::range::Range;
use crate::plan::scenario::{MAX_CASES, MAX_RUN_CASES, Scenario};

/// The most initial conditions at one ω, `--force` or not: a basin holds
/// them all, with their records, in memory at once.
pub const MAX_ICS: usize = 1 << 22;

/// What `gearscan basin` is asked for, beside the scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spec {
    /// The ω values (one, or a range whose labels are continued).
    pub omega: Range,
    /// The x0 axis; `None`: sized to the response ([`response_grid`]).
    pub x0: Option<Range>,
    /// The x0′ axis; `None`: sized to the response.
    pub v0: Option<Range>,
    pub rounds: u32,
    pub tol: f64,
    pub match_tol: f64,
}

impl Spec {
    /// One ω with every default.
    pub fn new(omega: Range) -> Self {
        Spec {
            omega,
            x0: None,
            v0: None,
            rounds: ROUNDS,
            tol: TOL,
            match_tol: MATCH_TOL,
        }
    }

    /// Points per axis: as given, else the other axis's count, else
    /// [`GRID_POINTS`] for one ω and [`RANGE_GRID_POINTS`] for a range.
    pub fn counts(&self) -> (usize, usize) {
        let default = if self.omega.count == 1 {
            GRID_POINTS
        } else {
            RANGE_GRID_POINTS
        };
        let x = self.x0.map(|r| r.count);
        let v = self.v0.map(|r| r.count);
        (x.or(v).unwrap_or(default), v.or(x).unwrap_or(default))
    }

    /// Check the ranges, tolerances and the size (`force` lifts the limit).
    pub fn validate<M: Model>(&self, s: &Scenario<M>, force: bool) -> Result<()> {
        let bad = |name: &str, value: String, why: &str| {
            Err(Error::InvalidValue {
                name: name.into(),
                value,
                why: why.into(),
            })
        };
        self.omega.check("omega")?;
        let mut p = s.params.clone();
        for w in [self.omega.start, self.omega.stop] {
            p.set("omega", w)?;
        }
        for (name, r) in [("x0", self.x0), ("v0", self.v0)] {
            if let Some(r) = r {
                r.check(name)?;
            }
        }
        if self.rounds == 0 {
            return bad("rounds", "0".into(), "at least one round");
        }
        for (name, v) in [("tol", self.tol), ("match-tol", self.match_tol)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, v.to_string(), "must be a finite number > 0");
            }
        }
        let (nx, nv) = self.counts();
        let per_omega = nx.saturating_mul(nv);
        if per_omega > MAX_ICS {
            return Err(Error::Limit {
                what: "the number of initial conditions at one ω".into(),
                size: per_omega,
                limit: MAX_ICS,
                why: "all of them are held in memory at once, even with --force".into(),
            });
        }
        let cases = self.omega.count.saturating_mul(per_omega);
        if cases > MAX_RUN_CASES {
            return Err(Error::Limit {
                what: "the number of initial conditions".into(),
                size: cases,
                limit: MAX_RUN_CASES,
                why: "even with --force; split the ω range".into(),
            });
        }
        if !force && cases > MAX_CASES {
            return Err(Error::TooLarge {
                what: "the number of initial conditions".into(),
                size: cases,
                limit: MAX_CASES,
            });
        }
        Ok(())
    }
}

/// What a basin job produced.
#[derive(Clone, Debug)]
pub struct BasinResult<P> {
    pub grid: IcGrid,
    /// One per ω, in ascending order, labels continued.
    pub basins: Vec<Basin<P>>,
    pub files: Vec<PathBuf>,
    pub elapsed: Duration,
}

impl<P> BasinResult<P> {
    /// Initial conditions over all ω.
    pub fn ics(&self) -> usize {
        self.basins.iter().map(|b| b.outcomes.len()).sum()
    }

    /// Cases integrated (all rounds, the representatives).
    pub fn cases(&self) -> usize {
        self.basins.iter().map(|b| b.cases).sum()
    }
}

/// Run the basins of a gear scenario (its parameters, `spec`'s ω values and
/// grid, settling rounds of `s.settings`) on `threads` threads and write
/// the tables `basins` and `attractors` into `out` (new or empty).
///
/// `basins`: one row per (ω, initial condition): `omega, ix, iv, x0, v0,
/// label` (−1: not settled), `period, class, x_rms` (of its last round),
/// `periods` (integrated), `rounds`. `attractors`: one row per (ω, label):
/// `omega, label, period, regime, class, x_mean, x_rms, x_min, x_max,
/// lyap_1, basin_fraction, count, x0, v0` (its first initial condition),
/// `orbit_x, orbit_v` (its strobe orbit as JSON arrays).
pub fn job<M: Model>(
    s: &Scenario<M>,
    spec: &Spec,
    out: &Path,
    threads: usize,
) -> Result<BasinResult<M::Params>> {
    let _lock = parquet::prepare_output_dir(out)?;
    let begin = Instant::now();
    let points: Vec<M::Params> = spec
        .omega
        .values()
        .into_iter()
        .map(|omega| {
            let mut p = s.params.clone();
            p.set("omega", omega).expect("validated");
            p
        })
        .collect();
    let m = jobs::model(s);
    let counts = spec.counts();
    let grid = match (spec.x0, spec.v0) {
        (Some(x0), Some(v0)) => IcGrid { x0, v0 },
        (x0, v0) => {
            let g = response_grid(&m, &s.settings, &points, s.start, counts, threads);
            IcGrid {
                x0: x0.unwrap_or(g.x0),
                v0: v0.unwrap_or(g.v0),
            }
        }
    };
    let opts = BasinOptions {
        settings: s.settings.clone(),
        rounds: spec.rounds,
        tol: spec.tol,
        match_tol: spec.match_tol,
        observe_record: OBSERVE_RECORD,
    };
    let basins = basins(&m, &opts, &points, &grid.points(), threads);
    let mut meta = jobs::metadata(s);
    let mut json: serde_json::Value =
        serde_json::from_str(&meta.scenario_json).expect("a scenario is JSON");
    json["basin"] = serde_json::json!({ "spec": spec, "grid": grid });
    meta.scenario_json = json.to_string();
    let part = "part-00000";
    let files = vec![
        parquet::write_table(out, "basins", part, &basins_columns(&grid, &basins), &meta)?,
        parquet::write_table(
            out,
            "attractors",
            part,
            &attractors_columns(&grid, &basins),
            &meta,
        )?,
    ];
    Ok(BasinResult {
        grid,
        basins,
        files,
        elapsed: begin.elapsed(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_count_default_sensibly_and_refuse_nonsense() {
        let mut spec = Spec::new(Range::single(0.78));
        assert_eq!(spec.counts(), (GRID_POINTS, GRID_POINTS));
        spec.omega = Range::parse("omega", "0.7:0.9:41").unwrap();
        assert_eq!(spec.counts(), (RANGE_GRID_POINTS, RANGE_GRID_POINTS));
        spec.v0 = Some(Range::parse("v0", "-1:1:7").unwrap());
        assert_eq!(spec.counts(), (7, 7));
        let s = Scenario::from_preset("paper-light").unwrap();
        assert!(spec.validate(&s, false).is_ok());
        spec.rounds = 0;
        assert!(spec.validate(&s, false).is_err());
        spec.rounds = 1;
        spec.omega = Range::parse("omega", "0.7:0.9:200000").unwrap();
        assert!(matches!(
            spec.validate(&s, false),
            Err(Error::TooLarge { .. })
        ));
        assert!(spec.validate(&s, true).is_ok());
        spec.omega = Range::single(0.78);
        spec.v0 = Some(Range::parse("v0", "-1:1:3000").unwrap());
        assert!(matches!(spec.validate(&s, true), Err(Error::Limit { .. })));
    }
}
