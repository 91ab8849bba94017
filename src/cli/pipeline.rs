//! The frame every ensemble command (sweep, bifurcation, chaos-map, basin)
//! runs in, written once. In order: the outputs reserved before any work,
//! with a manifest beside each sharded output under `--shard`; the run's
//! identity; the checkpoint journal; the engine, chosen for the ensemble's
//! size; the command's own settling, under a progress bar; then — after the
//! command has written its files — the manifests, the class counts, the
//! all-or-nothing commit, and only then the journal's removal (so a commit
//! that fails leaves the run resumable). A command supplies only its
//! request, its guards, its writes and its report.

use super::args::{CheckpointArgs, CommonArgs, EngineArgs};
use super::progress::Bar;
use super::settings::{
    engine, engine_kind, finish_journal, identify, journal, reserve_manifests, start_run,
    write_manifests, ShardRange, Targets,
};
use anyhow::Result;
use fullcar::analysis::journal::Journal;
use fullcar::ensemble::Backend;
use fullcar::model::Params;
use fullcar::output::manifest::BasinShard;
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
        args: &impl serde::Serialize,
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
        self.journal = journal(checkpoint, &mut self.run)?;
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
