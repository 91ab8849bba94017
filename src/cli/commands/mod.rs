//! The command line's definition ([`Cli`], [`Command`]) and one module per
//! command, each holding its own flags (clap) beside the code that turns
//! them into an analysis call and its outputs; the option groups several
//! commands share are flattened from [`crate::cli::args`].

mod basin;
mod bench;
mod bifurcation;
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
mod sweep;
mod validate;
mod verify;

use crate::cli::args::{CommonArgs, FigureArgs, LogArgs, RunArgs};
use crate::cli::progress::Bar;
use anyhow::Result;
use basin::BasinArgs;
use bench::BenchArgs;
use bifurcation::BifurcationArgs;
use chaos_map::ChaosMapArgs;
use clap::{Args, Parser, Subcommand};
use continuation::ContinueArgs;
use lyapunov::LyapunovArgs;
use merge::MergeArgs;
use orbit::OrbitArgs;
use params::ParamsArgs;
use poincare::PoincareArgs;
use reproduce::ReproduceArgs;
use ride::RideArgs;
use sensitivity::SensitivityArgs;
use simulate::SimulateArgs;
use sweep::SweepArgs;
use validate::ValidateArgs;
use verify::VerifyArgs;

/// The command line: one command and its flags.
#[derive(Debug, Parser)]
#[command(
    name = "fullcar",
    version,
    about = "Nonlinear 7-DOF full-vehicle model: trajectories, ensembles and the paper's analyses",
    after_help = "Start with `fullcar reproduce`: the paper's Figs. 2-5 and a summary at its settings, on built-in defaults (`fullcar reproduce --help` for the folder and the steps). `fullcar COMMAND --help` shows a command's options and examples; `fullcar man COMMAND` its manual page.",
    propagate_version = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// Every command, its flags defined beside its module.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Integrate one vehicle and write its trajectory as CSV (and optionally a PNG)
    #[command(after_long_help = crate::cli::examples::text("simulate"))]
    Simulate(SimulateArgs),
    /// Print the effective parameter table: key, value, unit, meaning
    #[command(after_long_help = crate::cli::examples::text("params"))]
    Params(ParamsArgs),
    /// List the GPU adapters found and which one `--backend auto` would use
    #[command(after_long_help = crate::cli::examples::text("info"))]
    Info,
    /// Run a built-in ensemble of periodic and chaotic members on the CPU and the GPU and compare
    #[command(after_long_help = crate::cli::examples::text("validate"))]
    Validate(ValidateArgs),
    /// Frequency-response sweep up and/or down as a continuation (the paper's Fig. 2)
    #[command(after_long_help = crate::cli::examples::text("sweep"))]
    Sweep(SweepArgs),
    /// Poincaré map: the state once per period after transients (the paper's Fig. 3)
    #[command(after_long_help = crate::cli::examples::text("poincare"))]
    Poincare(PoincareArgs),
    /// Bifurcation diagram: Poincaré points against a parameter (the paper's Fig. 4)
    #[command(after_long_help = crate::cli::examples::text("bifurcation"))]
    Bifurcation(BifurcationArgs),
    /// Regenerate the paper's Figs. 2-4 at its settings, with CSVs and a summary
    #[command(after_long_help = crate::cli::examples::text("reproduce"))]
    Reproduce(ReproduceArgs),
    /// Largest Lyapunov exponent of one member and the verdict
    #[command(after_long_help = crate::cli::examples::text("lyapunov"))]
    Lyapunov(LyapunovArgs),
    /// A period-k orbit by Newton shooting, its 14 Floquet multipliers and its stability
    #[command(after_long_help = crate::cli::examples::text("orbit"))]
    Orbit(OrbitArgs),
    /// Pseudo-arclength continuation of a period-k orbit over a parameter, through folds, with its bifurcation points
    #[command(after_long_help = crate::cli::examples::text("continue"))]
    Continue(ContinueArgs),
    /// Print a shell completion script (e.g. `fullcar completions bash > ~/.local/share/bash-completion/completions/fullcar`)
    #[command(after_long_help = crate::cli::examples::text("completions"))]
    Completions(CompletionsArgs),
    /// Print the manual page (roff) of fullcar, or of one command (`fullcar man sweep`: fullcar-sweep(1)), generated from the same definitions as --help
    #[command(after_long_help = crate::cli::examples::text("man"))]
    Man(ManArgs),
    /// The exponent over a grid of two parameters: a chaos map
    #[command(name = "chaos-map")]
    #[command(after_long_help = crate::cli::examples::text("chaos-map"))]
    ChaosMap(ChaosMapArgs),
    /// Basins of attraction over a grid of two initial-state entries
    #[command(after_long_help = crate::cli::examples::text("basin"))]
    Basin(BasinArgs),
    /// Time the same ensemble on one CPU thread, all CPU threads and the GPU
    #[command(after_long_help = crate::cli::examples::text("bench"))]
    Bench(BenchArgs),
    /// Join the CSVs of --shard runs into the file one run would have written
    #[command(after_long_help = crate::cli::examples::text("merge"))]
    Merge(MergeArgs),
    /// Which parameter removes the chaos: every parameter scaled, each member classified
    #[command(after_long_help = crate::cli::examples::text("sensitivity"))]
    Sensitivity(SensitivityArgs),
    /// Ride comfort over speeds × road realizations × a parameter: ISO 2631-1 weighted accelerations, suspension travel, tire loads
    #[command(after_long_help = crate::cli::examples::text("ride"))]
    Ride(RideArgs),
    /// Check the files a run record (NAME.run.json) names against their hashes
    #[command(after_long_help = crate::cli::examples::text("verify"))]
    Verify(VerifyArgs),
}

