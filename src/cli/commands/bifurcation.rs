//! `fullcar bifurcation`: Poincaré points against any parameter key.

use super::with_bar;
use crate::analysis::bifurcation::{Bifurcation, BifurcationRequest};
use crate::analysis::grid::{param_key, Linspace};
use crate::analysis::sweep::Direction;
use crate::cli::args::{BifurcationArgs, CheckpointArgs, CommonArgs, ContinuationArg, EngineArgs};
use crate::cli::guard;
use crate::cli::settings::{
    effective_params, engine, initial_state, require_extension, require_positive, shard_range,
    stage_manifest, with_checkpoint,
};
use crate::ensemble::Status;
use crate::model::params::Value;
use crate::output::atomic::{commit_all, Staged};
use crate::output::csv;
use crate::output::plot::plot_bifurcation;
use anyhow::Result;
use std::path::Path;

pub fn request(common: &CommonArgs, args: &BifurcationArgs) -> Result<BifurcationRequest> {
    let base = effective_params(common)?;
    let key = param_key(&args.param)?;
    let grid = Linspace::new(&format!("--param {key}"), args.from, args.to, args.count)?;
    require_positive("--points", args.points)?;
    let values = grid.values();
    for v in [grid.from, grid.to] {
        base.clone().set(key, &Value::Number(v))?;
    }
    Ok(BifurcationRequest {
        base,
        key,
        values,
        transient: args.transient,
        points: args.points,
        continuation: args.continuation.map(|c| match c {
            ContinuationArg::Up => Direction::Up,
            ContinuationArg::Down => Direction::Down,
        }),
        initial: initial_state(&args.initial)?,
        dt_max: common.dt_max,
        min_steps: common.min_steps,
    })
}

pub fn execute(
    req: &BifurcationRequest,
    engine_args: &EngineArgs,
    out: &Path,
    plot: Option<&Path>,
    checkpoint: Option<&CheckpointArgs>,
) -> Result<Bifurcation> {
    require_extension(out, "--out", "csv")?;
    if let Some(p) = plot {
        require_extension(p, "--plot", "png")?;
    }
    let mut staged = vec![Staged::new(out)?];
    if let Some(p) = plot {
        staged.push(Staged::new(p)?);
    }
    let members = if req.continuation.is_some() {
        1
    } else {
        req.values.len()
    };
    let hint = "record fewer --points or fewer --count values";
    let rows = (req.values.len() * req.points as usize) as f64;
    guard::check_memory(
        guard::ensemble_bytes(req.values.len(), req.points as usize, 0),
        "this bifurcation diagram",
        hint,
    )?;
    guard::check_disk(out, rows * 200.0, hint)?;
    let mut chosen = engine(engine_args, members)?;
    if let Some(c) = checkpoint {
        with_checkpoint(&mut chosen, c)?;
    }
    let b = with_bar(req.total_member_steps(), "bifurcation", |bar| {
        Ok(req.run(chosen.backend.as_mut(), bar)?)
    })?;
    staged[0].write_with(|w| csv::write_bifurcation(w, &b))?;
    if let Some(png) = staged.get(1) {
        let points: Vec<(f64, [f64; 7])> = b
            .values
            .iter()
            .zip(&b.points)
            .flat_map(|(v, ps)| ps.iter().map(move |p| (*v, std::array::from_fn(|i| p[i]))))
            .collect();
        let p = &req.base;
        let title = format!(
            "bifurcation over {}: f = {} Hz, A = {} m, {} points per value after {} periods",
            req.key, p.frequency, p.amplitude, req.points, req.transient
        );
        plot_bifurcation(&png.temp, req.key, &points, &title)?;
    }
    commit_all(staged)?;
    chosen.backend.complete()?;
    let failed = b.status.iter().filter(|s| **s != Status::Ok).count();
    if failed > 0 {
        eprintln!(
            "warning: {failed} of {} values failed (status column)",
            b.values.len()
        );
    }
    eprintln!("wrote {} values to {}", b.values.len(), out.display());
    Ok(b)
}

pub fn run(common: &CommonArgs, args: &BifurcationArgs) -> Result<()> {
    let mut req = request(common, args)?;
    let total = req.values.len();
    let shard = shard_range(&args.shard, total, args.plot.as_deref())?;
    if let Some((_, range)) = &shard {
        if req.continuation.is_some() {
            anyhow::bail!("--shard cannot split a --continuation run: each value starts where the previous ended");
        }
        req.values = req.values[range.clone()].to_vec();
    }
    let manifest = stage_manifest(&args.out, shard.as_ref(), total)?;
    execute(
        &req,
        &args.engine,
        &args.out,
        args.plot.as_deref(),
        Some(&args.checkpoint),
    )?;
    if let Some(m) = manifest {
        m.commit()?;
    }
    Ok(())
}
