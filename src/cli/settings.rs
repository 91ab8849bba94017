//! Second layer of the CLI: raw arguments validated into real objects — the
//! effective parameter set, the step grid, initial states — with messages that
//! name the offending value.

use super::args::{BackendArg, CommonArgs, EngineArgs, PrecisionArg};
use anyhow::{bail, Context, Result};
use fullcar::backend::select::{choose, plan, BackendChoice, Chosen, Kind};
use fullcar::ensemble::Precision;
use fullcar::integrate::StepGrid;
use fullcar::model::config::{apply_override, load_config};
use fullcar::model::{Params, State};
use fullcar::output::manifest::{manifest_path, raw_path, BasinShard, Manifest};
use fullcar::output::record::{params_json, Identity};
use fullcar::output::run::Run;
use std::path::Path;

/// Defaults, then the config file, then each `--set` in order.
/// The step rule of `--dt-max` and `--min-steps`, after `transient` periods.
pub fn steps(common: &CommonArgs, transient: u32) -> fullcar::analysis::Steps {
    fullcar::analysis::Steps::new(common.dt_max, common.min_steps, transient)
}

pub fn effective_params(common: &CommonArgs) -> Result<Params> {
    let mut params = Params::default();
    if let Some(path) = &common.config {
        load_config(path, &mut params)?;
    }
    for text in &common.sets {
        apply_override(text, &mut params)?;
    }
    params.validate()?;
    Ok(params)
}

/// The step grid at `frequency` from `--dt-max` and `--min-steps`.
pub fn step_grid(common: &CommonArgs, frequency: f64) -> Result<StepGrid> {
    Ok(StepGrid::new(frequency, common.dt_max, common.min_steps)?)
}

/// The index of a state entry named on the command line by `flag`, or an
/// error naming it and the nearest valid name.
pub fn state_entry(flag: &str, name: &str) -> Result<usize> {
    fullcar::model::state::state_entry(name).map_err(|e| anyhow::anyhow!("{flag}: {e}"))
}

/// A state at rest with the entries named by `--initial NAME=VALUE` set.
pub fn initial_state(assignments: &[String]) -> Result<State> {
    fullcar::model::state::assigned_state(assignments).map_err(|e| match e {
        fullcar::model::state::StateError::Name { .. } => anyhow::anyhow!("--initial: {e}"),
        e => anyhow::anyhow!("--initial {e}"),
    })
}

/// Refuses an output path whose extension is not `ext`.
pub fn require_extension(path: &Path, flag: &str, ext: &str) -> Result<()> {
    let Some(name) = path.file_name().map(|n| n.to_string_lossy()) else {
        bail!(
            "{flag} {} names no file (give a name ending in .{ext})",
            path.display()
        );
    };
    if path.as_os_str().to_string_lossy().ends_with('/') {
        bail!(
            "{flag} {} names a folder (give a file name ending in .{ext})",
            path.display()
        );
    }
    if name.eq_ignore_ascii_case(&format!(".{ext}")) {
        bail!("{flag} {} has no name before .{ext}", path.display());
    }
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case(ext) => Ok(()),
        _ => bail!("{flag} {} must end in .{ext}", path.display()),
    }
}

/// Refuses a settling budget (`--max-periods`) that leaves no room for the
/// first test after the transient.
pub fn check_budget(policy: &fullcar::analysis::settle::Policy) -> Result<()> {
    if policy.max_periods < policy.steps.transient.saturating_add(policy.first) {
        bail!(
            "--max-periods {} leaves no room for the first test after --transient {} and {} periods",
            policy.max_periods,
            policy.steps.transient,
            policy.first
        );
    }
    Ok(())
}

/// Most cells a two-axis grid may have (sharded or not): the cell index
/// arithmetic stays well inside `usize`.
pub const MAX_CELLS: usize = 1 << 40;

