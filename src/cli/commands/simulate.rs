//! `fullcar simulate`: one trajectory to CSV and, optionally, a PNG figure.

use crate::cli::args::{CommonArgs, FigureArgs, RoadArgs};
use crate::cli::guard;
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{
    effective_params_on_road, initial_state, main_targets, require_positive, road_spec, step_grid,
};
use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use fullcar::analysis::simulate::RoadSimulation;
use fullcar::analysis::simulate::{Method, SimulateRequest, Trajectory};
use fullcar::ensemble::Status;
use fullcar::model::road::{Profile, RoadInput, RoadKind, RoadSpec, Wheels};
use fullcar::model::{Params, Vehicle};
use fullcar::output::run::Run;
use fullcar::output::{csv, plot};
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MethodArg {
    /// Fixed-step RK4 with a whole number of steps per period
    Rk4,
    /// Adaptive Dormand-Prince 5(4) at rtol 1e-12 (the reference)
    Adaptive,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Road frequency in Hz (default: the `frequency` parameter, 3.4)
    #[arg(long, allow_hyphen_values = true)]
    pub frequency: Option<f64>,
    /// Forcing periods to record
    #[arg(long, allow_hyphen_values = true, default_value_t = 50)]
    pub periods: u32,
    /// Forcing periods to integrate before recording
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub transient: u32,
    /// Write a row every K steps (every period end is always written)
    #[arg(long, allow_hyphen_values = true, default_value_t = 1)]
    pub every: u32,
    /// Initial state entry by column name, e.g. --initial z_s=0.01 (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true, value_parser = crate::cli::values::entry_parser(), hide_possible_values = true)]
    pub initial: Vec<crate::cli::values::Entry>,
    /// Integrator
    #[arg(long, value_enum, default_value_t = MethodArg::Rk4)]
    pub method: MethodArg,
    /// CSV file to write
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Figure of the seven displacements against time (PNG, SVG or PDF by the extension)
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    /// Speed on a road other than sine [m/s] [default: the config's [road] speed, else 20]
    #[arg(long, value_name = "M/S", allow_hyphen_values = true)]
    pub speed: Option<f64>,
    /// Seconds simulated on a road other than sine (which counts --periods)
    #[arg(
        long,
        value_name = "SECONDS",
        allow_hyphen_values = true,
        default_value_t = 10.0
    )]
    pub duration: f64,
    /// Also write the road height under each wheel, the body's accelerations, the suspension forces and the tire loads
    #[arg(long)]
    pub derived: bool,
    #[command(flatten)]
    pub road: RoadArgs,
    #[command(flatten)]
    pub common: CommonArgs,
    #[command(flatten)]
    pub figures: FigureArgs,
}

determined!(
    SimulateArgs { derived, duration, every, frequency, method, periods, speed, transient }
    elsewhere [
        vec![ ("initial", why::INITIAL), ("out", why::OUTPUT), ("plot", why::OUTPUT), ],
        d::road(),
        d::common(),
        d::figures(),
    ]
);

/// Host bytes per recorded row (time, state, and the figure's copy) and
/// bytes per CSV row.
const ROW_BYTES: f64 = 3.0 * 15.0 * 8.0;
const CSV_ROW_BYTES: f64 = 16.0 * 22.0;

