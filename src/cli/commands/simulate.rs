//! `fullcar simulate`: one trajectory to CSV and, optionally, a PNG figure.

use crate::analysis::simulate::{Method, SimulateRequest};
use crate::cli::args::{CommonArgs, MethodArg, SimulateArgs};
use crate::cli::settings::{
    effective_params, initial_state, require_positive, stage_outputs, step_grid,
};
use crate::model::Vehicle;
use crate::output::{csv, plot};
use anyhow::Result;

pub fn run(common: &CommonArgs, args: &SimulateArgs) -> Result<()> {
    let mut params = effective_params(common)?;
    if let Some(f) = args.frequency {
        params.set("frequency", &crate::model::params::Value::Number(f))?;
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
    let staged = stage_outputs(&args.out, args.plot.as_deref())?;
    let traj = request.run()?;
    staged
        .csv
        .write_with(|w| csv::write_trajectory(w, &traj.t, &traj.states))?;
    if let Some(png) = &staged.plot {
        let title = format!(
            "fullcar simulate: f = {} Hz, A = {} m, D_N = {}",
            params.frequency, params.amplitude, params.d_n
        );
        plot::plot_trajectory(&png.temp, &traj.t, &traj.states, &title)?;
    }
    staged.commit()?;
    eprintln!(
        "wrote {} rows ({} steps per period, dt = {:.4e} s) to {}",
        traj.t.len(),
        request.grid.steps_per_period,
        request.grid.dt,
        args.out.display()
    );
    Ok(())
}
