//! `fullcar lyapunov`: one member settled with its largest exponent, the
//! exponent's standard error (batch means), its convergence, and the verdict.

use super::with_points_bar;
use crate::analysis::chaos::{exponent_of, policy};
use crate::analysis::verdict::{Class, Sign, EXPONENT_RESOLUTION};
use crate::cli::args::{CommonArgs, LyapunovArgs};
use crate::cli::settings::{
    check_budget, effective_params, engine, initial_state, require_positive,
};
use crate::integrate::lyapunov::CONFIDENCE_SIGMAS;
use crate::model::params::Value;
use anyhow::Result;

pub fn run(common: &CommonArgs, args: &LyapunovArgs) -> Result<()> {
    let mut params = effective_params(common)?;
    if let Some(f) = args.frequency {
        params.set("frequency", &Value::Number(f))?;
    }
    require_positive("--max-periods", args.max_periods)?;
    let p = policy(
        common.dt_max,
        common.min_steps,
        args.transient,
        args.max_periods,
    );
    check_budget(&p)?;
    let mut chosen = engine(&args.engine, 1)?;
    let cell = with_points_bar(1, "lyapunov", |bar| {
        Ok(exponent_of(
            chosen.backend.as_mut(),
            params,
            initial_state(&args.initial)?,
            &p,
            bar,
        )?)
    })?;
    print!(
        "f = {} Hz, D_N = {}, A = {} m: ",
        params.frequency, params.d_n, params.amplitude
    );
    match cell.exponent {
        Some(e) if e.value.is_finite() => {
            println!(
                "largest Lyapunov exponent {:.4} ± {:.4} 1/s (batch means) over {} periods of {}",
                e.value, e.se, e.intervals, cell.periods
            );
            println!(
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
        _ => println!(
            "no exponent (the member failed after {} periods)",
            cell.periods
        ),
    }
    println!(
        "exponent: {} (decided at {CONFIDENCE_SIGMAS} standard errors, resolution {EXPONENT_RESOLUTION} 1/s)",
        cell.sign().name()
    );
    println!("class: {}", cell.class);
    match (&cell.class, cell.sign()) {
        (Class::Unsettled, _) => println!(
            "verdict: undecided within --max-periods {}",
            args.max_periods
        ),
        (class, Sign::Undecided) if !matches!(class, Class::Failed(_)) => println!(
            "verdict: {class}, the exponent's sign undecided within --max-periods {}",
            args.max_periods
        ),
        (class, _) => println!("verdict: {class}"),
    }
    Ok(())
}
