//! The `gearscan` command: choose the kernel ([`dispatch`]), parse, run
//! (scenario → job → report, [`cli::commands`]), exit with a code that says
//! what went wrong.

mod cli;
mod dispatch;

use std::process::ExitCode;

use clap::Parser;
use cli::args::Cli;

fn main() -> ExitCode {
    // First, while this is the only thread: it may replace the process.
    if let Err(e) = dispatch::choose() {
        let text = e.to_string();
        eprintln!("error: {}", gearscan::error::escape_controls(&text));
        return ExitCode::from(e.exit_code());
    }
    quiet_broken_pipe();
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A name or path with a newline must not split the one line.
            let text = format!("{e:#}");
            eprintln!("error: {}", gearscan::error::escape_controls(&text));
            ExitCode::from(exit_code(&e))
        }
    }
}

/// `gearscan status DIR | head -1`: when the reader goes away, end quietly
/// as other command-line tools do (killed by SIGPIPE, exit status 141), not
/// with a panic of `println!`. Rust ignores SIGPIPE by default; this puts
/// back the default action before anything is written. A run into a
/// directory stopped this way leaves it consistent, as after `kill -9`.
fn quiet_broken_pipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any other thread exists;
    // setting a signal's disposition to its default has no other effect.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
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
