//! `fullcar ride`: ride comfort over speeds × road realizations × one
//! parameter's values, on the f64 CPU engine or the GPU's f64 ride kernel; one row per member, the
//! groups' spread beside it, comfort against speed and (with --vary) a heat
//! map over speed × value.

use crate::cli::args::{
    CommonArgs, EngineArgs, FigureArgs, FormatArg, LogArgs, ParamArgs, PrecisionArg, RoadArgs,
    RunArgs, DEFAULT_DT_MAX,
};
use crate::cli::commands::with_bar;
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{effective_params_on_road, main_targets, road_spec, table_format};
use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use fullcar::analysis::ride::{comfort, groups, RideRequest, RideRow, Settle, COMFORT_BANDS};
use fullcar::ensemble::{RideRecord, RideSchedule, Status};
use fullcar::model::params::axis_label;
use fullcar::model::road::{Profile, RoadKind, RoadSpec};
use fullcar::output::plot::{plot_heatmap, plot_ride, Heatmap, RideCurve};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A ride metric a figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MetricArg {
    /// W_k-weighted RMS vertical acceleration at the seat [m/s²]
    WkSeat,
    /// W_k-weighted RMS vertical acceleration at the centre of gravity [m/s²]
    WkCg,
    /// Unweighted RMS vertical acceleration at the centre of gravity [m/s²]
    RmsCg,
    /// W_e-weighted RMS roll acceleration [rad/s²]
    WeRoll,
    /// W_e-weighted RMS pitch acceleration [rad/s²]
    WePitch,
    /// Vibration dose value at the seat [m/s^1.75]
    VdvSeat,
    /// Largest W_k-weighted acceleration at the seat [m/s²]
    PeakSeat,
    /// Largest suspension travel over the corners [m]
    TravelMax,
    /// RMS dynamic tire load over static load, the largest corner [–]
    LoadRms,
    /// Fraction of the time off the ground, the largest corner [–]
    OffGround,
}

#[derive(Debug, Args)]
pub struct RideArgs {
    /// Speeds [m/s]: one value, or FROM:TO:COUNT (default: the road's speed, 20)
    #[arg(long, value_name = "V|FROM:TO:COUNT", allow_hyphen_values = true, value_parser = crate::cli::values::speeds)]
    pub speed: Option<crate::cli::values::Speeds>,
    /// Road realizations per speed and value: seeds --seed, --seed + 1, … (iso8608 only) [default: 8]
    #[arg(long)]
    pub realizations: Option<u32>,
    /// Vary one parameter over COUNT values: KEY=FROM:TO:COUNT
    #[arg(long, value_name = "KEY=FROM:TO:COUNT", value_parser = crate::cli::values::vary)]
    pub vary: Option<crate::cli::values::Vary>,
    /// The seat: metres ahead of and to the left of the centre of gravity, X,Y
    #[arg(
        long,
        value_name = "X,Y",
        default_value = "0.3,0.35",
        value_parser = crate::cli::values::seat,
        allow_hyphen_values = true
    )]
    pub seat: crate::cli::values::Seat,
    /// Seconds driven before recording, discarding the start from rest [default: 5; a bump: 0, its whole pass recorded]
    #[arg(
        long,
        value_name = "SECONDS",
        conflicts_with = "settle_distance",
        allow_hyphen_values = true
    )]
    pub settle: Option<f64>,
    /// Metres driven before recording, instead of --settle
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub settle_distance: Option<f64>,
    /// Most seconds recorded per member
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 300.0,
        allow_hyphen_values = true
    )]
    pub max_time: f64,
    /// Seconds per batch of the convergence test
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 5.0,
        allow_hyphen_values = true
    )]
    pub batch: f64,
    /// Stop a member once the batch-means relative standard error of its seat's mean-square W_k acceleration is below this (about half of it on the RMS); 0 records --max-time whole
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    pub tolerance: f64,
    /// RK4 step [s]
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_DT_MAX, allow_hyphen_values = true)]
    pub dt: f64,
    /// Table to write: one row per member (speed, realization, value, metrics); the spread per speed and value beside it (NAME.summary.csv)
    #[arg(long, value_name = "FILE.csv|parquet")]
    pub out: PathBuf,
    /// Format of the --out table (default: the one its name's extension says, .parquet or else CSV; the name must end to match)
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// Comfort against speed (mean and spread over realizations, ISO 2631-1's comfort bands), with --vary a heat map over speed × value beside it (NAME.map.EXT)
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    /// The metric --plot shows [default: wk-seat; a bump: vdv-seat]
    #[arg(long, value_enum, requires = "plot")]
    pub metric: Option<MetricArg>,
    #[command(flatten)]
    pub road: RoadArgs,
    #[command(flatten)]
    pub engine: EngineArgs,
    #[command(flatten)]
    pub params: ParamArgs,
    #[command(flatten)]
    pub log: LogArgs,
    #[command(flatten)]
    pub figures: FigureArgs,
}