/// The cells of an `nx` × `ny` grid (`--x`, `--y`), refused beyond [`MAX_CELLS`].
pub fn grid_cells(nx: usize, ny: usize) -> Result<usize> {
    match nx.checked_mul(ny).filter(|&n| n <= MAX_CELLS) {
        Some(n) => Ok(n),
        None => bail!("--x {nx} and --y {ny} make more than {MAX_CELLS} cells; use a coarser grid"),
    }
}

/// Refuses a count that must be at least 1.
pub fn require_positive(flag: &str, value: u32) -> Result<()> {
    if value == 0 {
        bail!("{flag} = 0 must be at least 1");
    }
    Ok(())
}

pub fn precision(arg: PrecisionArg) -> Precision {
    match arg {
        PrecisionArg::F32 => Precision::F32,
        PrecisionArg::F64 => Precision::F64,
    }
}

/// Opens the engine an ensemble of `members` runs on and says which on stderr.
pub fn engine(args: &EngineArgs, members: usize) -> Result<Chosen> {
    let choice = backend_choice(args);
    let settings = super::env::engine_settings(args.threads)?;
    let chosen = choose(choice, args.precision.map(precision), members, &settings)?;
    eprintln!("backend: {} ({})", chosen.backend.describe(), chosen.reason);
    fullcar::output::record::note_engine(chosen.backend.describe());
    Ok(chosen)
}

fn backend_choice(args: &EngineArgs) -> BackendChoice {
    match args.backend {
        BackendArg::Auto => BackendChoice::Auto,
        BackendArg::Cpu => BackendChoice::Cpu,
        BackendArg::Gpu => BackendChoice::Gpu,
    }
}

/// The engine an ensemble of `members` runs on, as its identity names it.
pub fn engine_kind(args: &EngineArgs, members: usize) -> Result<Kind> {
    let settings = super::env::engine_settings(args.threads)?;
    Ok(plan(
        backend_choice(args),
        args.precision.map(precision),
        members,
        &settings,
    )?
    .0)
}

/// Independent CPU engines for `tracks` tracks settled side by side: as many
/// as there are tracks and threads (`threads`, or one per core), the threads
/// shared out among them.
pub fn cpu_engines(
    threads: usize,
    tracks: usize,
) -> Result<Vec<Box<dyn fullcar::ensemble::Backend + Send>>> {
    let settings = super::env::engine_settings(threads)?;
    let total = fullcar::backend::cpu::thread_count(settings.threads)?;
    let n = tracks.min(total).max(1);
    (0..n)
        .map(|i| {
            let mine = fullcar::backend::EngineSettings {
                threads: total / n + usize::from(i < total % n),
                ..settings.clone()
            };
            Ok(
                Box::new(fullcar::backend::CpuBackend::from_settings(&mine)?)
                    as Box<dyn fullcar::ensemble::Backend + Send>,
            )
        })
        .collect()
}

/// The member range of `--shard K/N` for `total` members (all of them without
/// the flag); a sharded run draws no figure, since the figure needs all shards.
pub fn shard_range(
    args: &super::args::ShardArgs,
    total: usize,
    plot: Option<&Path>,
) -> Result<Option<(fullcar::analysis::shard::Shard, std::ops::Range<usize>)>> {
    let Some(text) = &args.shard else {
        return Ok(None);
    };
    let shard = fullcar::analysis::shard::Shard::parse(text)?;
    if plot.is_some() {
        bail!("--plot cannot be used with --shard: merge the shards, then plot from the merged CSV's run");
    }
    Ok(Some((shard, shard.range(total)?)))
}

/// What a command writes: each target with what names it (a flag, or "the
/// jumps file"), all reserved before any work.
pub type Targets = Vec<(std::path::PathBuf, String)>;

/// `--out` (ending in `.ext`) and `--plot` (`.png`), checked.
pub fn main_targets(out: &Path, ext: &str, plot: Option<&Path>) -> Result<Targets> {
    require_extension(out, "--out", ext)?;
    let mut t = vec![(out.to_path_buf(), "--out".to_string())];
    if let Some(p) = plot {
        require_extension(p, "--plot", "png")?;
        t.push((p.to_path_buf(), "--plot".to_string()));
    }
    Ok(t)
}

