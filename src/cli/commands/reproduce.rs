//! `fullcar reproduce`: the paper's Figs. 2–4 at its settings — sweeps up and
//! down over 0.01–15 Hz, the Poincaré map at 3.4 Hz, the bifurcation diagram
//! over D_N — as CSV and PNG, and a summary of jumps and unsettled D_N ranges.

use super::{bifurcation, poincare, sweep};
use crate::analysis::bifurcation::BifurcationRequest;
use crate::analysis::grid::{frequency_steps, Linspace};
use crate::analysis::poincare::PoincareRequest;
use crate::analysis::sweep::{Direction, Jump, SweepRequest};
use crate::cli::args::{CommonArgs, ReproduceArgs};
use crate::cli::settings::{effective_params, require_positive};
use crate::model::Params;
use crate::output::atomic::Staged;
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::time::Instant;

/// The paper's sweep range, Poincaré frequency and D_N range.
pub const SWEEP_FROM: f64 = 0.01;
pub const SWEEP_TO: f64 = 15.0;
pub const POINCARE_FREQUENCY: f64 = 3.4;
pub const D_N_RANGE: (f64, f64) = (0.3, 2.0);

/// Contiguous runs of grid values that are in `subset`, as (first, last, count).
fn runs(grid: &[f64], subset: &[f64]) -> Vec<(f64, f64, usize)> {
    let mut out: Vec<(f64, f64, usize)> = Vec::new();
    let mut open = false;
    for v in grid {
        if subset.contains(v) {
            match (open, out.last_mut()) {
                (true, Some(last)) => {
                    last.1 = *v;
                    last.2 += 1;
                }
                _ => out.push((*v, *v, 1)),
            }
            open = true;
        } else {
            open = false;
        }
    }
    out
}

fn jump_lines(jumps: &[Jump]) -> String {
    let mut s = String::new();
    for j in jumps {
        let _ = writeln!(
            s,
            "  sweep {:<4} {:>8} Hz -> {:>8} Hz   max|z_s| {:.4} m -> {:.4} m",
            j.direction.name(),
            j.f_before,
            j.f_after,
            j.before,
            j.after
        );
    }
    if jumps.is_empty() {
        s.push_str("  none\n");
    }
    s
}

pub fn run(common: &CommonArgs, args: &ReproduceArgs) -> Result<()> {
    require_positive("--points", args.points)?;
    let base = effective_params(common)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let dir = &args.out;
    let mut summary = format!(
        "fullcar reproduce: A = {} m, alpha = {} deg, beta = {} deg, dt_max = {} s, min_steps = {}\n\n",
        base.amplitude, base.alpha, base.beta, common.dt_max, common.min_steps
    );
    let summary_file = Staged::new(&dir.join("summary.txt"))?;

    let started = Instant::now();
    let sweep_req = SweepRequest {
        base,
        frequencies: frequency_steps(SWEEP_FROM, SWEEP_TO, args.step)?,
        directions: vec![Direction::Up, Direction::Down],
        vary: None,
        transient: 10,
        record: 5,
        dt_max: common.dt_max,
        min_steps: common.min_steps,
        slice: None,
    };
    let (_, jumps) = sweep::execute(
        &sweep_req,
        &args.engine,
        &dir.join("fig2_sweep.csv"),
        Some(&dir.join("fig2_sweep.png")),
        None,
        Vec::new(),
    )?;
    let _ = writeln!(
        summary,
        "Fig. 2, frequency response {SWEEP_FROM}-{SWEEP_TO} Hz, step {} Hz, up and down ({:.1} s): {} jumps\n{}",
        args.step,
        started.elapsed().as_secs_f64(),
        jumps.len(),
        jump_lines(&jumps)
    );

    let started = Instant::now();
    let poincare_req = PoincareRequest {
        params: Params {
            frequency: POINCARE_FREQUENCY,
            ..base
        },
        initial: [0.0; 14],
        transient: 300,
        points: args.points,
        dt_max: common.dt_max,
        min_steps: common.min_steps,
    };
    poincare::execute(
        &poincare_req,
        &args.engine,
        &dir.join("fig3_poincare.csv"),
        Some(&dir.join("fig3_poincare.png")),
    )?;
    let _ = writeln!(
        summary,
        "Fig. 3, Poincare map at {POINCARE_FREQUENCY} Hz: {} points after 300 periods ({:.1} s)\n",
        args.points,
        started.elapsed().as_secs_f64()
    );

    let started = Instant::now();
    let grid = Linspace::new("--count", D_N_RANGE.0, D_N_RANGE.1, args.count)?;
    let bif_req = BifurcationRequest {
        base: Params {
            frequency: POINCARE_FREQUENCY,
            ..base
        },
        key: "d_n",
        values: grid.values(),
        transient: 200,
        points: args.points.min(100),
        continuation: None,
        initial: [0.0; 14],
        dt_max: common.dt_max,
        min_steps: common.min_steps,
    };
    let b = bifurcation::execute(
        &bif_req,
        &args.engine,
        &dir.join("fig4_bifurcation.csv"),
        Some(&dir.join("fig4_bifurcation.png")),
        None,
        Vec::new(),
    )?;
    let unsettled = b.unsettled_values();
    let _ = writeln!(
        summary,
        "Fig. 4, bifurcation over D_N {}-{} at {POINCARE_FREQUENCY} Hz, {} values ({:.1} s): {} values do not settle to a period <= 16",
        D_N_RANGE.0,
        D_N_RANGE.1,
        args.count,
        started.elapsed().as_secs_f64(),
        unsettled.len()
    );
    for (a, z, n) in runs(&grid.values(), &unsettled) {
        let _ = writeln!(summary, "  D_N in [{a}, {z}] ({n} values)");
    }
    summary_file.write_with(|w| Ok(w.write_all(summary.as_bytes())?))?;
    summary_file.commit()?;
    print!("{summary}");
    eprintln!("wrote Figs. 2-4 and summary.txt to {}", dir.display());
    Ok(())
}