determined!(
    RideArgs { batch, dt, max_time, realizations, seat, settle, settle_distance, speed, tolerance, vary }
    elsewhere [
        vec![ ("out", why::OUTPUT), ("format", why::OUTPUT), ("plot", why::OUTPUT), ("metric", why::FIGURE), ],
        d::road(),
        d::engine(),
        d::params(),
        d::progress(),
        d::figures(),
    ]
);

/// Most members one ride may have.
pub const MAX_MEMBERS: usize = 1_000_000;

/// Fewest batches before the convergence test may stop a member.
pub const MIN_BATCHES: u32 = 4;

/// `run.csv` → `run.summary.csv`.
fn summary_path(out: &Path) -> PathBuf {
    beside(out, "summary", "csv")
}

/// `run.csv` + `ride.png` → `ride.map.png`.
fn map_path(plot: &Path) -> PathBuf {
    let ext = plot
        .extension()
        .map_or("png".into(), |e| e.to_string_lossy().to_string());
    beside(plot, "map", &ext)
}

fn beside(path: &Path, what: &str, ext: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or("ride".into(), |s| s.to_string_lossy().to_string());
    path.with_file_name(format!("{stem}.{what}.{ext}"))
}

/// Refuses a `--set` or `--vary` of a parameter this ride's road does not
/// read (and says so of a config file's): every ride road lies in space, so
/// `frequency` never applies; `amplitude` and `beta` shape only `sine-speed`.
fn unused_road_keys(args: &RideArgs, kind: RoadKind) -> Result<()> {
    let unused: &[&str] = if kind == RoadKind::SineSpeed {
        &["frequency"]
    } else {
        &["frequency", "amplitude", "beta"]
    };
    for key in unused {
        let how = format!("the {} road does not read {key}", kind.name());
        crate::cli::settings::varied_key(&args.params, key, &how)?;
        if let Some(v) = args.vary.as_ref().filter(|v| v.key().ok() == Some(*key)) {
            bail!("--vary {v}: {how}; vary a parameter it reads");
        }
    }
    Ok(())
}

/// A bump ride records the bump's pass and what follows it: `--max-time`
/// and `--tolerance` (which end a steady ride) cannot apply, and a settling
/// that carries the front wheels onto the bump would miss it.
fn bump_ride_checks(road: &RoadSpec, settle: Settle, speeds: &[f64]) -> Result<()> {
    crate::cli::given::refuse_typed(
        &["max_time", "tolerance"],
        &format!(
            "a bump ride records from the end of --settle until the rear wheels are {} s past the bump",
            fullcar::analysis::ride::AFTER_BUMP
        ),
    )?;
    for &v in speeds {
        let travelled = settle.seconds(v) * v;
        if travelled >= road.bump_at {
            bail!(
                "the settling covers {travelled} m at {v} m/s, past the bump {} m ahead, which would go unrecorded: settle over less than {} m, or place the bump farther ahead",
                road.bump_at,
                road.bump_at
            );
        }
    }
    Ok(())
}

