//! `fullcar bifurcation`: settled Poincaré points and verdicts against any
//! parameter key.

use super::with_points_bar;
use crate::cli::args::{CommonArgs, EngineArgs, EnsembleArgs};
use crate::cli::engines::engine;
use crate::cli::guard;
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{
    check_budget, effective_params, initial_state, main_targets, require_positive, shard_range,
    table_format, ShardRange,
};
use anyhow::Result;
use clap::{Args, ValueEnum};
use fullcar::analysis::bifurcation::{policy, BifurcationRequest, Classes};
use fullcar::analysis::grid::Linspace;
use fullcar::analysis::journal::Journal;
use fullcar::analysis::sweep::Direction;
use fullcar::analysis::verdict::Class;
use fullcar::model::params::{axis_label, Value};
use fullcar::output::csv;
use fullcar::output::parquet::TableFormat;
use fullcar::output::plot::plot_bifurcation;
use fullcar::output::run::Run;
use std::path::{Path, PathBuf};

/// Which state entries a bifurcation CSV writes per point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StatesArg {
    /// The seven displacements
    Displacements,
    /// All 14 entries: the displacements and their rates
    All,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContinuationArg {
    Up,
    Down,
}

#[derive(Debug, Args)]
pub struct BifurcationArgs {
    /// Parameter key on the horizontal axis
    #[arg(long, default_value = "d_n", value_parser = crate::cli::values::key_parser(), hide_possible_values = true)]
    pub param: crate::cli::values::Key,
    /// Lowest value of --param
    #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
    pub from: f64,
    /// Highest value of --param
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    pub to: f64,
    /// Number of parameter values
    #[arg(long, allow_hyphen_values = true, default_value_t = 341)]
    pub count: usize,
    /// Periods each value runs before the first test
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar::analysis::bifurcation::TRANSIENT)]
    pub transient: u32,
    /// Poincaré points written per value (the last of its settled window)
    #[arg(long, allow_hyphen_values = true, default_value_t = 100)]
    pub points: u32,
    /// Most periods a value may take before it is "unsettled"
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar::analysis::bifurcation::MAX_PERIODS)]
    pub max_periods: u32,
    /// Start each value from where the previous one ended, in this order
    #[arg(long, value_enum)]
    pub continuation: Option<ContinuationArg>,
    /// State entries written per point: the seven displacements, or all 14 with their rates
    #[arg(long, value_enum, default_value_t = StatesArg::Displacements)]
    pub states: StatesArg,
    /// Initial state entry by column name (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true, value_parser = crate::cli::values::entry_parser(), hide_possible_values = true)]
    pub initial: Vec<crate::cli::values::Entry>,
    /// Table to write: the settled points and class of each value
    #[arg(long, value_name = "FILE.csv|parquet")]
    pub out: PathBuf,
    /// Figure of the points against the parameter, one panel per displacement (PNG, SVG or PDF by the extension)
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub ensemble: EnsembleArgs,
}

determined!(
    BifurcationArgs { continuation, count, from, max_periods, param, points, states, to, transient }
    elsewhere [
        vec![("initial", why::INITIAL)],
        d::ensemble(),
    ]
);

pub fn request(common: &CommonArgs, args: &BifurcationArgs) -> Result<BifurcationRequest> {
    let base = effective_params(common)?;
    let key = args.param.key;
    crate::cli::settings::varied_key(
        &common.params,
        key,
        &format!("bifurcation varies {key} (--param)"),
    )?;
    if args.count == 0 {
        anyhow::bail!("--count = 0 must be at least 1");
    }
    let grid = Linspace::new(&format!("--param {key}"), args.from, args.to, args.count)?;
    require_positive("--points", args.points)?;
    require_positive("--max-periods", args.max_periods)?;
    let values = grid.values();
    for v in [grid.from, grid.to] {
        base.clone().set(key, &Value::Number(v))?;
    }
    let policy = settle_policy(common, args.transient, args.max_periods, args.points)?;
    let req = BifurcationRequest::new(base, key, values, initial_state(&args.initial)?, policy)?;
    Ok(match args.continuation {
        Some(ContinuationArg::Up) => req.continuation(Direction::Up),
        Some(ContinuationArg::Down) => req.continuation(Direction::Down),
        None => req,
    })
}

