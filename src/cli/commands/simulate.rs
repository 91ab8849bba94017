//! `fullcar simulate`: one trajectory to CSV and, optionally, a PNG figure.

use crate::cli::args::{CommonArgs, MethodArg, SimulateArgs};
use crate::cli::guard;
use crate::cli::pipeline::{identify, start_run};
use crate::cli::settings::{
    effective_params, initial_state, main_targets, require_positive, step_grid,
};
use anyhow::Result;
use fullcar::analysis::simulate::{Method, SimulateRequest};
use fullcar::ensemble::Status;
use fullcar::model::Vehicle;
use fullcar::output::run::record_path;
use fullcar::output::{csv, plot};

/// Host bytes per recorded row (time, state, and the figure's copy) and
/// bytes per CSV row.
const ROW_BYTES: f64 = 3.0 * 15.0 * 8.0;
const CSV_ROW_BYTES: f64 = 16.0 * 22.0;

pub fn run(common: &CommonArgs, args: &SimulateArgs) -> Result<()> {
    let mut params = effective_params(common)?;
    if let Some(f) = args.frequency {
        params.set("frequency", &fullcar::model::params::Value::Number(f))?;
    }
    require_positive("--periods", args.periods)?;
    require_positive("--every", args.every)?;
    let request = SimulateRequest {
        vehicle: Vehicle::new(&params),
        grid: step_grid(common, params.frequency)?,
        transient: args.transient,
        periods: args.periods,
        every: args.every,
        initial: initial_state(&args.initial)?,
        method: match args.method {
            MethodArg::Rk4 => Method::Rk4,
            MethodArg::Adaptive => Method::Adaptive,
        },
    };
    let per_period = request.grid.steps_per_period as f64 / args.every as f64 + 1.0;
    let rows = per_period * args.periods as f64 + 1.0;
    let hint = "record fewer --periods or a larger --every";
    guard::check_memory(rows * ROW_BYTES, "this trajectory", hint)?;
    guard::check_disk(&args.out, rows * CSV_ROW_BYTES, hint)?;
    let targets = main_targets(&args.out, "csv", args.plot.as_deref())?;
    let mut run = start_run(&record_path(&args.out), &targets)?;
    identify(
        &mut run,
        "simulate",
        common,
        &params,
        None,
        args,
        serde_json::json!({ "initial": request.initial }),
    )?;
    let traj = request.run()?;
    run.write(&args.out, |w| csv::write_trajectory(w, &traj))?;
    if let Some(png) = &args.plot {
        let title = format!(
            "fullcar simulate: f = {} Hz, A = {} m, D_N = {}",
            params.frequency, params.amplitude, params.d_n
        );
        plot::plot_trajectory(&run.temp(png)?, &traj.t, &traj.states, &title)?;
    }
    run.count("rows", traj.t.len() as u64);
    run.count(traj.status.name(), 1);
    if traj.status != Status::Ok {
        eprintln!(
            "warning: the trajectory failed ({}) at t = {} s; the last row is the failed state (status column); try a smaller --dt-max or gentler parameters",
            traj.status.name(),
            traj.end()
        );
    }
    run.commit()?;
    eprintln!(
        "wrote {} rows ({} steps per period, dt = {:.4e} s) to {}",
        traj.t.len(),
        request.grid.steps_per_period,
        request.grid.dt,
        args.out.display()
    );
    Ok(())
}