/// The request `args` ask for.
fn request(args: &RideArgs) -> Result<RideRequest> {
    let base = effective_params_on_road(&args.params)?;
    let road = road_spec(&args.params, &args.road, RoadKind::Iso8608, None)?;
    if road.kind == RoadKind::Sine {
        bail!("ride drives a road at a speed; the paper's sinusoid in time has none: give --road sine-speed (the same sinusoid in space), iso8608, bump or profile");
    }
    unused_road_keys(args, road.kind)?;
    let speeds = match &args.speed {
        Some(s) => s.values.clone(),
        None if road.speed.is_finite() && road.speed > 0.0 => vec![road.speed],
        None => bail!("the road's speed {} must be above 0 m/s", road.speed),
    };
    let random = road.kind == RoadKind::Iso8608;
    let realizations = match args.realizations {
        Some(n) if !random && n != 1 => bail!(
            "--realizations {n}: road {} is the same every time; only iso8608 roads have realizations",
            road.kind.name()
        ),
        Some(0) => bail!("--realizations 0 must be at least 1"),
        Some(n) => n,
        None if random => 8,
        None => 1,
    };
    let vary = match &args.vary {
        None => None,
        Some(v) if v.name.eq_ignore_ascii_case("speed") => {
            bail!("--vary {v}: the speeds are ride's own axis, --speed FROM:TO:COUNT; --vary takes a parameter of `fullcar params`")
        }
        Some(v) => {
            let (key, range) = (v.key()?, v.grid);
            crate::cli::settings::varied_key(&args.params, key, &format!("--vary varies {key}"))?;
            Some((key, range.values()))
        }
    };
    let bump = road.kind == RoadKind::Bump;
    let settle = match (args.settle, args.settle_distance) {
        (_, Some(d)) if !(d.is_finite() && d >= 0.0) => {
            bail!("--settle-distance {d} must be >= 0 m")
        }
        (_, Some(d)) => Settle::Distance(d),
        (Some(t), None) if !(t.is_finite() && t >= 0.0) => bail!("--settle {t} must be >= 0 s"),
        (Some(t), None) => Settle::Time(t),
        (None, None) => Settle::Time(if bump { 0.0 } else { 5.0 }),
    };
    if bump {
        bump_ride_checks(&road, settle, &speeds)?;
    }
    if !(args.dt > 0.0 && args.dt <= 0.01) {
        bail!("--dt {} must be above 0 and at most 0.01 s", args.dt);
    }
    if !(args.max_time.is_finite() && args.max_time >= args.batch * MIN_BATCHES as f64) {
        bail!(
            "--max-time {} s must allow {MIN_BATCHES} batches of --batch {} s",
            args.max_time,
            args.batch
        );
    }
    if !(args.batch.is_finite() && args.batch >= args.dt) {
        bail!("--batch {} s must be at least one step", args.batch);
    }
    if !(args.tolerance.is_finite() && (0.0..1.0).contains(&args.tolerance)) {
        bail!(
            "--tolerance {} must be from 0 to below 1 (0: record --max-time whole)",
            args.tolerance
        );
    }
    let measured = match (&road.kind, &road.profile) {
        (RoadKind::Profile, Some(path)) => Some(Arc::new(Profile::from_csv(path)?)),
        _ => None,
    };
    let fastest = speeds.iter().copied().fold(0.0, f64::max);
    road.check_step(args.dt, fastest, measured.as_deref())
        .map_err(|e| anyhow::anyhow!("--dt {}: {e}", args.dt))?;
    let req = RideRequest {
        base,
        road,
        speeds,
        realizations,
        vary,
        seat: (args.seat.x, args.seat.y),
        settle,
        max_time: args.max_time,
        schedule: RideSchedule {
            dt: args.dt,
            batch: args.batch,
            min_batches: MIN_BATCHES,
            tolerance: (args.tolerance > 0.0 && !bump).then_some(args.tolerance),
        },
        measured,
    };
    crate::cli::guard::check_work(
        req.most_steps(),
crate::cli::guard::WorkPath::Ensemble,
        "this ride",
        "give a larger --dt, a shorter --max-time or --settle, or fewer speeds, realizations or values",
    )?;
    if req.member_count() > MAX_MEMBERS {
        bail!(
            "{} members (speeds × realizations × values) is more than {MAX_MEMBERS}",
            req.member_count()
        );
    }
    Ok(req)
}

