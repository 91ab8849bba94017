//! The ensemble: N members (each a full parameter set and an initial state), a
//! schedule, what to record, and the result with a status per member. The
//! [`Backend`] trait is the only door from analyses to the engines.

pub mod checkpoint;
mod result;
pub mod ride;
mod schedule;

pub use result::{EnsembleResult, Status};
pub use ride::{RideMember, RideRecord, RideSchedule, RideStage};
#[allow(deprecated)]
pub use schedule::Record;
pub use schedule::{lyapunov_separation, PerPeriod, Schedule};

use crate::model::{Params, State};

/// Where a stage's initial states come from.
#[derive(Debug, Clone, PartialEq)]
pub enum Initial {
    /// One state per member.
    Given(Vec<State>),
    /// The final states of the previous stage run on the same backend (a
    /// continuation); a backend may keep them on its device.
    Continue,
}

impl Initial {
    /// The states a stage of `members` members starts from: the given ones,
    /// or `previous` (the last stage's final states) if it has one per member.
    pub fn states<'a>(
        &'a self,
        previous: Option<&'a [State]>,
        members: usize,
    ) -> Result<&'a [State], BackendError> {
        match (self, previous) {
            (Initial::Given(states), _) => Ok(states),
            (Initial::Continue, Some(prev)) if prev.len() == members => Ok(prev),
            (Initial::Continue, prev) => Err(BackendError::NoPrevious {
                had: prev.map_or(0, <[State]>::len),
                want: members,
            }),
        }
    }
}

/// One stage of work: members, where they start, and how long they run.
#[derive(Debug, Clone)]
pub struct Stage {
    /// One parameter set per member.
    pub params: Vec<Params>,
    /// Where the members start.
    pub initial: Initial,
    /// How long they run.
    pub schedule: Schedule,
    /// What is kept of them.
    pub record: PerPeriod,
    /// Recorded periods per member, each at most `schedule.recorded` (None:
    /// every member runs `schedule.recorded`). Lets one stage give members at
    /// very different frequencies about equal work.
    pub lengths: Option<Vec<u32>>,
    /// Direction of each member's Lyapunov separation at the start, to
    /// continue an exponent from an earlier stage's `final_separation` (None,
    /// or a zero vector: the default direction).
    pub separation: Option<Vec<State>>,
}

impl Stage {
    /// A stage in which every member runs the whole schedule from the
    /// default Lyapunov direction.
    pub fn new(
        params: Vec<Params>,
        initial: Initial,
        schedule: Schedule,
        record: PerPeriod,
    ) -> Stage {
        Stage {
            params,
            initial,
            schedule,
            record,
            lengths: None,
            separation: None,
        }
    }

    /// Number of members.
    pub fn len(&self) -> usize {
        self.params.len()
    }

    /// Recorded periods of member `m`.
    pub fn length(&self, m: usize) -> u32 {
        self.lengths
            .as_ref()
            .map_or(self.schedule.recorded, |l| l[m])
    }

    /// Members `range` of this stage, as a stage of their own.
    pub fn slice(&self, range: std::ops::Range<usize>, initial: Initial) -> Stage {
        Stage {
            params: self.params[range.clone()].to_vec(),
            initial,
            schedule: self.schedule,
            record: self.record,
            lengths: self.lengths.as_ref().map(|l| l[range.clone()].to_vec()),
            separation: self.separation.as_ref().map(|s| s[range].to_vec()),
        }
    }

    /// Whether the stage has no members.
    pub fn is_empty(&self) -> bool {
        self.params.is_empty()
    }

    /// Refuses a stage whose parts do not fit together.
    pub fn check(&self) -> Result<(), BackendError> {
        if let Initial::Given(states) = &self.initial {
            if states.len() != self.params.len() {
                return Err(BackendError::Count {
                    what: "initial states",
                    got: states.len(),
                    members: self.params.len(),
                });
            }
        }
        for (i, p) in self.params.iter().enumerate() {
            p.validate()
                .map_err(|error| BackendError::Member { index: i, error })?;
        }
        let n = self.params.len();
        if let Some(lengths) = &self.lengths {
            if lengths.len() != n {
                return Err(BackendError::Count {
                    what: "lengths",
                    got: lengths.len(),
                    members: n,
                });
            }
            if let Some((m, l)) = lengths
                .iter()
                .enumerate()
                .find(|(_, &l)| l > self.schedule.recorded)
            {
                return Err(BackendError::Shape(format!(
                    "member {m}: length {l} exceeds the schedule's {} recorded periods",
                    self.schedule.recorded
                )));
            }
        }
        if let Some(sep) = &self.separation {
            if sep.len() != n {
                return Err(BackendError::Count {
                    what: "separations",
                    got: sep.len(),
                    members: n,
                });
            }
        }
        self.schedule.check()
    }
}