#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell to complete for
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

#[derive(Debug, Args)]
pub struct ManArgs {
    /// The command whose page to print (its page is fullcar-COMMAND(1)); none: fullcar(1)
    #[arg(value_name = "COMMAND", value_parser = command_name)]
    pub command: Option<String>,
}

/// A command's name, refused with the list of them.
fn command_name(text: &str) -> Result<String, crate::cli::values::Refused> {
    use clap::CommandFactory;
    let cli = Cli::command();
    let names: Vec<&str> = cli.get_subcommands().map(|c| c.get_name()).collect();
    if names.contains(&text) && text != "help" {
        return Ok(text.to_string());
    }
    let listed: Vec<&str> = names.into_iter().filter(|n| *n != "help").collect();
    Err(crate::cli::values::Refused(format!(
        "`{text}` is not a command; the commands are {}",
        listed.join(", ")
    )))
}

/// The man page of fullcar, or of its command `name` as `fullcar-NAME`
/// (the name the top page's SEE ALSO gives it).
fn man_page(name: Option<&str>) -> Result<Vec<u8>> {
    use clap::CommandFactory;
    let cli = Cli::command();
    let page = match name {
        None => cli,
        Some(name) => {
            let sub = cli
                .find_subcommand(name)
                .cloned()
                .ok_or_else(|| anyhow::anyhow!("`{name}` is not a command"))?;
            // clap takes a name for the program's life; this one is printed
            // once, as the process ends.
            let page: &'static str = Box::leak(format!("fullcar-{name}").into_boxed_str());
            sub.name(page).version(env!("CARGO_PKG_VERSION"))
        }
    };
    let mut text = Vec::new();
    clap_mangen::Man::new(page).render(&mut text)?;
    Ok(roff_ascii(&String::from_utf8_lossy(&text)).into_bytes())
}

