//! `fullcar sweep`: continuation sweeps up and down, many at once with
//! `--vary`; CSV, jumps beside it, and response curves or heat maps.

use super::with_bar;
use crate::analysis::grid::{frequency_steps, parse_vary};
use crate::analysis::sweep::{detect_jumps, Direction, Jump, SweepRequest, SweepRow};
use crate::cli::args::{CheckpointArgs, CommonArgs, DirectionArg, EngineArgs, SweepArgs};
use crate::cli::guard;
use crate::cli::settings::{
    effective_params, engine, require_positive, shard_range, stage_manifest, stage_outputs,
    with_checkpoint,
};
use crate::ensemble::Status;
use crate::model::params::axis_label;
use crate::output::atomic::Staged;
use crate::output::csv;
use crate::output::plot::{plot_heatmap, plot_sweep, Heatmap};
use anyhow::{bail, Result};
use std::path::{Path, PathBuf};

/// Validates the flags into a request.
pub fn request(common: &CommonArgs, args: &SweepArgs) -> Result<SweepRequest> {
    let base = effective_params(common)?;
    require_positive("--record", args.record)?;
    let vary = match &args.vary {
        Some(text) => {
            let (key, range) = parse_vary(text)?;
            if key == "frequency" {
                bail!("--vary frequency: the frequency is the sweep's own axis; vary another key");
            }
            Some((key, range.values()))
        }
        None => None,
    };
    Ok(SweepRequest {
        base,
        frequencies: frequency_steps(args.from, args.to, args.step)?,
        directions: match args.direction {
            DirectionArg::Up => vec![Direction::Up],
            DirectionArg::Down => vec![Direction::Down],
            DirectionArg::Both => vec![Direction::Up, Direction::Down],
        },
        vary,
        transient: args.transient,
        record: args.record,
        dt_max: common.dt_max,
        min_steps: common.min_steps,
        slice: None,
    })
}

/// `run.csv` → `run.jumps.csv`.
pub fn jumps_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or("sweep".into(), |s| s.to_string_lossy().to_string());
    out.with_file_name(format!("{stem}.jumps.csv"))
}

/// Runs the sweep and writes CSV, jumps and figure; returns rows and jumps.
pub fn execute(
    req: &SweepRequest,
    engine_args: &EngineArgs,
    out: &Path,
    plot: Option<&Path>,
    checkpoint: Option<&CheckpointArgs>,
    extra: Vec<Staged>,
) -> Result<(Vec<SweepRow>, Vec<Jump>)> {
    let mut staged = stage_outputs(out, plot)?;
    let jumps_file = Staged::new(&jumps_path(out))?;
    let hint = "use a larger --step or fewer --vary values";
    let rows = (req.member_count() * req.frequencies.len()) as f64;
    guard::check_memory(
        rows * 128.0 + guard::ensemble_bytes(req.member_count(), 0, 0),
        "this sweep",
        hint,
    )?;
    guard::check_disk(out, rows * 180.0, hint)?;
    let mut chosen = engine(engine_args, req.member_count())?;
    if let Some(c) = checkpoint {
        with_checkpoint(&mut chosen, c)?;
    }
    let rows = with_bar(req.total_member_steps(), "sweep", |bar| {
        Ok(req.run(chosen.backend.as_mut(), bar)?)
    })?;
    let jumps = detect_jumps(&rows);
    let key = req.vary.as_ref().map(|(k, _)| *k);
    staged.csv.write_with(|w| csv::write_sweep(w, key, &rows))?;
    jumps_file.write_with(|w| csv::write_jumps(w, key, &jumps))?;
    staged.extra.push(jumps_file);
    if let Some(png) = &staged.plot {
        draw(&png.temp, req, &rows)?;
    }
    staged.extra.extend(extra);
    staged.commit()?;
    chosen.backend.complete()?;
    report(&rows, &jumps, key);
    eprintln!(
        "wrote {} rows to {} and {} jumps to {}",
        rows.len(),
        out.display(),
        jumps.len(),
        jumps_path(out).display()
    );
    Ok((rows, jumps))
}

fn draw(path: &Path, req: &SweepRequest, rows: &[SweepRow]) -> Result<()> {
    let p = &req.base;
    let title = format!(
        "frequency response: A = {} m, alpha = {} deg, beta = {} deg",
        p.amplitude, p.alpha, p.beta
    );
    let Some((key, values)) = &req.vary else {
        return plot_sweep(path, rows, &format!("{title}, D_N = {}", p.d_n));
    };
    let panels: Vec<Heatmap> = req
        .directions
        .iter()
        .map(|d| Heatmap {
            caption: format!("sweep {}", d.name()),
            x: req.frequencies.clone(),
            y: values.clone(),
            values: values
                .iter()
                .flat_map(|v| req.frequencies.iter().map(move |f| (*v, *f)))
                .map(|(v, f)| {
                    rows.iter()
                        .find(|r| r.direction == *d && r.vary == Some(v) && r.frequency == f)
                        .filter(|r| r.status == Status::Ok)
                        .map(|r| r.max_abs[0])
                })
                .collect(),
        })
        .collect();
    plot_heatmap(
        path,
        &title,
        &panels,
        ("frequency [Hz]", &axis_label(key)),
        "max |z_s| [m]",
        false,
    )
}

fn report(rows: &[SweepRow], jumps: &[Jump], key: Option<&str>) {
    let failed = rows.iter().filter(|r| r.status != Status::Ok).count();
    if failed > 0 {
        eprintln!(
            "warning: {failed} of {} rows are from failed members (status column)",
            rows.len()
        );
    }
    for j in jumps {
        let at = match (key, j.vary) {
            (Some(k), Some(v)) => format!(" at {k} = {v}"),
            _ => String::new(),
        };
        println!(
            "jump ({}{at}): {} Hz -> {} Hz, max |z_s| {:.4} m -> {:.4} m",
            j.direction.name(),
            j.f_before,
            j.f_after,
            j.before,
            j.after
        );
    }
}

pub fn run(common: &CommonArgs, args: &SweepArgs) -> Result<()> {
    let mut req = request(common, args)?;
    let total = req.total_members();
    let shard = shard_range(&args.shard, total, args.plot.as_deref())?;
    req.slice = shard.as_ref().map(|s| s.1.clone());
    let manifests = [
        stage_manifest(&args.out, shard.as_ref(), total)?,
        stage_manifest(&jumps_path(&args.out), shard.as_ref(), total)?,
    ];
    let (out, plot) = (&args.out, args.plot.as_deref());
    let extra = manifests.into_iter().flatten().collect();
    execute(&req, &args.engine, out, plot, Some(&args.checkpoint), extra).map(|_| ())
}