pub fn run(common: &CommonArgs, args: &SimulateArgs) -> Result<()> {
    let road = road_spec(&common.params, &args.road, RoadKind::Sine, args.speed)?;
    if road.kind != RoadKind::Sine {
        return run_on_road(common, args, road);
    }
    if args.speed.is_some() {
        bail!("--speed drives a road other than sine (the paper's sinusoid in time has none); give --road sine-speed, iso8608, bump or profile");
    }
    crate::cli::given::refuse_typed(
        &["duration"],
        "the sine road is simulated for --periods forcing periods (after --transient)",
    )?;
    let mut params = effective_params_on_road(&common.params)?;
    crate::cli::settings::frequency_flag(&mut params, &common.params, args.frequency, None)?;
    require_positive("--periods", args.periods)?;
    require_positive("--every", args.every)?;
    let request = SimulateRequest {
        vehicle: Vehicle::new(&params),
        grid: step_grid(common, params.frequency)?,
        transient: args.transient,
        periods: args.periods,
        every: args.every,
        initial: initial_state(&args.initial)?,
        method: method(args.method),
    };
    let per_period = request.grid.steps_per_period as f64 / args.every as f64 + 1.0;
    let rows = per_period * args.periods as f64 + 1.0;
    let mut pipe = begin(
        common,
        args,
        &params,
        (rows, "record fewer --periods or a larger --every"),
        None,
        serde_json::json!({ "initial": request.initial }),
    )?;
    let traj = request.run()?;
    let vehicle = &request.vehicle;
    let pulling = write(&mut pipe.run, args, &traj, vehicle, |t| {
        vehicle.road(vehicle.road_phase(t))
    })?;
    let title = format!(
        "fullcar simulate: f = {} Hz, A = {} m, D_N = {}",
        params.frequency, params.amplitude, params.d_n
    );
    finish(pipe, &traj, args, &title, pulling)?;
    errln!(
        "wrote {} rows ({} steps per period, dt = {:.4e} s) to {}",
        traj.t.len(),
        request.grid.steps_per_period,
        request.grid.dt,
        args.out.display()
    );
    Ok(())
}

/// `simulate` on a road other than the paper's sinusoid: a row every
/// `--every` steps of `--dt-max` for `--duration` seconds.
fn run_on_road(common: &CommonArgs, args: &SimulateArgs, road: RoadSpec) -> Result<()> {
    let params = effective_params_on_road(&common.params)?;
    if args.frequency.is_some() || args.transient != 0 {
        bail!("--frequency and --transient belong to the sine road; road {} is driven at --speed for --duration seconds", road.kind.name());
    }
    crate::cli::given::refuse_typed(
        &["periods", "min_steps"],
        &format!(
            "road {} is driven for --duration seconds at steps of --dt-max; periods belong to the sine road",
            road.kind.name()
        ),
    )?;
    require_positive("--every", args.every)?;
    if !(args.duration.is_finite() && args.duration > 0.0 && args.duration <= 1e5) {
        bail!(
            "--duration {} must be above 0 and at most 1e5 s",
            args.duration
        );
    }
    let dt = common.run.dt_max;
    let surface = match road.kind {
        RoadKind::Iso8608 => Some(Arc::new(fullcar::model::iso8608::generate(
            &road.realization(),
            road.speed * args.duration + params.a + params.b + 10.0,
        )?)),
        RoadKind::Profile => Some(Arc::new(Profile::from_csv(
            road.profile.as_deref().expect("checked by road_spec"),
        )?)),
        _ => None,
    };
    let measured = surface
        .as_deref()
        .filter(|_| road.kind == RoadKind::Profile);
    road.check_step(dt, road.speed, measured)
        .map_err(|e| anyhow::anyhow!("--dt-max {dt}: {e}"))?;
    let sim = RoadSimulation {
        vehicle: Vehicle::new(&params),
        road: RoadInput::build(&road, &params, surface)?,
        dt,
        duration: args.duration,
        every: args.every,
        initial: initial_state(&args.initial)?,
        method: method(args.method),
    };
    let rows = sim.steps() as f64 / args.every as f64 + 2.0;
    let mut pipe = begin(
        common,
        args,
        &params,
        (
            rows,
            "simulate a shorter --duration or write every more steps (--every)",
        ),
        road.profile.as_deref(),
        serde_json::json!({ "initial": sim.initial, "road": road }),
    )?;
    let traj = sim.run()?;
    let pulling = write(&mut pipe.run, args, &traj, &sim.vehicle, |t| {
        sim.road.wheels(t)
    })?;
    let title = format!(
        "fullcar simulate: {}, D_N = {}",
        road.describe(),
        params.d_n
    );
    finish(pipe, &traj, args, &title, pulling)?;
    let cut = sim.end() < args.duration;
    errln!(
        "wrote {} rows (dt = {dt:.4e} s, {} s{}) to {}",
        traj.t.len(),
        sim.end(),
        if cut { ", where the profile ends" } else { "" },
        args.out.display()
    );
    Ok(())
}

