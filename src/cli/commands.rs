//! What each command does: its scenario from the flags, the job, the
//! report. The model is chosen once per command ([`with_scenario!`]); from
//! there on everything runs for that model's type.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;
use gearscan::models::Model;
use gearscan::plan::scenario::Scenario;
use gearscan::{jobs, with_scenario};

use super::args::{Command, RunFlags};
use super::{ensemble, progress, report};

/// Run one command.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Point(a) => {
            let s = a.scenario()?;
            with_scenario!(&s, |s| report::point(s, &jobs::point(s), a.json))
        }
        Command::Grid(a) => {
            let s = a.scenario()?;
            let out = a.out.clone().unwrap_or_else(|| report::default_out("grid"));
            with_scenario!(&s, |s| write_run("grid", s, &out, a.case.threads, &a.run))
        }
        Command::Sweep(a) => {
            let s = a.scenario()?;
            match &a.out {
                Some(out) => {
                    with_scenario!(&s, |s| write_run("sweep", s, out, a.case.threads, &a.run))
                }
                None => with_scenario!(&s, |s| {
                    let (r, summary) = jobs::sweep(s, a.case.threads);
                    let param = report::line_param(s);
                    report::sweep(param, &r.jumps, &r.windows, &summary, r.refine_cases, None);
                    Ok(())
                }),
            }
        }
        Command::Scan(a) => {
            let s = a.scenario()?;
            let out = a.out.clone().unwrap_or_else(|| report::default_out("scan"));
            with_scenario!(&s, |s| write_run("scan", s, &out, a.case.threads, &a.run))
        }
        Command::Status(a) => report::status(&a.dir, a.verify),
        Command::Compact(a) => {
            let t = std::time::Instant::now();
            let r = gearscan::io::compact::compact(
                &a.dir,
                gearscan::io::compact::Options {
                    min_cases: a.min_cases.map(|n| n as usize),
                    only_if_complete: false,
                },
            )?;
            report::compaction(&r, t.elapsed());
            Ok(())
        }
        Command::Presets(a) => report::presets(a.name.as_deref()),
        Command::Basin(a) => {
            let (s, spec) = a.scenario()?;
            let out = a
                .out
                .clone()
                .unwrap_or_else(|| report::default_out("basin"));
            with_scenario!(&s, |s| {
                // Refuse a used directory before the banner says it starts
                // (the job locks it again for its run).
                drop(gearscan::io::parquet::prepare_output_dir(&out)?);
                report::basin_start(&spec, &out);
                let result = jobs::basin::job(s, &spec, &out, a.case.threads)?;
                report::basin(&result, &out);
                Ok(())
            })
        }
        Command::Bifurcation(a) => {
            let s = a.scenario()?;
            let out = a
                .out
                .clone()
                .unwrap_or_else(|| report::default_out("bifurcation"));
            with_scenario!(&s, |s| {
                let _lock = gearscan::io::parquet::prepare_output_dir(&out)?;
                let (r, summary) = jobs::sweep(s, a.case.threads);
                let files = jobs::write_sweep_part(&out, "part-00000", s, &r, None)?;
                report::bifurcation(&r, &summary, &files);
                Ok(())
            })
        }
        Command::Continue(a) => {
            let (s, o) = a.scenario()?;
            with_scenario!(&s, |s| {
                let start = std::time::Instant::now();
                let mut seeds = Vec::new();
                for &v in &a.seed {
                    seeds.push(jobs::continuation::seed_at(s, v, a.period, &o)?);
                }
                if let Some(dir) = &a.from {
                    seeds.extend(jobs::continuation::seeds_from(s, dir, &o)?);
                }
                let c = jobs::continuation::run(s, &seeds, &o)?;
                let files = match &a.out {
                    Some(out) => jobs::continuation::write(out, s, &o.param, &c)?,
                    None => Vec::new(),
                };
                report::continued(&c, &o.param, start.elapsed(), &files, a.json)
            })
        }
        Command::Trace(a) => {
            let (s, window) = a.scenario()?;
            let out = a
                .out
                .clone()
                .unwrap_or_else(|| report::default_out("trace"));
            with_scenario!(&s, |s| {
                let result = jobs::trace::job(s, window, &out)?;
                report::trace(&result, &out);
                Ok(())
            })
        }
        Command::Plot(a) => {
            let plotted = gearscan::plot::plot(&a.dir, &a.options())?;
            report::plot(&plotted);
            Ok(())
        }
        Command::Ensemble(a) => ensemble::run(&a),
    }
}

/// Set by Ctrl-C or SIGTERM: runs stop at their next check.
static STOP: AtomicBool = AtomicBool::new(false);

/// A run into a directory: chunked, resumable, shardable, interruptible.
fn write_run<M: Model>(
    what: &str,
    s: &Scenario<M>,
    out: &Path,
    threads: usize,
    flags: &RunFlags,
) -> anyhow::Result<()> {
    let shard = flags.shard()?;
    if flags.dry_run {
        return report::dry_run(s, shard, threads);
    }
    ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::Relaxed) {
            // A second signal: stop now; the directory is consistent anyway.
            std::process::exit(130);
        }
    })
    .context("installing the signal handler")?;
    let title = format!("{what} `{}` → {}", s.name, out.display());
    let progress = progress::Progress::new(flags.quiet, title);
    let o = jobs::scan::RunOptions {
        threads,
        resume: flags.resume,
        shard,
        allow_version: flags.allow_version,
        stop: &STOP,
        progress: &|e| progress.report(e),
    };
    let outcome = jobs::scan::run(s, out, &o)?;
    progress.finish();
    report::outcome(what, s, &outcome, out, shard);
    if outcome.interrupted {
        return Err(Interrupted(report::resume_command(out, shard)).into());
    }
    Ok(())
}

/// A run stopped by a signal, with the command that resumes it.
#[derive(Debug, thiserror::Error)]
#[error("interrupted: finished chunks are kept; resume with `{0}`")]
pub struct Interrupted(String);
