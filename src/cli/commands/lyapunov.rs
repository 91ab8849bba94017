//! `fullcar lyapunov`: one member settled with its largest exponent, the
//! exponent's standard error (batch means), its convergence, and the verdict.

use super::with_points_bar;
use crate::cli::args::{CommonArgs, EngineArgs};
use crate::cli::engines::{engine, engine_kind};
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{
    check_budget, effective_params, initial_state, main_targets, require_positive,
};
use anyhow::Result;
use clap::Args;
use fullcar::analysis::chaos::{exponent_of, policy};
use fullcar::analysis::verdict::{Class, Sign, EXPONENT_RESOLUTION};
use fullcar::integrate::lyapunov::CONFIDENCE_SIGMAS;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct LyapunovArgs {
    /// Road frequency in Hz (default: the `frequency` parameter, 3.4)
    #[arg(long, allow_hyphen_values = true)]
    pub frequency: Option<f64>,
    /// Periods run before the first test
    #[arg(long, allow_hyphen_values = true, default_value_t = 100)]
    pub transient: u32,
    /// Most periods the run may take: it stops once the class and the
    /// exponent's sign are decided, and says "undecided" if they are not by then
    #[arg(long = "max-periods", allow_hyphen_values = true, visible_alias = "periods", default_value_t = fullcar::analysis::chaos::MAX_PERIODS)]
    pub max_periods: u32,
    /// Initial state entry by column name (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true, value_parser = crate::cli::values::entry_parser(), hide_possible_values = true)]
    pub initial: Vec<crate::cli::values::Entry>,
    /// Also write the result as JSON: exponent, standard error, convergence, class, verdict
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
    /// All 14 exponents by repeated QR of the tangent vectors, on the f64 reference
    #[arg(long)]
    pub spectrum: bool,
    /// With --spectrum: forcing periods recorded after --transient
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value_t = 2000,
        requires = "spectrum"
    )]
    pub spectrum_periods: u32,
    /// With --spectrum: CSV of the running exponents after each recorded period
    #[arg(long, value_name = "FILE.csv", requires = "spectrum")]
    pub trace: Option<PathBuf>,
    #[command(flatten)]
    pub engine: EngineArgs,
    #[command(flatten)]
    pub common: CommonArgs,
}

determined!(
    LyapunovArgs { frequency, max_periods, spectrum, spectrum_periods, transient }
    elsewhere [
        vec![ ("initial", why::INITIAL), ("out", why::OUTPUT), ("trace", why::OUTPUT), ],
        d::engine(),
        d::common(),
    ]
);

pub fn run(common: &CommonArgs, args: &LyapunovArgs) -> Result<()> {
    let mut params = effective_params(common)?;
    crate::cli::settings::frequency_flag(&mut params, &common.params, args.frequency, None)?;
    require_positive("--max-periods", args.max_periods)?;
    let p = policy(
        crate::cli::settings::steps(common, args.transient),
        args.max_periods,
    );
    check_budget(&p)?;
    crate::cli::guard::check_work(
        crate::cli::guard::steps_per_period(common, params.frequency)
            * f64::from(args.max_periods)
            * 2.0,
        crate::cli::guard::WorkPath::Scalar,
        "this exponent",
        "give fewer --max-periods, a higher --frequency or a larger --dt-max",
    )?;
    let initial = initial_state(&args.initial)?;
    let mut pipe = match &args.out {
        Some(out) => {
            let mut pipe = Pipeline::single(out, &main_targets(out, "json", None)?)?;
            pipe.identify_single(
                "lyapunov",
                common,
                &params,
                Some(engine_kind(&args.engine, 1)?),
                args,
                serde_json::json!({ "initial": initial }),
            )?;
            Some(pipe)
        }
        None => None,
    };
    let mut chosen = engine(&args.engine, 1)?;
    let cell = with_points_bar(1, "lyapunov", |bar| {
        Ok(exponent_of(
            chosen.backend.as_mut(),
            params,
            initial,
            &p,
            bar,
        )?)
    })?;
    let verdict = match (&cell.class, cell.sign()) {
        (Class::Unsettled, _) => format!("undecided within --max-periods {}", args.max_periods),
        (class, Sign::Undecided) if !matches!(class, Class::Failed(_)) => format!(
            "{class}, the exponent's sign undecided within --max-periods {}",
            args.max_periods
        ),
        (class, _) => class.to_string(),
    };
    if let (Some(mut pipe), Some(out)) = (pipe.take(), &args.out) {
        let e = cell.exponent.filter(|e| e.value.is_finite());
        let json = serde_json::json!({
            "frequency": params.frequency,
            "d_n": params.d_n,
            "amplitude": params.amplitude,
            "class": cell.class.to_string(),
            "periods": cell.periods,
            "exponent": e.map(|e| e.value),
            "standard_error": e.map(|e| e.se),
            "intervals": e.map(|e| e.intervals),
            "drift": e.map(|e| e.drift),
            "drift_se": e.map(|e| e.drift_se),
            "converged": e.map(|e| e.converged()),
            "sign": cell.sign().name(),
            "confidence_sigmas": CONFIDENCE_SIGMAS,
            "resolution": EXPONENT_RESOLUTION,
            "verdict": verdict,
        });
        pipe.run
            .write(out, |w| Ok(serde_json::to_writer_pretty(w, &json)?))?;
        pipe.finish([cell.class.to_string()], || {
            report(&cell, &params, &verdict);
            errln!("wrote {}", out.display());
        })
    } else {
        report(&cell, &params, &verdict);
        Ok(())
    }
}

/// Says the exponent, its convergence, its sign, the class and the verdict.
fn report(cell: &fullcar::analysis::chaos::Cell, params: &fullcar::model::Params, verdict: &str) {
    out!(
        "f = {} Hz, D_N = {}, A = {} m: ",
        params.frequency,
        params.d_n,
        params.amplitude
    );
    match cell.exponent {
        Some(e) if e.value.is_finite() => {
            outln!(
                "largest Lyapunov exponent {:.4} ± {:.4} 1/s (batch means) over {} periods of {}",
                e.value,
                e.se,
                e.intervals,
                cell.periods
            );
            outln!(
                "convergence: second half minus first half {:+.4} ± {:.4} 1/s ({})",
                e.drift,
                e.drift_se,
                if e.converged() {
                    "converged"
                } else {
                    "not converged"
                }
            );
        }
        _ => outln!(
            "no exponent (the member failed after {} periods)",
            cell.periods
        ),
    }
    outln!(
        "exponent: {} (decided at {CONFIDENCE_SIGMAS} standard errors, resolution {EXPONENT_RESOLUTION} 1/s)",
        cell.sign().name()
    );
    outln!("class: {}", cell.class);
    outln!("verdict: {verdict}");
}
