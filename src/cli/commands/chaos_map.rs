//! `fullcar chaos-map`: the exponent over a grid of two parameters, as one
//! ensemble; CSV and a diverging heat map centred on zero.

use super::with_bar;
use crate::analysis::chaos::ChaosMapRequest;
use crate::analysis::grid::{param_key, parse_axis};
use crate::cli::args::{ChaosMapArgs, CommonArgs};
use crate::cli::guard;
use crate::cli::settings::{
    effective_params, engine, require_positive, shard_range, stage_manifest, stage_outputs,
    with_checkpoint,
};
use crate::ensemble::Status;
use crate::model::params::{axis_label, Value};
use crate::output::csv;
use crate::output::plot::{plot_heatmap, Heatmap};
use anyhow::{bail, Result};

pub fn run(common: &CommonArgs, args: &ChaosMapArgs) -> Result<()> {
    let base = effective_params(common)?;
    let axis = |flag: &str, text: &str| -> Result<(&'static str, _)> {
        let (key, range) = parse_axis(flag, text)?;
        let key = param_key(key)?;
        for v in [range.from, range.to] {
            base.clone().set(key, &Value::Number(v))?;
        }
        Ok((key, range))
    };
    let (x, y) = (axis("--x", &args.x)?, axis("--y", &args.y)?);
    if x.0 == y.0 {
        bail!("--x and --y both vary `{}`; choose two different keys", x.0);
    }
    require_positive("--periods", args.periods)?;
    let mut staged = stage_outputs(&args.out, args.plot.as_deref())?;
    let total = x.1.count * y.1.count;
    let shard = shard_range(&args.shard, total, args.plot.as_deref())?;
    let req = ChaosMapRequest {
        base,
        x,
        y,
        transient: args.transient,
        periods: args.periods,
        dt_max: common.dt_max,
        min_steps: common.min_steps,
        slice: shard.as_ref().map(|s| s.1.clone()),
    };
    let members = shard.as_ref().map_or(total, |s| s.1.len());
    let hint = "use a coarser grid";
    guard::check_memory(
        guard::ensemble_bytes(members, 0, args.periods as usize),
        "this chaos map",
        hint,
    )?;
    guard::check_disk(&args.out, members as f64 * 70.0, hint)?;
    let mut chosen = engine(&args.engine, members)?;
    with_checkpoint(&mut chosen, &args.checkpoint)?;
    let map = with_bar(req.total_member_steps(), "chaos-map", |bar| {
        Ok(req.run(chosen.backend.as_mut(), bar)?)
    })?;
    staged
        .csv
        .write_with(|w| csv::write_chaos_map(w, (x.0, y.0), &map))?;
    if let Some(png) = &staged.plot {
        let panel = Heatmap {
            caption: format!(
                "{} x {} cells, exponent over {} periods after {}",
                x.1.count, y.1.count, args.periods, args.transient
            ),
            x: map.x.clone(),
            y: map.y.clone(),
            values: map
                .cells
                .iter()
                .map(|c| (c.status == Status::Ok).then_some(c.value))
                .collect(),
        };
        let title = format!("largest Lyapunov exponent: A = {} m", req.base.amplitude);
        plot_heatmap(
            &png.temp,
            &title,
            &[panel],
            (&axis_label(x.0), &axis_label(y.0)),
            "exponent [1/s]",
            true,
        )?;
    }
    staged
        .extra
        .extend(stage_manifest(&args.out, shard.as_ref(), total)?);
    staged.commit()?;
    chosen.backend.complete()?;
    let chaotic = map.cells.iter().filter(|c| c.is_chaotic()).count();
    let failed = map.cells.iter().filter(|c| c.status != Status::Ok).count();
    println!("{members} cells: {chaotic} chaotic (exponent clearly > 0), {failed} failed");
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
