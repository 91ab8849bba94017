//! `fullcar sweep`: continuation sweeps up and down, many at once with
//! `--vary`, each frequency settled; CSV, jumps and bands beside it, and
//! response curves or heat maps.

use super::with_points_bar;
use crate::cli::args::{CommonArgs, EngineArgs, EnsembleArgs};
use crate::cli::engines::{cpu_engines, engine};
use crate::cli::guard;
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{
    check_budget, effective_params, main_targets, require_positive, shard_range, table_format,
    Targets,
};
use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use fullcar::analysis::grid::frequency_steps_named;
use fullcar::analysis::journal::Journal;
use fullcar::analysis::sweep::{
    detect_bands, detect_jumps, policy, Band, Direction, Jump, SweepRequest, SweepRow,
};
use fullcar::analysis::verdict::Class;
use fullcar::analysis::windows::{self, WindowReport};
use fullcar::model::params::axis_label;
use fullcar::output::csv;
use fullcar::output::parquet::TableFormat;
use fullcar::output::plot::{plot_heatmap, plot_sweep, Heatmap};
use fullcar::output::run::Run;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DirectionArg {
    Up,
    Down,
    Both,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Lowest frequency in Hz
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    pub from: f64,
    /// Highest frequency in Hz
    #[arg(long, default_value_t = 15.0, allow_hyphen_values = true)]
    pub to: f64,
    /// Frequency step in Hz
    #[arg(long, default_value_t = 0.001, allow_hyphen_values = true)]
    pub step: f64,
    /// Sweep direction: up (increasing frequency), down, or both as separate tracks
    #[arg(long, value_enum, default_value_t = DirectionArg::Both)]
    pub direction: DirectionArg,
    /// Panels of the response figure, comma separated: any of z_s, phi, theta, z_ufl, z_ufr, z_url, z_urr, or `all` (default: the paper's z_s,phi,theta,z_ufl)
    #[arg(long, value_delimiter = ',', value_name = "NAME,NAME,...", value_parser = crate::cli::values::panel_parser(), hide_possible_values = true)]
    pub vars: Vec<crate::cli::values::Panel>,
    /// Periods run at each frequency before the first test (each frequency
    /// then runs until its verdict is decided)
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub transient: u32,
    /// Most periods one frequency may take before it is "unsettled"
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar::analysis::sweep::MAX_PERIODS)]
    pub max_periods: u32,
    /// Start every frequency where the previous one ended (the paper's
    /// procedure), never from the secant through the two previous settled
    /// period-1 states
    #[arg(long)]
    pub no_predictor: bool,
    /// Settle each sweep one frequency after another, as one track, instead
    /// of as windows side by side whose junctions are checked (the serial
    /// procedure; the windowed one gives its verdicts, docs/VERDICTS.md)
    #[arg(long)]
    pub serial: bool,
    /// Run COUNT sweeps at once, one per value of KEY: KEY=FROM:TO:COUNT
    #[arg(long, value_name = "KEY=FROM:TO:COUNT", value_parser = crate::cli::values::vary)]
    pub vary: Option<crate::cli::values::Vary>,
    /// Table to write: one row per track and frequency (jumps and bands beside it, as CSV)
    #[arg(long, value_name = "FILE.csv|parquet")]
    pub out: PathBuf,
    /// Response curves (or, with --vary, heat maps per direction); PNG, SVG or PDF by the extension
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub ensemble: EnsembleArgs,
}

determined!(
    SweepArgs { direction, from, max_periods, no_predictor, serial, step, to, transient, vary }
    elsewhere [
        vec![("vars", why::FIGURE)],
        d::ensemble(),
    ]
);

