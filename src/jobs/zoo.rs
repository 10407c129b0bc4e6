//! Runs of the reference models (Duffing, the driven pendulum) for
//! `point`, `grid` and `sweep` with `--model`: parameters by name, written
//! in one go (one file per table).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::Serialize;

use crate::analysis::sweep::{self, Analysis, SweepResult};
use crate::engine::batch::{Chain, Settings, collect};
use crate::engine::oscillator::Oscillator;
use crate::engine::record::CaseRecord;
use crate::error::{Error, Result};
use crate::io::parquet;
use crate::io::schema;
use crate::io::table::{Column, Metadata, Values};
use crate::jobs::Summary;
use crate::lanes::Wide;
use crate::models::duffing::Duffing;
use crate::models::pendulum::Pendulum;
use crate::models::{ModelName, Named};
use crate::plan::lines::Line;
use crate::plan::range::{Direction, Range};

/// What a zoo command runs: a model's parameters, grid axes or a sweep,
/// and the integration settings.
#[derive(Clone, Debug, Serialize)]
pub struct Job<P> {
    pub params: P,
    pub settings: Settings,
    /// Initial (x, x′); `None`: the model's rest state.
    pub start: Option<(f64, f64)>,
    /// Grid axes by parameter name (first slowest).
    pub axes: Vec<(String, Range)>,
    pub threads: usize,
}

impl<P: Named> Job<P> {
    /// Check the parameters at every axis end.
    pub fn validate(&self) -> Result<()> {
        self.params.validate()?;
        for (name, r) in &self.axes {
            r.check(name)?;
            for v in [r.start, r.stop] {
                let mut p = self.params.clone();
                p.set(name, v)?;
                p.validate()?;
            }
        }
        crate::plan::scenario::validate_settings(&self.settings)
    }

    /// Number of grid cases.
    pub fn cases(&self) -> usize {
        self.axes
            .iter()
            .fold(1usize, |n, (_, r)| n.saturating_mul(r.count))
    }

    /// Grid case `i` (row-major, first axis slowest).
    pub fn case(&self, mut i: usize) -> P {
        let mut p = self.params.clone();
        for (name, r) in self.axes.iter().rev() {
            p.set(name, r.value(i % r.count))
                .expect("axes are validated");
            i /= r.count;
        }
        p
    }

    fn metadata(&self) -> Metadata {
        Metadata {
            scenario_json: serde_json::to_string(&serde_json::json!({
                "model": P::MODEL,
                "job": self,
            }))
            .expect("a job serializes"),
            harmonics: 1,
            form: P::MODEL.into(),
            ste: String::new(),
        }
    }
}

/// One case of `job` (its parameters, no axes).
pub fn point<M: Oscillator<Params = P>, P: Named>(m: &M, job: &Job<P>) -> CaseRecord<P> {
    let chain = Chain {
        id: 0,
        points: vec![job.params.clone()],
        start: job.start,
    };
    collect::<Wide, M>(m, &job.settings, &[chain], 1)
        .pop()
        .expect("one chain gives one record")
}

/// The `cases` columns of a zoo model's records: `extra`, `chain`, `index`,
/// `model`, its parameters, then the statistics.
fn cases_columns<P: Named>(records: &[CaseRecord<P>], extra: Vec<Column>) -> Vec<Column> {
    let mut cols = extra;
    cols.push(Column {
        name: "chain".into(),
        values: Values::U64(records.iter().map(|r| r.chain).collect()),
    });
    cols.push(Column {
        name: "index".into(),
        values: Values::U32(records.iter().map(|r| r.index).collect()),
    });
    cols.push(Column {
        name: "model".into(),
        values: Values::Str(records.iter().map(|_| P::MODEL.to_string()).collect()),
    });
    for &n in P::NAMES {
        cols.push(Column {
            name: n.into(),
            values: Values::F64(
                records
                    .iter()
                    .map(|r| r.params.get(n).expect("a name of the model"))
                    .collect(),
            ),
        });
    }
    cols.extend(schema::cases::stat_columns(records));
    cols
}

