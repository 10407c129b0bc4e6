//! The `gearscan` command: parse, run (scenario → job → report,
//! [`cli::commands`]), exit with a code that says what went wrong.

mod cli;

use std::process::ExitCode;

use clap::Parser;
use cli::args::Cli;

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
    cli::commands::run(parse()?.command)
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
    if e.is::<cli::commands::Interrupted>() {
        return 130;
    }
    match e.downcast_ref::<Error>() {
        Some(Error::Write { .. }) | None => 1,
        Some(_) => 2,
    }
}
