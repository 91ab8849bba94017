//! `fullcar reproduce`: the paper's Figs. 2–4 at its settings — sweeps up and
//! down over 0.01–15 Hz over the period-1 branch continued through its folds
//! (and the period-2 branches born at its doublings), the Poincaré map at
//! 3.4 Hz, the bifurcation diagram over D_N — every point settled, as CSV and
//! PNG; each jump and band edge of the sweeps named by the bifurcation that
//! causes it (`analysis::explain`), or said to have none; a check of how far ±10 %
//! suspension stiffness moves the jumps; which parameter removes the chaos
//! at 3.4 Hz (Fig. 5, beyond the paper); and a summary (text and JSON) that
//! states the science beside the paper's own figures.

use super::{bifurcation, poincare, sensitivity, sweep, with_points_bar};
use crate::cli::args::{CommonArgs, EngineArgs, FigureArgs};
use crate::cli::engines::{engine, engine_kind};
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{effective_params, main_targets, require_positive, Targets};
use anyhow::{bail, Context, Result};
use clap::Args;
use fullcar::analysis::bifurcation::BifurcationRequest;
use fullcar::analysis::branches::{follow, Family};
use fullcar::analysis::chaos::{exponent_of, exponents_of, MAX_PERIODS};
use fullcar::analysis::continuation::{ContinuationRequest, Heading};
use fullcar::analysis::explain::explain;
use fullcar::analysis::grid::{frequency_steps_named, Linspace};
use fullcar::analysis::orbit::{OrbitRequest, MAX_ITERATIONS};
use fullcar::analysis::paper::StiffnessSweep;
use fullcar::analysis::paper::{Evidence, Findings};
use fullcar::analysis::poincare::PoincareRequest;
use fullcar::analysis::sensitivity::{default_keys, scales, SensitivityRequest};
use fullcar::analysis::sweep::{Direction, SweepRequest};
use fullcar::model::Params;
use fullcar::output::parquet::TableFormat;
use fullcar::output::run::Run;
use fullcar::output::summary;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory (created if missing)
    #[arg(long, default_value = "fullcar-out")]
    pub out: PathBuf,
    /// Sweep frequency step in Hz (the paper's 0.001; larger for a quick look)
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.001)]
    pub step: f64,
    /// Number of D_N values in the bifurcation diagram
    #[arg(long, allow_hyphen_values = true, default_value_t = 341)]
    pub count: usize,
    /// Poincaré points (Fig. 3) and per D_N value (Fig. 4 uses 100 unless fewer)
    #[arg(long, allow_hyphen_values = true, default_value_t = 500)]
    pub points: u32,
    /// Scale factors per parameter in Fig. 5 (the sensitivity study)
    #[arg(long, allow_hyphen_values = true, default_value_t = SENSITIVITY_COUNT)]
    pub sensitivity_count: usize,
    /// Settle the sweeps one frequency after another (`sweep --serial`)
    #[arg(long)]
    pub serial: bool,
    #[command(flatten)]
    pub engine: EngineArgs,
    #[command(flatten)]
    pub common: CommonArgs,
    #[command(flatten)]
    pub figures: FigureArgs,
}

determined!(
    ReproduceArgs { count, points, sensitivity_count, serial, step }
    elsewhere [
        vec![("out", why::OUTPUT)],
        d::engine(),
        d::common(),
        d::figures(),
    ]
);

