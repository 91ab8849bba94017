//! `fullcar sensitivity`: every parameter scaled over a range at one forcing
//! frequency, each member settled and classified in one ensemble; a CSV, a
//! ranking of the smallest change that makes the response non-chaotic, and
//! a class map.

use super::with_points_bar;
use crate::cli::args::{CommonArgs, EngineArgs, FigureArgs};
use crate::cli::engines::{engine, engine_kind};
use crate::cli::guard;
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{
    check_budget, effective_params, main_targets, require_positive, Targets,
};
use anyhow::{bail, Result};
use clap::Args;
use fullcar::analysis::bifurcation::policy;
use fullcar::analysis::sensitivity::{default_keys, scales, Sensitivity, SensitivityRequest};
use fullcar::analysis::verdict::Class;
use fullcar::output::csv;
use fullcar::output::plot::{plot_class_map, ClassMap};
use fullcar::output::run::Run;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct SensitivityArgs {
    /// Road frequency in Hz whose response is studied (default: the config's
    /// or --set's frequency, else the paper's chaotic 3.4 Hz)
    #[arg(long, allow_hyphen_values = true)]
    pub frequency: Option<f64>,
    /// Smallest scale factor of each parameter
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    pub scale_from: f64,
    /// Largest scale factor of each parameter
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    pub scale_to: f64,
    /// Scale factors per parameter, evenly spaced in ln (an odd count around 1 includes 1)
    #[arg(long, allow_hyphen_values = true, default_value_t = 101)]
    pub count: usize,
    /// Parameters to scale, comma separated (default: every numeric key but frequency)
    #[arg(long, value_delimiter = ',', value_name = "KEY,KEY,...", value_parser = crate::cli::values::key_parser(), hide_possible_values = true)]
    pub params: Vec<crate::cli::values::Key>,
    /// Periods each member runs before the first test
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar::analysis::bifurcation::TRANSIENT)]
    pub transient: u32,
    /// Most periods a member may take before it is "unsettled"
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar::analysis::bifurcation::MAX_PERIODS)]
    pub max_periods: u32,
    /// CSV of every member's verdict; the ranking goes beside it (.ranking.csv)
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Class map: one row per parameter, the scale across (PNG, SVG or PDF by the extension)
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
    SensitivityArgs { count, frequency, max_periods, params, scale_from, scale_to, transient }
    elsewhere [
        vec![("out", why::OUTPUT), ("plot", why::OUTPUT)],
        d::engine(),
        d::common(),
        d::figures(),
    ]
);

/// `sens.csv` → `sens.ranking.csv`.
pub fn ranking_path(out: &Path) -> PathBuf {
    beside(out, "ranking")
}

/// `sens.csv` → `sens.windows.csv`.
pub fn windows_path(out: &Path) -> PathBuf {
    beside(out, "windows")
}

fn beside(out: &Path, what: &str) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or("sensitivity".into(), |s| s.to_string_lossy().to_string());
    out.with_file_name(format!("{stem}.{what}.csv"))
}

pub fn request(common: &CommonArgs, args: &SensitivityArgs) -> Result<SensitivityRequest> {
    let mut base = effective_params(common)?;
    crate::cli::settings::frequency_flag(
        &mut base,
        &common.params,
        args.frequency,
        Some(fullcar::analysis::sensitivity::FREQUENCY),
    )?;
    for (flag, v) in [
        ("--scale-from", args.scale_from),
        ("--scale-to", args.scale_to),
    ] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{flag} {v} must be finite and > 0");
        }
    }
    if args.scale_from >= args.scale_to {
        bail!(
            "--scale-from {} must be below --scale-to {}",
            args.scale_from,
            args.scale_to
        );
    }
    if args.count < 2 {
        bail!("--count {} must be at least 2", args.count);
    }
    require_positive("--max-periods", args.max_periods)?;
    let keys = if args.params.is_empty() {
        default_keys()
    } else {
        let mut keys = Vec::new();
        for k in &args.params {
            let key = k.key;
            if key == "frequency" {
                bail!("--params frequency: the frequency is fixed by --frequency");
            }
            if !keys.contains(&key) {
                keys.push(key);
            }
        }
        keys
    };
    let p = policy(
        crate::cli::settings::steps(common, args.transient),
        args.max_periods,
        0,
    );
    check_budget(&p)?;
    let req = SensitivityRequest {
        base,
        keys,
        scales: scales(args.scale_from, args.scale_to, args.count),
        policy: p,
    };
    req.check()?;
    Ok(req)
}

/// What the study writes: CSV, ranking beside it, figure.
pub fn targets(out: &Path, plot: Option<&Path>) -> Result<Targets> {
    let mut t = main_targets(out, "csv", plot)?;
    t.push((ranking_path(out), "the ranking file".into()));
    t.push((windows_path(out), "the windows file".into()));
    Ok(t)
}

