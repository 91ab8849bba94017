//! `fullcar lyapunov`: one member's largest exponent and the verdict.

use super::with_bar;
use crate::analysis::chaos::{exponent_stage, Exponent};
use crate::cli::args::{CommonArgs, LyapunovArgs};
use crate::cli::settings::{effective_params, engine, initial_state, require_positive};
use crate::ensemble::member_steps;
use crate::model::params::Value;
use anyhow::Result;

pub fn run(common: &CommonArgs, args: &LyapunovArgs) -> Result<()> {
    let mut params = effective_params(common)?;
    if let Some(f) = args.frequency {
        params.set("frequency", &Value::Number(f))?;
    }
    require_positive("--periods", args.periods)?;
    let stage = exponent_stage(
        vec![params],
        vec![initial_state(&args.initial)?],
        args.transient,
        args.periods,
        common.dt_max,
        common.min_steps,
    );
    let mut chosen = engine(&args.engine, 1)?;
    let r = with_bar(member_steps(&stage), "lyapunov", |bar| {
        Ok(chosen.backend.run(&stage, bar)?)
    })?;
    let e = Exponent {
        value: r.lyapunov[0],
        se: r.lyapunov_se[0],
        status: r.status[0],
    };
    println!(
        "f = {} Hz, D_N = {}, A = {} m: largest Lyapunov exponent {:.4} ± {:.4} 1/s over {} periods after {}",
        params.frequency, params.d_n, params.amplitude, e.value, e.se, args.periods, args.transient
    );
    println!("verdict: {}", e.verdict());
    Ok(())
}