/// Which arithmetic an engine integrates in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// Single precision (GPU only).
    F32,
    /// Double precision.
    F64,
}

impl Precision {
    /// `f32` or `f64`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

/// Why a backend could not run a stage (a failed *member* is not an error:
/// it is a [`Status`] in the result).
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    /// A stage's list of `what` (initial states, lengths, separations)
    /// whose length is not its member count.
    #[error("ensemble is malformed: {got} {what} for {members} members")]
    Count {
        /// What the list holds.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The stage's members.
        members: usize,
    },
    /// A member whose parameters are refused.
    #[error("ensemble is malformed: member {index}: {error}")]
    Member {
        /// The member's index in the stage.
        index: usize,
        /// Why its parameters are refused.
        error: crate::model::params::ParamError,
    },
    /// A parameter an analysis set for its members is refused.
    #[error("ensemble is malformed: {0}")]
    Param(#[from] crate::model::params::ParamError),
    /// A member's step grid cannot be built.
    #[error("ensemble is malformed: {0}")]
    Grid(#[from] crate::integrate::grid::GridError),
    /// The caller that takes an analysis's results as they come stopped
    /// it (its own error says why).
    #[error("stopped by the caller")]
    Stopped,
    /// Other parts that do not fit together (a member's length beyond the
    /// schedule, a policy or schedule out of range, a track without points).
    #[error("ensemble is malformed: {0}")]
    Shape(String),
    /// A continuation with no previous stage of the same size.
    #[error("no previous stage to continue from (or it had {had} members, this one {want})")]
    NoPrevious {
        /// Members of the previous stage (0 if none).
        had: usize,
        /// Members of this one.
        want: usize,
    },
    /// The GPU failed (see [`GpuError`]); under `--backend auto` the run
    /// moves to the CPU.
    #[error("GPU: {0}")]
    Gpu(#[from] GpuError),
    /// The engine cannot run this (a precision it lacks, a setting out of range).
    #[error("{0}")]
    Unsupported(String),
    /// The engine cannot run this stage, and another can: `remedy` says which.
    #[error("{why}; {}", .remedy.words())]
    Refused {
        /// Why this engine cannot.
        why: String,
        /// What runs it instead.
        remedy: Remedy,
    },
    /// The checkpoint journal cannot be read or written.
    #[error("checkpoint: {0}")]
    Checkpoint(#[from] checkpoint::CheckpointError),
}

/// What runs a stage an engine refused, in the library's words (the binary
/// says it with its flags).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Remedy {
    /// The f64 CPU engine.
    CpuEngine,
    /// An engine in f64: the GPU opened in f64, or the CPU engine.
    F64,
    /// The GPU opened in f64 (its ride path).
    GpuF64,
    /// The GPU in f32, or the CPU engine.
    F32OrCpu,
    /// f32 is the GPU engine's precision; every other engine is f64.
    F32OnGpu,
}

impl Remedy {
    /// The remedy in words.
    pub fn words(self) -> &'static str {
        match self {
            Remedy::CpuEngine => "the f64 CPU engine runs it",
            Remedy::F64 => "an f64 engine runs it (the GPU in f64, or the CPU engine)",
            Remedy::GpuF64 => "the GPU opened in f64 runs it",
            Remedy::F32OrCpu => "the GPU in f32, or the CPU engine, runs it",
            Remedy::F32OnGpu => {
                "f32 is a precision of the GPU engine; in f64 the CPU engine runs it"
            }
        }
    }
}

/// How the GPU failed. The driver's own words are kept as text: this type
/// names no wgpu type, so analyses can match on it without the `gpu` feature.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GpuError {
    /// No adapter was found.
    #[error("no GPU adapter found (install a Vulkan driver, e.g. mesa-vulkan-drivers, or run on the CPU engine)")]
    NoAdapter,
    /// The adapter cannot compute in f64.
    #[error("adapter {adapter} does not support f64 in shaders (SHADER_F64); run in f32, or on the CPU engine")]
    NoF64 {
        /// The adapter's name.
        adapter: String,
    },
    /// The device could not be opened.
    #[error("cannot open {adapter}: {message}")]
    Open {
        /// The adapter's name.
        adapter: String,
        /// The driver's message.
        message: String,
    },
    /// A kernel failed to compile.
    #[error("the {precision} kernel does not compile: {message}")]
    Compile {
        /// `f32` or `f64`.
        precision: &'static str,
        /// The validation error.
        message: String,
    },
    /// The device ran out of memory.
    #[error("out of device memory: {0}")]
    OutOfMemory(String),
    /// The driver refused a command (a validation error).
    #[error("{0}")]
    Validation(String),
    /// The device was lost or failed internally.
    #[error("device lost: {0}")]
    Lost(String),
    /// Results could not be read back.
    #[error("cannot read results back: {0}")]
    Readback(String),
}

/// Progress of a long run: member-steps done (engines report these), and
/// points whose verdict is decided (settling reports these; its work per
/// point is not known in advance).
pub trait Progress: Sync {
    /// `member_steps` more member-steps are done.
    fn advance(&self, member_steps: u64);
    /// `points` more points have their verdict.
    fn decided(&self, _points: u64) {}
    /// The member-steps a settling run has left changed by `change` (see
    /// `analysis::outlook`): the sums of all changes are what is left.
    /// Dropped by default.
    fn work_left(&self, _change: WorkLeft) {}
    /// Something the user should know that is not an error (an engine
    /// falling back to the CPU): the library prints nothing itself, so the
    /// program decides where it goes. Dropped by default.
    fn notice(&self, _message: &str) {}
}

/// Member-steps a settling run has left (or a change of them): the
/// estimate, the most (every undecided member to its budget), and how many
/// members' share of the estimate is only a lower bound.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WorkLeft {
    /// The estimate.
    pub estimate: i64,
    /// The most.
    pub most: i64,
    /// Members whose share of the estimate is a lower bound.
    pub unsure: i64,
}

