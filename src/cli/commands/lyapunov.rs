//! `fullcar lyapunov`: one member settled with its largest exponent, the
//! exponent's standard error (batch means), its convergence, and the verdict.

use super::with_points_bar;
use crate::cli::args::{CommonArgs, LyapunovArgs};
use crate::cli::engines::{engine, engine_kind};
use crate::cli::pipeline::{identify, start_run};
use crate::cli::settings::{
    check_budget, effective_params, initial_state, main_targets, require_positive,
};
use anyhow::Result;
use fullcar::analysis::chaos::{exponent_of, policy};
use fullcar::analysis::verdict::{Class, Sign, EXPONENT_RESOLUTION};
use fullcar::integrate::lyapunov::CONFIDENCE_SIGMAS;
use fullcar::output::run::record_path;

pub fn run(common: &CommonArgs, args: &LyapunovArgs) -> Result<()> {
    let mut params = effective_params(common)?;
    crate::cli::settings::frequency_flag(&mut params, &common.params, args.frequency, None)?;
    if args.spectrum {
        return super::spectrum::run(common, args, params);
    }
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
    let mut run = match &args.out {
        Some(out) => {
            let mut run = start_run(&record_path(out), &main_targets(out, "json", None)?)?;
            identify(
                &mut run,
                "lyapunov",
                common,
                &params,
                Some(engine_kind(&args.engine, 1)?),
                args,
                serde_json::json!({ "initial": initial }),
            )?;
            Some(run)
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
    let verdict = match (&cell.class, cell.sign()) {
        (Class::Unsettled, _) => format!("undecided within --max-periods {}", args.max_periods),
        (class, Sign::Undecided) if !matches!(class, Class::Failed(_)) => format!(
            "{class}, the exponent's sign undecided within --max-periods {}",
            args.max_periods
        ),
        (class, _) => class.to_string(),
    };
    outln!("verdict: {verdict}");
    if let (Some(mut run), Some(out)) = (run.take(), &args.out) {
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
        run.write(out, |w| Ok(serde_json::to_writer_pretty(w, &json)?))?;
        run.count(cell.class.to_string(), 1);
        run.commit()?;
        errln!("wrote {}", out.display());
    }
    Ok(())
}