/// Checks a trajectory of `rows` rows against memory and disk (the hint
/// says how to shorten it), reserves its targets, reads a measured
/// `profile` in and identifies the run.
fn begin(
    common: &CommonArgs,
    args: &SimulateArgs,
    params: &Params,
    (rows, hint): (f64, &str),
    profile: Option<&Path>,
    more: serde_json::Value,
) -> Result<Pipeline> {
    // The derived columns about double a row.
    let row_bytes = CSV_ROW_BYTES * if args.derived { 2.0 } else { 1.0 };
    guard::check_memory(rows * ROW_BYTES, "this trajectory", hint)?;
    guard::check_disk(&args.out, rows * row_bytes, hint)?;
    let targets = main_targets(&args.out, "csv", args.plot.as_deref())?;
    let mut pipe = Pipeline::single(&args.out, &targets)?;
    let mut more = more;
    if let Some(p) = profile {
        pipe.run.input(p, "--profile")?;
        more["profile"] = crate::cli::pipeline::content_of(p)?;
    }
    pipe.identify_single("simulate", common, params, None, args, more)?;
    Ok(pipe)
}

/// Writes the trajectory; with `--derived`, what `vehicle` feels on the
/// road `wheels` gives at each row's time beside it.
fn write(
    run: &mut Run,
    args: &SimulateArgs,
    traj: &Trajectory,
    vehicle: &Vehicle,
    wheels: impl Fn(f64) -> Wheels,
) -> Result<Pulling> {
    // Each row's loads are derived once: for the --derived columns and
    // for the pulling tire alike.
    let seen = std::cell::Cell::new(Pulling::default());
    let derive = |t: f64, y: &fullcar::model::State| {
        let (r, rd) = wheels(t);
        let d = vehicle.derived(&r, &rd, y);
        seen.set(seen.get().with(t, &d.tire_load));
        d
    };
    run.write(&args.out, |w| {
        if args.derived {
            csv::write_trajectory_derived(w, traj, derive)
        } else {
            csv::write_trajectory(w, traj)
        }
    })?;
    if !args.derived {
        for (t, y) in traj.t.iter().zip(&traj.states) {
            derive(*t, y);
        }
    }
    Ok(seen.get())
}

/// Where a tire pulled its wheel down (a negative load, which only the
/// paper's bilateral tire can give): the rows where one did, and the most
/// negative load with its time and corner.
#[derive(Debug, Clone, Copy, Default)]
struct Pulling {
    rows: u64,
    most: Option<(f64, f64, &'static str)>,
}

impl Pulling {
    /// With the row at `t` whose tire loads are `loads`.
    fn with(mut self, t: f64, loads: &[f64; 4]) -> Pulling {
        let (c, load) = loads
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        if load < 0.0 {
            self.rows += 1;
            if self.most.is_none_or(|m| load < m.0) {
                self.most = Some((load, t, fullcar::model::rhs::CORNERS[c]));
            }
        }
        self
    }
}

/// The figure (titled `title`), the counts, a failure said, the commit.
fn finish(
    mut pipe: Pipeline,
    traj: &Trajectory,
    args: &SimulateArgs,
    title: &str,
    pulling: Pulling,
) -> Result<()> {
    if let Some(png) = &args.plot {
        plot::plot_trajectory(
            &pipe.run.temp(png)?,
            crate::cli::commands::figure_style(),
            &traj.t,
            &traj.states,
            title,
        )?;
    }
    pipe.run.count("rows", traj.t.len() as u64);
    if pulling.rows > 0 {
        pipe.run
            .count("rows where a tire pulls its wheel down", pulling.rows);
    }
    pipe.finish([traj.status.name().to_string()], || {
        if let Some((load, t, corner)) = pulling.most {
            errln!(
                "note: beyond the model's physical validity: in {} rows a tire pulls its wheel down (tire_load_{corner} {load:.0} N at t = {t:.4} s), as the paper's bilateral tire does; a real tire leaves the road there: `--set tire_contact=unilateral` models that",
                pulling.rows
            );
        }
        if traj.status != Status::Ok {
            errln!(
                "warning: the trajectory failed ({}) at t = {} s; the last row is the failed state (status column); try a smaller --dt-max or gentler parameters",
                traj.status.name(),
                traj.end()
            );
        }
    })
}

/// The integrator `--method` names.
fn method(arg: MethodArg) -> Method {
    match arg {
        MethodArg::Rk4 => Method::Rk4,
        MethodArg::Adaptive => Method::Adaptive,
    }
}