/// The engine arguments a ride runs on: those given, in f64 (both engines'
/// ride paths compute in f64; the GPU's ride kernel needs SHADER_F64).
fn ride_engine_args(args: &RideArgs) -> Result<EngineArgs> {
    if args.engine.precision == Some(PrecisionArg::F32) {
        bail!("--precision f32: ride computes in f64 on either engine (its ISO 2631-1 filters and kilometres of road need it); the GPU's ride kernel needs an adapter with SHADER_F64");
    }
    Ok(EngineArgs {
        precision: Some(PrecisionArg::F64),
        ..args.engine.clone()
    })
}

pub fn run(args: &RideArgs) -> Result<()> {
    let req = request(args)?;
    let format = table_format(args.format, &args.out, false)?;
    let mut targets = main_targets(&args.out, format.extension(), args.plot.as_deref())?;
    targets.push((summary_path(&args.out), "the summary table".into()));
    if let (Some(p), Some(_)) = (&args.plot, &req.vary) {
        targets.push((map_path(p), "the heat map".into()));
    }
    let mut pipe = Pipeline::single(&args.out, &targets)?;
    let mut more = serde_json::json!({ "road": req.road, "settle": req.settle, "seat": req.seat });
    if let Some(p) = &req.road.profile {
        pipe.run.input(p, "--profile")?;
        more["profile"] = crate::cli::pipeline::content_of(p)?;
    }
    let engine_args = ride_engine_args(args)?;
    let common = CommonArgs {
        params: args.params.clone(),
        run: RunArgs {
            dt_max: args.dt,
            min_steps: fullcar::integrate::grid::DEFAULT_MIN_STEPS,
            log: args.log.clone(),
        },
    };
    pipe.identify_single(
        "ride",
        &common,
        &req.base,
        Some(crate::cli::engines::engine_kind(
            &engine_args,
            req.member_count(),
        )?),
        args,
        more,
    )?;
    crate::cli::guard::check_memory(
        req.member_count() as f64 * 2000.0 + road_bytes(&req),
        "this ride",
        "fewer speeds, realizations or values",
    )?;
    let mut backend = crate::cli::engines::engine(&engine_args, req.member_count())
        .map_err(f64_only)?
        .backend;
    let rows = with_bar(req.member_steps(), "ride", |bar| {
        Ok(req.run(backend.as_mut(), bar)?)
    })?;
    let key = req.vary.as_ref().map(|(k, _)| *k);
    let run = &mut pipe.run;
    run.write_table(
        &args.out,
        format,
        &fullcar::output::ride::ride_table(key),
        &rows,
    )?;
    let sustained = req.road.kind != RoadKind::Bump;
    run.write(&summary_path(&args.out), |w| {
        fullcar::output::ride::write_ride_summary(w, key, &rows, sustained)
    })?;
    if let Some(p) = &args.plot {
        let metric = metric(args, req.road.kind);
        draw(&run.temp(p)?, &req, &rows, &metric)?;
        if req.vary.is_some() {
            draw_map(&run.temp(&map_path(p))?, &req, &rows, &metric)?;
        }
    }
    let failed = rows
        .iter()
        .filter(|r| r.record.status != Status::Ok)
        .count();
    run.count("members", rows.len() as u64);
    run.count("failed", failed as u64);
    run.count(
        "converged",
        rows.iter().filter(|r| r.record.converged).count() as u64,
    );
    pipe.finish([], || {
        report(&req, &rows);
        if failed > 0 {
            errln!(
                "warning: {failed} of {} members failed (status column); their metrics are empty",
                rows.len()
            );
        }
        errln!(
            "wrote {} members to {} and their groups to {}",
            rows.len(),
            args.out.display(),
            summary_path(&args.out).display()
        );
    })?;
    Ok(())
}

/// Host bytes of the generated or measured surfaces.
fn road_bytes(req: &RideRequest) -> f64 {
    let fastest = req.speeds.iter().copied().fold(0.0, f64::max);
    match req.road.kind {
        RoadKind::Iso8608 => {
            let metres = fastest * (req.settle.seconds(fastest) + req.max_time) * 2.0;
            req.realizations as f64 * 2.0 * 8.0 * metres / fullcar::model::iso8608::DX
        }
        _ => 0.0,
    }
}

