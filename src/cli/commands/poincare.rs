//! `fullcar poincare`: one member's Poincaré points to CSV and a (q, q̇) figure.

use super::with_bar;
use crate::cli::args::{CommonArgs, EngineArgs, FigureArgs};
use crate::cli::engines::{engine, engine_kind};
use crate::cli::guard;
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{effective_params, initial_state, main_targets, require_positive};
use anyhow::{bail, Result};
use clap::Args;
use fullcar::analysis::poincare::{PoincareMap, PoincareRequest};
use fullcar::ensemble::{member_steps, Status};
use fullcar::output::csv;
use fullcar::output::plot::plot_poincare;
use fullcar::output::run::Run;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct PoincareArgs {
    /// Road frequency in Hz (default: the `frequency` parameter, 3.4)
    #[arg(long, allow_hyphen_values = true)]
    pub frequency: Option<f64>,
    /// Forcing periods integrated before the first point
    #[arg(long, allow_hyphen_values = true, default_value_t = 300)]
    pub transient: u32,
    /// Poincaré points (periods recorded)
    #[arg(long, allow_hyphen_values = true, default_value_t = 500)]
    pub points: u32,
    /// Initial state entry by column name (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true, value_parser = crate::cli::values::entry_parser(), hide_possible_values = true)]
    pub initial: Vec<crate::cli::values::Entry>,
    /// CSV file to write: one row per point
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Figure of each degree of freedom's (q, q̇) points (PNG, SVG or PDF by the extension)
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub engine: EngineArgs,
    #[command(flatten)]
    pub common: CommonArgs,
    #[command(flatten)]
    pub figures: FigureArgs,
}

determined!(
    PoincareArgs { frequency, points, transient }
    elsewhere [
        vec![ ("initial", why::INITIAL), ("out", why::OUTPUT), ("plot", why::OUTPUT), ],
        d::engine(),
        d::common(),
        d::figures(),
    ]
);

pub fn request(common: &CommonArgs, args: &PoincareArgs) -> Result<PoincareRequest> {
    let mut params = effective_params(common)?;
    crate::cli::settings::frequency_flag(&mut params, &common.params, args.frequency, None)?;
    require_positive("--points", args.points)?;
    Ok(PoincareRequest::new(
        params,
        initial_state(&args.initial)?,
        crate::cli::settings::steps(common, args.transient),
        args.points,
    ))
}

pub fn execute(
    req: &PoincareRequest,
    engine_args: &EngineArgs,
    out: &Path,
    plot: Option<&Path>,
    run: &mut Run,
) -> Result<PoincareMap> {
    let hint = "record fewer --points";
    guard::check_memory(
        guard::ensemble_bytes(1, req.points as usize, 0),
        "this Poincare map",
        hint,
    )?;
    guard::check_disk(out, req.points as f64 * 300.0, hint)?;
    let mut chosen = engine(engine_args, 1)?;
    let map = with_bar(member_steps(&req.stage()), "poincare", |bar| {
        Ok(req.run(chosen.backend.as_mut(), bar)?)
    })?;
    if map.status != Status::Ok {
        bail!(
            "the member failed ({}) after {} points; nothing written",
            map.status.name(),
            map.points.len()
        );
    }
    let precision = chosen.backend.precision();
    let first = u64::from(req.steps.transient) + 1;
    run.write(out, |w| csv::write_points(w, &map.points, first, precision))?;
    if let Some(png) = plot {
        let p = &req.params;
        let title = format!(
            "Poincare map: f = {} Hz, A = {} m, D_N = {}, {} points after {} periods",
            p.frequency, p.amplitude, p.d_n, req.points, req.steps.transient
        );
        plot_poincare(
            &run.temp(png)?,
            crate::cli::commands::figure_style(),
            &map.points,
            &title,
        )?;
    }
    run.count("points", map.points.len() as u64);
    Ok(map)
}

pub fn run(common: &CommonArgs, args: &PoincareArgs) -> Result<()> {
    let req = request(common, args)?;
    let targets = main_targets(&args.out, "csv", args.plot.as_deref())?;
    let mut pipe = Pipeline::single(&args.out, &targets)?;
    pipe.identify_single(
        "poincare",
        common,
        &req.params,
        Some(engine_kind(&args.engine, 1)?),
        args,
        serde_json::json!({ "initial": req.initial }),
    )?;
    let map = execute(
        &req,
        &args.engine,
        &args.out,
        args.plot.as_deref(),
        &mut pipe.run,
    )?;
    pipe.finish([], || {
        errln!(
            "wrote {} Poincare points to {}",
            map.points.len(),
            args.out.display()
        )
    })
}
