//! Second layer of the CLI: raw arguments validated into real objects — the
//! effective parameter set, the step grid, initial states — with messages that
//! name the offending value.

use super::args::{BackendArg, CommonArgs, EngineArgs, PrecisionArg};
use crate::backend::select::{choose, BackendChoice, Chosen};
use crate::ensemble::Precision;
use crate::integrate::StepGrid;
use crate::model::config::{apply_override, load_config};
use crate::model::state::state_index;
use crate::model::{Params, State, STATE_LEN};
use anyhow::{bail, Context, Result};
use std::path::Path;

/// Defaults, then the config file, then each `--set` in order.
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
    state_index(name).map_err(|near| {
        let hint = near
            .map(|n| format!(" (did you mean `{n}`?)"))
            .unwrap_or_default();
        anyhow::anyhow!(
            "{flag}: unknown state name `{name}`{hint}; names are those of the CSV columns, e.g. z_s, phi_dot"
        )
    })
}

/// A state at rest with the entries named by `--initial NAME=VALUE` set.
pub fn initial_state(assignments: &[String]) -> Result<State> {
    let mut y = [0.0; STATE_LEN];
    for text in assignments {
        let (name, value) = text
            .split_once('=')
            .with_context(|| format!("--initial `{text}` is not of the form NAME=VALUE"))?;
        let name = name.trim();
        let index = state_entry("--initial", name)?;
        let v: f64 = value
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .with_context(|| {
                format!(
                    "--initial {name} = `{}` is not a finite number",
                    value.trim()
                )
            })?;
        y[index] = v;
    }
    Ok(y)
}

/// Refuses an output path whose extension is not `ext`.
pub fn require_extension(path: &Path, flag: &str, ext: &str) -> Result<()> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case(ext) => Ok(()),
        _ => bail!("{flag} {} must end in .{ext}", path.display()),
    }
}

/// Refuses a settling budget (`--max-periods`) that leaves no room for the
/// first test after the transient.
pub fn check_budget(policy: &crate::analysis::settle::Policy) -> Result<()> {
    if policy.max_periods < policy.transient.saturating_add(policy.first) {
        bail!(
            "--max-periods {} leaves no room for the first test after --transient {} and {} periods",
            policy.max_periods,
            policy.transient,
            policy.first
        );
    }
    Ok(())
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
    let choice = match args.backend {
        BackendArg::Auto => BackendChoice::Auto,
        BackendArg::Cpu => BackendChoice::Cpu,
        BackendArg::Gpu => BackendChoice::Gpu,
    };
    let chosen = choose(choice, args.precision.map(precision), members, args.threads)?;
    eprintln!("backend: {} ({})", chosen.backend.describe(), chosen.reason);
    Ok(chosen)
}

/// Independent CPU engines for `tracks` tracks settled side by side: as many
/// as there are tracks and threads (`threads`, or one per core), the threads
/// shared out among them.
pub fn cpu_engines(
    threads: usize,
    tracks: usize,
) -> Result<Vec<Box<dyn crate::ensemble::Backend + Send>>> {
    let total = if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    };
    let n = tracks.min(total).max(1);
    (0..n)
        .map(|i| {
            let mine = total / n + usize::from(i < total % n);
            Ok(Box::new(crate::backend::CpuBackend::new(mine)?)
                as Box<dyn crate::ensemble::Backend + Send>)
        })
        .collect()
}

/// The member range of `--shard K/N` for `total` members (all of them without
/// the flag); a sharded run draws no figure, since the figure needs all shards.
pub fn shard_range(
    args: &super::args::ShardArgs,
    total: usize,
    plot: Option<&Path>,
) -> Result<Option<(crate::analysis::shard::Shard, std::ops::Range<usize>)>> {
    let Some(text) = &args.shard else {
        return Ok(None);
    };
    let shard = crate::analysis::shard::Shard::parse(text)?;
    if plot.is_some() {
        bail!("--plot cannot be used with --shard: merge the shards, then plot from the merged CSV's run");
    }
    Ok(Some((shard, shard.range(total)?)))
}

/// The command line without --shard, --out and --plot (and their values): what
/// every shard of one run has in common.
pub fn run_signature() -> String {
    signature_without(&["--shard", "--out", "--plot", "--checkpoint"])
}

/// The command line without the `excluded` flags and their values.
pub fn signature_without(excluded: &[&str]) -> String {
    let mut out = Vec::new();
    let mut skip = false;
    for a in std::env::args().skip(1) {
        if skip {
            skip = false;
            continue;
        }
        let flag = a.split('=').next().unwrap_or("");
        if excluded.contains(&flag) {
            skip = !a.contains('=');
            continue;
        }
        out.push(a);
    }
    out.join(" ")
}

/// Writes the manifest of a shard's output `out` (staged with the outputs).
pub fn stage_manifest(
    out: &Path,
    shard: Option<&(crate::analysis::shard::Shard, std::ops::Range<usize>)>,
    total: usize,
) -> Result<Option<crate::output::atomic::Staged>> {
    let Some((shard, range)) = shard else {
        return Ok(None);
    };
    let manifest = crate::output::manifest::Manifest {
        run: run_signature(),
        shard: *shard,
        members: total,
        first_member: range.start,
        end_member: range.end,
        basin: None,
    };
    let staged = crate::output::atomic::Staged::new(&crate::output::manifest::manifest_path(out))?;
    staged.write_with(|w| Ok(serde_json::to_writer_pretty(w, &manifest)?))?;
    Ok(Some(staged))
}

/// The journal of `--checkpoint FILE`, if given: the verdicts of an earlier
/// run of the same command line (less --checkpoint and --plot) are taken up,
/// new ones written down as they come.
pub fn journal(
    args: &super::args::CheckpointArgs,
) -> Result<Option<crate::analysis::journal::Journal>> {
    let Some(path) = &args.checkpoint else {
        return Ok(None);
    };
    let run = signature_without(&["--checkpoint", "--plot"]);
    let j = crate::analysis::journal::Journal::open(path.clone(), run)?;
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
pub fn finish_journal(journal: Option<crate::analysis::journal::Journal>) -> Result<()> {
    if let Some(j) = journal {
        j.complete()?;
    }
    Ok(())
}

/// Checks `--out FILE.csv` and `--plot FILE.png` and reserves both.
pub fn stage_outputs(out: &Path, plot: Option<&Path>) -> Result<crate::output::atomic::Outputs> {
    require_extension(out, "--out", "csv")?;
    if let Some(p) = plot {
        require_extension(p, "--plot", "png")?;
    }
    Ok(crate::output::atomic::Outputs {
        csv: crate::output::atomic::Staged::new(out)?,
        plot: plot.map(crate::output::atomic::Staged::new).transpose()?,
        extra: Vec::new(),
    })
}
