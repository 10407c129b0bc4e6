//! Jobs: a checked scenario planned, run and written — what the commands do,
//! as library calls.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::error::Result;
use crate::model::{Gear, Params};
use crate::output::{self, Column, Metadata, Values};
use crate::plan;
use crate::record::CaseRecord;
use crate::run::{self, Chain};
use crate::scenario::Scenario;
use crate::sweep::{SweepResult, direction_of};

/// The gear model of a scenario, able to hold every case's harmonics.
pub fn model(s: &Scenario, cases: &[Params]) -> Gear {
    Gear::new(s.form, s.ste, cases.iter().chain([&s.params]))
}

/// One case: the scenario's parameters from its initial state.
pub fn point(s: &Scenario) -> CaseRecord<Params> {
    let chains = [Chain {
        id: 0,
        points: vec![s.params.clone()],
        start: s.start,
    }];
    let m = model(s, &chains[0].points);
    run::collect::<crate::lanes::Wide, _>(&m, &s.settings, &chains, 1)
        .pop()
        .expect("one chain gives one record")
}

/// What a finished grid or scan reports.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    pub cases: usize,
    pub elapsed: Duration,
    pub by_status: BTreeMap<&'static str, usize>,
    pub by_class: BTreeMap<&'static str, usize>,
    pub by_regime: BTreeMap<&'static str, usize>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Accepted and rejected steps over all cases.
    pub steps: u64,
    pub rejected: u64,
}

impl Summary {
    /// Count one record.
    pub fn add<P>(&mut self, r: &CaseRecord<P>) {
        self.cases += 1;
        *self.by_status.entry(r.status.as_str()).or_default() += 1;
        *self.by_class.entry(r.class.as_str()).or_default() += 1;
        *self.by_regime.entry(r.regime.as_str()).or_default() += 1;
        self.steps += r.steps;
        self.rejected += r.rejected;
    }

    /// Cases per second of wall time.
    pub fn rate(&self) -> f64 {
        self.cases as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }
}

/// The metadata every file of a scenario's run carries.
pub fn metadata(s: &Scenario, harmonics: usize) -> Metadata {
    Metadata {
        scenario_json: s.to_json(),
        harmonics,
        form: s.form.to_string(),
        ste: s.ste.to_string(),
    }
}

/// Run a grid scenario on `threads` threads (0: all cores) and write the
/// tables `cases` and `strobe` into `out`, which must be new or empty.
pub fn grid(s: &Scenario, out: &Path, threads: usize) -> Result<Summary> {
    output::prepare_output_dir(out)?;
    let start = Instant::now();
    let chains = plan::grid_chains(s);
    let cases: Vec<Params> = chains.iter().flat_map(|c| c.points.clone()).collect();
    let m = model(s, &cases);
    let rows = Mutex::new(Vec::with_capacity(chains.len()));
    run::run(&m, &s.settings, &chains, threads, &|r| {
        rows.lock().expect("no panic holds the lock").push(r)
    });
    let mut rows = rows.into_inner().expect("no panic holds the lock");
    rows.sort_by_key(|r| (r.chain, r.index));
    let mut summary = Summary::default();
    rows.iter().for_each(|r| summary.add(r));
    let meta = metadata(s, m.harmonics);
    summary.files.push(output::write_cases(out, "part-00000", &rows, &meta)?);
    summary.files.push(output::write_strobe(out, "part-00000", &rows, &meta)?);
    summary.elapsed = start.elapsed();
    Ok(summary)
}

/// Run a sweep scenario; with `out`, write the tables `cases`, `strobe`,
/// `jumps` and `windows` there (it must be new or empty).
pub fn sweep(
    s: &Scenario,
    out: Option<&Path>,
    threads: usize,
) -> Result<(SweepResult<Params>, Summary)> {
    if let Some(dir) = out {
        output::prepare_output_dir(dir)?;
    }
    let start = Instant::now();
    let lines = plan::sweep_lines(s);
    let cases: Vec<Params> = lines.iter().flat_map(|l| l.points.clone()).collect();
    let m = model(s, &cases);
    let sw = s.sweep.as_ref().expect("a sweep scenario");
    let result = crate::sweep::run(&m, &s.settings, &lines, sw.direction, sw.refine, threads);
    let mut summary = Summary::default();
    result.records.iter().for_each(|r| summary.add(r));
    if let Some(dir) = out {
        let meta = metadata(s, m.harmonics);
        let extra = vec![
            Column {
                name: "line".into(),
                values: Values::U64(result.records.iter().map(|r| r.chain / 2).collect()),
            },
            Column {
                name: "direction".into(),
                values: Values::Str(
                    result
                        .records
                        .iter()
                        .map(|r| direction_of(r.chain).to_string())
                        .collect(),
                ),
            },
        ];
        let part = "part-00000";
        summary.files.push(output::write_cases_with(dir, part, extra, &result.records, &meta)?);
        // The strobe rows of a sweep carry its line and direction too.
        let per_sample = |r: &CaseRecord<Params>| r.strobe.len();
        let mut strobe = vec![
            Column {
                name: "line".into(),
                values: Values::U64(
                    result
                        .records
                        .iter()
                        .flat_map(|r| std::iter::repeat_n(r.chain / 2, per_sample(r)))
                        .collect(),
                ),
            },
            Column {
                name: "direction".into(),
                values: Values::Str(
                    result
                        .records
                        .iter()
                        .flat_map(|r| {
                            std::iter::repeat_n(direction_of(r.chain).to_string(), per_sample(r))
                        })
                        .collect(),
                ),
            },
        ];
        strobe.extend(output::strobe_columns(&result.records));
        summary.files.push(output::write_table(dir, output::STROBE, part, &strobe, &meta)?);
        let line_name = sw.line.as_ref().map_or("", |a| a.name.as_str());
        summary.files.push(output::write_table(
            dir,
            "jumps",
            part,
            &crate::sweep::jumps_columns(&result.jumps, line_name),
            &meta,
        )?);
        summary.files.push(output::write_table(
            dir,
            "windows",
            part,
            &crate::sweep::windows_columns(&result.windows, line_name),
            &meta,
        )?);
    }
    summary.elapsed = start.elapsed();
    Ok((result, summary))
}