/// The paper's sweep range, Poincaré frequency and D_N range.
pub const SWEEP_FROM: f64 = 0.01;
pub const SWEEP_TO: f64 = 15.0;
pub const POINCARE_FREQUENCY: f64 = 3.4;
pub use fullcar::analysis::paper::D_N_RANGE;
/// The stiffness check: suspension springs scaled together, swept over the
/// range of the paper's jumps and unstable region at a coarser step (the
/// unscaled springs too, so every scale is read at the same step).
pub const STIFFNESS_SCALES: [f64; 3] = [0.9, 1.0, 1.1];
pub use fullcar::analysis::paper::STIFFNESS_RANGE;
pub const STIFFNESS_STEP: f64 = 0.005;
/// Frequencies inside the paper's beat ranges whose exponents are measured
/// (a weakly damped period-1 response beats for a while before it settles).
pub const BEAT_CHECK: [f64; 3] = [7.6, 7.8, 8.0];
/// Scale factors per parameter in reproduce's sensitivity figure (the
/// `sensitivity` command's default is 101).
pub const SENSITIVITY_COUNT: usize = 21;
/// Periods run at 0.01 Hz before the first orbit of the branch is shot for:
/// a period lasts 100 s there and the car follows the road quasi-statically
/// (its slowest free mode decays in about a second), so a few suffice.
pub const BRANCH_TRANSIENT: u32 = 20;
/// Period doublings followed from the period-1 branch: one level, the
/// period-2 branches whose folds end the sweep's period-2 band.
pub const BRANCH_DOUBLINGS: u32 = 1;
/// The continuation's largest arclength step (`continue --ds-max`'s default),
/// also its first: the branch starts from a quasi-static orbit at 0.01 Hz,
/// where a period is 100,000 steps and the branch is straight, so ramping
/// the step up from a tenth would cost five points of the dearest kind (a
/// step too long for the corrector halves anyway); and its point budget per
/// branch (the period-1 branch takes about 1,100).
pub const BRANCH_DS_MAX: f64 = 0.05;
pub const BRANCH_MAX_POINTS: usize = 5000;

/// The period-1 branch over the sweep's range from the orbit at its start,
/// and the period-2 branches born at its doublings.
fn continue_branches(base: Params, common: &CommonArgs) -> Result<Family> {
    let params = Params {
        frequency: SWEEP_FROM,
        ..base
    };
    let start = OrbitRequest {
        params,
        initial: [0.0; 14],
        steps: crate::cli::settings::steps(common, BRANCH_TRANSIENT),
        period: 1,
        max_iterations: MAX_ITERATIONS,
    }
    .run()
    .map_err(|e| anyhow::anyhow!("the period-1 orbit at {SWEEP_FROM} Hz: {e}"))?;
    let request = ContinuationRequest {
        base: params,
        key: "frequency",
        range: (SWEEP_FROM, SWEEP_TO),
        heading: Heading::Up,
        start: start.fixed_point,
        period: 1,
        dt_max: common.run.dt_max,
        min_steps: common.run.min_steps,
        ds: (BRANCH_DS_MAX, BRANCH_DS_MAX * 1e-5, BRANCH_DS_MAX),
        max_points: BRANCH_MAX_POINTS,
    };
    Ok(follow(request, BRANCH_DOUBLINGS)?)
}

fn sweep_request(
    base: Params,
    common: &CommonArgs,
    from: f64,
    to: f64,
    step: f64,
) -> Result<SweepRequest> {
    Ok(SweepRequest {
        base,
        frequencies: frequency_steps_named(from, to, step, crate::cli::settings::SWEEP_FLAGS)?,
        directions: vec![Direction::Up, Direction::Down],
        vary: None,
        policy: sweep::settle_policy(common, 0, fullcar::analysis::sweep::MAX_PERIODS)?,
        slice: None,
    })
}

/// Sweeps with both suspension springs scaled by each of [`STIFFNESS_SCALES`].
fn stiffness_check(
    base: Params,
    common: &CommonArgs,
    args: &ReproduceArgs,
) -> Result<Vec<StiffnessSweep>> {
    let step = STIFFNESS_STEP.max(args.step);
    let reqs = STIFFNESS_SCALES
        .iter()
        .map(|&scale| {
            let p = Params {
                k_sf: base.k_sf * scale,
                k_sr: base.k_sr * scale,
                ..base
            };
            sweep_request(p, common, STIFFNESS_RANGE.0, STIFFNESS_RANGE.1, step)
        })
        .collect::<Result<Vec<_>>>()?;
    // The three scales' sweeps as one ensemble of windows.
    let swept = sweep::settle_together(&reqs, &args.engine, sweep::Mode::of(args.serial))?;
    Ok(STIFFNESS_SCALES
        .iter()
        .zip(swept)
        .map(|(&scale, s)| StiffnessSweep {
            scale,
            step,
            jumps: s.jumps,
            bands: s.bands,
        })
        .collect())
}