/// Validates the flags into a request.
pub fn request(common: &CommonArgs, args: &SweepArgs) -> Result<SweepRequest> {
    let base = effective_params(common)?;
    require_positive("--max-periods", args.max_periods)?;
    crate::cli::settings::varied_key(
        &common.params,
        "frequency",
        "sweep varies frequency from --from to --to",
    )?;
    let vary = match &args.vary {
        Some(v) => {
            let (key, range) = (v.key()?, v.grid);
            if key == "frequency" {
                bail!("--vary frequency: the frequency is the sweep's own axis; vary another key");
            }
            crate::cli::settings::varied_key(&common.params, key, &format!("--vary varies {key}"))?;
            for v in [range.from, range.to] {
                base.clone()
                    .set(key, &fullcar::model::params::Value::Number(v))
                    .map_err(|e| anyhow::anyhow!("--vary: {e}"))?;
            }
            Some((key, range.values()))
        }
        None => None,
    };
    Ok(SweepRequest {
        base,
        frequencies: frequency_steps_named(
            args.from,
            args.to,
            args.step,
            crate::cli::settings::SWEEP_FLAGS,
        )?,
        directions: match args.direction {
            DirectionArg::Up => vec![Direction::Up],
            DirectionArg::Down => vec![Direction::Down],
            DirectionArg::Both => vec![Direction::Up, Direction::Down],
        },
        vary,
        policy: fullcar::analysis::settle::Policy {
            predictor: !args.no_predictor,
            ..settle_policy(common, args.transient, args.max_periods)?
        },
        slice: None,
    })
}

/// The sweep's settling policy, refused with the flags' names where they do not fit.
pub fn settle_policy(
    common: &CommonArgs,
    transient: u32,
    max_periods: u32,
) -> Result<fullcar::analysis::settle::Policy> {
    let p = policy(crate::cli::settings::steps(common, transient), max_periods);
    check_budget(&p)?;
    Ok(p)
}

/// `run.csv` → `run.jumps.csv`.
pub fn jumps_path(out: &Path) -> PathBuf {
    beside(out, "jumps")
}

/// `run.csv` → `run.bands.csv`.
pub fn bands_path(out: &Path) -> PathBuf {
    beside(out, "bands")
}

fn beside(out: &Path, what: &str) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or("sweep".into(), |s| s.to_string_lossy().to_string());
    out.with_file_name(format!("{stem}.{what}.csv"))
}

/// What a sweep found.
pub struct Swept {
    pub rows: Vec<SweepRow>,
    pub jumps: Vec<Jump>,
    pub bands: Vec<Band>,
    /// How its windows went (None: settled serially).
    pub windows: Option<WindowReport>,
}

/// How a sweep's tracks are settled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// As windows side by side, junctions checked (`analysis::windows`).
    Windows,
    /// One frequency after another (`--serial`).
    Serial,
}

impl Mode {
    /// `--serial` or not.
    pub fn of(serial: bool) -> Mode {
        if serial {
            Mode::Serial
        } else {
            Mode::Windows
        }
    }
}

/// Settles the sweep and reads its jumps and bands, writing no output (but
/// recording its verdicts in `journal`).
pub fn settle(
    req: &SweepRequest,
    engine_args: &EngineArgs,
    journal: Option<&Journal>,
    mode: Mode,
) -> Result<Swept> {
    let (rows, windows) = match mode {
        Mode::Serial => (settle_rows(req, engine_args, journal)?, None),
        Mode::Windows => {
            let (rows, report) = settle_windows(req, engine_args, journal)?;
            (rows, Some(report))
        }
    };
    let jumps = detect_jumps(&rows);
    let bands = detect_bands(&rows);
    Ok(Swept {
        rows,
        jumps,
        bands,
        windows,
    })
}

/// Settles several sweeps (one policy) as windows together on the chosen
/// engine, or one after another with `Mode::Serial`; what each found.
pub fn settle_together(
    reqs: &[SweepRequest],
    engine_args: &EngineArgs,
    mode: Mode,
) -> Result<Vec<Swept>> {
    if mode == Mode::Serial {
        return reqs
            .iter()
            .map(|r| settle(r, engine_args, None, mode))
            .collect();
    }
    let points: u64 = reqs.iter().map(SweepRequest::total_points).sum();
    let width = (points as usize / windows::MIN_WINDOW_POINTS).min(windows::MAX_WINDOWS);
    let mut chosen = engine(engine_args, width)?;
    let (rows, report) = with_points_bar(points, "sweeps", |bar| {
        Ok(SweepRequest::run_windowed_together(
            reqs,
            chosen.backend.as_mut(),
            bar,
        )?)
    })?;
    errln!("{}", windows_line(&report));
    Ok(rows
        .into_iter()
        .map(|rows| Swept {
            jumps: detect_jumps(&rows),
            bands: detect_bands(&rows),
            rows,
            windows: Some(report),
        })
        .collect())
}

