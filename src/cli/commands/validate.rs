//! `fullcar validate`: the built-in ensemble settled on the CPU reference and
//! on the GPU, a table of deviations by the reference's member classes, each
//! against its tolerance with its margin, and a verdict.

use super::{with_bar, with_points_bar};
use crate::cli::args::{CommonArgs, PrecisionArg, RunArgs};
use crate::cli::settings::{check_budget, precision, require_positive};
use anyhow::{bail, Context, Result};
use clap::Args;
use fullcar::analysis::validate::{builtin_cases, compare, policy, settle_cases, ClassRow, KS_TOL};
use fullcar::analysis::validate_ride::{compare_rides, ride_cases, RIDE_REL};
use fullcar::backend::gpu::{GpuBackend, GpuOptions};
use fullcar::backend::CpuBackend;
use fullcar::ensemble::{Backend, Precision, RideRecord};
use fullcar::integrate::lyapunov::CONFIDENCE_SIGMAS;

#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// GPU arithmetic to validate
    #[arg(long, value_enum, default_value_t = PrecisionArg::F32)]
    pub precision: PrecisionArg,
    /// Initial states per parameter set
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar_defaults::PER_GROUP)]
    pub per_set: usize,
    /// Periods each member runs before the first test
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar_defaults::TRANSIENT)]
    pub transient: u32,
    /// Most periods a member may take before it is "unsettled"
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar_defaults::MAX_PERIODS)]
    pub max_periods: u32,
    #[command(flatten)]
    pub run: RunArgs,
}

mod fullcar_defaults {
    use fullcar::analysis::validate as v;
    pub const PER_GROUP: usize = v::DEFAULT_PER_GROUP;
    pub const TRANSIENT: u32 = v::DEFAULT_TRANSIENT;
    pub const MAX_PERIODS: u32 = v::DEFAULT_MAX_PERIODS;
}

fn cell(v: Option<f64>, tol: Option<f64>) -> String {
    match (v, tol) {
        (Some(x), Some(t)) if x.is_finite() => format!("{x:.2e} (tol {t:.0e})"),
        (Some(x), None) if x.is_finite() => format!("{x:.3}"),
        (Some(_), _) => "class differs".into(),
        (None, _) => "-".into(),
    }
}

fn print_table(rows: &[ClassRow]) {
    outln!(
        "{:<28} {:>7} {:>10}  {:>24}  {:>16}  {:>10}  verdict",
        "class (reference)",
        "members",
        "same class",
        "orbit dev [m]",
        "exponent diff [σ]",
        "KS dist"
    );
    for r in rows {
        outln!(
            "{:<28} {:>7} {:>10}  {:>24}  {:>16}  {:>10}  {}",
            r.class,
            r.members,
            r.same_class,
            cell(r.point_dev, r.point_tol),
            cell(r.exponent_sigmas, None),
            cell(r.ks, None),
            match (r.pass, r.note) {
                (true, Some(note)) => format!("pass ({note})"),
                (true, None) => "pass".into(),
                (false, _) => "FAIL".into(),
            }
        );
    }
}

pub fn run(common: &CommonArgs, args: &ValidateArgs) -> Result<()> {
    require_positive("--max-periods", args.max_periods)?;
    if args.per_set == 0 {
        bail!("--per-set = 0 must be at least 1");
    }
    let p = policy(
        crate::cli::settings::steps(common, args.transient),
        args.max_periods,
    );
    check_budget(&p)?;
    let groups = builtin_cases(1).len();
    crate::cli::guard::check_memory(
        2.0 * crate::cli::guard::ensemble_bytes(
            groups.saturating_mul(args.per_set),
            2 * p.window as usize,
            0,
        ),
        "this validation",
        "use a smaller --per-set",
    )?;
    let cases = builtin_cases(args.per_set);
    let tested_precision = precision(args.precision);
    let mut gpu = GpuBackend::new(GpuOptions {
        precision: tested_precision,
        ..Default::default()
    })
    .context("validate compares the GPU with the CPU and needs a GPU adapter")?;
    let mut cpu = CpuBackend::from_settings(&crate::cli::env::engine_settings(0)?)?;
    let run = |b: &mut dyn Backend, label: &str| -> Result<_> {
        with_points_bar(cases.len() as u64, label, |bar| {
            Ok(settle_cases(b, &cases, &p, bar)?)
        })
    };
    let reference = run(&mut cpu, "cpu f64")?;
    let tested = run(&mut gpu, "gpu")?;
    outln!(
        "{} members, each settled: reference {} vs {}",
        cases.len(),
        cpu.describe(),
        gpu.describe()
    );
    outln!(
        "tolerances: periodic orbits point by point (per precision, below); aperiodic groups: the mean exponent within {CONFIDENCE_SIGMAS} combined standard errors, and the Poincare values' KS distance at most {KS_TOL}"
    );
    let rows = compare(&cases, &reference, &tested, tested_precision);
    print_table(&rows);
    let rides = validate_rides(&mut cpu, gpu, tested_precision)?;
    if rows.iter().all(|r| r.pass) && rides {
        outln!("verdict: PASS");
        Ok(())
    } else {
        bail!("validation FAILED: the GPU differs from the CPU reference beyond tolerance")
    }
}

/// The built-in ride stage on the CPU and on the GPU's ride kernel (f64:
/// `gpu` itself where it was opened in f64, else one opened so), a row per
/// road kind; whether all passed. An adapter without f64 has no ride path,
/// and is said to have none.
fn validate_rides(cpu: &mut CpuBackend, gpu: GpuBackend, precision: Precision) -> Result<bool> {
    let (names, stage) = ride_cases()?;
    let mut gpu = if precision == Precision::F64 {
        gpu
    } else {
        drop(gpu);
        match GpuBackend::new(GpuOptions {
            precision: Precision::F64,
            ..Default::default()
        }) {
            Ok(g) => g,
            Err(e) => {
                outln!("roads: not compared: the GPU's ride kernel runs in f64 and this adapter cannot ({e})");
                return Ok(true);
            }
        }
    };
    let dt = stage.schedule.dt;
    let steps: u64 = stage.members.iter().map(|m| m.step_limits(dt).1).sum();
    let drive = |b: &mut dyn Backend, label: &str| -> Result<Vec<RideRecord>> {
        with_bar(steps, label, |bar| Ok(b.ride(&stage, bar)?))
    };
    let reference = drive(cpu, "ride cpu f64")?;
    let tested = drive(&mut gpu, "ride gpu f64")?;
    outln!(
        "roads: {} members driven on {} and {}, every metric within {RIDE_REL:.0e} relative, the same status, steps and convergence",
        stage.members.len(),
        cpu.describe(),
        gpu.describe()
    );
    outln!(
        "{:<12} {:>7} {:>9}  {:>16}  verdict",
        "road",
        "members",
        "same run",
        "worst rel. diff"
    );
    let rows = compare_rides(&names, &reference, &tested);
    for r in &rows {
        outln!(
            "{:<12} {:>7} {:>9}  {:>16.2e}  {}",
            r.road,
            r.members,
            r.same_run,
            r.worst,
            if r.pass { "pass" } else { "FAIL" }
        );
    }
    Ok(rows.iter().all(|r| r.pass))
}
