//! Jobs: a checked scenario planned, run and written — what the commands do,
//! as library calls. Runs that write files go through [`crate::jobs::scan`]
//! (chunked, resumable, shardable); this module holds the pieces they share.

pub mod basin;
pub mod continuation;
pub mod scan;
pub mod trace;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::analysis::starts::StartRow;
use crate::analysis::sweep::SweepResult;
use crate::engine::batch::{self, Chain};
use crate::engine::record::CaseRecord;
use crate::error::Result;
use crate::io::parquet;
use crate::io::schema::{self};
use crate::io::table::{Column, Metadata, Values};
use crate::models::{Model, Named};
use crate::plan;
use crate::plan::scenario::Scenario;

/// The model of a scenario, able to hold every case's harmonics.
pub fn model<M: Model>(s: &Scenario<M>) -> M {
    M::build(&s.model, plan::harmonics(s).max(1))
}

/// One case: the scenario's parameters from its initial state.
pub fn point<M: Model>(s: &Scenario<M>) -> CaseRecord<M::Params> {
    let chains = [Chain::single(0, s.params.clone(), s.start)];
    batch::collect::<crate::lanes::Wide, _>(&model(s), &s.settings, &chains, 1)
        .pop()
        .expect("one chain gives one record")
}

/// What a grid, sweep or scan reports.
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
    /// Extra cases run from the starts (`--starts`), not counted in `cases`.
    pub starts: usize,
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
        (self.cases + self.starts) as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }
}

/// The metadata every file of a scenario's run carries.
pub fn metadata<M: Model>(s: &Scenario<M>) -> Metadata {
    Metadata {
        scenario_json: s.to_json(),
        harmonics: plan::harmonics(s).max(1),
        labels: M::labels(&s.model),
    }
}

/// What a sweep scenario asks beyond its sweeps.
pub fn analysis<M: Model>(s: &Scenario<M>) -> crate::analysis::sweep::Analysis {
    crate::analysis::sweep::Analysis {
        refine: s.sweep.as_ref().and_then(|sw| sw.refine),
        starts: s.starts,
    }
}

/// Run a sweep scenario in memory (nothing written).
pub fn sweep<M: Model>(s: &Scenario<M>, threads: usize) -> (SweepResult<M::Params>, Summary) {
    let start = Instant::now();
    let lines = plan::sweep_lines(s);
    let sw = s.sweep.as_ref().expect("a sweep scenario");
    let result = crate::analysis::sweep::run(
        &model(s),
        &s.settings,
        &lines,
        sw.direction,
        analysis(s),
        threads,
    );
    let mut summary = Summary {
        starts: result.starts.len(),
        ..Summary::default()
    };
    result.records.iter().for_each(|r| summary.add(r));
    summary.elapsed = start.elapsed();
    (result, summary)
}

/// Write one part of a sweep map's tables `cases`, `strobe`, `jumps`,
/// `windows` (and `starts`, if the scenario has starts); returns the files.
pub fn write_sweep_part<M: Model>(
    dir: &Path,
    part: &str,
    s: &Scenario<M>,
    r: &SweepResult<M::Params>,
    orbits: Option<&crate::analysis::continuation::Continued<M::Params>>,
) -> Result<Vec<PathBuf>> {
    let meta = metadata(s);
    let line_name = s
        .sweep
        .as_ref()
        .and_then(|sw| sw.line.as_ref())
        .map_or("", |a| a.name.as_str());
    let (cases, strobe) = case_tables(s, &r.records, &r.attractors, &meta)?;
    let mut files = vec![
        parquet::write_table(dir, schema::cases::TABLE, part, &cases, &meta)?,
        parquet::write_table(dir, schema::strobe::TABLE, part, &strobe, &meta)?,
        parquet::write_table(
            dir,
            schema::jumps::TABLE,
            part,
            &crate::io::schema::jumps::jumps_columns(&r.jumps, line_name, orbits.is_some()),
            &meta,
        )?,
        parquet::write_table(
            dir,
            schema::windows::TABLE,
            part,
            &crate::io::schema::windows::windows_columns(&r.windows, line_name),
            &meta,
        )?,
    ];
    if s.starts > 0 {
        files.push(write_starts(dir, part, &r.starts, "line", true, &meta)?);
    }
    if let Some(c) = orbits {
        files.extend(continuation::write_parts(dir, part, &meta, "omega", c)?);
    }
    Ok(files)
}

