//! `fullcar continue`: a period-k orbit continued over one parameter by
//! pseudo-arclength, through folds; the branch as CSV (value, stability,
//! max |q| per degree of freedom, the 14 multipliers), its fold,
//! period-doubling and Neimark–Sacker points as JSON, and a summary that
//! says why the branch ended.

use crate::cli::args::{BackendArg, CommonArgs, EngineArgs, FigureArgs};
use crate::cli::pipeline::Pipeline;
use crate::cli::settings::{effective_params, initial_state, main_targets, require_positive};
use anyhow::{bail, Result};
use clap::Args;
use fullcar::analysis::branches::{follow_with, Followed};
use fullcar::analysis::continuation::{quote, Branch, ContinuationRequest, End, Heading};
use fullcar::analysis::orbit::{OrbitRequest, Stability};
use fullcar::model::params::Value;
use fullcar::model::state::DOF;
use fullcar::model::STATE_NAMES;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct ContinueArgs {
    /// Parameter key continued
    #[arg(long, default_value = "frequency", value_parser = crate::cli::values::key_parser(), hide_possible_values = true)]
    pub param: crate::cli::values::Key,
    /// Start of the range: the branch starts from the orbit found here
    #[arg(long, allow_hyphen_values = true)]
    pub from: f64,
    /// End of the range, above or below --from: the branch is followed from --from towards it
    #[arg(long, allow_hyphen_values = true)]
    pub to: f64,
    /// The orbit's period, in forcing periods
    #[arg(long, allow_hyphen_values = true, default_value_t = 1)]
    pub period: u32,
    /// Forcing periods run from --initial at --from before the first orbit is shot for
    #[arg(long, allow_hyphen_values = true, default_value_t = 200)]
    pub transient: u32,
    /// Initial state entry by column name (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true, value_parser = crate::cli::values::entry_parser(), hide_possible_values = true)]
    pub initial: Vec<crate::cli::values::Entry>,
    /// Largest arclength step (state in units of the orbit's size, the parameter in units of the range)
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.05)]
    pub ds_max: f64,
    /// Most points on the branch
    #[arg(long, allow_hyphen_values = true, default_value_t = 2000)]
    pub max_points: usize,
    /// At each period doubling, switch to the period-2k branch and follow it too, this many doublings deep
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub follow_doublings: u32,
    /// Branch CSV to write (the bifurcation points as JSON beside it: NAME.points.json)
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Figure (PNG, SVG or PDF by the extension) of max |q| per degree of freedom along the branch: stable solid, unstable dashed, bifurcation points marked (with --vary: the two-parameter diagram of the bifurcation points)
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    /// Continue COUNT branches at once, one per value of another key (e.g. d_n=0.5:2:16), each Newton iteration of all of them one ensemble on --backend (monodromy by central differences, f64 only); one CSV with the key's value in its first column
    #[arg(long, value_name = "KEY=FROM:TO:COUNT", value_parser = crate::cli::values::vary)]
    pub vary: Option<crate::cli::values::Vary>,
    #[command(flatten)]
    pub engine: EngineArgs,
    #[command(flatten)]
    pub common: CommonArgs,
    #[command(flatten)]
    pub figures: FigureArgs,
}

determined!(
    ContinueArgs { ds_max, follow_doublings, from, max_points, param, period, to, transient, vary }
    elsewhere [
        vec![ ("initial", why::INITIAL), ("out", why::OUTPUT), ("plot", why::OUTPUT), ],
        d::engine(),
        d::common(),
        d::figures(),
    ]
);

/// `branch.csv` → `branch.points.json`.
pub fn points_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or("branch".into(), |s| s.to_string_lossy().to_string());
    out.with_file_name(format!("{stem}.points.json"))
}

/// The range the branch is followed in, low to high (it starts at --from,
/// either end).
pub fn range(args: &ContinueArgs) -> (f64, f64) {
    (args.from.min(args.to), args.from.max(args.to))
}

/// The corrector iterations a continuation point typically takes, for the
/// work estimate.
const TYPICAL_CORRECTOR: u32 = 4;

