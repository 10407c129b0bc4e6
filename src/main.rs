//! The `gearscan` command: parse → validate → plan → run → write → report.

mod cli;

use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;
use gearscan::plan::scenario::Scenario;

use clap::Parser;
use cli::args::{self as flags, Cli, Command};
use cli::{ensemble, progress, report};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(exit_code(&e))
        }
    }
}

fn run() -> anyhow::Result<()> {
    match parse()?.command {
        Command::Point(a) if a.case.zoo()?.is_some() => {
            let job = a.case.zoo_job(&[("omega", a.omega)])?;
            if a.fp.is_some() || a.a.is_some() {
                anyhow::bail!(gearscan::error::Error::InvalidValue {
                    name: "--fp/--a".into(),
                    value: a.case.model.clone().unwrap_or_default(),
                    why: "gear parameters; set the model's own with --set NAME=VALUE".into(),
                });
            }
            gearscan::jobs::zoo::with_model(a.case.zoo()?.expect("a zoo model"), |m| {
                let (params, r) = m.point(&job)?;
                Ok((m.name(), params, r))
            })
            .map_err(anyhow::Error::from)
            .and_then(|(name, params, r)| report::zoo_point(name, &params, &r, a.json))
        }
        Command::Grid(a) if a.case.zoo()?.is_some() => {
            let job = a.zoo_job()?;
            let out = a.out.clone().unwrap_or_else(|| report::default_out("grid"));
            let summary =
                gearscan::jobs::zoo::with_model(a.case.zoo()?.expect("a zoo model"), |m| {
                    m.grid(&job, &out)
                })?;
            report::summary("grid", &summary, &out);
            Ok(())
        }
        Command::Sweep(a) if a.case.zoo()?.is_some() => {
            let job = a.case.zoo_job(&[])?;
            let spec = a.zoo_spec()?;
            let (r, summary) =
                gearscan::jobs::zoo::with_model(a.case.zoo()?.expect("a zoo model"), |m| {
                    m.sweep(&job, &spec, a.out.as_deref())
                })?;
            let param = spec.line.as_ref().map_or("", |l| l.0.as_str());
            report::sweep(
                param,
                &r.jumps,
                &r.windows,
                &summary,
                r.refine_cases,
                a.out.as_deref(),
            );
            Ok(())
        }
        Command::Point(a) => {
            let s = a.scenario()?;
            let r = gearscan::jobs::point(&s);
            report::point(&s, &r, a.json)
        }
        Command::Grid(a) => {
            let s = a.scenario()?;
            let out = a.out.clone().unwrap_or_else(|| report::default_out("grid"));
            write_run("grid", &s, &out, a.case.threads, &a.run)
        }
        Command::Sweep(a) => {
            let s = a.scenario()?;
            match &a.out {
                Some(out) => write_run("sweep", &s, out, a.case.threads, &a.run),
                None => {
                    let (result, summary) = gearscan::jobs::sweep(&s, a.case.threads);
                    report::sweep(
                        report::line_param(&s),
                        &result.jumps,
                        &result.windows,
                        &summary,
                        result.refine_cases,
                        None,
                    );
                    Ok(())
                }
            }
        }
        Command::Scan(a) => {
            a.case.gear_only("scan")?;
            let s = a.scenario()?;
            let out = a.out.clone().unwrap_or_else(|| report::default_out("scan"));
            write_run("scan", &s, &out, a.case.threads, &a.run)
        }
        Command::Status(a) => report::status(&a.dir),
        Command::Presets(a) => report::presets(a.name.as_deref()),
        Command::Basin(a) => {
            a.case.gear_only("basin")?;
            let (s, spec) = a.scenario()?;
            let out = a
                .out
                .clone()
                .unwrap_or_else(|| report::default_out("basin"));
            report::basin_start(&spec, &out);
            let result = gearscan::jobs::basin::job(&s, &spec, &out, a.case.threads)?;
            report::basin(&result, &out);
            Ok(())
        }
        Command::Bifurcation(a) => {
            a.case.gear_only("bifurcation")?;
            let s = a.scenario()?;
            let out = a
                .out
                .clone()
                .unwrap_or_else(|| report::default_out("bifurcation"));
            gearscan::io::parquet::prepare_output_dir(&out)?;
            let (r, summary) = gearscan::jobs::sweep(&s, a.case.threads);
            let files = gearscan::jobs::write_sweep_part(&out, "part-00000", &s, &r)?;
            report::bifurcation(&r, &summary, &files);
            Ok(())
        }
        Command::Trace(a) => {
            a.case.gear_only("trace")?;
            let (s, window) = a.scenario()?;
            let out = a
                .out
                .clone()
                .unwrap_or_else(|| report::default_out("trace"));
            let result = gearscan::jobs::trace::job(&s, window, &out)?;
            report::trace(&result, &out);
            Ok(())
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
fn write_run(
    what: &str,
    s: &Scenario,
    out: &Path,
    threads: usize,
    flags: &flags::RunFlags,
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
    let o = gearscan::jobs::scan::Options {
        threads,
        resume: flags.resume,
        shard,
        stop: &STOP,
        progress: &|e| progress.report(e),
    };
    let outcome = gearscan::jobs::scan::run(s, out, &o)?;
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
struct Interrupted(String);

/// The flags, or a one-line error (clap's own messages span several lines);
/// `--help` and `--version` print and exit as usual.
fn parse() -> anyhow::Result<Cli> {
    use clap::error::ErrorKind;
    Cli::try_parse().map_err(|e| match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => e.exit(),
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = e.print();
            std::process::exit(2)
        }
        _ => {
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("bad arguments");
            anyhow::Error::new(BadFlags(first.trim_start_matches("error: ").to_string()))
        }
    })
}

/// A command line clap could not parse.
#[derive(Debug, thiserror::Error)]
#[error("{0} (see --help)")]
struct BadFlags(String);

/// 2 for input the user must change (flags, values, output directory), 1 for
/// failures while running or writing.
fn exit_code(e: &anyhow::Error) -> u8 {
    use gearscan::error::Error;
    if e.is::<BadFlags>() {
        return 2;
    }
    if e.is::<Interrupted>() {
        return 130;
    }
    match e.downcast_ref::<Error>() {
        Some(Error::Write { .. }) | None => 1,
        Some(_) => 2,
    }
}
