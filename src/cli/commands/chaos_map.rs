//! `fullcar chaos-map`: every cell of a two-parameter grid settled with its
//! exponent, as one ensemble; CSV with class and exponent verdict per cell,
//! and a diverging heat map centred on zero.

use crate::cli::args::{CommonArgs, EnsembleArgs};
use crate::cli::guard;
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{
    check_budget, effective_params, grid_cells, main_targets, require_positive, shard_range,
    table_format,
};
use anyhow::{bail, Result};
use clap::Args;
use fullcar::analysis::chaos::{policy, ChaosMapRequest};
use fullcar::analysis::grid::param_key;
use fullcar::analysis::verdict::{Class, Sign};
use fullcar::model::params::{axis_label, Value};
use fullcar::output::csv;
use fullcar::output::plot::{plot_heatmap, Heatmap};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ChaosMapArgs {
    /// Horizontal axis: a parameter key and its grid
    #[arg(
        long,
        value_name = "KEY:FROM:TO:N",
        default_value = "frequency:0.5:15:64",
        value_parser = crate::cli::values::param_axis
    )]
    pub x: crate::cli::values::Axis,
    /// Vertical axis: a parameter key and its grid
    #[arg(long, value_name = "KEY:FROM:TO:N", default_value = "d_n:0.3:2:32", value_parser = crate::cli::values::param_axis)]
    pub y: crate::cli::values::Axis,
    /// Periods each cell runs before the first test
    #[arg(long, allow_hyphen_values = true, default_value_t = 50)]
    pub transient: u32,
    /// Most periods a cell may take before it is "unsettled" (its class; an exponent not decided by then is "undecided" in `exponent_sign`)
    #[arg(long = "max-periods", allow_hyphen_values = true, visible_alias = "periods", default_value_t = fullcar::analysis::chaos::MAP_MAX_PERIODS)]
    pub max_periods: u32,
    /// Table to write: each cell's class, exponent and its sign
    #[arg(long, value_name = "FILE.csv|parquet")]
    pub out: PathBuf,
    /// Heat map of the exponent (PNG, SVG or PDF by the extension), diverging about zero (grey: cells without one)
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub ensemble: EnsembleArgs,
}

determined!(
    ChaosMapArgs { max_periods, transient, x, y }
    elsewhere [
        d::ensemble(),
    ]
);

/// Host bytes per settled cell kept until the CSV is written (its verdict
/// and track), for the memory estimate.
const CELL_BYTES: f64 = 1024.0;

pub fn run(common: &CommonArgs, args: &ChaosMapArgs) -> Result<()> {
    let base = effective_params(common)?;
    let axis = |flag: &str, axis: &crate::cli::values::Axis| -> Result<(&'static str, _)> {
        let range = axis.grid;
        let key = param_key(&axis.name).map_err(|e| anyhow::anyhow!("{flag}: {e}"))?;
        crate::cli::settings::varied_key(
            &common.params,
            key,
            &format!("chaos-map varies {key} ({flag})"),
        )?;
        for v in [range.from, range.to] {
            base.clone().set(key, &Value::Number(v))?;
        }
        Ok((key, range))
    };
    let (x, y) = (axis("--x", &args.x)?, axis("--y", &args.y)?);
    if x.0 == y.0 {
        bail!("--x and --y both vary `{}`; choose two different keys", x.0);
    }
    require_positive("--max-periods", args.max_periods)?;
    let p = policy(
        crate::cli::settings::steps(common, args.transient),
        args.max_periods,
    );
    check_budget(&p)?;
    let total = grid_cells(x.1.count, y.1.count)?;
    let per_period = [&x, &y].iter().find(|a| a.0 == "frequency").map_or_else(
        || crate::cli::guard::steps_per_period(common, base.frequency),
        |a| crate::cli::guard::mean_steps_per_period(common, a.1.from, a.1.to),
    );
    let shard = shard_range(&args.ensemble.shard, total, args.plot.as_deref())?;
    let format = table_format(
        args.ensemble.format,
        &args.out,
        args.ensemble.shard.shard.is_some(),
    )?;
    let targets = main_targets(&args.out, format.extension(), args.plot.as_deref())?;
    let mut pipe = Pipeline::start(&args.out, &targets, &[&args.out], shard, total)?;
    let mut req = ChaosMapRequest::new(base, x, y, p);
    if let Some((_, cells)) = pipe.shard() {
        req = req.slice(cells.clone());
    }
    let members = req.cells().len();
    let hint = "use a coarser grid";
    guard::check_memory(
        guard::ensemble_bytes(members.min(1 << 16), p.window as usize * 2, 0)
            + members as f64 * CELL_BYTES,
        "this chaos map",
        hint,
    )?;
    guard::check_disk(&args.out, members as f64 * 120.0, hint)?;
    crate::cli::guard::check_settling(
        members as f64,
        args.max_periods,
        per_period,
        "this chaos map",
    )?;
    pipe.identify(
        "chaos-map",
        common,
        &req.base,
        &args.ensemble.engine,
        members,
        args,
        serde_json::json!({ "cells": total }),
        &args.ensemble.checkpoint,
    )?;
    let map = pipe.settle(
        &args.ensemble.engine,
        members,
        members as u64,
        "chaos-map",
        |b, bar, j| Ok(req.run(b, bar, j)?),
    )?;
    let run = &mut pipe.run;
    let cells: Vec<usize> = (0..map.cells.len()).collect();
    run.write_table(
        &args.out,
        format,
        &csv::chaos_map_table((x.0, y.0), &map),
        &cells,
    )?;
    if let Some(png) = &args.plot {
        let panel = Heatmap {
            caption: format!(
                "{} x {} cells, each settled (at most {} periods)",
                x.1.count, y.1.count, args.max_periods
            ),
            x: map.x.clone(),
            y: map.y.clone(),
            values: map.cells.iter().map(|c| c.value()).collect(),
        };
        let title = format!("largest Lyapunov exponent: A = {} m", req.base.amplitude);
        plot_heatmap(
            &run.temp(png)?,
            crate::cli::commands::figure_style(),
            &title,
            &[panel],
            (&axis_label(x.0), &axis_label(y.0)),
            "exponent [1/s]",
            true,
        )?;
    }
    pipe.commit(map.cells.iter().map(|c| c.class.to_string()), None)?;
    let count = |f: &dyn Fn(&fullcar::analysis::chaos::Cell) -> bool| {
        map.cells.iter().filter(|c| f(c)).count()
    };
    outln!(
        "{members} cells: {} chaotic, {} quasi-periodic, {} periodic, {} unsettled, {} failed; exponent undecided in {}",
        count(&|c| c.class == Class::Chaotic),
        count(&|c| c.class == Class::QuasiPeriodic),
        count(&|c| c.class.is_periodic()),
        count(&|c| c.class == Class::Unsettled),
        count(&|c| matches!(c.class, Class::Failed(_))),
        count(&|c| c.sign() == Sign::Undecided),
    );
    errln!("wrote {}", args.out.display());
    Ok(())
}