/// The columns of the `cases` and `strobe` tables of a part's `records`,
/// as the part writers write them: a sweep's `line` and `direction` first,
/// the `attractors` and `label` of a scenario with starts (`per_record`:
/// one entry per record), the strobe samples the scenario keeps
/// ([`schema::strobe::kept`]).
fn case_tables<M: Model>(
    s: &Scenario<M>,
    records: &[CaseRecord<M::Params>],
    per_record: &[(u32, i64)],
    meta: &Metadata,
) -> Result<(Vec<Column>, Vec<Column>)> {
    let keep = s.strobe;
    let (mut cases, mut strobe) = match s.sweep {
        Some(_) => (
            schema::line_columns(records, |_| 1),
            schema::line_columns(records, |r| schema::strobe::kept(r, keep).len()),
        ),
        None => (Vec::new(), Vec::new()),
    };
    cases.extend(attractor_columns(s, per_record));
    cases.extend(schema::cases::cases_columns(records, meta)?);
    strobe.extend(schema::strobe::strobe_columns(records, keep));
    Ok((cases, strobe))
}

/// The `attractors` and `label` columns of the cases of a scenario with
/// starts (none without).
fn attractor_columns<M: Model>(s: &Scenario<M>, per_record: &[(u32, i64)]) -> Vec<Column> {
    if s.starts == 0 {
        return Vec::new();
    }
    vec![
        Column {
            name: "attractors".into(),
            values: Values::U32(per_record.iter().map(|a| a.0).collect()),
        },
        Column {
            name: "label".into(),
            values: Values::I64(per_record.iter().map(|a| a.1).collect()),
        },
    ]
}

/// Write the `starts` table: key columns, then the case columns of each
/// start's record (without its internal chain numbering).
fn write_starts<P: Named>(
    dir: &Path,
    part: &str,
    rows: &[StartRow<P>],
    group: &str,
    with_point: bool,
    meta: &Metadata,
) -> Result<PathBuf> {
    let records: Vec<CaseRecord<P>> = rows.iter().map(|r| r.found.record.clone()).collect();
    let mut cols = crate::io::schema::starts::key_columns(rows, group, with_point);
    cols.extend(
        schema::cases::cases_columns(&records, meta)?
            .into_iter()
            .filter(|c| c.name != "chain" && c.name != "index"),
    );
    parquet::write_table(dir, crate::io::schema::starts::TABLE, part, &cols, meta)
}

/// Write one part of a grid's tables `cases`, `strobe` (and `starts`, with
/// `found` holding one entry per record); returns the files.
pub fn write_grid_part<M: Model>(
    dir: &Path,
    part: &str,
    s: &Scenario<M>,
    records: &[CaseRecord<M::Params>],
    found: &[crate::analysis::starts::PointStarts<M::Params>],
) -> Result<Vec<PathBuf>> {
    let meta = metadata(s);
    let per_record: Vec<(u32, i64)> = found
        .iter()
        .map(|f| (f.attractors, f.anchor_labels[0]))
        .collect();
    let (cases, strobe) = case_tables(s, records, &per_record, &meta)?;
    let mut files = vec![
        parquet::write_table(dir, schema::cases::TABLE, part, &cases, &meta)?,
        parquet::write_table(dir, schema::strobe::TABLE, part, &strobe, &meta)?,
    ];
    if s.starts > 0 {
        let keys: Vec<(u64, u32)> = records.iter().map(|r| (r.chain, 0)).collect();
        let rows = crate::analysis::starts::rows(&keys, found);
        files.push(write_starts(dir, part, &rows, "case", false, &meta)?);
    }
    Ok(files)
}

/// What a short calibration run measured ([`calibrate`]).
#[derive(Debug)]
pub struct Calibration<P> {
    /// Cases run.
    pub cases: usize,
    /// Their wall time, in seconds.
    pub secs: f64,
    /// Their records, for [`estimate_disk`].
    pub records: Vec<CaseRecord<P>>,
}

/// Time a small sample of the scenario's cases (every lane of every thread
/// busy once), keeping their records.
pub fn calibrate<M: Model>(s: &Scenario<M>, threads: usize) -> Calibration<M::Params> {
    let threads = if threads == 0 {
        rayon::current_num_threads()
    } else {
        threads
    };
    // The sample's cases are built one by one: a plan too large for memory
    // (a dry run of 1e12 cases) is estimated without being built.
    let total = match &s.sweep {
        Some(sw) => sw
            .omega
            .count
            .saturating_mul(sw.line.as_ref().map_or(1, |a| a.range.count)),
        None => s.cases(),
    };
    let n = (threads * crate::lanes::WIDTH).min(total.max(1));
    let chains: Vec<Chain<M::Params>> = (0..n)
        .map(|k| {
            // Spread the sample evenly over the cases, each a bit further
            // into its stretch (of a sweep map: not every line's first ω).
            let (k, total, n) = (k as u128, total as u128, n as u128);
            let i = (k * total / n + k * total / (n * n)) as usize;
            let p: M::Params = match plan::sweep_point(s, i) {
                Some(p) => p,
                None => plan::grid_case(s, i),
            };
            Chain::single(k as u64, p, s.start)
        })
        .collect();
    let t = Instant::now();
    let records = batch::collect::<crate::lanes::Wide, _>(&model(s), &s.settings, &chains, threads);
    Calibration {
        cases: n,
        secs: t.elapsed().as_secs_f64(),
        records,
    }
}

