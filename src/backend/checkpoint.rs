//! `--checkpoint FILE`: a backend wrapper that runs each stage in chunks of
//! members and saves the finished chunks atomically (after every chunk of a
//! stage that has several; at most once a second for runs of many one-chunk
//! stages such as sweeps), so a killed run started again with the same command
//! resumes where it stopped and ends with the same output. The file is
//! removed when the run has written its outputs. Every stage is run
//! from explicit initial states (continuations take the previous stage's final
//! states from the checkpoint), which makes the result independent of where the
//! run was interrupted.

use crate::ensemble::{
    member_steps, Backend, BackendError, EnsembleResult, Initial, Precision, Progress, Stage,
    Status,
};
use crate::model::{State, STATE_LEN};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Default members per chunk. A stage of several chunks is saved after each;
/// runs of many small stages (sweeps) are saved at most once a second.
pub const CHUNK_MEMBERS: usize = 4096;
pub const SAVE_INTERVAL: Duration = Duration::from_secs(1);

/// One chunk's results with every f64 stored as its bits (exact, NaN-safe).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Packed {
    status: Vec<u32>,
    failed_at: Vec<u32>,
    final_state: Vec<u64>,
    max_abs: Vec<u64>,
    points_per_member: usize,
    poincare: Vec<u64>,
    lyapunov: Vec<u64>,
    lyapunov_se: Vec<u64>,
}

fn bits(v: impl IntoIterator<Item = f64>) -> Vec<u64> {
    v.into_iter().map(f64::to_bits).collect()
}

fn floats(v: &[u64]) -> Vec<f64> {
    v.iter().map(|b| f64::from_bits(*b)).collect()
}

fn states<const N: usize>(v: &[u64]) -> Vec<[f64; N]> {
    v.chunks_exact(N)
        .map(|c| std::array::from_fn(|i| f64::from_bits(c[i])))
        .collect()
}

impl Packed {
    pub fn pack(r: &EnsembleResult) -> Packed {
        Packed {
            status: r.status.iter().map(|s| s.code()).collect(),
            failed_at: r.failed_at.clone(),
            final_state: bits(r.final_state.iter().flatten().copied()),
            max_abs: bits(r.max_abs.iter().flatten().copied()),
            points_per_member: r.points_per_member,
            poincare: bits(r.poincare.iter().flatten().copied()),
            lyapunov: bits(r.lyapunov.iter().copied()),
            lyapunov_se: bits(r.lyapunov_se.iter().copied()),
        }
    }

    pub fn unpack(&self) -> EnsembleResult {
        EnsembleResult {
            status: self.status.iter().map(|c| Status::from_code(*c)).collect(),
            failed_at: self.failed_at.clone(),
            final_state: states::<STATE_LEN>(&self.final_state),
            max_abs: states(&self.max_abs),
            points_per_member: self.points_per_member,
            poincare: states::<STATE_LEN>(&self.poincare),
            lyapunov: floats(&self.lyapunov),
            lyapunov_se: floats(&self.lyapunov_se),
        }
    }
}

/// The checkpoint file: which run, and the finished chunks of each stage.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Progressed {
    run: String,
    stages: Vec<Vec<Packed>>,
}

/// Appends `b`'s members to `a`.
pub fn extend(a: &mut EnsembleResult, b: EnsembleResult) {
    a.status.extend(b.status);
    a.failed_at.extend(b.failed_at);
    a.final_state.extend(b.final_state);
    a.max_abs.extend(b.max_abs);
    a.poincare.extend(b.poincare);
    a.lyapunov.extend(b.lyapunov);
    a.lyapunov_se.extend(b.lyapunov_se);
}

pub struct Checkpointed {
    inner: Box<dyn Backend>,
    path: PathBuf,
    saved: Progressed,
    stage: usize,
    previous: Option<Vec<State>>,
    last_save: Instant,
    chunk: usize,
}

