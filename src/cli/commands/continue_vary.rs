//! `fullcar continue --vary KEY=FROM:TO:COUNT`: COUNT continuations at
//! once, one per value of another key, every Newton iteration of all of them
//! one ensemble on the chosen engine (`analysis::batched`); one CSV, the
//! bifurcation points of every value as JSON, and the two-parameter diagram
//! of the fold, period-doubling and Neimark–Sacker points.

use super::continuation::{points_json, write_rows};
use crate::cli::args::{CommonArgs, EngineArgs, PrecisionArg};
use crate::cli::commands::continuation::ContinueArgs;
use crate::cli::engines::{engine, engine_kind};
use crate::cli::pipeline::{with_points_bar, Pipeline};
use crate::cli::settings::{initial_state, main_targets};
use anyhow::{bail, Result};
use fullcar::analysis::batched::{run_tasks, FD_REL};
use fullcar::analysis::branches::{start_and_follow, Family};
use fullcar::analysis::continuation::{ContinuationRequest, Heading};
use fullcar::analysis::orbit::{OrbitRequest, MAX_ITERATIONS};
use fullcar::ensemble::Progress;
use fullcar::model::params::Value;

use fullcar::output::plot::{plot_two_parameter, TwoParameterPoint};
use serde_json::json;

/// Most branches one `--vary` run follows: each has its own thread.
pub const MAX_BRANCHES: usize = 1024;

/// The `--vary` run (`vary` its value): the continued key from the
/// starting parameters of [`super::continuation::setup`], at `--from`.
pub fn run(
    common: &CommonArgs,
    args: &ContinueArgs,
    vary: &crate::cli::values::Vary,
) -> Result<()> {
    let (key, base) = super::continuation::setup(common, args)?;
    // Newton's tolerance (1e-10) lies below f32's rounding: the engine
    // integrates in f64, a GPU's too.
    if args.engine.precision == Some(PrecisionArg::F32) {
        bail!("--precision f32: `continue --vary` shoots in f64 (Newton's tolerance 1e-10 lies below f32's rounding); leave --precision out or give f64");
    }
    let engine_args = EngineArgs {
        precision: Some(PrecisionArg::F64),
        ..args.engine.clone()
    };
    let (vary, range) = (vary.key()?, vary.grid);
    crate::cli::settings::varied_key(&common.params, vary, &format!("--vary varies {vary}"))?;
    if vary == key {
        bail!("--vary {vary}: that is the key continued (--param); vary another key");
    }
    let values = range.values();
    if values.len() > MAX_BRANCHES {
        bail!(
            "--vary {vary}: {} values; `continue --vary` follows at most {MAX_BRANCHES} branches at once (one thread each)",
            values.len()
        );
    }
    let mut bases = Vec::with_capacity(values.len());
    for &v in &values {
        let mut p = base;
        p.set(vary, &Value::Number(v))
            .map_err(|e| anyhow::anyhow!("--vary: {e}"))?;
        bases.push(p);
    }
    let mut targets = main_targets(&args.out, "csv", args.plot.as_deref())?;
    let json_path = super::continuation::points_path(&args.out);
    targets.push((json_path.clone(), "the bifurcation points file".into()));
    let mut pipe = Pipeline::single(&args.out, &targets)?;
    let initial = initial_state(&args.initial)?;
    // Each Newton iteration of a branch is one tangent job: 1 + 2 × 14 members.
    let members = values.len() * 29;
    pipe.identify_single(
        "continue",
        common,
        &base,
        Some(engine_kind(&engine_args, members)?),
        args,
        json!({ "initial": initial, "fd_rel": FD_REL }),
    )?;
    let mut chosen = engine(&engine_args, members)?;
    let steps = crate::cli::settings::steps(common, args.transient);
    let tasks: Vec<_> = bases
        .iter()
        .map(|&p| {
            let orbit = OrbitRequest {
                params: p,
                initial,
                steps,
                period: args.period,
                max_iterations: MAX_ITERATIONS,
            };
            let request = ContinuationRequest {
                base: p,
                key,
                range: super::continuation::range(args),
                heading: Heading::towards(args.from, args.to),
                start: initial,
                period: args.period,
                dt_max: common.run.dt_max,
                min_steps: common.run.min_steps,
                ds: (args.ds_max / 10.0, args.ds_max * 1e-5, args.ds_max),
                max_points: args.max_points,
            };
            (orbit, request)
        })
        .collect();
    let families = with_points_bar(values.len() as u64, "branches", |bar| {
        let progress: &dyn Progress = bar;
        let work = tasks
            .into_iter()
            .map(|(orbit, request)| {
                move |maps: &dyn fullcar::analysis::maps::PeriodMaps| {
                    let out = start_and_follow(&orbit, request, args.follow_doublings, maps);
                    progress.decided(1);
                    out
                }
            })
            .collect();
        Ok(run_tasks(chosen.backend.as_mut(), progress, work)?)
    })?;
    let done: Vec<(f64, &Family)> = values
        .iter()
        .zip(&families)
        .filter_map(|(v, f)| f.as_ref().ok().map(|f| (*v, f)))
        .collect();
    for (v, f) in values.iter().zip(&families) {
        if let Err(e) = f {
            errln!("{vary} = {v}: no branch: {e}");
        }
    }
    if done.is_empty() {
        bail!("no value of --vary {vary} gave a branch (see above)");
    }
    let run = &mut pipe.run;
    run.write(&args.out, |w| {
        let mut c = ::csv::Writer::from_writer(w);
        let mut first = true;
        for (v, f) in &done {
            write_rows(&mut c, key, &f.branches, Some((vary, *v)), first)?;
            first = false;
        }
        c.flush()?;
        Ok(())
    })?;
    let json = json!({
        "vary": vary,
        "values": values.iter().zip(&families).map(|(v, f)| match f {
            Ok(f) => json!({"value": v, "result": points_json(key, super::continuation::range(args), args.max_points, &f.branches)}),
            Err(e) => json!({"value": v, "error": e.to_string()}),
        }).collect::<Vec<_>>(),
    });
    run.write(&json_path, |w| Ok(serde_json::to_writer_pretty(w, &json)?))?;
    if let Some(png) = &args.plot {
        let points = two_parameter_points(&done);
        let title = format!(
            "bifurcation points over {key} and {vary}: period-{} branches from {key} = {}, A = {} m",
            args.period, args.from, base.amplitude
        );
        plot_two_parameter(
            &run.temp(png)?,
            crate::cli::commands::figure_style(),
            (key, vary),
            &points,
            &title,
        )?;
    }
    let classes = done.iter().flat_map(|(_, f)| {
        f.branches.iter().flat_map(|b| {
            b.branch
                .points
                .iter()
                .map(|p| p.stability.name().to_string())
        })
    });
    pipe.finish(classes.collect::<Vec<_>>(), || {
        report(key, vary, args.max_points, &done);
        errln!("wrote {} and {}", args.out.display(), json_path.display());
    })
}