/// Bytes on disk of a run's tables, estimated by [`estimate_disk`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskEstimate {
    /// Bytes per case in the `cases` table.
    pub cases_per_case: f64,
    /// Bytes per case in the `strobe` table, with the samples the scenario
    /// keeps (`strobe`).
    pub strobe_per_case: f64,
    /// Strobe rows per case.
    pub strobe_rows_per_case: f64,
    /// Bytes per case in the `starts` table (0 without starts).
    pub starts_per_case: f64,
    /// Bytes of a chunk's files without rows (schemas, footers with the
    /// scenario): one file per table of each chunk.
    pub per_chunk: f64,
}

impl DiskEstimate {
    /// Bytes per case over all tables, the files' fixed part aside.
    pub fn per_case(&self) -> f64 {
        self.cases_per_case + self.strobe_per_case + self.starts_per_case
    }

    /// Bytes of `cases` cases in `chunks` chunks.
    pub fn bytes(&self, cases: usize, chunks: usize) -> f64 {
        cases as f64 * self.per_case() + chunks as f64 * self.per_chunk
    }
}

/// Estimate the bytes a run of `s` writes from sample `records` (a
/// [`Calibration`]'s): their `cases` and `strobe` tables are built as a
/// chunk's part writers build them and encoded in memory by the one table
/// writer ([`parquet::encoded_len`]), once with all the records and once
/// with the first half. The difference per record of the second half is
/// the bytes per case; the rest of the files is the fixed part of each
/// chunk's files (a sweep's `jumps` and `windows` files counted as an empty
/// `strobe` file each, their few rows aside, a `starts` file as a `cases`
/// file); a `starts` row is counted as a `cases` row. A small sample of
/// dissimilar cases compresses worse than a chunk of neighbours, so the
/// `cases` bytes tend to be overestimated; the `strobe` bytes, mostly
/// (x, x′) pairs that hardly compress, follow the sample's mix of periodic
/// and other cases. Nothing of the scan is built. Errors only if a table
/// cannot be encoded.
pub fn estimate_disk<M: Model>(
    s: &Scenario<M>,
    records: &[CaseRecord<M::Params>],
) -> Result<DiskEstimate> {
    let meta = metadata(s);
    let per_record = vec![(1, 0); records.len()];
    let size = |records: &[CaseRecord<M::Params>], per: &[(u32, i64)]| -> Result<(f64, f64)> {
        let (cases, strobe) = case_tables(s, records, per, &meta)?;
        Ok((
            parquet::encoded_len(schema::cases::TABLE, &cases, &meta)? as f64,
            parquet::encoded_len(schema::strobe::TABLE, &strobe, &meta)? as f64,
        ))
    };
    let n = records.len();
    // The marginal bytes of the sample's second half over its first: what
    // each file has anyway (schema, footer, a column chunk per column)
    // cancels out, and is counted once per chunk.
    let half = n / 2;
    let (base_cases, base_strobe) = size(&records[..half], &per_record[..half])?;
    let (cases, strobe) = size(records, &per_record)?;
    let more = (n - half).max(1) as f64;
    let cases_per_case = (cases - base_cases).max(0.0) / more;
    let strobe_per_case = (strobe - base_strobe).max(0.0) / more;
    let empty_strobe = size(&[], &[])?.1;
    let fixed_cases = (cases - n as f64 * cases_per_case).max(0.0);
    let fixed_strobe = (strobe - n as f64 * strobe_per_case).max(0.0);
    let rows: usize = records
        .iter()
        .map(|r| schema::strobe::kept(r, s.strobe).len())
        .sum();
    // Start rows per case: N per parameter point, which a two-way sweep's
    // up- and down-case share.
    let points_per_case = match &s.sweep {
        Some(sw) if sw.direction == crate::plan::range::Direction::Both => 0.5,
        _ => 1.0,
    };
    // Beside `cases` and `strobe`: a sweep's `jumps` and `windows`, and a
    // `starts` file with starts.
    let sweep_files = if s.sweep.is_some() { 2.0 } else { 0.0 };
    let starts_files = if s.starts > 0 { 1.0 } else { 0.0 };
    Ok(DiskEstimate {
        cases_per_case,
        strobe_per_case,
        strobe_rows_per_case: rows as f64 / n.max(1) as f64,
        starts_per_case: cases_per_case * s.starts as f64 * points_per_case,
        per_chunk: (1.0 + starts_files) * fixed_cases + fixed_strobe + sweep_files * empty_strobe,
    })
}
