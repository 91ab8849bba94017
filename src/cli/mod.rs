//! The command line: clap definitions ([`args`]), validation of raw arguments
//! into analysis requests ([`settings`]), and the commands themselves.

pub mod args;
pub mod commands;
pub mod guard;
pub mod settings;

use clap::Parser;
use std::process::ExitCode;

/// Parses the command line, runs the command and maps errors to exit codes:
/// 0 success, 1 a failed run or refused input, 2 a malformed command line.
pub fn main() -> ExitCode {
    let cli = args::Cli::parse();
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err}");
            for cause in err.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}