/// Settles the sweep's tracks as windows on the chosen engine, and says
/// how its junctions went.
fn settle_windows(
    req: &SweepRequest,
    engine_args: &EngineArgs,
    journal: Option<&Journal>,
) -> Result<(Vec<SweepRow>, WindowReport)> {
    let width =
        (req.total_points() as usize / windows::MIN_WINDOW_POINTS).min(windows::MAX_WINDOWS);
    let mut chosen = engine(engine_args, width)?;
    let (rows, report) = with_points_bar(req.total_points(), "sweep", |bar| {
        Ok(req.run_windowed(chosen.backend.as_mut(), bar, journal)?)
    })?;
    errln!("{}", windows_line(&report));
    Ok((rows, report))
}

/// "1024 windows after a coarse pass of 246 points; junctions: 980 on one
/// orbit, 30 statistical, 13 windows run again (4 rounds)".
pub fn windows_line(r: &WindowReport) -> String {
    format!(
        "settled as {} windows after a coarse pass of {} points; junctions: {} on one orbit, {} aperiodic by their statistics, {} windows run again from the serial state ({} rounds)",
        r.windows, r.coarse_points, r.held, r.statistical, r.rerun, r.rounds
    )
}

/// Settles the sweep's tracks: on one CPU engine per track (up to the
/// threads) when the CPU runs it, else on the chosen engine.
fn settle_rows(
    req: &SweepRequest,
    engine_args: &EngineArgs,
    journal: Option<&Journal>,
) -> Result<Vec<SweepRow>> {
    let mut chosen = engine(engine_args, req.member_count())?;
    let bar_total = req.total_points();
    let engines = if chosen.on_cpu && req.member_count() > 1 {
        cpu_engines(engine_args.threads, req.member_count())?
    } else {
        Vec::new()
    };
    let parallel = engines.len() > 1;
    if parallel {
        errln!(
            "settling {} sweeps on {} CPU engines at once",
            req.member_count(),
            engines.len()
        );
    }
    let rows = with_points_bar(bar_total, "sweep", |bar| {
        Ok(if parallel {
            req.run_parallel(engines, bar, journal)?
        } else {
            req.run_with(chosen.backend.as_mut(), bar, journal)?
        })
    })?;
    Ok(rows)
}

/// What a sweep writes: CSV, jumps and bands beside it, figure; and, when
/// not a shard, the jumps and bands as JSON.
pub fn targets(
    out: &Path,
    format: TableFormat,
    plot: Option<&Path>,
    sharded: bool,
) -> Result<Targets> {
    let mut t = main_targets(out, format.extension(), plot)?;
    t.push((jumps_path(out), "the jumps file".into()));
    t.push((bands_path(out), "the bands file".into()));
    if !sharded {
        t.push((summary_path(out), "the sweep's JSON summary".into()));
    }
    Ok(t)
}

/// `run.csv` → `run.summary.json`.
pub fn summary_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or("sweep".into(), |s| s.to_string_lossy().to_string());
    out.with_file_name(format!("{stem}.summary.json"))
}

/// How a sweep is settled: on which engine, and as windows or serially.
pub struct Settling<'a> {
    pub engine: &'a EngineArgs,
    pub mode: Mode,
}

