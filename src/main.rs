//! The `gearscan` command: parse → validate → plan → run → write → report.

mod cli;
mod report;

use std::process::ExitCode;

use clap::Parser;
use cli::{Cli, Command};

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
        Command::Point(a) => {
            let s = a.scenario()?;
            let r = gearscan::job::point(&s);
            report::point(&s, &r, a.json)
        }
        Command::Grid(a) => {
            let s = a.scenario()?;
            let out = a.out.clone().unwrap_or_else(|| report::default_out("grid"));
            eprintln!("gearscan grid: {} cases → {}", s.cases(), out.display());
            let summary = gearscan::job::grid(&s, &out, a.case.threads)?;
            report::summary("grid", &summary, &out);
            Ok(())
        }
        Command::Sweep(a) => {
            let s = a.scenario()?;
            let (result, summary) = gearscan::job::sweep(&s, a.out.as_deref(), a.case.threads)?;
            report::sweep(&s, &result, &summary, a.out.as_deref());
            Ok(())
        }
        Command::Scan(a) => {
            let s = a.scenario()?;
            let out = a.out.clone().unwrap_or_else(|| report::default_out("scan"));
            eprintln!("gearscan scan `{}`: {} cases → {}", s.name, s.cases(), out.display());
            let (result, summary) = gearscan::job::sweep(&s, Some(&out), a.case.threads)?;
            report::scan(&result, &summary);
            report::summary("scan", &summary, &out);
            Ok(())
        }
        Command::Presets(a) => report::presets(a.name.as_deref()),
    }
}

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
    match e.downcast_ref::<Error>() {
        Some(Error::Write { .. }) | None => 1,
        Some(_) => 2,
    }
}