/// The checks every `continue` makes, one branch or many (`--vary`): the
/// continued key and the starting parameters, the work guarded.
pub fn setup(
    common: &CommonArgs,
    args: &ContinueArgs,
) -> Result<(&'static str, fullcar::model::Params)> {
    let key = args.param.key;
    crate::cli::settings::varied_key(
        &common.params,
        key,
        &format!("continue follows {key} (--param)"),
    )?;
    if !(args.from.is_finite() && args.to.is_finite()) || args.from == args.to {
        bail!(
            "--from {} and --to {} must be two different finite values",
            args.from,
            args.to
        );
    }
    if !(args.ds_max.is_finite() && args.ds_max > 0.0) {
        bail!("--ds-max = {} must be finite and > 0", args.ds_max);
    }
    require_positive("--period", args.period)?;
    if args.period > fullcar::analysis::orbit::MAX_ORBIT_PERIOD {
        bail!(
            "--period {} is longer than the {} periods fullcar shoots for",
            args.period,
            fullcar::analysis::orbit::MAX_ORBIT_PERIOD
        );
    }
    if args.max_points < 2 {
        bail!("--max-points = {} must be at least 2", args.max_points);
    }
    let mut base = effective_params(common)?;
    for v in [args.to, args.from] {
        base.set(key, &Value::Number(v))
            .map_err(|e| anyhow::anyhow!("--from/--to: {e}"))?;
    }
    // The branch's planned work: its points spread evenly over the range,
    // each at the mean period length there, with a corrector's typical
    // iterations (it stops at 2 to 4) and the dt/2 check — an estimate, not
    // the worst case, that stops the runs no one means (0.001–0.002 Hz).
    let mean_steps = if key == "frequency" {
        crate::cli::guard::mean_steps_per_period(common, args.from, args.to)
    } else {
        crate::cli::guard::steps_per_period(common, base.frequency)
    };
    let per_point = f64::from(TYPICAL_CORRECTOR + 3) * crate::cli::guard::newton_steps(args.period);
    crate::cli::guard::check_work(
        mean_steps * (f64::from(args.transient) + args.max_points as f64 * per_point),
        crate::cli::guard::WorkPath::Scalar,
        "this branch",
        "continue over higher frequencies, with a larger --dt-max or fewer --max-points",
    )?;
    Ok((key, base))
}

/// One branch (`continue` without `--vary`).
pub fn run(common: &CommonArgs, args: &ContinueArgs) -> Result<()> {
    let (key, base) = setup(common, args)?;
    let e = &args.engine;
    if e.backend != BackendArg::Auto || e.precision.is_some() || e.threads != 0 {
        bail!("--backend, --precision and --threads apply to `continue --vary`; one branch runs on the f64 reference with the exact monodromy");
    }
    let mut targets = main_targets(&args.out, "csv", args.plot.as_deref())?;
    let json_path = points_path(&args.out);
    targets.push((json_path.clone(), "the bifurcation points file".into()));
    let mut pipe = Pipeline::single(&args.out, &targets)?;
    let initial = initial_state(&args.initial)?;
    pipe.identify_single(
        "continue",
        common,
        &base,
        None,
        args,
        serde_json::json!({ "initial": initial }),
    )?;
    let watched =
        crate::cli::progress::Watched::new(&fullcar::analysis::maps::ExactMaps, key, "continue");
    let start = OrbitRequest {
        params: base,
        initial,
        steps: crate::cli::settings::steps(common, args.transient),
        period: args.period,
        max_iterations: fullcar::analysis::orbit::MAX_ITERATIONS,
    }
    .run_with(&watched)
    .map_err(|e| anyhow::anyhow!("the orbit at {key} = {}: {e}", args.from))?;
    let request = ContinuationRequest {
        base,
        key,
        range: range(args),
        heading: Heading::towards(args.from, args.to),
        start: start.fixed_point,
        period: args.period,
        dt_max: common.run.dt_max,
        min_steps: common.run.min_steps,
        ds: (args.ds_max / 10.0, args.ds_max * 1e-5, args.ds_max),
        max_points: args.max_points,
    };
    let family = follow_with(request, args.follow_doublings, &watched);
    watched.finish();
    let family = family?;
    let skipped = family.skipped;
    let branches = family.branches;
    let run = &mut pipe.run;
    run.write(&args.out, |w| write_branches(w, key, &branches))?;
    run.write(&json_path, |w| {
        Ok(serde_json::to_writer_pretty(
            w,
            &points_json(key, range(args), args.max_points, &branches),
        )?)
    })?;
    if let Some(png) = &args.plot {
        let title = format!(
            "branches over {key} from the period-{} orbit at {}: A = {} m",
            args.period, args.from, base.amplitude
        );
        let drawn: Vec<(u32, &Branch)> = branches.iter().map(|b| (b.period, &b.branch)).collect();
        fullcar::output::plot::plot_branch(
            &run.temp(png)?,
            crate::cli::commands::figure_style(),
            key,
            &drawn,
            &title,
        )?;
    }
    let classes = branches.iter().flat_map(|b| {
        b.branch
            .points
            .iter()
            .map(|p| p.stability.name().to_string())
    });
    pipe.finish(classes.collect::<Vec<_>>(), || {
        for s in &skipped {
            errln!("{}", s.describe());
        }
        for b in &branches {
            report(key, args.max_points, b);
        }
        errln!("wrote {} and {}", args.out.display(), json_path.display());
    })
}

/// Why a branch ended, for the user.
pub fn end_text(end: &End, range: (f64, f64), max_points: usize) -> String {
    match end {
        End::RangeEnd => format!("reached the end of the range {} to {}", range.0, range.1),
        End::MaxPoints => format!("stopped at --max-points {max_points}"),
        End::NoConvergence { residual } => {
            format!("the corrector did not converge at the smallest step (residual {residual:.3e})")
        }
        End::Failed(s) => format!("the orbit's trajectory became {}", s.name()),
        End::Collapsed { value } => format!(
            "met the orbit of half its period at about {value:.4} (estimated from the points on either side), where that orbit doubles (past it the branch would retrace itself)"
        ),
        End::Closed => "came back to its first point: a closed curve, followed once round".into(),
    }
}