/// Starts a run whose record goes to `record`, every target reserved.
pub fn start_run(record: &Path, targets: &Targets) -> Result<Run> {
    let mut run = Run::start(record, super::env::command_line())?;
    for (path, what) in targets {
        run.stage(path, what)?;
    }
    Ok(run)
}

/// Gives `run` its identity: the effective parameters, the step schedule,
/// the engine (when it computes), and the command's own determinants
/// (`args`, serialised without output paths or threads, plus `more`). The
/// config file, if any, is claimed as an input.
pub fn identify(
    run: &mut Run,
    command: &str,
    common: &CommonArgs,
    params: &Params,
    engine: Option<Kind>,
    args: &impl serde::Serialize,
    more: serde_json::Value,
) -> Result<()> {
    if let Some(c) = &common.config {
        run.input(c, "--config")?;
    }
    let determinants = serde_json::json!({
        "fullcar": env!("CARGO_PKG_VERSION"),
        "params": params_json(params),
        "dt_max": common.dt_max,
        "min_steps": common.min_steps,
        "engine": engine.map(Kind::name),
        "args": serde_json::to_value(args)?,
        "more": more,
    });
    run.identify(Identity::new(command, determinants));
    Ok(())
}

/// The journal of `--checkpoint FILE`, if given (claimed in `run`): the
/// verdicts of an earlier run with the same identity are taken up, new ones
/// written down as they come; one of another run is refused with what differs.
pub fn journal(
    args: &super::args::CheckpointArgs,
    run: &mut Run,
) -> Result<Option<fullcar::analysis::journal::Journal>> {
    let Some(path) = &args.checkpoint else {
        return Ok(None);
    };
    run.claim(path, "--checkpoint")?;
    let identity = run
        .identity()
        .context("internal error: a journal before the run's identity")?
        .clone();
    let j = fullcar::analysis::journal::Journal::open(path.clone(), identity)?;
    if j.resumed() > 0 {
        eprintln!(
            "resuming from {}: {} verdicts already decided",
            path.display(),
            j.resumed()
        );
    }
    Ok(Some(j))
}

/// Removes a finished run's journal.
pub fn finish_journal(journal: Option<fullcar::analysis::journal::Journal>) -> Result<()> {
    if let Some(j) = journal {
        j.complete()?;
    }
    Ok(())
}

/// The member range of `--shard K/N`, if given.
pub type ShardRange = (fullcar::analysis::shard::Shard, std::ops::Range<usize>);

/// Reserves the manifest of each sharded output in `outs` (beside it).
pub fn reserve_manifests(run: &mut Run, outs: &[&Path], shard: Option<&ShardRange>) -> Result<()> {
    if shard.is_some() {
        for out in outs {
            run.stage(&manifest_path(out), "a shard manifest")?;
        }
    }
    Ok(())
}

/// Writes the manifests reserved by [`reserve_manifests`] once their
/// outputs are written: the slice, the run's identity, and each output's
/// row count and hash (and, for basins, the raw file's hash).
pub fn write_manifests(
    run: &mut Run,
    outs: &[&Path],
    shard: Option<&ShardRange>,
    total: usize,
    basin: Option<BasinShard>,
) -> Result<()> {
    let Some((shard, range)) = shard else {
        return Ok(());
    };
    let identity = run
        .identity()
        .context("internal error: a manifest before the run's identity")?
        .clone();
    for out in outs {
        let (bytes, sha256) = run.hash_of(out)?;
        let raw = match &basin {
            Some(_) => Some(run.hash_of(&raw_path(out))?.1),
            None => None,
        };
        let m = Manifest {
            format: fullcar::output::record::FORMAT,
            identity: identity.clone(),
            shard: *shard,
            members: total,
            first_member: range.start,
            end_member: range.end,
            bytes,
            sha256,
            raw_sha256: raw,
            basin: basin.clone(),
        };
        run.write(&manifest_path(out), |w| {
            Ok(serde_json::to_writer_pretty(w, &m)?)
        })?;
    }
    Ok(())
}