/// Run the grid of `job` into `out` (new or empty): tables `cases` and
/// `strobe`, one file each.
pub fn grid<M: Oscillator<Params = P>, P: Named>(
    m: &M,
    job: &Job<P>,
    out: &Path,
) -> Result<Summary> {
    parquet::prepare_output_dir(out)?;
    let start = Instant::now();
    let chains: Vec<Chain<P>> = (0..job.cases())
        .map(|i| Chain {
            id: i as u64,
            points: vec![job.case(i)],
            start: job.start,
        })
        .collect();
    let records = collect::<Wide, M>(m, &job.settings, &chains, job.threads);
    let meta = job.metadata();
    let mut summary = Summary::default();
    records.iter().for_each(|r| summary.add(r));
    summary.files = vec![
        parquet::write_table(
            out,
            schema::cases::TABLE,
            "part-00000",
            &cases_columns(&records, Vec::new()),
            &meta,
        )?,
        parquet::write_table(
            out,
            schema::strobe::TABLE,
            "part-00000",
            &schema::strobe::strobe_columns_by(&records, |p| m.omega(p)),
            &meta,
        )?,
    ];
    summary.elapsed = start.elapsed();
    Ok(summary)
}

/// A sweep of a zoo model: ω values, an optional line parameter and its
/// values, the directions and what to find.
#[derive(Clone, Debug)]
pub struct SweepSpec {
    pub omega: Range,
    pub line: Option<(String, Range)>,
    pub direction: Direction,
    pub analysis: Analysis,
}

/// Run the sweeps of `spec` in memory, and write their tables (`cases`,
/// `strobe`, `jumps`, `windows`) into `out` if given.
pub fn sweep<M: Oscillator<Params = P>, P: Named>(
    m: &M,
    job: &Job<P>,
    spec: &SweepSpec,
    out: Option<&Path>,
) -> Result<(SweepResult<P>, Summary)> {
    for (name, r) in [("omega".to_string(), spec.omega)]
        .iter()
        .chain(spec.line.iter())
    {
        r.check(name)?;
        for v in [r.start, r.stop] {
            let mut p = job.params.clone();
            p.set(name, v)?;
            p.validate()?;
        }
    }
    if let Some(dir) = out {
        parquet::prepare_output_dir(dir)?;
    }
    let start = Instant::now();
    let values = spec.line.as_ref().map_or(vec![f64::NAN], |l| l.1.values());
    let lines: Vec<Line<P>> = values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let mut base = job.params.clone();
            if let Some((name, _)) = &spec.line {
                base.set(name, v).expect("checked above");
            }
            Line {
                id: i as u64,
                value: v,
                points: spec
                    .omega
                    .values()
                    .into_iter()
                    .map(|w| m.with_omega(&base, w))
                    .collect(),
                start: job.start,
            }
        })
        .collect();
    let records = collect::<Wide, M>(
        m,
        &job.settings,
        &crate::plan::lines::chains(&lines, spec.direction),
        job.threads,
    );
    let r = sweep::analyse(
        m,
        &job.settings,
        &lines,
        records,
        spec.analysis,
        job.threads,
        &AtomicBool::new(false),
        &|| {},
    )
    .expect("never stopped");
    let mut summary = Summary {
        starts: r.starts.len(),
        ..Summary::default()
    };
    r.records.iter().for_each(|x| summary.add(x));
    if let Some(dir) = out {
        summary.files = write_sweep(m, job, spec, &r, dir)?;
    }
    summary.elapsed = start.elapsed();
    Ok((r, summary))
}

fn write_sweep<M: Oscillator<Params = P>, P: Named>(
    m: &M,
    job: &Job<P>,
    spec: &SweepSpec,
    r: &SweepResult<P>,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    let meta = job.metadata();
    let line_name = spec.line.as_ref().map_or("", |l| l.0.as_str());
    let mut strobe = crate::io::schema::line_columns(&r.records, |x| x.strobe.len());
    strobe.extend(schema::strobe::strobe_columns_by(&r.records, |p| {
        m.omega(p)
    }));
    let part = "part-00000";
    Ok(vec![
        parquet::write_table(
            dir,
            schema::cases::TABLE,
            part,
            &cases_columns(
                &r.records,
                crate::io::schema::line_columns(&r.records, |_| 1),
            ),
            &meta,
        )?,
        parquet::write_table(dir, schema::strobe::TABLE, part, &strobe, &meta)?,
        parquet::write_table(
            dir,
            schema::jumps::TABLE,
            part,
            &crate::io::schema::jumps::jumps_columns(&r.jumps, line_name),
            &meta,
        )?,
        parquet::write_table(
            dir,
            schema::windows::TABLE,
            part,
            &crate::io::schema::windows::windows_columns(&r.windows, line_name),
            &meta,
        )?,
    ])
}

