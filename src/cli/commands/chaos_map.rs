//! `fullcar chaos-map`: every cell of a two-parameter grid settled with its
//! exponent, as one ensemble; CSV with class and exponent verdict per cell,
//! and a diverging heat map centred on zero.

use super::with_points_bar;
use crate::cli::args::{ChaosMapArgs, CommonArgs};
use crate::cli::guard;
use crate::cli::settings::{
    check_budget, effective_params, engine, engine_kind, finish_journal, grid_cells, identify,
    journal, main_targets, require_positive, reserve_manifests, shard_range, start_run,
    write_manifests,
};
use anyhow::{bail, Result};
use fullcar::analysis::chaos::{policy, ChaosMapRequest};
use fullcar::analysis::grid::{param_key, parse_axis};
use fullcar::analysis::verdict::{Class, Sign};
use fullcar::model::params::{axis_label, Value};
use fullcar::output::csv;
use fullcar::output::plot::{plot_heatmap, Heatmap};
use fullcar::output::run::record_path;

/// Host bytes per settled cell kept until the CSV is written (its verdict
/// and track), for the memory estimate.
const CELL_BYTES: f64 = 1024.0;

pub fn run(common: &CommonArgs, args: &ChaosMapArgs) -> Result<()> {
    let base = effective_params(common)?;
    let axis = |flag: &str, text: &str| -> Result<(&'static str, _)> {
        let (key, range) = parse_axis(flag, "KEY:FROM:TO:N", text)?;
        let key = param_key(key).map_err(|e| anyhow::anyhow!("{flag}: {e}"))?;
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
    let shard = shard_range(&args.shard, total, args.plot.as_deref())?;
    let mut run = start_run(
        &record_path(&args.out),
        &main_targets(&args.out, "csv", args.plot.as_deref())?,
    )?;
    reserve_manifests(&mut run, &[&args.out], shard.as_ref())?;
    let req = ChaosMapRequest {
        base,
        x,
        y,
        policy: p,
        slice: shard.as_ref().map(|s| s.1.clone()),
    };
    let members = req.cells().len();
    let hint = "use a coarser grid";
    guard::check_memory(
        guard::ensemble_bytes(members.min(1 << 16), p.window as usize * 2, 0)
            + members as f64 * CELL_BYTES,
        "this chaos map",
        hint,
    )?;
    guard::check_disk(&args.out, members as f64 * 120.0, hint)?;
    identify(
        &mut run,
        "chaos-map",
        common,
        &req.base,
        Some(engine_kind(&args.engine, members)?),
        args,
        serde_json::json!({ "cells": total }),
    )?;
    let journal = journal(&args.checkpoint, &mut run)?;
    let mut chosen = engine(&args.engine, members)?;
    let map = with_points_bar(members as u64, "chaos-map", |bar| {
        Ok(req.run(chosen.backend.as_mut(), bar, journal.as_ref())?)
    })?;
    run.write(&args.out, |w| csv::write_chaos_map(w, (x.0, y.0), &map))?;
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
            &title,
            &[panel],
            (&axis_label(x.0), &axis_label(y.0)),
            "exponent [1/s]",
            true,
        )?;
    }
    write_manifests(&mut run, &[&args.out], shard.as_ref(), total, None)?;
    for c in &map.cells {
        run.count(c.class.to_string(), 1);
    }
    run.commit()?;
    finish_journal(journal)?;
    let count = |f: &dyn Fn(&fullcar::analysis::chaos::Cell) -> bool| {
        map.cells.iter().filter(|c| f(c)).count()
    };
    println!(
        "{members} cells: {} chaotic, {} quasi-periodic, {} periodic, {} unsettled, {} failed; exponent undecided in {}",
        count(&|c| c.class == Class::Chaotic),
        count(&|c| c.class == Class::QuasiPeriodic),
        count(&|c| c.class.is_periodic()),
        count(&|c| c.class == Class::Unsettled),
        count(&|c| matches!(c.class, Class::Failed(_))),
        count(&|c| c.sign() == Sign::Undecided),
    );
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
