//! The frame every command that computes runs in, written once. In order:
//! the outputs reserved before any work, with a manifest beside each sharded
//! output under `--shard`; the run's identity; the checkpoint journal (where
//! the command keeps one); the engine, chosen for the ensemble's size; the
//! command's own work, under a progress bar; then — after the command has
//! written its files — the manifests, the class counts, the all-or-nothing
//! commit, the journal's removal only after it (so a commit that fails
//! leaves the run resumable), and last the report. A command supplies only
//! its request, its guards, its writes and its report; shards and journals
//! are optional ([`Pipeline::single`] has neither).

use super::args::{CheckpointArgs, CommonArgs, EngineArgs};
use super::determinants::Determined;
use super::engines::{engine, engine_kind};
use super::progress::Bar;
use super::settings::{ShardRange, Targets};
use anyhow::{Context, Result};
use fullcar::analysis::journal::Journal;
use fullcar::backend::select::Kind;
use fullcar::ensemble::Backend;
use fullcar::model::Params;
use fullcar::output::manifest::{manifest_path, raw_path, BasinShard, Manifest};
use fullcar::output::record::{params_json, Identity};
use fullcar::output::run::{record_path, Run};
use std::path::{Path, PathBuf};

/// One ensemble command's run, from reserved outputs to commit.
pub struct Pipeline {
    /// The run: write the command's outputs through it.
    pub run: Run,
    shard: Option<ShardRange>,
    sharded: Vec<PathBuf>,
    total: usize,
    journal: Option<Journal>,
}

impl Pipeline {
    /// Reserves `targets` (the run record beside `out`) and, under `shard`, a
    /// manifest beside each of `sharded`; `total` is the whole run's members.
    pub fn start(
        out: &Path,
        targets: &Targets,
        sharded: &[&Path],
        shard: Option<ShardRange>,
        total: usize,
    ) -> Result<Pipeline> {
        let mut run = start_run(&record_path(out), targets)?;
        reserve_manifests(&mut run, sharded, shard.as_ref())?;
        Ok(Pipeline {
            run,
            shard,
            sharded: sharded.iter().map(|p| p.to_path_buf()).collect(),
            total,
            journal: None,
        })
    }

    /// A run of one output set without shards or a journal (`orbit`,
    /// `simulate`, `ride`, …): its targets reserved, the record beside `out`.
    pub fn single(out: &Path, targets: &Targets) -> Result<Pipeline> {
        Pipeline::single_at(&record_path(out), targets)
    }

    /// [`Pipeline::single`] with its record at `record` (`reproduce`'s
    /// `run.json` in its folder).
    pub fn single_at(record: &Path, targets: &Targets) -> Result<Pipeline> {
        Ok(Pipeline {
            run: start_run(record, targets)?,
            shard: None,
            sharded: Vec::new(),
            total: 0,
            journal: None,
        })
    }

    /// Gives a run without a journal its identity; `engine` is the engine
    /// it computes on, where that decides its output.
    pub fn identify_single(
        &mut self,
        command: &str,
        common: &CommonArgs,
        params: &Params,
        engine: Option<Kind>,
        args: &impl Determined,
        more: serde_json::Value,
    ) -> Result<()> {
        identify(&mut self.run, command, common, params, engine, args, more)
    }

    /// Commits, then says `report` (nothing is reported of files not in
    /// place).
    pub fn finish(
        self,
        classes: impl IntoIterator<Item = String>,
        report: impl FnOnce(),
    ) -> Result<()> {
        self.commit(classes, None)?;
        report();
        Ok(())
    }

    /// The shard this run computes, if any.
    pub fn shard(&self) -> Option<&ShardRange> {
        self.shard.as_ref()
    }

    /// Gives the run its identity (the engine an ensemble of `members` would
    /// run on is part of it), then opens the journal of `checkpoint`.
    #[allow(clippy::too_many_arguments)]
    pub fn identify(
        &mut self,
        command: &str,
        common: &CommonArgs,
        params: &Params,
        engine_args: &EngineArgs,
        members: usize,
        args: &impl Determined,
        more: serde_json::Value,
        checkpoint: &CheckpointArgs,
    ) -> Result<()> {
        let kind = engine_kind(engine_args, members)?;
        identify(
            &mut self.run,
            command,
            common,
            params,
            Some(kind),
            args,
            more,
        )?;
        self.journal = journal(checkpoint, &mut self.run, self.shard.as_ref())?;
        Ok(())
    }

    /// The checkpoint journal, if one is kept.
    pub fn journal(&self) -> Option<&Journal> {
        self.journal.as_ref()
    }

    /// The run to write through and the journal, borrowed together.
    pub fn run_and_journal(&mut self) -> (&mut Run, Option<&Journal>) {
        (&mut self.run, self.journal.as_ref())
    }

