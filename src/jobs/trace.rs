//! `gearscan trace`: one case of a scenario, densely sampled over a window
//! of periods, written as the tables `trace`, `strobe` and `cases`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::engine::record::CaseRecord;
use crate::engine::trace::{Trace, trace_case};
use crate::error::{Error, Result};
use crate::io::{parquet, schema};
use crate::jobs;
use crate::models::{Model, Named};
use crate::plan::scenario::Scenario;

/// Most rows one trace may have (periods × per-period).
pub const MAX_ROWS: usize = 50_000_000;

/// Which periods to trace and how finely.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TraceWindow {
    /// First traced period, counted from the end of the transient (0: the
    /// first recorded period).
    pub first: u32,
    /// One past the last traced period.
    pub end: u32,
    /// Samples per period.
    pub per_period: u32,
}

impl TraceWindow {
    /// Parse `A:B` (periods A..B) with `per_period` samples each, checking it.
    pub fn parse(periods: &str, per_period: u32) -> Result<Self> {
        let err = |why: &str| Error::Parse {
            name: "--periods".into(),
            text: periods.into(),
            why: why.into(),
        };
        let (a, b) = periods
            .split_once(':')
            .ok_or_else(|| err("expected FIRST:END, e.g. 0:10"))?;
        let num = |s: &str| {
            s.trim()
                .parse::<u32>()
                .map_err(|_| err("periods are whole numbers"))
        };
        let w = TraceWindow {
            first: num(a)?,
            end: num(b)?,
            per_period,
        };
        w.check()?;
        Ok(w)
    }

    /// Check the window's shape and size.
    pub fn check(&self) -> Result<()> {
        let bad = |name: &str, value: String, why: &str| {
            Err(Error::InvalidValue {
                name: name.into(),
                value,
                why: why.into(),
            })
        };
        if self.end <= self.first {
            return bad(
                "--periods",
                format!("{}:{}", self.first, self.end),
                "the end must be after the first period",
            );
        }
        if self.per_period == 0 {
            return bad("--per-period", "0".into(), "at least one sample per period");
        }
        let rows = (self.end - self.first) as usize * self.per_period as usize;
        if rows > MAX_ROWS {
            return Err(Error::TooLarge {
                what: "the number of trace rows".into(),
                size: rows,
                limit: MAX_ROWS,
            });
        }
        Ok(())
    }

    /// Number of traced periods.
    pub fn periods(&self) -> u32 {
        self.end - self.first
    }
}

/// What `gearscan trace` computed.
#[derive(Clone, Debug)]
pub struct TraceResult<P> {
    /// The traced case's record (transient, then at least `window.end`
    /// recorded periods): its strobe samples `first..end` are the `strobe`
    /// table.
    pub case: CaseRecord<P>,
    pub trace: Trace,
    pub window: TraceWindow,
    pub files: Vec<PathBuf>,
    pub elapsed: Duration,
}

/// Trace one case of a gear scenario over `window` and write the tables
/// `trace`, `strobe` and `cases` into `out` (which must be new or empty).
///
/// The case runs once, as every command runs it (the scenario's transient
/// n_T, then max(n_S, `window.end`) recorded periods), and is sampled
/// densely over the window as it runs ([`trace_case`]): that gives the
/// `cases` row, the strobe samples and the trace, whose phase-0 rows are the
/// strobe samples exactly. If the case does not end `ok` the trace holds the
/// rows up to where it stopped.
///
/// `trace` columns: `t` (time since the window's start), `period` (k,
/// counted like the strobe samples from the end of the transient), `phase`
/// ∈ [0, 1), `x`, `xd` (x′), `y`, `yd` (y = x + e, the absolute
/// displacement, and y′), `e` (the STE), `contact` ([`contact`](crate::io::schema::trace::contact)). Rows
/// `per_period` per period plus the window's end point (period `end`,
/// phase 0); the strobe sample `k` is the row with period `k + 1` and phase
/// 0. `strobe` columns as everywhere (`chain, index, omega, k, x, v`) for
/// `k ∈ [first, end)`.
pub fn job<M: Model>(
    s: &Scenario<M>,
    window: TraceWindow,
    out: &Path,
) -> Result<TraceResult<M::Params>> {
    let omega = s.params.get("omega")?;
    window.check()?;
    let _lock = parquet::prepare_output_dir(out)?;
    let begin = Instant::now();
    let p = s.params.clone();
    let m = jobs::model(s);
    let (trace, case) = trace_case(
        &m,
        &p,
        &s.settings,
        s.start,
        (window.first, window.end),
        window.per_period,
    );
    let meta = jobs::metadata(s);
    let ste: Vec<(f64, f64)> = trace.points.iter().map(|q| m.offset(&p, q.tau)).collect();
    let part = "part-00000";
    let columns = schema::trace::columns(&trace.points, window.first, &ste);
    let mut files = vec![parquet::write_table(
        out,
        schema::trace::TABLE,
        part,
        &columns,
        &meta,
    )?];
    let lo = (window.first as usize).min(case.strobe.len());
    let hi = (window.end as usize).min(case.strobe.len());
    let strobe = schema::strobe::samples_columns(&case, omega, lo as u32, &case.strobe[lo..hi]);
    files.push(parquet::write_table(
        out,
        schema::strobe::TABLE,
        part,
        &strobe,
        &meta,
    )?);
    files.push(schema::cases::write_cases(
        out,
        part,
        std::slice::from_ref(&case),
        &meta,
    )?);
    Ok(TraceResult {
        case,
        trace,
        window,
        files,
        elapsed: begin.elapsed(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_parse_and_refuse_nonsense() {
        let w = TraceWindow::parse("2:5", 10).unwrap();
        assert_eq!((w.first, w.end, w.periods()), (2, 5, 3));
        for bad in ["5:2", "3:3", "a:b", "3", "-1:2"] {
            assert!(TraceWindow::parse(bad, 10).is_err(), "{bad}");
        }
        assert!(TraceWindow::parse("0:2", 0).is_err());
        assert_eq!(
            [
                schema::trace::contact(-1.0),
                schema::trace::contact(0.3),
                schema::trace::contact(1.0)
            ],
            ["back", "free", "drive"]
        );
    }
}