/// The bifurcation's settling policy, refused with the flags' names where
/// they do not fit.
pub fn settle_policy(
    common: &CommonArgs,
    transient: u32,
    max_periods: u32,
    points: u32,
) -> Result<fullcar::analysis::settle::Policy> {
    let p = policy(
        crate::cli::settings::steps(common, transient),
        max_periods,
        points,
    );
    check_budget(&p)?;
    Ok(p)
}

/// Values per streamed chunk: about 256 MiB of settling windows at a time.
fn chunk_values(window: u32) -> usize {
    let per_value = window.max(1) as usize * std::mem::size_of::<fullcar::model::State>() * 2;
    ((256usize << 20) / per_value).clamp(1, 65_536)
}

/// A point drawn in the figure: the parameter's value and the displacements.
pub type Drawn = (f64, [f64; 7]);

/// Most points drawn in the figure (evenly thinned beyond that).
pub const PLOT_MAX_POINTS: usize = 2_000_000;

/// What the bifurcation table holds and how it is written.
#[derive(Debug, Clone, Copy)]
pub struct Table {
    /// State entries per point: 7 (displacements) or 14 (with the rates).
    pub entries: usize,
    /// CSV or Parquet.
    pub format: TableFormat,
}

pub fn execute(
    req: &BifurcationRequest,
    engine_args: &EngineArgs,
    out: &Path,
    plot: Option<&Path>,
    journal: Option<&Journal>,
    run: &mut Run,
    table: Table,
) -> Result<(Classes, Vec<Drawn>)> {
    let Table { entries, format } = table;
    let chunk = chunk_values(req.policy.window);
    let members = if req.continuation.is_some() {
        1
    } else {
        req.values.len().min(chunk)
    };
    let hint = "record fewer --points or fewer --count values";
    let rows = (req.values.len() * req.points as usize) as f64;
    let total_points = rows as usize;
    // A Parquet table is converted from the whole CSV held in memory.
    let table_bytes = match format {
        TableFormat::Csv => 0.0,
        TableFormat::Parquet => rows * 400.0,
    };
    guard::check_memory(
        guard::ensemble_bytes(members, 2 * req.policy.window as usize, 0)
            + total_points.min(PLOT_MAX_POINTS) as f64 * 64.0
            + table_bytes,
        "this bifurcation diagram",
        hint,
    )?;
    guard::check_disk(out, rows * 200.0, hint)?;
    // Every value run to its budget, at its own steps per period.
    let frequency = |v: f64| {
        let mut p = req.base;
        let _ = p.set(req.key, &Value::Number(v));
        p.frequency
    };
    let per_period =
        guard::mean_grid_steps(&req.policy.steps, req.values.iter().map(|&v| frequency(v)));
    guard::check_settling(
        req.values.len() as f64,
        req.policy.max_periods,
        per_period,
        "this bifurcation diagram",
    )?;
    let mut chosen = engine(engine_args, members)?;
    // The digits written are the engine's at the start (a GPU that falls
    // back to the CPU mid-run keeps them).
    let precision = chosen.backend.precision();
    let stride = total_points.div_ceil(PLOT_MAX_POINTS).max(1);
    let mut drawn: Vec<(f64, [f64; 7])> = Vec::new();
    let mut classes = Classes::default();
    let mut failed = 0;
    let mut seen = 0usize;
    let table = csv::bifurcation_table(req.key, entries, precision);
    run.write(out, |w| {
        let mut writer = table.writer(format, w)?;
        let mut write_err = None;
        with_points_bar(req.values.len() as u64, "bifurcation", |bar| {
            Ok(
                req.run_chunked(chosen.backend.as_mut(), bar, chunk, journal, |b| {
                    let written = csv::bifurcation_rows(b)
                        .iter()
                        .try_for_each(|r| writer.push(r));
                    if let Err(e) = written {
                        write_err = Some(e);
                        return Err(fullcar::ensemble::BackendError::Stopped);
                    }
                    failed += b
                        .verdicts
                        .iter()
                        .filter(|v| matches!(v.class, Class::Failed(_)))
                        .count();
                    classes.extend(b);
                    for (v, verdict) in b.values.iter().zip(&b.verdicts) {
                        for p in &verdict.points {
                            if seen.is_multiple_of(stride) {
                                drawn.push((*v, std::array::from_fn(|i| p[i])));
                            }
                            seen += 1;
                        }
                    }
                    Ok(())
                })?,
            )
        })
        .map_err(|e| write_err.take().unwrap_or(e))?;
        writer.finish()
    })?;
    run.declare(out, table.schema());
    if let Some(png) = plot {
        let p = &req.base;
        let title = format!(
            "bifurcation over {}: {}, the last {} settled points per value",
            req.key,
            fixed_settings(p, req.key),
            req.points
        );
        plot_bifurcation(
            &run.temp(png)?,
            crate::cli::commands::figure_style(),
            &axis_label(req.key),
            &drawn,
            &title,
        )?;
    }
    if failed > 0 {
        errln!(
            "warning: {failed} of {} values failed (status column)",
            classes.values.len()
        );
    }
    for (from, to, n, class) in classes.stretches() {
        outln!("{} {from} .. {to} ({n} values): {class}", req.key);
    }
    errln!("wrote {} values to {}", classes.values.len(), out.display());
    Ok((classes, drawn))
}