/// Runs the sweep and writes the files of [`targets`] (reserved in `run`).
pub fn execute(
    req: &SweepRequest,
    how: Settling,
    out: &Path,
    plot: Option<(&Path, &[usize])>,
    journal: Option<&Journal>,
    run: &mut Run,
    format: TableFormat,
) -> Result<Swept> {
    let hint = "use a larger --step or fewer --vary values";
    let rows = (req.member_count() * req.frequencies.len()) as f64;
    let window = req.policy.window as usize * req.member_count();
    guard::check_memory(
        rows * 160.0 + guard::ensemble_bytes(req.member_count(), window, 0),
        "this sweep",
        hint,
    )?;
    guard::check_disk(out, rows * 300.0, hint)?;
    // Every point run to its budget, at its own steps per period.
    let per_period = guard::mean_grid_steps(&req.policy.steps, req.frequencies.iter().copied());
    guard::check_settling(rows, req.policy.max_periods, per_period, "this sweep")?;
    let Swept {
        rows,
        jumps,
        bands,
        windows,
    } = settle(req, how.engine, journal, how.mode)?;
    let key = req.vary.as_ref().map(|(k, _)| *k);
    run.write_table(out, format, &csv::sweep_table(key), &rows)?;
    run.write(&jumps_path(out), |w| csv::write_jumps(w, key, &jumps))?;
    run.write(&bands_path(out), |w| csv::write_bands(w, key, &bands))?;
    if run.has(&summary_path(out)) {
        let mut json = summary_json(key, &rows, &jumps, &bands);
        json["windows"] = serde_json::to_value(windows)?;
        run.write(&summary_path(out), |w| {
            Ok(serde_json::to_writer_pretty(w, &json)?)
        })?;
    }
    if let Some((png, panels)) = plot {
        draw(&run.temp(png)?, req, &rows, &[], panels)?;
    }
    report(&rows, &jumps, &bands, key);
    errln!(
        "wrote {} rows to {}, {} jumps to {} and {} bands to {}",
        rows.len(),
        out.display(),
        jumps.len(),
        jumps_path(out).display(),
        bands.len(),
        bands_path(out).display()
    );
    Ok(Swept {
        rows,
        jumps,
        bands,
        windows,
    })
}

