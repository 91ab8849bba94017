//! `fullcar basin`: a grid of initial states, each member classified, the
//! attractors deduplicated; a table, CSV labels and a basin image.

use super::with_bar;
use crate::analysis::basin::BasinRequest;
use crate::analysis::grid::parse_axis;
use crate::cli::args::{BasinArgs, CommonArgs};
use crate::cli::guard;
use crate::cli::settings::{
    effective_params, engine, initial_state, require_positive, stage_outputs, with_checkpoint,
};
use crate::model::params::Value;
use crate::model::state::{state_index, STATE_NAMES};
use crate::output::atomic::commit_all;
use crate::output::csv;
use crate::output::plot::plot_basin;
use anyhow::{anyhow, bail, Result};

fn state_axis(flag: &str, text: &str) -> Result<(usize, crate::analysis::grid::Linspace)> {
    let (name, range) = parse_axis(flag, text)?;
    let index = state_index(name).map_err(|near| {
        let hint = near
            .map(|n| format!(" (did you mean `{n}`?)"))
            .unwrap_or_default();
        anyhow!("{flag}: unknown state name `{name}`{hint}")
    })?;
    Ok((index, range))
}

pub fn run(common: &CommonArgs, args: &BasinArgs) -> Result<()> {
    let mut params = effective_params(common)?;
    params.set("frequency", &Value::Number(args.frequency))?;
    let (x, y) = (state_axis("--x", &args.x)?, state_axis("--y", &args.y)?);
    if x.0 == y.0 {
        bail!(
            "--x and --y are both `{}`; choose two different state entries",
            STATE_NAMES[x.0]
        );
    }
    require_positive("--points", args.points)?;
    let staged = stage_outputs(&args.out, args.plot.as_deref())?;
    let req = BasinRequest {
        params,
        x,
        y,
        initial: initial_state(&args.initial)?,
        transient: args.transient,
        points: args.points,
        dt_max: common.dt_max,
        min_steps: common.min_steps,
    };
    let members = x.1.count * y.1.count;
    let hint = "use fewer --points or a coarser grid";
    guard::check_memory(
        guard::ensemble_bytes(members, args.points as usize, args.points as usize),
        "this basin",
        hint,
    )?;
    guard::check_disk(&args.out, members as f64 * 60.0, hint)?;
    let mut chosen = engine(&args.engine, members)?;
    with_checkpoint(&mut chosen, &args.checkpoint)?;
    let basin = with_bar(req.total_member_steps(), "basin", |bar| {
        Ok(req.run(chosen.backend.as_mut(), bar)?)
    })?;
    let names = (STATE_NAMES[x.0], STATE_NAMES[y.0]);
    staged[0].write_with(|w| csv::write_basin(w, names, &basin))?;
    if let Some(png) = staged.get(1) {
        let title = format!(
            "basins of attraction: f = {} Hz, A = {} m, D_N = {}",
            params.frequency, params.amplitude, params.d_n
        );
        plot_basin(&png.temp, &basin, names, &title)?;
    }
    commit_all(staged)?;
    chosen.backend.complete()?;
    println!(
        "{:>3}  {:<15} {:>6}  {:>14}  {:>11}  {:>8}",
        "id", "class", "period", "exponent [1/s]", "max|z_s| [m]", "fraction"
    );
    for a in &basin.attractors {
        println!(
            "{:>3}  {:<15} {:>6}  {:>14.4}  {:>11.4}  {:>8.3}",
            a.id,
            a.class.to_string(),
            a.class.period().map_or("-".into(), |k| k.to_string()),
            a.exponent,
            a.max_z_s,
            a.fraction(members)
        );
    }
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