impl WorkLeft {
    /// `self − other`, entry by entry.
    pub fn minus(self, other: WorkLeft) -> WorkLeft {
        WorkLeft {
            estimate: self.estimate - other.estimate,
            most: self.most - other.most,
            unsure: self.unsure - other.unsure,
        }
    }
}

/// A progress sink that ignores everything.
pub struct NoProgress;

impl Progress for NoProgress {
    fn advance(&self, _: u64) {}
}

/// An engine that integrates ensembles. Analyses talk only to this trait.
pub trait Backend {
    /// Short description, e.g. "cpu f64 (2 threads)".
    fn describe(&self) -> String;
    /// The arithmetic it integrates in.
    fn precision(&self) -> Precision;
    /// Runs one stage; `Initial::Continue` starts from the previous stage's final states.
    fn run(
        &mut self,
        stage: &Stage,
        progress: &dyn Progress,
    ) -> Result<EnsembleResult, BackendError>;
    /// Runs a ride stage (members driving roads, see [`ride`]); engines
    /// without a ride path refuse it, naming themselves.
    fn ride(
        &mut self,
        _stage: &RideStage,
        _progress: &dyn Progress,
    ) -> Result<Vec<RideRecord>, BackendError> {
        Err(BackendError::Refused {
            why: format!("{} has no ride path", self.describe()),
            remedy: Remedy::CpuEngine,
        })
    }
}

/// Member-steps one member takes through a schedule, recording `recorded` periods.
pub fn member_steps_of(params: &Params, schedule: &Schedule, recorded: u32) -> u64 {
    schedule
        .grid(params.frequency)
        .map_or(0, |g| g.steps_per_period as u64)
        * (schedule.transient as u64 + recorded as u64)
}

/// Total member-steps of a stage (for progress bars and throughput).
pub fn member_steps(stage: &Stage) -> u64 {
    stage
        .params
        .iter()
        .enumerate()
        .map(|(m, p)| member_steps_of(p, &stage.schedule, stage.length(m)))
        .sum()
}