pub fn run(common: &CommonArgs, args: &ReproduceArgs) -> Result<()> {
    require_positive("--points", args.points)?;
    if args.sensitivity_count < 2 {
        bail!(
            "--sensitivity-count {} must be at least 2",
            args.sensitivity_count
        );
    }
    if !(args.step.is_finite() && args.step > 0.0) {
        bail!("--step {} must be finite and > 0", args.step);
    }
    let base = effective_params(common)?;
    // Everything that can be refused is refused before the first figure.
    let sweep_req = sweep_request(base, common, SWEEP_FROM, SWEEP_TO, args.step)?;
    let grid = Linspace::new("--count", D_N_RANGE.0, D_N_RANGE.1, args.count)?;
    let at_3_4 = Params {
        frequency: POINCARE_FREQUENCY,
        ..base
    };
    let points = args.points.min(100);
    let bif_req = BifurcationRequest {
        base: at_3_4,
        key: "d_n",
        values: grid.values(),
        points,
        continuation: None,
        initial: [0.0; 14],
        policy: bifurcation::settle_policy(
            common,
            fullcar::analysis::bifurcation::TRANSIENT,
            fullcar::analysis::bifurcation::MAX_PERIODS,
            points,
        )?,
    };
    let sens_req = SensitivityRequest {
        base: at_3_4,
        keys: default_keys(),
        scales: scales(0.5, 2.0, args.sensitivity_count),
        policy: fullcar::analysis::bifurcation::policy(
            crate::cli::settings::steps(common, fullcar::analysis::bifurcation::TRANSIENT),
            fullcar::analysis::bifurcation::MAX_PERIODS,
            0,
        ),
    };
    sens_req.check()?;
    if args.out.exists() && !args.out.is_dir() {
        bail!(
            "--out {} is a file; reproduce writes its figures into a folder",
            args.out.display()
        );
    }
    let created = fullcar::output::atomic::make_folders(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let requests = Requests {
        sweep: sweep_req,
        bifurcation: bif_req,
        sensitivity: sens_req,
        at_3_4,
    };
    let result = reproduce(common, args, base, &requests);
    if result.is_err() {
        // Nothing was written: the folders this run made go too.
        fullcar::output::atomic::remove_made_folders(&created);
    } else {
        fullcar::output::atomic::forget_folders(&created);
    }
    result
}

/// The figures' requests, validated before any work.
struct Requests {
    sweep: SweepRequest,
    bifurcation: BifurcationRequest,
    sensitivity: SensitivityRequest,
    at_3_4: Params,
}

/// Every file reproduce writes in `dir`.
fn targets(dir: &Path) -> Result<Targets> {
    let fig = |name: &str| {
        (
            dir.join(format!("{name}.csv")),
            dir.join(format!("{name}.png")),
        )
    };
    let (s, sp) = fig("fig2_sweep");
    let (c, cp) = fig("fig2_branches");
    let (p, pp) = fig("fig3_poincare");
    let (b, bp) = fig("fig4_bifurcation");
    let (f, fp) = fig("fig5_sensitivity");
    let mut t = sweep::targets(&s, TableFormat::Csv, Some(&sp), false)?;
    t.extend(main_targets(&c, "csv", Some(&cp))?);
    t.push((
        super::continuation::points_path(&c),
        "the bifurcation points file".into(),
    ));
    t.extend(main_targets(&p, "csv", Some(&pp))?);
    t.extend(main_targets(&b, "csv", Some(&bp))?);
    t.extend(sensitivity::targets(&f, Some(&fp))?);
    t.push((dir.join("overview.png"), "the overview".into()));
    t.push((dir.join("summary.txt"), "the summary".into()));
    t.push((dir.join("summary.json"), "the JSON summary".into()));
    Ok(t)
}

fn reproduce(common: &CommonArgs, args: &ReproduceArgs, base: Params, r: &Requests) -> Result<()> {
    let dir = &args.out;
    let mut pipe = Pipeline::single_at(&dir.join("run.json"), &targets(dir)?)?;
    pipe.identify_single(
        "reproduce",
        common,
        &base,
        Some(engine_kind(&args.engine, r.sweep.member_count())?),
        args,
        serde_json::Value::Null,
    )?;
    let run = &mut pipe.run;
    let (sweep_req, bif_req, sens_req, at_3_4) =
        (&r.sweep, &r.bifurcation, &r.sensitivity, r.at_3_4);
    let all = Instant::now();
    let mut timing = Vec::new();

    let started = Instant::now();
    let family = continue_branches(base, common)?;
    write_branches(run, dir, &family, base)?;
    timing.push(("fig2_branches", started.elapsed().as_secs_f64()));

    let started = Instant::now();
    let how = sweep::Settling {
        engine: &args.engine,
        mode: sweep::Mode::of(args.serial),
    };
    let swept = sweep::execute(
        sweep_req,
        how,
        &dir.join("fig2_sweep.csv"),
        None,
        None,
        run,
        TableFormat::Csv,
    )?;
    let drawn: Vec<_> = family
        .branches
        .iter()
        .map(|b| (b.period, &b.branch))
        .collect();
    sweep::draw(
        &run.temp(&dir.join("fig2_sweep.png"))?,
        sweep_req,
        &swept.rows,
        &drawn,
        &fullcar::output::plot::PAPER_PANELS,
    )?;
    let explained = explain(&swept.rows, &swept.jumps, &swept.bands, &family);
    timing.push(("fig2_sweep", started.elapsed().as_secs_f64()));

    let started = Instant::now();
    let poincare_req = PoincareRequest {
        params: at_3_4,
        initial: [0.0; 14],
        steps: crate::cli::settings::steps(common, 300),
        points: args.points,
    };
    let map = poincare::execute(
        &poincare_req,
        &args.engine,
        &dir.join("fig3_poincare.csv"),
        Some(&dir.join("fig3_poincare.png")),
        run,
    )?;
    let policy =
        fullcar::analysis::chaos::policy(crate::cli::settings::steps(common, 100), MAX_PERIODS);
    let mut chosen = engine(&args.engine, 1)?;
    let at_3_4_cell = with_points_bar(1, "3.4 Hz", |bar| {
        Ok(exponent_of(
            chosen.backend.as_mut(),
            at_3_4,
            [0.0; 14],
            &policy,
            bar,
        )?)
    })?;
    timing.push(("fig3_poincare", started.elapsed().as_secs_f64()));

    let started = Instant::now();
    let beat_params: Vec<Params> = BEAT_CHECK
        .iter()
        .map(|&f| Params {
            frequency: f,
            ..base
        })
        .collect();
    let beats = with_points_bar(BEAT_CHECK.len() as u64, "beat check", |bar| {
        Ok(exponents_of(
            chosen.backend.as_mut(),
            &beat_params,
            [0.0; 14],
            &policy,
            bar,
        )?)
    })?;
    timing.push(("beat_check", started.elapsed().as_secs_f64()));

    let started = Instant::now();
    let (classes, bif_points) = bifurcation::execute(
        bif_req,
        &args.engine,
        &dir.join("fig4_bifurcation.csv"),
        Some(&dir.join("fig4_bifurcation.png")),
        None,
        run,
        bifurcation::Table {
            entries: fullcar::model::DOF,
            format: TableFormat::Csv,
        },
    )?;
    timing.push(("fig4_bifurcation", started.elapsed().as_secs_f64()));
    let overview = fullcar::output::plot::Overview {
        rows: &swept.rows,
        branches: &drawn,
        poincare: (
            &map.points,
            format!("Poincare map at {POINCARE_FREQUENCY} Hz"),
        ),
        bifurcation: (
            &bif_points,
            fullcar::model::params::axis_label("d_n"),
            format!("bifurcation over D_N at {POINCARE_FREQUENCY} Hz"),
        ),
    };
    fullcar::output::plot::plot_overview(
        &run.temp(&dir.join("overview.png"))?,
        crate::cli::commands::figure_style(),
        &overview,
        &format!(
            "Figs. 2-4 at A = {} m, alpha = {} deg, beta = {} deg",
            base.amplitude, base.alpha, base.beta
        ),
    )?;

    let started = Instant::now();
    let stiffness = stiffness_check(base, common, args)?;
    timing.push(("stiffness_check", started.elapsed().as_secs_f64()));

    let started = Instant::now();
    let sens = sensitivity::execute(
        sens_req,
        &args.engine,
        &dir.join("fig5_sensitivity.csv"),
        Some(&dir.join("fig5_sensitivity.png")),
        run,
    )?;
    timing.push(("fig5_sensitivity", started.elapsed().as_secs_f64()));
    timing.push(("total", all.elapsed().as_secs_f64()));

    let findings = Findings::new(&Evidence {
        base,
        dt_max: common.run.dt_max,
        min_steps: common.run.min_steps,
        step: args.step,
        rows: &swept.rows,
        jumps: &swept.jumps,
        bands: &swept.bands,
        windows: swept.windows,
        family: &family,
        explained: &explained,
        at_3_4: at_3_4_cell,
        beats: BEAT_CHECK.iter().copied().zip(beats).collect(),
        classes: &classes,
        stiffness: &stiffness,
        ranking: sens.ranking(),
        baseline: sens.baseline.class,
        timing,
    });
    let text = summary::text(&findings);
    let json = summary::json(&findings)?;
    run.write(&dir.join("summary.txt"), |w| {
        Ok(w.write_all(text.as_bytes())?)
    })?;
    run.write(&dir.join("summary.json"), |w| {
        Ok(serde_json::to_writer_pretty(w, &json)?)
    })?;
    let classes = (classes.classes.iter().map(|c| format!("fig4 {c}")))
        .chain(swept.rows.iter().map(|row| format!("fig2 {}", row.class)));
    pipe.finish(classes.collect::<Vec<_>>(), || {
        sensitivity::report(sens_req, &sens, &dir.join("fig5_sensitivity.csv"));
        out!("{text}");
        errln!(
            "wrote Figs. 2-5, summary.txt, summary.json and run.json to {}",
            dir.display()
        );
    })
}

/// The continued branches as `fig2_branches.csv`, `.points.json` and `.png`.
fn write_branches(run: &mut Run, dir: &Path, family: &Family, base: Params) -> Result<()> {
    let csv = dir.join("fig2_branches.csv");
    let branches = &family.branches;
    run.write(&csv, |w| {
        super::continuation::write_branches(w, "frequency", branches)
    })?;
    let json = super::continuation::points_json(
        "frequency",
        (SWEEP_FROM, SWEEP_TO),
        BRANCH_MAX_POINTS,
        branches,
    );
    run.write(&super::continuation::points_path(&csv), |w| {
        Ok(serde_json::to_writer_pretty(w, &json)?)
    })?;
    let drawn: Vec<_> = branches.iter().map(|b| (b.period, &b.branch)).collect();
    let title = format!(
        "the period-1 branch over {SWEEP_FROM}-{SWEEP_TO} Hz and the period-2 branches of its doublings: A = {} m",
        base.amplitude
    );
    fullcar::output::plot::plot_branch(
        &run.temp(&dir.join("fig2_branches.png"))?,
        crate::cli::commands::figure_style(),
        "frequency [Hz]",
        &drawn,
        &title,
    )?;
    for b in branches {
        for p in &b.branch.points {
            run.count(format!("fig2 branch {}", p.stability.name()), 1);
        }
    }
    Ok(())
}