/// Every bifurcation of every value's branches, marked where the branch
/// is stable on one side (where a sweep can see it).
fn two_parameter_points(done: &[(f64, &Family)]) -> Vec<TwoParameterPoint> {
    let mut out = Vec::new();
    for (v, f) in done {
        for b in &f.branches {
            for x in &b.branch.bifurcations {
                out.push(TwoParameterPoint {
                    x: x.value,
                    y: *v,
                    kind: x.kind,
                    seen: b.branch.stable_side(x).is_some(),
                });
            }
        }
    }
    out
}

fn report(key: &str, vary: &str, max_points: usize, done: &[(f64, &Family)]) {
    for (v, f) in done {
        let ends: Vec<String> = f
            .branches
            .iter()
            .map(|b| super::continuation::end_text(&b.branch.end, b.range, max_points))
            .collect();
        let points: usize = f.branches.iter().map(|b| b.branch.points.len()).sum();
        let marks: Vec<String> = f
            .landmarks()
            .iter()
            .map(|m| format!("{} {:.6}", m.kind().name(), m.value()))
            .collect();
        let n = f.branches.len();
        outln!(
            "{vary} = {v}: {n} branch{}, {points} points; where stability changes over {key}: {}; {}",
            if n == 1 { "" } else { "es" },
            if marks.is_empty() {
                "nowhere".to_string()
            } else {
                marks.join(", ")
            },
            ends.join("; ")
        );
    }
}
