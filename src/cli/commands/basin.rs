//! `fullcar basin`: a grid of initial states, each member settled and
//! classified, the attractors deduplicated; a table (also as CSV), CSV
//! labels and a basin image.

use crate::cli::args::{CommonArgs, EnsembleArgs};
use crate::cli::guard;
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{
    check_budget, effective_params, grid_cells, initial_state, main_targets, require_positive,
    shard_range, state_entry, table_format,
};
use anyhow::{bail, Result};
use clap::Args;
use fullcar::analysis::basin::BasinRequest;
use fullcar::analysis::journal::VerdictRecord;
use fullcar::analysis::settle::{Exponents, Policy, Verdict};
use fullcar::model::state::STATE_NAMES;
use fullcar::output::csv;
use fullcar::output::manifest::{raw_path, BasinShard};
use fullcar::output::plot::plot_basin;
use fullcar::output::run::Run;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct BasinArgs {
    /// Horizontal axis: a state entry and its grid
    #[arg(
        long,
        value_name = "STATE:FROM:TO:N",
        default_value = "z_s:-0.5:0.5:40",
        value_parser = crate::cli::values::state_axis,
        allow_hyphen_values = true
    )]
    pub x: crate::cli::values::Axis,
    /// Vertical axis: a state entry and its grid
    #[arg(
        long,
        value_name = "STATE:FROM:TO:N",
        default_value = "z_s_dot:-5:5:40",
        value_parser = crate::cli::values::state_axis,
        allow_hyphen_values = true
    )]
    pub y: crate::cli::values::Axis,
    /// Road frequency in Hz (default: the config's or --set's frequency,
    /// else 3.2 Hz, where up and down sweeps disagree)
    #[arg(long, allow_hyphen_values = true)]
    pub frequency: Option<f64>,
    /// The other initial-state entries (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true, value_parser = crate::cli::values::entry_parser(), hide_possible_values = true)]
    pub initial: Vec<crate::cli::values::Entry>,
    /// Periods each cell runs before the first test
    #[arg(long, allow_hyphen_values = true, default_value_t = 100)]
    pub transient: u32,
    /// Poincaré points per cell kept to tell attractors apart
    #[arg(long, allow_hyphen_values = true, default_value_t = 256)]
    pub points: u32,
    /// Most periods a cell may take before it is "unsettled"
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar::analysis::bifurcation::MAX_PERIODS)]
    pub max_periods: u32,
    /// Table of each cell's attractor label and class (the attractor table beside it, as CSV)
    #[arg(long, value_name = "FILE.csv|parquet")]
    pub out: PathBuf,
    /// Basin map (PNG, SVG or PDF by the extension), one colour per attractor, with its legend
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub ensemble: EnsembleArgs,
}

determined!(
    BasinArgs { frequency, max_periods, points, transient, x, y }
    elsewhere [
        vec![("initial", why::INITIAL)],
        d::ensemble(),
    ]
);

fn state_axis(
    flag: &str,
    axis: &crate::cli::values::Axis,
) -> Result<(usize, fullcar::analysis::grid::Linspace)> {
    Ok((state_entry(flag, &axis.name)?, axis.grid))
}

