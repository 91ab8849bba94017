//! `fullcar orbit`: a period-k orbit of the forced car by Newton shooting
//! from the state after a transient; prints and writes (JSON, and the
//! multipliers as CSV) the fixed point, its residual and integration error,
//! the 14 Floquet multipliers with their moduli and errors, and the
//! stability verdict. A shooting that does not converge is refused, saying
//! how far it got.

use crate::cli::args::CommonArgs;
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{
    effective_params, initial_state, main_targets, require_positive, steps,
};
use anyhow::Result;
use clap::Args;
use fullcar::analysis::orbit::{Orbit, OrbitRequest};
use fullcar::model::STATE_NAMES;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct OrbitArgs {
    /// Road frequency in Hz (default: the `frequency` parameter, 3.4)
    #[arg(long, allow_hyphen_values = true)]
    pub frequency: Option<f64>,
    /// The orbit's period, in forcing periods
    #[arg(long, allow_hyphen_values = true, default_value_t = 1)]
    pub period: u32,
    /// Forcing periods run from --initial before Newton starts
    #[arg(long, allow_hyphen_values = true, default_value_t = 200)]
    pub transient: u32,
    /// Initial state entry by column name, e.g. --initial z_s=0.01 (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true, value_parser = crate::cli::values::entry_parser(), hide_possible_values = true)]
    pub initial: Vec<crate::cli::values::Entry>,
    /// Newton iterations allowed
    #[arg(long, allow_hyphen_values = true, default_value_t = 40)]
    pub max_iterations: u32,
    /// JSON file to write (the multipliers also as CSV beside it: NAME.multipliers.csv)
    #[arg(long, value_name = "FILE.json")]
    pub out: PathBuf,
    #[command(flatten)]
    pub common: CommonArgs,
}

determined!(
    OrbitArgs { frequency, max_iterations, period, transient }
    elsewhere [
        vec![("initial", why::INITIAL), ("out", why::OUTPUT)],
        d::common(),
    ]
);

/// `orbit.json` → `orbit.multipliers.csv`.
pub fn multipliers_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or("orbit".into(), |s| s.to_string_lossy().to_string());
    out.with_file_name(format!("{stem}.multipliers.csv"))
}

pub fn run(common: &CommonArgs, args: &OrbitArgs) -> Result<()> {
    let mut params = effective_params(common)?;
    crate::cli::settings::frequency_flag(&mut params, &common.params, args.frequency, None)?;
    require_positive("--period", args.period)?;
    if args.period > fullcar::analysis::orbit::MAX_ORBIT_PERIOD {
        anyhow::bail!(
            "--period {} is longer than the {} periods fullcar shoots for",
            args.period,
            fullcar::analysis::orbit::MAX_ORBIT_PERIOD
        );
    }
    require_positive("--max-iterations", args.max_iterations)?;
    use crate::cli::guard::{check_work, newton_steps, steps_per_period};
    check_work(
        steps_per_period(common, params.frequency)
            * (f64::from(args.transient)
                + f64::from(args.max_iterations) * newton_steps(args.period)),
        crate::cli::guard::WorkPath::Scalar,
        "this orbit",
        "give a higher --frequency, a larger --dt-max or fewer --max-iterations",
    )?;
    let request = OrbitRequest {
        params,
        initial: initial_state(&args.initial)?,
        steps: steps(common, args.transient),
        period: args.period,
        max_iterations: args.max_iterations,
    };
    let mut targets = main_targets(&args.out, "json", None)?;
    let csv_path = multipliers_path(&args.out);
    targets.push((csv_path.clone(), "the multipliers file".into()));
    let mut pipe = Pipeline::single(&args.out, &targets)?;
    pipe.identify_single(
        "orbit",
        common,
        &params,
        None,
        args,
        serde_json::json!({ "initial": request.initial }),
    )?;
    let watched = crate::cli::progress::Watched::new(
        &fullcar::analysis::maps::ExactMaps,
        "frequency",
        "orbit",
    );
    let orbit = request.run_with(&watched);
    watched.finish();
    let orbit = orbit?;
    pipe.run.write(&args.out, |w| {
        Ok(serde_json::to_writer_pretty(w, &orbit_json(&orbit))?)
    })?;
    pipe.run
        .write(&csv_path, |w| write_multipliers(w, &orbit))?;
    pipe.finish([orbit.stability.name().to_string()], || {
        report(&orbit, params.frequency);
        errln!("wrote {} and {}", args.out.display(), csv_path.display());
    })
}

fn orbit_json(o: &Orbit) -> serde_json::Value {
    use serde_json::json;
    let state: serde_json::Map<String, serde_json::Value> = STATE_NAMES
        .iter()
        .zip(o.fixed_point)
        .map(|(n, v)| (n.to_string(), json!(v)))
        .collect();
    json!({
        "period": o.period,
        "fixed_point": state,
        "residual": o.residual,
        "fixed_point_error": o.fixed_point_error,
        "newton_residuals": o.history,
        "stability": o.stability.name(),
        "multipliers": o.multipliers.iter().map(|m| json!({
            "re": m.value.re,
            "im": m.value.im,
            "modulus": m.modulus,
            "modulus_error": m.error,
        })).collect::<Vec<_>>(),
    })
}

fn write_multipliers(w: &mut dyn Write, o: &Orbit) -> Result<()> {
    let mut c = ::csv::Writer::from_writer(w);
    c.write_record(["index", "re", "im", "modulus", "modulus_error"])?;
    for (i, m) in o.multipliers.iter().enumerate() {
        c.write_record([
            i.to_string(),
            m.value.re.to_string(),
            m.value.im.to_string(),
            m.modulus.to_string(),
            m.error.to_string(),
        ])?;
    }
    c.flush()?;
    Ok(())
}

fn report(o: &Orbit, frequency: f64) {
    outln!(
        "period-{} orbit at {frequency} Hz: {} (residual {:.2e} after {} Newton iterations; integration error of the fixed point {:.2e})",
        o.period,
        o.stability.name(),
        o.residual,
        o.history.len(),
        o.fixed_point_error
    );
    for (n, v) in STATE_NAMES.iter().zip(o.fixed_point) {
        outln!("  {n:>9} = {v:+.6e}");
    }
    outln!("  multiplier (re, im)              |mu|      error");
    for m in &o.multipliers {
        outln!(
            "  ({:+.6}, {:+.6})  {:>9.6}  {:.1e}",
            m.value.re,
            m.value.im,
            m.modulus,
            m.error
        );
    }
}