/// Runs the study and writes the files of [`targets`] (reserved in `run`).
pub fn execute(
    req: &SensitivityRequest,
    engine_args: &EngineArgs,
    out: &Path,
    plot: Option<&Path>,
    run: &mut Run,
) -> Result<Sensitivity> {
    let members = req.members();
    let hint = "use a smaller --count or fewer --params";
    guard::check_memory(
        guard::ensemble_bytes(members, 2 * req.policy.window as usize, 0),
        "this sensitivity study",
        hint,
    )?;
    guard::check_disk(out, members as f64 * 150.0, hint)?;
    guard::check_settling(
        members as f64,
        req.policy.max_periods,
        guard::mean_grid_steps(&req.policy.steps, std::iter::once(req.base.frequency)),
        "this sensitivity study",
    )?;
    let mut chosen = engine(engine_args, members)?;
    let s = with_points_bar(members as u64, "sensitivity", |bar| {
        Ok(req.run(chosen.backend.as_mut(), bar)?)
    })?;
    let ranking = s.ranking();
    run.write(out, |w| csv::write_sensitivity(w, &s, &req.base))?;
    run.write(&ranking_path(out), |w| csv::write_ranking(w, &ranking))?;
    run.write(&windows_path(out), |w| csv::write_windows(w, &s))?;
    if let Some(png) = plot {
        let rows: Vec<String> = s.keys.iter().map(|k| k.to_string()).collect();
        let classes: Vec<Class> = s.verdicts.iter().map(|v| v.class).collect();
        let ticks: Vec<(usize, f64)> = (0..s.keys.len())
            .flat_map(|r| {
                let w = s.windows(r);
                let edges: Vec<f64> = w
                    .windows(2)
                    .filter(|p| p[0].class == Class::Chaotic || p[1].class == Class::Chaotic)
                    .map(|p| p[0].to.scale())
                    .collect();
                edges.into_iter().map(move |e| (r, e))
            })
            .collect();
        let title = format!(
            "class at f = {} Hz with one parameter scaled (unscaled: {}; bars: located edges of chaos)",
            req.base.frequency, s.baseline.class
        );
        plot_class_map(
            &run.temp(png)?,
            crate::cli::commands::figure_style(),
            &title,
            &ClassMap {
                rows: &rows,
                values: &s.scales,
                classes: &classes,
                x_desc: "scale factor of the parameter (others unscaled)",
                marker: Some(1.0),
                ticks: &ticks,
            },
        )?;
    }
    Ok(s)
}

/// Says the study's ranking, and where it was written (after the commit).
pub fn report(req: &SensitivityRequest, s: &Sensitivity, out: &Path) {
    let members = req.members();
    outln!(
        "f = {} Hz, all parameters unscaled: {}",
        req.base.frequency,
        s.baseline.class
    );
    outln!(
        "smallest change of each parameter past which the response is settled for at least x{:.2} (thresholds bisected to {:.1} %):",
        1.0 + fullcar::analysis::sensitivity::thresholds::STRETCH_REL,
        100.0 * fullcar::analysis::sensitivity::thresholds::THRESHOLD_REL
    );
    for c in &s.ranking() {
        match c.describe() {
            Some(d) => outln!("  {:<10} {d}", c.key),
            None => outln!(
                "  {:<10} none within x{:.3}..x{:.3}",
                c.key,
                req.scales[0],
                req.scales[req.scales.len() - 1]
            ),
        }
    }
    errln!(
        "located the edges of chaos with {} more members (bisection, and the stretches sampled)",
        s.refined
    );
    errln!(
        "wrote {members} members to {}, the ranking to {} and the windows to {}",
        out.display(),
        ranking_path(out).display(),
        windows_path(out).display()
    );
}

pub fn run(common: &CommonArgs, args: &SensitivityArgs) -> Result<()> {
    let req = request(common, args)?;
    let (out, plot) = (&args.out, args.plot.as_deref());
    let mut pipe = Pipeline::single(out, &targets(out, plot)?)?;
    pipe.identify_single(
        "sensitivity",
        common,
        &req.base,
        Some(engine_kind(&args.engine, req.members())?),
        args,
        serde_json::Value::Null,
    )?;
    let s = execute(&req, &args.engine, out, plot, &mut pipe.run)?;
    // One count per CSV row: the scaled members and the baseline.
    let classes = s
        .verdicts
        .iter()
        .chain([&s.baseline])
        .map(|v| v.class.to_string());
    pipe.finish(classes.collect::<Vec<_>>(), || report(&req, &s, out))
}