impl Checkpointed {
    /// Wraps `inner`; resumes from `path` if it holds a checkpoint of the same
    /// `run` (the command line), and refuses one of another run.
    pub fn open(
        inner: Box<dyn Backend>,
        path: PathBuf,
        run: String,
        chunk: usize,
    ) -> Result<Checkpointed, BackendError> {
        let saved = match std::fs::read_to_string(&path) {
            Ok(text) => {
                let p: Progressed = serde_json::from_str(&text).map_err(|e| {
                    BackendError::Checkpoint(format!("{} is not a checkpoint: {e}", path.display()))
                })?;
                if p.run != run {
                    return Err(BackendError::Checkpoint(format!(
                        "{} belongs to another run (`{}`); remove it or use another file",
                        path.display(),
                        p.run
                    )));
                }
                let chunks: usize = p.stages.iter().map(Vec::len).sum();
                eprintln!("resuming from {}: {chunks} finished chunks", path.display());
                p
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Progressed {
                run,
                stages: Vec::new(),
            },
            Err(e) => {
                return Err(BackendError::Checkpoint(format!(
                    "cannot read {}: {e}",
                    path.display()
                )))
            }
        };
        Ok(Checkpointed {
            inner,
            path,
            saved,
            stage: 0,
            previous: None,
            last_save: Instant::now(),
            chunk: chunk.max(1),
        })
    }

    fn save(&mut self) -> Result<(), BackendError> {
        let err = |e: String| {
            BackendError::Checkpoint(format!("cannot write {}: {e}", self.path.display()))
        };
        let text = serde_json::to_string(&self.saved).map_err(|e| err(e.to_string()))?;
        let mut temp = self.path.clone().into_os_string();
        temp.push(".partial");
        std::fs::write(&temp, text).map_err(|e| err(e.to_string()))?;
        std::fs::rename(&temp, &self.path).map_err(|e| err(e.to_string()))?;
        self.last_save = Instant::now();
        Ok(())
    }
}

impl Backend for Checkpointed {
    fn describe(&self) -> String {
        format!(
            "{} with checkpoints in {}",
            self.inner.describe(),
            self.path.display()
        )
    }

    fn precision(&self) -> Precision {
        self.inner.precision()
    }

    /// The run and its outputs are done: the checkpoint is no longer needed.
    fn complete(&mut self) -> Result<(), BackendError> {
        match std::fs::remove_file(&self.path) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(BackendError::Checkpoint(format!(
                "cannot remove {}: {e}",
                self.path.display()
            ))),
        }
    }

    fn run(
        &mut self,
        stage: &Stage,
        progress: &dyn Progress,
    ) -> Result<EnsembleResult, BackendError> {
        stage.check()?;
        let initial = stage
            .initial
            .states(self.previous.as_deref(), stage.len())?
            .to_vec();
        if self.saved.stages.len() <= self.stage {
            self.saved.stages.push(Vec::new());
        }
        let n = stage.len();
        let chunks = n.div_ceil(self.chunk);
        let mut result: Option<EnsembleResult> = None;
        for c in 0..chunks {
            let range = c * self.chunk..((c + 1) * self.chunk).min(n);
            let sub = Stage {
                params: stage.params[range.clone()].to_vec(),
                initial: Initial::Given(initial[range].to_vec()),
                ..stage.clone()
            };
            let part = match self.saved.stages[self.stage].get(c) {
                Some(p) => {
                    progress.advance(member_steps(&sub));
                    p.unpack()
                }
                None => {
                    let r = self.inner.run(&sub, progress)?;
                    self.saved.stages[self.stage].push(Packed::pack(&r));
                    if chunks > 1 || self.last_save.elapsed() >= SAVE_INTERVAL {
                        self.save()?;
                    }
                    r
                }
            };
            match &mut result {
                Some(r) => extend(r, part),
                None => result = Some(part),
            }
        }
        let result = result.ok_or_else(|| BackendError::Shape("empty stage".into()))?;
        self.previous = Some(result.final_state.clone());
        self.stage += 1;
        Ok(result)
    }
}
