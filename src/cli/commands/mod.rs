//! One module per command; each turns validated settings into an analysis call
//! and its outputs.

mod info;
mod params;
mod simulate;
mod validate;

use super::args::{Cli, Command};
use anyhow::Result;

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate(args) => simulate::run(&cli.common, &args),
        Command::Params => params::run(&cli.common),
        Command::Info => info::run(),
        Command::Validate(args) => validate::run(&cli.common, &args),
    }
}