    /// Settles `points` points of `members` members on the engine chosen
    /// for them, under a progress bar labelled `label`.
    pub fn settle<T>(
        &self,
        engine_args: &EngineArgs,
        members: usize,
        points: u64,
        label: &str,
        work: impl FnOnce(&mut dyn Backend, &Bar, Option<&Journal>) -> Result<T>,
    ) -> Result<T> {
        let mut chosen = engine(engine_args, members)?;
        with_points_bar(points, label, |bar| {
            work(chosen.backend.as_mut(), bar, self.journal())
        })
    }

    /// Writes the manifests (with `basin`'s raw-file record for a basin
    /// shard), counts each of `classes` once, commits every file together,
    /// and then removes the journal.
    pub fn commit(
        mut self,
        classes: impl IntoIterator<Item = String>,
        basin: Option<BasinShard>,
    ) -> Result<()> {
        let sharded: Vec<&Path> = self.sharded.iter().map(PathBuf::as_path).collect();
        write_manifests(
            &mut self.run,
            &sharded,
            self.shard.as_ref(),
            self.total,
            basin,
        )?;
        for c in classes {
            self.run.count(c, 1);
        }
        self.run.commit()?;
        finish_journal(self.journal)
    }
}

/// Runs `work` under a bar of `total` points to decide.
pub fn with_points_bar<T>(
    total: u64,
    label: &str,
    work: impl FnOnce(&Bar) -> Result<T>,
) -> Result<T> {
    let bar = Bar::points(total, label);
    let out = work(&bar);
    bar.finish();
    out
}

// The frame's stages.

/// Starts a run whose record goes to `record`, every target reserved.
fn start_run(record: &Path, targets: &Targets) -> Result<Run> {
    let mut run = Run::start(record, super::env::command_line())?;
    for (path, what) in targets {
        run.stage(path, what)?;
    }
    Ok(run)
}

/// Gives `run` its identity: the effective parameters, the step schedule,
/// the engine (when it computes), and the command's own determinants
/// (`args`' [`Determined::determinants`], plus `more`). The
/// config file, if any, is claimed as an input.
fn identify(
    run: &mut Run,
    command: &str,
    common: &CommonArgs,
    params: &Params,
    engine: Option<Kind>,
    args: &impl Determined,
    more: serde_json::Value,
) -> Result<()> {
    if let Some(c) = &common.params.config {
        run.input(c, "--config")?;
    }
    let determinants = serde_json::json!({
        "fullcar": env!("CARGO_PKG_VERSION"),
        "params": params_json(params),
        "dt_max": common.run.dt_max,
        "min_steps": common.run.min_steps,
        "engine": engine.map(Kind::name),
        "args": args.determinants().into_json(),
        "more": more,
    });
    run.identify(Identity::new(command, determinants));
    Ok(())
}

/// What a measured input (`--profile FILE`) adds to a run's identity: its
/// content's SHA-256, so that a resume or merge over an edited profile is
/// refused (its path is not a determinant; its content is).
pub fn content_of(path: &Path) -> Result<serde_json::Value> {
    let (bytes, sha256) = fullcar::output::record::sha256_file(path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    Ok(serde_json::json!({ "bytes": bytes, "sha256": sha256 }))
}

/// The journal of `--checkpoint FILE`, if given (claimed in `run`): the
/// verdicts of an earlier run with the same identity are taken up, new ones
/// written down as they come; one of another run is refused with what differs.
pub fn journal(
    args: &super::args::CheckpointArgs,
    run: &mut Run,
    shard: Option<&ShardRange>,
) -> Result<Option<fullcar::analysis::journal::Journal>> {
    let Some(path) = &args.checkpoint else {
        return Ok(None);
    };
    run.claim(path, "--checkpoint")?;
    let folder = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !folder.is_dir() {
        anyhow::bail!(
            "--checkpoint {}: folder {} does not exist",
            path.display(),
            folder.display()
        );
    }
    let mut identity = run
        .identity()
        .context("internal error: a journal before the run's identity")?
        .clone();
    if let Some((s, _)) = shard {
        // A shard's journal holds its members only: another shard's is not its.
        identity = identity.with("shard", serde_json::json!(format!("{}/{}", s.k, s.n)));
    }
    let j = fullcar::analysis::journal::Journal::open(path.clone(), identity)?;
    if j.resumed() > 0 {
        errln!(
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
            columns: run.schema_of(out).cloned(),
            basin: basin.clone(),
        };
        run.write(&manifest_path(out), |w| {
            Ok(serde_json::to_writer_pretty(w, &m)?)
        })?;
    }
    Ok(())
}