/// A group's label: the varied key's value, or nothing.
fn label(req: &RideRequest, vary: Option<f64>) -> String {
    match (&req.vary, vary) {
        (Some((k, _)), Some(v)) => {
            format!("{} = {v}", axis_label(k).split(" [").next().unwrap_or(k))
        }
        _ => String::new(),
    }
}

/// One line per group on stdout: the seat's W_k RMS, its spread and ISO
/// 2631-1's words for it.
fn report(req: &RideRequest, rows: &[RideRow]) {
    let bump = req.road.kind == RoadKind::Bump;
    let metric = |m: &fullcar::ensemble::RideRecord| if bump { m.vdv_seat } else { m.wk_seat };
    for (speed, vary, s) in groups(rows, metric) {
        let what = label(req, vary);
        let head = if what.is_empty() {
            format!("{speed} m/s")
        } else {
            format!("{speed} m/s, {what}")
        };
        match s {
            Some(s) if bump => outln!(
                "{head}: seat VDV = {:.3} m/s^1.75 over the pass ({} members)",
                s.mean,
                s.members
            ),
            Some(s) => outln!(
                "{head}: seat a_w = {:.3} m/s² (sd {:.3}, {} members): {}",
                s.mean,
                s.sd,
                s.members,
                comfort(s.mean)
            ),
            None => outln!("{head}: every member failed: undecided"),
        }
    }
}

fn title(req: &RideRequest) -> String {
    let mut surface = req.road.surface();
    if req.realizations > 1 {
        let first = req.road.seed;
        surface = surface.replace(
            &format!("seed {first}"),
            &format!("seeds {first}–{}", first + req.realizations as u64 - 1),
        );
    }
    format!(
        "ride: {surface}, seat at ({}, {}) m, {} realization{}",
        req.seat.0,
        req.seat.1,
        req.realizations,
        if req.realizations == 1 { "" } else { "s" }
    )
}

/// The metric a figure shows: its value of a record, its axis, and
/// whether ISO 2631-1's comfort bands apply to it.
struct Metric {
    of: fn(&RideRecord) -> f64,
    axis: &'static str,
    comfort: bool,
}