/// The jumps, bands and rows per class, as JSON.
fn summary_json(
    key: Option<&str>,
    rows: &[SweepRow],
    jumps: &[Jump],
    bands: &[Band],
) -> serde_json::Value {
    use serde_json::json;
    let mut classes = std::collections::BTreeMap::<String, usize>::new();
    for r in rows {
        *classes.entry(r.class.to_string()).or_default() += 1;
    }
    json!({
        "vary": key,
        "rows": rows.len(),
        "classes": classes,
        "jumps": jumps.iter().map(|j| json!({
            "direction": j.direction.name(),
            "vary_value": j.vary,
            "f_before": j.f_before,
            "f_after": j.f_after,
            "max_z_s_before": j.before,
            "max_z_s_after": j.after,
            "class_before": j.class_before.to_string(),
            "class_after": j.class_after.to_string(),
        })).collect::<Vec<_>>(),
        "bands": bands.iter().map(|b| json!({
            "direction": b.direction.name(),
            "vary_value": b.vary,
            "from": b.from,
            "to": b.to,
            "class": b.label(),
            "rows_per_class": b.classes.iter().map(|(c, n)| (c.to_string(), *n)).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

/// The sweep's figure (response curves over `branches`, or heat maps with `--vary`).
pub fn draw(
    path: &Path,
    req: &SweepRequest,
    rows: &[SweepRow],
    branches: &[(u32, &fullcar::analysis::continuation::Branch)],
    panels: &[usize],
) -> Result<()> {
    let p = &req.base;
    let title = format!(
        "frequency response: A = {} m, alpha = {} deg, beta = {} deg",
        p.amplitude, p.alpha, p.beta
    );
    let Some((key, values)) = &req.vary else {
        return plot_sweep(
            path,
            crate::cli::commands::figure_style(),
            rows,
            &format!("{title}, D_N = {}", p.d_n),
            branches,
            panels,
        );
    };
    // Rows come track by track (direction-major, then value), each track in
    // sweep order: cell (value, frequency) of a direction is found by index.
    let nf = req.frequencies.len();
    let panels: Vec<Heatmap> = req
        .directions
        .iter()
        .enumerate()
        .map(|(di, d)| {
            let track = |vi: usize| &rows[(di * values.len() + vi) * nf..][..nf];
            Heatmap {
                caption: format!("sweep {}", d.name()),
                x: req.frequencies.clone(),
                y: values.clone(),
                values: (0..values.len())
                    .flat_map(|vi| {
                        (0..nf).map(move |fi| {
                            let r = &track(vi)[if *d == Direction::Down {
                                nf - 1 - fi
                            } else {
                                fi
                            }];
                            (!matches!(r.class, Class::Failed(_))).then_some(r.max_abs[0])
                        })
                    })
                    .collect(),
            }
        })
        .collect();
    plot_heatmap(
        path,
        crate::cli::commands::figure_style(),
        &title,
        &panels,
        ("frequency [Hz]", &axis_label(key)),
        "max |z_s| [m]",
        false,
    )
}

fn at(key: Option<&str>, vary: Option<f64>) -> String {
    match (key, vary) {
        (Some(k), Some(v)) => format!(" at {k} = {v}"),
        _ => String::new(),
    }
}

fn report(rows: &[SweepRow], jumps: &[Jump], bands: &[Band], key: Option<&str>) {
    let failed = rows
        .iter()
        .filter(|r| matches!(r.class, Class::Failed(_)))
        .count();
    if failed > 0 {
        errln!(
            "warning: {failed} of {} rows are from failed members (status column); the next frequency restarts from rest",
            rows.len()
        );
    }
    let unsettled = rows.iter().filter(|r| r.class == Class::Unsettled).count();
    if unsettled > 0 {
        errln!(
            "note: {unsettled} of {} rows are unsettled within --max-periods (class column)",
            rows.len()
        );
    }
    for j in jumps {
        outln!(
            "jump ({}{}): {} Hz -> {} Hz, settled max |z_s| {:.4} m ({}) -> {:.4} m ({})",
            j.direction.name(),
            at(key, j.vary),
            j.f_before,
            j.f_after,
            j.before,
            j.class_before,
            j.after,
            j.class_after
        );
    }
    for b in bands {
        outln!(
            "band ({}{}): {} Hz -> {} Hz, {} ({})",
            b.direction.name(),
            at(key, b.vary),
            b.from,
            b.to,
            b.label(),
            b.composition()
        );
    }
}

/// `--vars`: the figure's panels by name (the paper's four without it).
pub fn panels(names: &[crate::cli::values::Panel]) -> Result<Vec<usize>> {
    match names {
        [] => Ok(fullcar::output::plot::PAPER_PANELS.to_vec()),
        [one] => Ok(one.indices.clone()),
        _ => match names.iter().find(|p| p.indices.len() > 1) {
            Some(all) => bail!("--vars {all} stands alone: it shows every displacement"),
            None => Ok(names.iter().map(|p| p.indices[0]).collect()),
        },
    }
}

pub fn run(common: &CommonArgs, args: &SweepArgs) -> Result<()> {
    if !args.vars.is_empty() && (args.plot.is_none() || args.vary.is_some()) {
        bail!("--vars chooses the panels of a single sweep's --plot (with --vary the heat maps show max |z_s|)");
    }
    let panels = panels(&args.vars)?;
    let mut req = request(common, args)?;
    let total = req.total_members();
    let shard = shard_range(&args.ensemble.shard, total, args.plot.as_deref())?;
    if let Some((_, tracks)) = &shard {
        req = req.slice(tracks.clone());
    }
    let (out, plot) = (&args.out, args.plot.as_deref());
    let format = table_format(args.ensemble.format, &args.out, shard.is_some())?;
    let targets = targets(out, format, plot, shard.is_some())?;
    let (jumps, bands) = (jumps_path(out), bands_path(out));
    let sharded = [out.as_path(), jumps.as_path(), bands.as_path()];
    let mut pipe = Pipeline::start(out, &targets, &sharded, shard, total)?;
    pipe.identify(
        "sweep",
        common,
        &req.base,
        &args.ensemble.engine,
        req.member_count(),
        args,
        serde_json::Value::Null,
        &args.ensemble.checkpoint,
    )?;
    let (run, journal) = pipe.run_and_journal();
    let how = Settling {
        engine: &args.ensemble.engine,
        mode: Mode::of(args.serial),
    };
    let swept = execute(
        &req,
        how,
        out,
        plot.map(|p| (p, panels.as_slice())),
        journal,
        run,
        format,
    )?;
    pipe.commit(swept.rows.iter().map(|r| r.class.to_string()), None)
}