/// The shared options of the command `command` runs, where it has them:
/// those of every integrating command, and those of its figures.
fn shared(command: &Command) -> (Option<&RunArgs>, Option<&FigureArgs>) {
    match command {
        // A ride has no period grid: only its progress options.
        Command::Ride(_) => (None, None),
        Command::Simulate(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::Validate(a) => (Some(&a.run), None),
        Command::Sweep(a) => (Some(&a.ensemble.common.run), Some(&a.ensemble.figures)),
        Command::Poincare(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::Bifurcation(a) => (Some(&a.ensemble.common.run), Some(&a.ensemble.figures)),
        Command::Reproduce(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::Lyapunov(a) => (Some(&a.common.run), None),
        Command::Orbit(a) => (Some(&a.common.run), None),
        Command::Continue(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::ChaosMap(a) => (Some(&a.ensemble.common.run), Some(&a.ensemble.figures)),
        Command::Basin(a) => (Some(&a.ensemble.common.run), Some(&a.ensemble.figures)),
        Command::Sensitivity(a) => (Some(&a.common.run), Some(&a.figures)),
        Command::Params(_)
        | Command::Info
        | Command::Completions(_)
        | Command::Man(_)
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

/// Fixes the figure style from `--size` and `--dpi` (refused where out of range).
fn configure_figures(figures: &FigureArgs) -> Result<()> {
    use fullcar::output::plot::{Style, StyleError};
    let size = figures.size.map(|s| (s.width, s.height));
    let style = Style::new(size, figures.dpi).map_err(|e| match e {
        StyleError::Size(w, h) => anyhow::anyhow!("--size {w}x{h}: {e}"),
        StyleError::Dpi(d) => anyhow::anyhow!("--dpi {d}: {e}"),
    })?;
    let _ = STYLE.set(style);
    Ok(())
}

/// How this run's figures are drawn (`--size`, `--dpi`), fixed once before
/// any work.
static STYLE: std::sync::OnceLock<fullcar::output::plot::Style> = std::sync::OnceLock::new();

/// This run's figure style (each figure's own size at 100 dpi where the
/// command has no figure options).
pub fn figure_style() -> &'static fullcar::output::plot::Style {
    STYLE.get_or_init(fullcar::output::plot::Style::default)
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
        fullcar::integrate::StepGrid::new(1.0, c.dt_max, c.min_steps)
            .map_err(crate::cli::settings::schedule_error)?;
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
        Command::Sweep(args) => sweep::run(&args.ensemble.common, &args),
        Command::Poincare(args) => poincare::run(&args.common, &args),
        Command::Bifurcation(args) => bifurcation::run(&args.ensemble.common, &args),
        Command::Reproduce(args) => reproduce::run(&args.common, &args),
        Command::Lyapunov(args) if args.spectrum => spectrum::run(&args.common, &args),
        Command::Lyapunov(args) => lyapunov::run(&args.common, &args),
        Command::Orbit(args) => orbit::run(&args.common, &args),
        Command::Continue(args) => match &args.vary {
            Some(text) => continue_vary::run(&args.common, &args, text),
            None => continuation::run(&args.common, &args),
        },
        Command::Completions(args) => {
            use clap::CommandFactory;
            let mut cmd = Cli::command();
            let mut text = Vec::new();
            clap_complete::generate(args.shell, &mut cmd, "fullcar", &mut text);
            crate::cli::say::report_bytes(&text);
            Ok(())
        }
        Command::Man(args) => {
            crate::cli::say::report_bytes(&man_page(args.command.as_deref())?);
            Ok(())
        }
        Command::ChaosMap(args) => chaos_map::run(&args.ensemble.common, &args),
        Command::Basin(args) => basin::run(&args.ensemble.common, &args),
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

#[cfg(test)]
mod args_tests {
    use super::Cli;
    use clap::CommandFactory;

    /// Every flag of every command says what it is (clap appends the default).
    #[test]
    fn every_flag_has_a_help_line() {
        let cli = Cli::command();
        let mut missing = Vec::new();
        let mut check = |cmd: &clap::Command, name: &str| {
            for a in cmd.get_arguments() {
                let id = a.get_id().as_str();
                if matches!(id, "help" | "version") {
                    continue;
                }
                if a.get_help().is_none() && a.get_long_help().is_none() {
                    missing.push(format!("{name} --{}", a.get_long().unwrap_or(id)));
                }
            }
        };
        check(&cli, "fullcar");
        for sub in cli.get_subcommands() {
            check(sub, sub.get_name());
        }
        assert!(missing.is_empty(), "flags without help: {missing:?}");
    }
}

/// The determinants of a parsed command and its other flags, for the
/// commands whose runs have an identity (None for the rest).
#[cfg(test)]
fn determined(
    command: &Command,
) -> Option<(
    crate::cli::determinants::Determinants,
    Vec<(&'static str, &'static str)>,
)> {
    use crate::cli::determinants::Determined;
    fn of<T: Determined>(
        a: &T,
    ) -> Option<(
        crate::cli::determinants::Determinants,
        Vec<(&'static str, &'static str)>,
    )> {
        Some((a.determinants(), T::elsewhere()))
    }
    match command {
        Command::Simulate(a) => of(a),
        Command::Sweep(a) => of(a),
        Command::Poincare(a) => of(a),
        Command::Bifurcation(a) => of(a),
        Command::Reproduce(a) => of(a),
        Command::Lyapunov(a) => of(a),
        Command::Orbit(a) => of(a),
        Command::Continue(a) => of(a),
        Command::ChaosMap(a) => of(a),
        Command::Basin(a) => of(a),
        Command::Bench(a) => of(a),
        Command::Sensitivity(a) => of(a),
        Command::Ride(a) => of(a),
        Command::Params(_)
        | Command::Info
        | Command::Validate(_)
        | Command::Completions(_)
        | Command::Man(_)
        | Command::Merge(_)
        | Command::Verify(_) => None,
    }
}

#[cfg(test)]
mod determinant_tests {
    use super::*;
    use clap::{CommandFactory, Parser};
    use std::collections::{BTreeMap, BTreeSet};

    /// Commands whose runs have no identity of their own: they write no
    /// run record (params, info, validate, completions, man, verify) or take
    /// their shards' (merge).
    const WITHOUT_IDENTITY: [&str; 7] = [
        "params",
        "info",
        "validate",
        "completions",
        "man",
        "verify",
        "merge",
    ];

    /// Every flag of every command with an identity is one of its
    /// determinants or listed with why it is not — never neither, never both
    /// — and no list names a flag the command does not have.
    #[test]
    fn every_flag_is_a_determinant_or_says_why_not() {
        let mut faults = Vec::new();
        for sub in Cli::command().get_subcommands() {
            let name = sub.get_name();
            let line = crate::cli::examples::of(name)[0].1;
            let parsed = Cli::try_parse_from(line.split_whitespace()).unwrap();
            let Some((own, elsewhere)) = determined(&parsed.command) else {
                assert!(
                    WITHOUT_IDENTITY.contains(&name),
                    "`{name}` has an identity but no determinants"
                );
                continue;
            };
            assert!(!WITHOUT_IDENTITY.contains(&name), "{name}");
            let own: BTreeSet<&str> = own.flags().collect();
            let other: BTreeMap<&str, &str> = elsewhere.iter().copied().collect();
            if other.len() != elsewhere.len() {
                faults.push(format!("{name}: a flag listed twice among the others"));
            }
            let ids: BTreeSet<&str> = sub
                .get_arguments()
                .map(|a| a.get_id().as_str())
                .filter(|id| !matches!(*id, "help" | "version"))
                .collect();
            for id in &ids {
                match (own.contains(id), other.contains_key(id)) {
                    (false, false) => faults.push(format!(
                        "{name} --{id}: neither a determinant nor said why not"
                    )),
                    (true, true) => faults.push(format!(
                        "{name} --{id}: a determinant and listed as not one"
                    )),
                    _ => {}
                }
            }
            for id in own.iter().chain(other.keys()) {
                if !ids.contains(id) {
                    faults.push(format!("{name}: `{id}` is not one of its flags"));
                }
            }
        }
        assert!(faults.is_empty(), "{faults:#?}");
    }

    /// A flag without a reason is caught: the check above is not vacuous.
    #[test]
    fn a_flag_left_out_is_caught() {
        let parsed = Cli::try_parse_from(["fullcar", "sweep", "--out", "s.csv"]).unwrap();
        let (own, elsewhere) = determined(&parsed.command).unwrap();
        let own: BTreeSet<&str> = own.flags().collect();
        assert!(own.contains("step") && own.contains("max_periods"));
        assert!(!own.contains("out") && !own.contains("threads"));
        let other: BTreeSet<&str> = elsewhere.iter().map(|(f, _)| *f).collect();
        assert!(other.contains("out") && other.contains("vars") && !other.contains("step"));
    }
}