/// The branches' points as CSV (branch, period, point, the parameter,
/// stability, max |q| per degree of freedom, the 14 multipliers).
pub fn write_branches(w: &mut dyn Write, key: &str, branches: &[Followed]) -> Result<()> {
    let mut c = ::csv::Writer::from_writer(w);
    write_rows(&mut c, key, branches, None, true)?;
    c.flush()?;
    Ok(())
}

/// The rows of `branches` (after the header, if `header`), each led by the
/// varied key's value where `vary` gives one.
pub fn write_rows<W: Write>(
    c: &mut ::csv::Writer<W>,
    key: &str,
    branches: &[Followed],
    vary: Option<(&str, f64)>,
    header: bool,
) -> Result<()> {
    if header {
        let mut h: Vec<String> = vary.iter().map(|(k, _)| k.to_string()).collect();
        h.extend(["branch", "period", "point", key, "stability"].map(String::from));
        h.extend(STATE_NAMES[..DOF].iter().map(|n| format!("max_abs_{n}")));
        for i in 1..=14 {
            h.push(format!("mu{i}_re"));
            h.push(format!("mu{i}_im"));
        }
        c.write_record(&h)?;
    }
    for (k, b) in branches.iter().enumerate() {
        for (i, p) in b.branch.points.iter().enumerate() {
            let mut row: Vec<String> = vary.iter().map(|(_, v)| v.to_string()).collect();
            row.extend([
                k.to_string(),
                b.period.to_string(),
                i.to_string(),
                p.value.to_string(),
                p.stability.name().into(),
            ]);
            row.extend(p.max_abs.iter().map(|x| x.to_string()));
            for m in &p.multipliers {
                row.push(m.re.to_string());
                row.push(m.im.to_string());
            }
            c.write_record(&row)?;
        }
    }
    Ok(())
}

/// The bifurcation points of `branches`, continued over `range` with at
/// most `max_points` points each, as JSON.
pub fn points_json(
    key: &str,
    range: (f64, f64),
    max_points: usize,
    branches: &[Followed],
) -> serde_json::Value {
    use serde_json::json;
    json!({
        "param": key,
        "from": range.0,
        "to": range.1,
        "branches": branches.iter().enumerate().map(|(k, b)| branch_json(k, b, max_points)).collect::<Vec<_>>(),
    })
}

fn branch_json(index: usize, f: &Followed, max_points: usize) -> serde_json::Value {
    use serde_json::json;
    let b = &f.branch;
    json!({
        "branch": index,
        "period": f.period,
        "born_at_doubling": f.born_at,
        "points": b.points.len(),
        "end": end_text(&b.end, f.range, max_points),
        "bifurcations": b.bifurcations.iter().map(|x| json!({
            "type": x.kind.name(),
            "value": x.value,
            "bracket_width": x.width,
            "grid": x.grid.map(|g| json!({
                "half_step": g.half,
                "quarter_step": g.quarter,
                "error": g.error,
                "extrapolated": g.extrapolated,
            })),
            "stable_side": b.stable_below(x).map(|below| if below { "below" } else { "above" }),
            "critical_multiplier": [x.critical().re, x.critical().im],
            "state": x.point.state,
            "multipliers": x.point.multipliers.iter().map(|m| json!([m.re, m.im])).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

fn report(key: &str, max_points: usize, f: &Followed) {
    let b = &f.branch;
    let count = |s: Stability| b.points.iter().filter(|p| p.stability == s).count();
    let (unstable, undecided) = (count(Stability::Unstable), count(Stability::Undecided));
    outln!(
        "period-{} branch over {key}{}: {} points ({unstable} unstable, {undecided} undecided); {}",
        f.period,
        f.born_at.map_or(String::new(), |v| format!(
            " (born at the doubling at {})",
            quote(v, f.born_error, "")
        )),
        b.points.len(),
        end_text(&b.end, f.range, max_points)
    );
    for x in &b.bifurcations {
        let m = x.critical();
        outln!(
            "  {:<15} at {key} = {}; crossing multiplier {:+.4} {:+.4}i",
            x.kind.name(),
            quoted(x),
            m.re,
            m.im
        );
    }
}

/// A bifurcation's value to the digits its step grid's error allows, with
/// that error and the location's bracket (all digits where no grid error
/// was measured, said so).
pub fn quoted(x: &fullcar::analysis::continuation::Bifurcation) -> String {
    let value = quote(x.value, x.grid.map(|g| g.error), "");
    match x.grid {
        Some(g) => format!(
            "{value} (step grid: dt/2{}; located to {:.1e})",
            if g.quarter.is_some() { ", dt/4" } else { "" },
            x.width
        ),
        None => format!(
            "{value} (located to {:.1e}; its step grid's error not measured)",
            x.width
        ),
    }
}
