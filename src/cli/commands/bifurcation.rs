//! `fullcar bifurcation`: Poincaré points against any parameter key.

use super::with_bar;
use crate::analysis::bifurcation::{BifurcationRequest, Settled};
use crate::analysis::grid::{param_key, Linspace};
use crate::analysis::sweep::Direction;
use crate::cli::args::{BifurcationArgs, CheckpointArgs, CommonArgs, ContinuationArg, EngineArgs};
use crate::cli::guard;
use crate::cli::settings::{
    effective_params, engine, initial_state, require_positive, shard_range, stage_manifest,
    stage_outputs, with_checkpoint,
};
use crate::ensemble::Status;
use crate::model::params::{axis_label, Value};
use crate::output::atomic::Staged;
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

/// Values per streamed chunk: about 256 MiB of Poincaré points at a time.
fn chunk_values(points: u32) -> usize {
    let per_value = points.max(1) as usize * std::mem::size_of::<crate::model::State>();
    ((256usize << 20) / per_value).clamp(1, 65_536)
}

/// Most points drawn in the figure (evenly thinned beyond that).
pub const PLOT_MAX_POINTS: usize = 2_000_000;

pub fn execute(
    req: &BifurcationRequest,
    engine_args: &EngineArgs,
    out: &Path,
    plot: Option<&Path>,
    checkpoint: Option<&CheckpointArgs>,
    extra: Vec<Staged>,
) -> Result<Settled> {
    let mut staged = stage_outputs(out, plot)?;
    let chunk = chunk_values(req.points);
    let members = if req.continuation.is_some() {
        1
    } else {
        req.values.len().min(chunk)
    };
    let hint = "record fewer --points or fewer --count values";
    let rows = (req.values.len() * req.points as usize) as f64;
    let total_points = rows as usize;
    guard::check_memory(
        guard::ensemble_bytes(members, req.points as usize, 0)
            + total_points.min(PLOT_MAX_POINTS) as f64 * 64.0,
        "this bifurcation diagram",
        hint,
    )?;
    guard::check_disk(out, rows * 200.0, hint)?;
    let mut chosen = engine(engine_args, members)?;
    if let Some(c) = checkpoint {
        with_checkpoint(&mut chosen, c)?;
    }
    let stride = total_points.div_ceil(PLOT_MAX_POINTS).max(1);
    let mut drawn: Vec<(f64, [f64; 7])> = Vec::new();
    let mut settled = Settled {
        values: Vec::new(),
        periods: Vec::new(),
    };
    let mut failed = 0;
    let mut seen = 0usize;
    staged.csv.write_with(|w| {
        let mut writer = ::csv::Writer::from_writer(w);
        csv::bifurcation_header(&mut writer, req.key)?;
        let mut write_err = None;
        with_bar(req.total_member_steps(), "bifurcation", |bar| {
            Ok(req.run_chunked(chosen.backend.as_mut(), bar, chunk, |b| {
                if let Err(e) = csv::bifurcation_rows(&mut writer, b) {
                    write_err = Some(e);
                    return Err(crate::ensemble::BackendError::Shape(
                        "cannot write the CSV".into(),
                    ));
                }
                failed += b.status.iter().filter(|s| **s != Status::Ok).count();
                settled.values.extend(&b.values);
                settled.periods.extend(b.periods());
                for (v, ps) in b.values.iter().zip(&b.points) {
                    for p in ps {
                        if seen.is_multiple_of(stride) {
                            drawn.push((*v, std::array::from_fn(|i| p[i])));
                        }
                        seen += 1;
                    }
                }
                Ok(())
            })?)
        })
        .map_err(|e| write_err.take().unwrap_or(e))?;
        writer.flush()?;
        Ok(())
    })?;
    if let Some(png) = &staged.plot {
        let p = &req.base;
        let title = format!(
            "bifurcation over {}: f = {} Hz, A = {} m, {} points per value after {} periods",
            req.key, p.frequency, p.amplitude, req.points, req.transient
        );
        plot_bifurcation(&png.temp, &axis_label(req.key), &drawn, &title)?;
    }
    staged.extra.extend(extra);
    staged.commit()?;
    chosen.backend.complete()?;
    if failed > 0 {
        eprintln!(
            "warning: {failed} of {} values failed (status column)",
            settled.values.len()
        );
    }
    eprintln!("wrote {} values to {}", settled.values.len(), out.display());
    Ok(settled)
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
    let extra = stage_manifest(&args.out, shard.as_ref(), total)?
        .into_iter()
        .collect();
    let (out, plot) = (&args.out, args.plot.as_deref());
    execute(&req, &args.engine, out, plot, Some(&args.checkpoint), extra).map(|_| ())
}
