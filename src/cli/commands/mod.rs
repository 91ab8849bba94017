//! One module per command; each turns validated settings into an analysis call
//! and its outputs.

mod basin;
mod bench;
mod bifurcation;
mod chaos_map;
mod info;
mod lyapunov;
mod merge;
mod params;
mod poincare;
mod reproduce;
mod sensitivity;
mod simulate;
mod summary;
mod sweep;
mod validate;

pub use reproduce::SENSITIVITY_COUNT;

use super::args::{Cli, Command};
use crate::output::progress::Bar;
use anyhow::Result;

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate(args) => simulate::run(&cli.common, &args),
        Command::Params => params::run(&cli.common),
        Command::Info => info::run(),
        Command::Validate(args) => validate::run(&cli.common, &args),
        Command::Sweep(args) => sweep::run(&cli.common, &args),
        Command::Poincare(args) => poincare::run(&cli.common, &args),
        Command::Bifurcation(args) => bifurcation::run(&cli.common, &args),
        Command::Reproduce(args) => reproduce::run(&cli.common, &args),
        Command::Lyapunov(args) => lyapunov::run(&cli.common, &args),
        Command::ChaosMap(args) => chaos_map::run(&cli.common, &args),
        Command::Basin(args) => basin::run(&cli.common, &args),
        Command::Bench(args) => bench::run(&args),
        Command::Merge(args) => merge::run(&args),
        Command::Sensitivity(args) => sensitivity::run(&cli.common, &args),
    }
}

/// Runs `work` with a progress bar of `total` member-steps on stderr.
fn with_bar<T>(total: u64, label: &str, work: impl FnOnce(&Bar) -> Result<T>) -> Result<T> {
    let bar = Bar::new(total, label);
    let out = work(&bar);
    bar.finish();
    out
}

/// Runs `work` with a progress bar of `total` points to settle on stderr.
fn with_points_bar<T>(total: u64, label: &str, work: impl FnOnce(&Bar) -> Result<T>) -> Result<T> {
    let bar = Bar::points(total, label);
    let out = work(&bar);
    bar.finish();
    out
}
