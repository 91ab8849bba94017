//! One module per command; each turns validated settings into an analysis call
//! and its outputs.

mod basin;
mod bench;
mod bifurcation;
mod causes;
mod chaos_map;
mod continuation;
mod continue_vary;
mod info;
mod lyapunov;
mod merge;
mod orbit;
mod params;
mod poincare;
mod reproduce;
mod sensitivity;
mod simulate;
mod spectrum;
mod summary;
mod sweep;
mod validate;
mod verify;

pub use reproduce::SENSITIVITY_COUNT;

use super::args::{Cli, Command, CommonArgs};
use crate::cli::progress::Bar;
use anyhow::Result;

/// Refuses the options every command accepts where `command` would ignore
/// them: `params` (whether it reads the parameter options) and `schedule`
/// (whether it reads --dt-max and --min-steps).
fn refuse_ignored(common: &CommonArgs, command: &str, params: bool, schedule: bool) -> Result<()> {
    let defaults = CommonArgs::default_schedule();
    let mut ignored = Vec::new();
    if !params && common.config.is_some() {
        ignored.push("--config");
    }
    if !params && !common.sets.is_empty() {
        ignored.push("--set");
    }
    if !schedule && common.dt_max != defaults.0 {
        ignored.push("--dt-max");
    }
    if !schedule && common.min_steps != defaults.1 {
        ignored.push("--min-steps");
    }
    if !ignored.is_empty() {
        anyhow::bail!(
            "`fullcar {command}` does not use {}; leave {} out",
            ignored.join(", "),
            if ignored.len() == 1 { "it" } else { "them" }
        );
    }
    Ok(())
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    crate::cli::env::engine_settings(0)?;
    let c = &cli.common;
    let every = c.progress_every;
    if !(every.is_finite() && every > 0.0 && every <= 1e7) {
        anyhow::bail!("--progress-every = {every} must be a number of seconds above 0");
    }
    crate::cli::progress::configure(c.quiet, std::time::Duration::from_secs_f64(every));
    if let Some(text) = &c.size {
        let parsed = text.split_once(['x', 'X']).and_then(|(w, h)| {
            Some((w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?))
        });
        let Some(size) = parsed else {
            anyhow::bail!("--size {text} is not WIDTHxHEIGHT, e.g. 2400x1600");
        };
        fullcar::output::plot::set_size(Some(size))
            .map_err(|e| anyhow::anyhow!("--size {text}: {e}"))?;
    }
    match &cli.command {
        Command::Params => refuse_ignored(c, "params", true, false)?,
        Command::Info => refuse_ignored(c, "info", false, false)?,
        Command::Bench(_) => refuse_ignored(c, "bench", false, false)?,
        Command::Merge(_) => refuse_ignored(c, "merge", false, false)?,
        Command::Verify(_) => refuse_ignored(c, "verify", false, false)?,
        Command::Completions(_) => refuse_ignored(c, "completions", false, false)?,
        Command::Man => refuse_ignored(c, "man", false, false)?,
        // Every command that integrates: the schedule refused before any work.
        _ => {
            fullcar::integrate::StepGrid::new(1.0, c.dt_max, c.min_steps)?;
        }
    }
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
        Command::Orbit(args) => orbit::run(&cli.common, &args),
        Command::Continue(args) => continuation::run(&cli.common, &args),
        Command::Completions(args) => {
            use clap::CommandFactory;
            let mut cmd = Cli::command();
            clap_complete::generate(args.shell, &mut cmd, "fullcar", &mut std::io::stdout());
            Ok(())
        }
        Command::Man => {
            use clap::CommandFactory;
            clap_mangen::Man::new(Cli::command()).render(&mut std::io::stdout())?;
            Ok(())
        }
        Command::ChaosMap(args) => chaos_map::run(&cli.common, &args),
        Command::Basin(args) => basin::run(&cli.common, &args),
        Command::Bench(args) => bench::run(&args),
        Command::Merge(args) => merge::run(&args),
        Command::Sensitivity(args) => sensitivity::run(&cli.common, &args),
        Command::Verify(args) => verify::run(&args),
    }
}

/// Runs `work` with a progress bar of `total` member-steps on stderr.
fn with_bar<T>(total: u64, label: &str, work: impl FnOnce(&Bar) -> Result<T>) -> Result<T> {
    let bar = Bar::new(total, label);
    let out = work(&bar);
    bar.finish();
    out
}

use crate::cli::pipeline::with_points_bar;
