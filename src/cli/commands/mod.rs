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
mod ride;
mod sensitivity;
mod simulate;
mod spectrum;
mod summary;
mod sweep;
mod validate;
mod verify;

pub use reproduce::SENSITIVITY_COUNT;

use super::args::{Cli, Command, CommonArgs, FigureArgs, LogArgs, RunArgs};
use crate::cli::progress::Bar;
use anyhow::Result;

/// The shared options of the command `command` runs, where it has them:
/// those of every integrating command, and those of its figures.
fn shared(command: &Command) -> (Option<&RunArgs>, Option<&FigureArgs>) {
    match command {
        // A ride has no period grid: only its progress options.
        Command::Ride(_) => (None, None),
        Command::Simulate(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::Validate(a) => (Some(&a.run), None),
        Command::Sweep(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::Poincare(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::Bifurcation(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::Reproduce(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::Lyapunov(a) => (Some(&a.common.run), None),
        Command::Orbit(a) => (Some(&a.common.run), None),
        Command::Continue(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::ChaosMap(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::Basin(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::Sensitivity(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::Params(_)
        | Command::Info
        | Command::Completions(_)
        | Command::Man
        | Command::Bench(_)
        | Command::Merge(_)
        | Command::Verify(_) => (None, None),
    }
}

/// Applies the progress options (refused where out of range).
fn configure_progress(log: &LogArgs) -> Result<()> {
    let every = log.progress_every;
    if !(every.is_finite() && every > 0.0 && every <= 1e7) {
        anyhow::bail!("--progress-every = {every} must be a number of seconds above 0");
    }
    crate::cli::progress::configure(crate::cli::progress::Settings {
        quiet: log.quiet,
        verbose: log.verbose,
        every: std::time::Duration::from_secs_f64(every),
    });
    Ok(())
}

/// Applies `--size` and `--dpi` to every later figure (refused where malformed).
fn configure_figures(figures: &FigureArgs) -> Result<()> {
    if let Some(text) = &figures.size {
        let parsed = text.split_once(['x', 'X']).and_then(|(w, h)| {
            Some((w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?))
        });
        let Some(size) = parsed else {
            anyhow::bail!("--size {text} is not WIDTHxHEIGHT, e.g. 2400x1600");
        };
        fullcar::output::plot::set_size(Some(size))
            .map_err(|e| anyhow::anyhow!("--size {text}: {e}"))?;
    }
    fullcar::output::plot::set_dpi(figures.dpi)
        .map_err(|e| anyhow::anyhow!("--dpi {}: {e}", figures.dpi))
}

/// Refuses `--size` or `--dpi` where no figure is drawn: a command with
/// `--plot` draws only when it is given (`reproduce` always draws).
fn figures_apply() -> Result<()> {
    if crate::cli::given::has_flag("plot") && !crate::cli::given::typed("plot") {
        crate::cli::given::refuse_typed(&["size", "dpi"], "no figure is drawn without --plot")?;
    }
    Ok(())
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    crate::cli::env::engine_settings(0)?;
    let (common, figures) = shared(&cli.command);
    if let Command::Ride(a) = &cli.command {
        configure_progress(&a.log)?;
        figures_apply()?;
        configure_figures(&a.figures)?;
    }
    if let Some(c) = common {
        configure_progress(&c.log)?;
        // The schedule refused before any work.
        fullcar::integrate::StepGrid::new(1.0, c.dt_max, c.min_steps)?;
    }
    if let Some(f) = figures {
        figures_apply()?;
        configure_figures(f)?;
    }
    match cli.command {
        Command::Simulate(args) => simulate::run(&args.common, &args),
        Command::Params(args) => params::run(&args.params),
        Command::Info => info::run(),
        Command::Validate(args) => {
            let common = CommonArgs {
                params: Default::default(),
                run: args.run.clone(),
            };
            validate::run(&common, &args)
        }
        Command::Sweep(args) => sweep::run(&args.common, &args),
        Command::Poincare(args) => poincare::run(&args.common, &args),
        Command::Bifurcation(args) => bifurcation::run(&args.common, &args),
        Command::Reproduce(args) => reproduce::run(&args.common, &args),
        Command::Lyapunov(args) => lyapunov::run(&args.common, &args),
        Command::Orbit(args) => orbit::run(&args.common, &args),
        Command::Continue(args) => continuation::run(&args.common, &args),
        Command::Completions(args) => {
            use clap::CommandFactory;
            let mut cmd = Cli::command();
            let mut text = Vec::new();
            clap_complete::generate(args.shell, &mut cmd, "fullcar", &mut text);
            crate::cli::say::report_bytes(&text);
            Ok(())
        }
        Command::Man => {
            use clap::CommandFactory;
            let mut text = Vec::new();
            clap_mangen::Man::new(Cli::command()).render(&mut text)?;
            crate::cli::say::report_bytes(roff_ascii(&String::from_utf8_lossy(&text)).as_bytes());
            Ok(())
        }
        Command::ChaosMap(args) => chaos_map::run(&args.common, &args),
        Command::Basin(args) => basin::run(&args.common, &args),
        Command::Bench(args) => bench::run(&args),
        Command::Merge(args) => merge::run(&args),
        Command::Sensitivity(args) => sensitivity::run(&args.common, &args),
        Command::Verify(args) => verify::run(&args),
        Command::Ride(args) => ride::run(&args),
    }
}

/// A man page's text with every character beyond ASCII written as troff's
/// escape (`×` → `\[u00D7]`), so groff reads it without a warning and
/// without a `preconv` pass.
fn roff_ascii(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii() {
                c.to_string()
            } else {
                format!("\\[u{:04X}]", u32::from(c))
            }
        })
        .collect()
}

/// Runs `work` with a progress bar of `total` member-steps on stderr.
fn with_bar<T>(total: u64, label: &str, work: impl FnOnce(&Bar) -> Result<T>) -> Result<T> {
    let bar = Bar::new(total, label);
    let out = work(&bar);
    bar.finish();
    out
}

use crate::cli::pipeline::with_points_bar;
