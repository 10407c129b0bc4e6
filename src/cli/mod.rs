//! The command line: clap types turned into scenarios, what is printed, and
//! the progress bar.

pub mod args;
pub mod commands;
pub mod ensemble;
pub mod progress;
pub mod report;
pub mod scenario;