fn largest(v: &[f64; 4]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

/// The metric of `--metric` (or the road's default).
fn metric(args: &RideArgs, kind: RoadKind) -> Metric {
    let chosen = args.metric.unwrap_or(if kind == RoadKind::Bump {
        MetricArg::VdvSeat
    } else {
        MetricArg::WkSeat
    });
    let m = |of: fn(&RideRecord) -> f64, axis, comfort| Metric { of, axis, comfort };
    match chosen {
        MetricArg::WkSeat => m(|r| r.wk_seat, "seat a_w, W_k-weighted RMS [m/s²]", true),
        MetricArg::WkCg => m(
            |r| r.wk_cg,
            "a_w at the centre of gravity, W_k-weighted RMS [m/s²]",
            true,
        ),
        MetricArg::RmsCg => m(
            |r| r.rms_cg,
            "RMS z̈_s at the centre of gravity, unweighted [m/s²]",
            false,
        ),
        MetricArg::WeRoll => m(
            |r| r.we_roll,
            "roll acceleration, W_e-weighted RMS [rad/s²]",
            false,
        ),
        MetricArg::WePitch => m(
            |r| r.we_pitch,
            "pitch acceleration, W_e-weighted RMS [rad/s²]",
            false,
        ),
        MetricArg::VdvSeat => m(|r| r.vdv_seat, "seat VDV [m/s^1.75]", false),
        MetricArg::PeakSeat => m(|r| r.peak_seat, "seat peak |a_w| [m/s²]", false),
        MetricArg::TravelMax => m(
            |r| largest(&r.travel_max),
            "largest suspension travel [m]",
            false,
        ),
        MetricArg::LoadRms => m(
            |r| largest(&r.load_rms),
            "RMS dynamic tire load / static, largest corner [–]",
            false,
        ),
        MetricArg::OffGround => m(
            |r| largest(&r.off_ground),
            "time off the ground, largest corner [–]",
            false,
        ),
    }
}

/// The metric against speed, a curve per value (at most 8, evenly chosen),
/// the band the realizations' range.
fn draw(path: &Path, req: &RideRequest, rows: &[RideRow], metric: &Metric) -> Result<()> {
    let all = groups(rows, metric.of);
    let mut values: Vec<Option<f64>> = Vec::new();
    for (_, v, _) in &all {
        if !values.contains(v) {
            values.push(*v);
        }
    }
    let shown: Vec<Option<f64>> = if values.len() > 8 {
        (0..8).map(|i| values[i * (values.len() - 1) / 7]).collect()
    } else {
        values
    };
    let curves: Vec<RideCurve> = shown
        .iter()
        .map(|v| RideCurve {
            label: label(req, *v),
            points: all
                .iter()
                .filter(|(_, g, _)| g == v)
                .filter_map(|(speed, _, s)| s.map(|s| (*speed, s.mean, s.min, s.max)))
                .collect(),
        })
        .collect();
    // A bump is one event: Annex C rates sustained vibration.
    let bands: &[(f64, &str)] = if metric.comfort && req.road.kind != RoadKind::Bump {
        &COMFORT_BANDS
    } else {
        &[]
    };
    let axis = if req.realizations > 1 {
        format!("{} (band: realizations' range)", metric.axis)
    } else {
        metric.axis.to_string()
    };
    plot_ride(
        path,
        crate::cli::commands::figure_style(),
        &title(req),
        &curves,
        &axis,
        bands,
    )
}

/// The metric's mean over speed × the varied value.
fn draw_map(path: &Path, req: &RideRequest, rows: &[RideRow], metric: &Metric) -> Result<()> {
    let Some((key, values)) = &req.vary else {
        return Ok(());
    };
    let all = groups(rows, metric.of);
    let cells: Vec<Option<f64>> = values
        .iter()
        .flat_map(|v| req.speeds.iter().map(move |s| (*s, *v)))
        .map(|(s, v)| {
            all.iter()
                .find(|(speed, g, _)| *speed == s && *g == Some(v))
                .and_then(|(_, _, sp)| sp.map(|sp| sp.mean))
        })
        .collect();
    let panel = Heatmap {
        caption: title(req)
            .trim_start_matches("ride: ")
            .split(", seat at")
            .next()
            .unwrap_or("")
            .to_string(),
        x: req.speeds.clone(),
        y: values.clone(),
        values: cells,
    };
    plot_heatmap(
        path,
        crate::cli::commands::figure_style(),
        &format!(
            "ride: the mean over {} realization{} (grey: every member failed)",
            req.realizations,
            if req.realizations == 1 { "" } else { "s" }
        ),
        &[panel],
        ("speed [m/s]", &axis_label(key)),
        metric.axis,
        false,
    )
}

/// An adapter without f64 refused for a ride, which has no f32 path: the
/// remedy is the CPU engine (the general refusal's hint offers f32).
fn f64_only(e: anyhow::Error) -> anyhow::Error {
    use fullcar::ensemble::{BackendError, GpuError, Remedy};
    match e.downcast_ref::<BackendError>() {
        Some(BackendError::Gpu(GpuError::NoF64 { adapter })) => BackendError::Refused {
            why: format!("adapter {adapter} does not support f64 in shaders (SHADER_F64), which a ride needs"),
            remedy: Remedy::CpuEngine,
        }
        .into(),
        _ => e,
    }
}

#[cfg(test)]
mod f64_tests {
    /// A ride on an adapter without f64 is pointed to the CPU engine, not
    /// to an f32 it does not have.
    #[test]
    fn a_ride_without_f64_is_sent_to_the_cpu() {
        use fullcar::ensemble::{BackendError, GpuError};
        let e = super::f64_only(
            BackendError::Gpu(GpuError::NoF64 {
                adapter: "card".into(),
            })
            .into(),
        );
        assert_eq!(crate::cli::flag_hint(&e), Some("--backend cpu"));
        assert!(e.to_string().contains("card"), "{e}");
    }
}