pub fn run(common: &CommonArgs, args: &BifurcationArgs) -> Result<()> {
    let mut req = request(common, args)?;
    let total = req.values.len();
    let shard: Option<ShardRange> = shard_range(&args.ensemble.shard, total, args.plot.as_deref())?;
    if let Some((_, range)) = &shard {
        if req.continuation.is_some() {
            anyhow::bail!("--shard cannot split a --continuation run: each value starts where the previous ended");
        }
        req.values = req.values[range.clone()].to_vec();
    }
    let (out, plot) = (&args.out, args.plot.as_deref());
    let format = table_format(args.ensemble.format, &args.out, shard.is_some())?;
    let targets = main_targets(out, format.extension(), plot)?;
    let mut pipe = Pipeline::start(out, &targets, &[out], shard, total)?;
    let members = if req.continuation.is_some() {
        1
    } else {
        req.values.len().min(chunk_values(req.policy.window))
    };
    pipe.identify(
        "bifurcation",
        common,
        &req.base,
        &args.ensemble.engine,
        members,
        args,
        serde_json::json!({ "initial": req.initial }),
        &args.ensemble.checkpoint,
    )?;
    let (run, journal) = pipe.run_and_journal();
    let entries = match args.states {
        StatesArg::Displacements => fullcar::model::DOF,
        StatesArg::All => fullcar::model::STATE_LEN,
    };
    let (classes, _) = execute(
        &req,
        &args.ensemble.engine,
        out,
        plot,
        journal,
        run,
        Table { entries, format },
    )?;
    pipe.commit(classes.classes.iter().map(|c| c.to_string()), None)
}

/// The settings a diagram over `key` holds fixed, for its title: frequency,
/// amplitude and damping scale, less the one swept.
fn fixed_settings(p: &fullcar::model::Params, key: &str) -> String {
    [
        ("frequency", format!("f = {} Hz", p.frequency)),
        ("amplitude", format!("A = {} m", p.amplitude)),
        ("d_n", format!("D_N = {}", p.d_n)),
    ]
    .into_iter()
    .filter(|(k, _)| *k != key)
    .map(|(_, text)| text)
    .collect::<Vec<_>>()
    .join(", ")
}

#[cfg(test)]
mod tests {
    use super::fixed_settings;
    use fullcar::model::Params;

    #[test]
    fn the_title_names_the_fixed_settings_not_the_swept_one() {
        let p = Params::default();
        let over_f = fixed_settings(&p, "frequency");
        assert!(!over_f.contains("f ="), "{over_f}");
        assert!(
            over_f.contains("A = 0.08 m") && over_f.contains("D_N = 1"),
            "{over_f}"
        );
        let over_dn = fixed_settings(&p, "d_n");
        assert!(
            over_dn.contains("f = 3.4 Hz") && !over_dn.contains("D_N"),
            "{over_dn}"
        );
    }
}