/// Run `f` with the zoo model `name` and its default parameters.
pub fn with_model<T>(name: ModelName, f: impl FnOnce(&dyn ZooRun) -> Result<T>) -> Result<T> {
    match name {
        ModelName::Duffing => f(&Zoo(Duffing)),
        ModelName::Pendulum => f(&Zoo(Pendulum)),
        ModelName::Gear => Err(Error::InvalidValue {
            name: "--model".into(),
            value: "gear".into(),
            why: "the gear model runs through scenarios, not the zoo".into(),
        }),
    }
}

/// A zoo model behind one object, so the command line can pick it at run
/// time: each method takes the parameters as `NAME=VALUE` pairs.
pub trait ZooRun {
    /// The model's name.
    fn name(&self) -> &'static str;
    /// Its parameters' names.
    fn names(&self) -> &'static [&'static str];
    /// One case; returns the record as JSON (parameters by name).
    fn point(&self, job: &JobSpec) -> Result<(serde_json::Value, CaseRecord<()>)>;
    /// A grid into `out`.
    fn grid(&self, job: &JobSpec, out: &Path) -> Result<Summary>;
    /// Sweeps, written into `out` if given.
    fn sweep(
        &self,
        job: &JobSpec,
        spec: &SweepSpec,
        out: Option<&Path>,
    ) -> Result<(SweepResult<()>, Summary)>;
}

/// A zoo job before the model is known: parameters as `NAME=VALUE` pairs.
#[derive(Clone, Debug)]
pub struct JobSpec {
    pub set: Vec<(String, f64)>,
    pub settings: Settings,
    pub start: Option<(f64, f64)>,
    pub axes: Vec<(String, Range)>,
    pub threads: usize,
}

struct Zoo<M>(M);

impl<M: Oscillator<Params = P>, P: Named> Zoo<M> {
    fn job(&self, spec: &JobSpec) -> Result<Job<P>> {
        let mut params = P::defaults();
        for (n, v) in &spec.set {
            params.set(n, *v)?;
        }
        let job = Job {
            params,
            settings: spec.settings.clone(),
            start: spec.start,
            axes: spec.axes.clone(),
            threads: spec.threads,
        };
        job.validate()?;
        Ok(job)
    }
}

/// A record without its parameters (they are reported by name).
fn strip<P>(r: CaseRecord<P>) -> CaseRecord<()> {
    CaseRecord {
        chain: r.chain,
        index: r.index,
        params: (),
        x_mean: r.x_mean,
        x_rms: r.x_rms,
        x_std: r.x_std,
        x_min: r.x_min,
        x_max: r.x_max,
        regime: r.regime,
        impacts_per_period: r.impacts_per_period,
        period: r.period,
        lyap_1: r.lyap_1,
        lyap_2: r.lyap_2,
        lyap_sum_residual: r.lyap_sum_residual,
        class: r.class,
        status: r.status,
        transient: r.transient,
        record: r.record,
        steps: r.steps,
        rejected: r.rejected,
        retaken: r.retaken,
        evals: r.evals,
        x_end: r.x_end,
        v_end: r.v_end,
        strobe: r.strobe,
    }
}

impl<M: Oscillator<Params = P>, P: Named> ZooRun for Zoo<M> {
    fn name(&self) -> &'static str {
        P::MODEL
    }
    fn names(&self) -> &'static [&'static str] {
        P::NAMES
    }
    fn point(&self, spec: &JobSpec) -> Result<(serde_json::Value, CaseRecord<()>)> {
        let job = self.job(spec)?;
        let r = point(&self.0, &job);
        let params = serde_json::to_value(&r.params).expect("parameters serialize");
        Ok((params, strip(r)))
    }
    fn grid(&self, spec: &JobSpec, out: &Path) -> Result<Summary> {
        let job = self.job(spec)?;
        if job.cases() > crate::plan::scenario::MAX_CASES {
            return Err(Error::TooLarge {
                what: "the number of cases".into(),
                size: job.cases(),
                limit: crate::plan::scenario::MAX_CASES,
            });
        }
        grid(&self.0, &job, out)
    }
    fn sweep(
        &self,
        spec: &JobSpec,
        sw: &SweepSpec,
        out: Option<&Path>,
    ) -> Result<(SweepResult<()>, Summary)> {
        let job = self.job(spec)?;
        let (r, summary) = sweep(&self.0, &job, sw, out)?;
        Ok((
            SweepResult {
                records: r.records.into_iter().map(strip).collect(),
                jumps: r.jumps,
                windows: r.windows,
                refine_cases: r.refine_cases,
                attractors: r.attractors,
                starts: Vec::new(),
            },
            summary,
        ))
    }
}