pub fn run(common: &CommonArgs, args: &BasinArgs) -> Result<()> {
    let mut params = effective_params(common)?;
    crate::cli::settings::frequency_flag(
        &mut params,
        &common.params,
        args.frequency,
        Some(fullcar::analysis::basin::FREQUENCY),
    )?;
    let (x, y) = (state_axis("--x", &args.x)?, state_axis("--y", &args.y)?);
    if x.0 == y.0 {
        bail!(
            "--x and --y are both `{}`; choose two different state entries",
            STATE_NAMES[x.0]
        );
    }
    for (flag, axis) in [("--x", x.0), ("--y", y.0)] {
        if let Some(e) = args.initial.iter().find(|e| e.index == axis) {
            bail!(
                "--initial {e}: {} is the basin's {flag} axis, whose grid gives every cell its value; set only the other entries",
                STATE_NAMES[axis]
            );
        }
    }
    require_positive("--points", args.points)?;
    require_positive("--max-periods", args.max_periods)?;
    let mut policy = Policy::new(
        crate::cli::settings::steps(common, args.transient),
        args.max_periods,
        Exponents::WhenAperiodic,
    );
    policy.window = policy.window.max(args.points);
    policy.keep = args.points as usize;
    policy.chaos_min_periods = policy.chaos_min_periods.min(args.max_periods);
    check_budget(&policy)?;
    let total = grid_cells(x.1.count, y.1.count)?;
    let shard = shard_range(&args.ensemble.shard, total, args.plot.as_deref())?;
    let format = table_format(
        args.ensemble.format,
        &args.out,
        args.ensemble.shard.shard.is_some(),
    )?;
    let mut targets = main_targets(&args.out, format.extension(), args.plot.as_deref())?;
    targets.push((attractors_path(&args.out), "the attractor table".into()));
    if shard.is_some() {
        targets.push((raw_path(&args.out), "the shard's raw file".into()));
    }
    let mut pipe = Pipeline::start(&args.out, &targets, &[&args.out], shard, total)?;
    let mut req = BasinRequest::new(params, x, y, initial_state(&args.initial)?, policy);
    if let Some((_, cells)) = pipe.shard() {
        req = req.slice(cells.clone());
    }
    let members = pipe.shard().map_or(total, |s| s.1.len());
    let hint = "use fewer --points or a coarser grid";
    guard::check_memory(
        guard::ensemble_bytes(members, 2 * policy.window as usize, 0),
        "this basin",
        hint,
    )?;
    guard::check_disk(&args.out, members as f64 * 60.0, hint)?;
    crate::cli::guard::check_settling(
        members as f64,
        args.max_periods,
        crate::cli::guard::steps_per_period(common, params.frequency),
        "this basin",
    )?;
    pipe.identify(
        "basin",
        common,
        &params,
        &args.ensemble.engine,
        members,
        args,
        serde_json::json!({ "initial": req.initial }),
        &args.ensemble.checkpoint,
    )?;
    let (basin, raw) = pipe.settle(
        &args.ensemble.engine,
        members,
        members as u64,
        "basin",
        |b, bar, j| Ok(req.run(b, bar, j)?),
    )?;
    let shard = pipe.shard().cloned();
    let run = &mut pipe.run;
    let names = (STATE_NAMES[x.0], STATE_NAMES[y.0]);
    let cells: Vec<usize> = (0..basin.labels.len()).collect();
    run.write_table(&args.out, format, &csv::basin_table(names, &basin), &cells)?;
    run.write(&attractors_path(&args.out), |w| {
        csv::write_attractors(w, &basin)
    })?;
    if let Some(png) = &args.plot {
        let title = format!(
            "basins of attraction: f = {} Hz, A = {} m, D_N = {}",
            params.frequency, params.amplitude, params.d_n
        );
        let label = |name: &str| {
            fullcar::model::state::state_index(name).map_or(name.to_string(), |i| {
                format!(
                    "{} [{}]",
                    fullcar::model::state::symbol(i),
                    fullcar::model::state::unit(i)
                )
            })
        };
        let axes = (label(names.0), label(names.1));
        plot_basin(
            &run.temp(png)?,
            crate::cli::commands::figure_style(),
            &basin,
            (&axes.0, &axes.1),
            &title,
        )?;
    }
    let meta = match &shard {
        Some(s) => {
            errln!(
                "shard {}/{}: attractor ids are local until `fullcar merge`",
                s.0.k,
                s.0.n
            );
            Some(write_basin_raw(run, &args.out, names, &basin, &raw)?)
        }
        None => None,
    };
    pipe.commit(basin.classes.iter().map(|c| c.to_string()), meta)?;
    outln!(
        "{:>3}  {:<15} {:>6}  {:>14}  {:>11}  {:>8}",
        "id",
        "class",
        "period",
        "exponent [1/s]",
        "max|z_s| [m]",
        "fraction"
    );
    for a in &basin.attractors {
        outln!(
            "{:>3}  {:<15} {:>6}  {:>14}  {:>11.4}  {:>8.3}",
            a.id,
            a.class.to_string(),
            a.class.period().map_or("-".into(), |k| k.to_string()),
            if a.exponent.is_finite() {
                format!("{:.4}", a.exponent)
            } else {
                "-".into()
            },
            a.max_z_s,
            a.fraction(members)
        );
    }
    errln!(
        "wrote {} and the attractor table {}",
        args.out.display(),
        attractors_path(&args.out).display()
    );
    Ok(())
}

/// `basin.csv` → `basin.attractors.csv`.
pub fn attractors_path(out: &std::path::Path) -> std::path::PathBuf {
    let stem = out
        .file_stem()
        .map_or("basin".into(), |s| s.to_string_lossy().to_string());
    out.with_file_name(format!("{stem}.attractors.csv"))
}

/// Writes a basin shard's raw member results, for `fullcar merge`; returns
/// what its manifest records of them.
fn write_basin_raw(
    run: &mut Run,
    out: &std::path::Path,
    names: (&str, &str),
    basin: &fullcar::analysis::basin::Basin,
    raw: &[Verdict],
) -> Result<BasinShard> {
    let packed: Vec<VerdictRecord> = raw.iter().map(VerdictRecord::pack).collect();
    run.write(&raw_path(out), |w| Ok(serde_json::to_writer(w, &packed)?))?;
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect();
    Ok(BasinShard {
        names: (names.0.to_string(), names.1.to_string()),
        x: bits(&basin.x),
        y: bits(&basin.y),
    })
}
