//! `fullcar lyapunov --spectrum`: all 14 Lyapunov exponents of one member by
//! repeated QR of its tangent vectors on the f64 reference, each with its
//! batch-means error, their sum beside the time average of the Jacobian's
//! trace (which it must equal), and optionally the convergence trace as CSV.

use crate::cli::args::{BackendArg, CommonArgs};
use crate::cli::commands::lyapunov::LyapunovArgs;
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{initial_state, main_targets, require_positive, step_grid, Targets};
use anyhow::{bail, Result};
use fullcar::ensemble::Schedule;
use fullcar::integrate::spectrum::{lyapunov_spectrum, Spectrum};
use fullcar::model::{Params, Vehicle};
use std::io::Write;
use std::path::Path;

pub fn run(common: &CommonArgs, args: &LyapunovArgs) -> Result<()> {
    let mut params = crate::cli::settings::effective_params(common)?;
    crate::cli::settings::frequency_flag(&mut params, &common.params, args.frequency, None)?;
    if args.engine.backend == BackendArg::Gpu || args.engine.precision.is_some() {
        bail!("--spectrum runs on the f64 CPU reference; leave out --backend gpu and --precision");
    }
    crate::cli::given::refuse_typed(
        &["max_periods", "threads"],
        "`lyapunov --spectrum` runs --spectrum-periods after --transient, on one thread of the f64 reference",
    )?;
    require_positive("--spectrum-periods", args.spectrum_periods)?;
    crate::cli::guard::check_work(
        crate::cli::guard::steps_per_period(common, params.frequency)
            * (f64::from(args.transient) + f64::from(args.spectrum_periods) * 15.0),
        crate::cli::guard::WorkPath::Scalar,
        "this spectrum",
        "give fewer --spectrum-periods, a higher --frequency or a larger --dt-max",
    )?;
    // The convergence trace keeps 14 exponents a period.
    crate::cli::guard::check_memory(
        args.spectrum_periods as f64 * (14.0 * 8.0 + 24.0),
        "this spectrum's convergence trace",
        "record fewer --spectrum-periods",
    )?;
    let grid = step_grid(common, params.frequency)?;
    let initial = initial_state(&args.initial)?;
    let mut targets: Targets = Vec::new();
    if let Some(out) = &args.out {
        targets.extend(main_targets(out, "json", None)?);
    }
    if let Some(trace) = &args.trace {
        crate::cli::settings::require_extension(trace, "--trace", "csv")?;
        targets.push((trace.clone(), "--trace".into()));
    }
    // The run record goes beside --out, else beside --trace.
    let main = args.out.as_ref().or(args.trace.as_ref());
    let pipe = match main {
        Some(main) => {
            let mut pipe = Pipeline::single(main, &targets)?;
            pipe.identify_single(
                "lyapunov-spectrum",
                common,
                &params,
                None,
                args,
                serde_json::json!({ "initial": initial }),
            )?;
            Some(pipe)
        }
        None => None,
    };
    let v = Vehicle::new(&params);
    let s = lyapunov_spectrum(
        &v,
        &grid,
        initial,
        args.transient,
        args.spectrum_periods,
        Schedule::DEFAULT_RUNAWAY,
    );
    if let Some(p) = s.failed_at {
        bail!(
            "the member failed (non-finite or beyond the runaway bound) in period {p}; no spectrum"
        );
    }
    let Some(mut pipe) = pipe else {
        report(&s, &params, args);
        return Ok(());
    };
    {
        let run = &mut pipe.run;
        if let Some(out) = &args.out {
            run.write(out, |w| {
                Ok(serde_json::to_writer_pretty(w, &json(&s, &params))?)
            })?;
        }
        if let Some(trace) = &args.trace {
            run.write(trace, |w| write_trace(w, &s, grid.period))?;
        }
    }
    // What the files hold: the exponents (and their signs), the trace's rows.
    let positive = s.exponents.iter().filter(|e| e.value > 0.0).count();
    pipe.run.count("exponents", s.exponents.len() as u64);
    pipe.run.count("positive exponents", positive as u64);
    if args.trace.is_some() {
        pipe.run.count("trace rows", s.trace.len() as u64);
    }
    pipe.finish([], || {
        report(&s, &params, args);
        for p in [args.out.as_deref(), args.trace.as_deref()]
            .into_iter()
            .flatten()
        {
            errln!("wrote {}", Path::new(p).display());
        }
    })
}

fn sum(s: &Spectrum) -> f64 {
    s.exponents.iter().map(|e| e.value).sum()
}

fn report(s: &Spectrum, p: &Params, args: &LyapunovArgs) {
    outln!(
        "f = {} Hz, D_N = {}, A = {} m: Lyapunov spectrum over {} periods after {} (1/s, ± batch-means error)",
        p.frequency, p.d_n, p.amplitude, args.spectrum_periods, args.transient
    );
    for (i, e) in s.exponents.iter().enumerate() {
        outln!("  {:>2}  {:+.5} ± {:.5}", i + 1, e.value, e.se);
    }
    outln!(
        "sum {:+.5} 1/s; time average of the Jacobian's trace {:+.5} 1/s (they must agree: phase volume)",
        sum(s),
        s.trace_mean
    );
}

fn json(s: &Spectrum, p: &Params) -> serde_json::Value {
    serde_json::json!({
        "frequency": p.frequency,
        "d_n": p.d_n,
        "amplitude": p.amplitude,
        "exponents": s.exponents.iter().map(|e| serde_json::json!({
            "value": e.value,
            "standard_error": e.se,
            "drift": e.drift,
            "drift_se": e.drift_se,
            "converged": e.converged(),
        })).collect::<Vec<_>>(),
        "sum": sum(s),
        "trace_mean": s.trace_mean,
    })
}

fn write_trace(w: &mut dyn Write, s: &Spectrum, period: f64) -> Result<()> {
    let mut c = ::csv::Writer::from_writer(w);
    let mut header = vec!["period".to_string(), "time_s".to_string()];
    header.extend((1..=s.exponents.len()).map(|i| format!("lambda_{i}")));
    c.write_record(&header)?;
    for (k, row) in s.trace.iter().enumerate() {
        let mut r = vec![(k + 1).to_string(), ((k + 1) as f64 * period).to_string()];
        r.extend(row.iter().map(|x| x.to_string()));
        c.write_record(&r)?;
    }
    c.flush()?;
    Ok(())
}
