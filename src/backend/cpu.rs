//! The CPU backend: f64 RK4 on each member's period grid, rayon across batches
//! of up to `LANES` members that are integrated together (see
//! `backend::lanes`). Members are packed into batches by their work (steps
//! to run), dearest first, so the members of one batch end together and
//! few-member stages still fill every thread; a lane's result never depends
//! on its batch (the same arithmetic in every lane, padding lanes repeat a
//! member), so results are bit-identical for any packing and thread count,
//! and every vector unit rounds alike (see `backend::units`).
//!
//! **Invariant.** CPU results are bit-identical for any thread count, packing
//! and shard split (tested).

use super::batch::{Batch, Records, Summary};
use super::lanes::LANES;
use super::settings::EngineSettings;
use super::units::integrate_batch;
pub use super::units::VectorUnit;
use crate::ensemble::{
    member_steps_of, Backend, BackendError, EnsembleResult, Initial, Precision, Progress, Stage,
};
use crate::model::{State, DOF};
use rayon::prelude::*;

/// Members a batch of [`LANES`] needs to outrun as many one-lane batches:
/// an eight-lane batch costs what its dearest lane does, about 3.5 times a
/// one-lane member's step on the same thread (AVX-512, measured: 1.39e7
/// member-steps/s for eight lanes, 4.0e6 for one).
const FULL_ENOUGH: usize = 3;

/// The batches of a stage of members with `work` each, on `threads`
/// threads: dearest first, in batches of [`LANES`] (fewer where the stage
/// has fewer than `threads` full batches, so every thread has one), and
/// one lane each where a batch would hold fewer than [`FULL_ENOUGH`].
fn pack(work: &[u64], threads: usize) -> Vec<Vec<usize>> {
    let n = work.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&m| (std::cmp::Reverse(work[m]), m));
    let count = n.div_ceil(LANES).max(n.min(threads.max(1)));
    let size = n.div_ceil(count.max(1)).max(1);
    let mut batches = Vec::with_capacity(count);
    for chunk in order.chunks(size) {
        if chunk.len() >= FULL_ENOUGH {
            batches.push(chunk.to_vec());
        } else {
            batches.extend(chunk.iter().map(|&m| vec![m]));
        }
    }
    batches
}

/// A batch's own record buffers, copied into the stage's afterwards.
struct Buffers {
    points: Vec<State>,
    max_abs: Vec<[f64; DOF]>,
    growth: Vec<f64>,
}

impl Buffers {
    fn new(members: usize, periods: usize, record: crate::ensemble::PerPeriod) -> Buffers {
        let slots = |on: bool| if on { members * periods } else { 0 };
        Buffers {
            points: vec![[0.0; 14]; slots(record.poincare)],
            max_abs: vec![[0.0; DOF]; slots(record.max_abs)],
            growth: vec![0.0; slots(record.lyapunov)],
        }
    }

    fn records(&mut self, periods: usize) -> Records<'_> {
        Records {
            periods,
            points: &mut self.points,
            max_abs: &mut self.max_abs,
            growth: &mut self.growth,
        }
    }
}

/// f64 reference engine; keeps the last stage's final states for continuations.
pub struct CpuBackend {
    pool: rayon::ThreadPool,
    unit: VectorUnit,
    previous: Option<Vec<State>>,
    previous_separation: Option<Vec<State>>,
}

/// Most CPU threads per core a run may ask for: beyond it a typo (5000)
/// would only make the run crawl or hang.
pub const MAX_THREADS_PER_CORE: usize = 64;

/// This machine's cores (1 if it cannot tell).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The threads a run of `requested` uses: `requested`, or one per core for
/// 0; refused beyond [`MAX_THREADS_PER_CORE`] per core.
pub fn thread_count(requested: usize) -> Result<usize, BackendError> {
    let cores = cores();
    let cap = MAX_THREADS_PER_CORE * cores;
    if requested > cap {
        return Err(BackendError::Unsupported(format!(
            "{requested} threads is more than {cap} ({MAX_THREADS_PER_CORE} per core on this machine's {cores} cores)"
        )));
    }
    Ok(if requested == 0 { cores } else { requested })
}

impl CpuBackend {
    /// A backend on `threads` threads (0: one per core), on the widest
    /// vector unit this processor has.
    pub fn new(threads: usize) -> Result<CpuBackend, BackendError> {
        CpuBackend::with_unit(threads, VectorUnit::detect())
    }

    /// A backend as `settings` say (threads, and the vector unit if named).
    pub fn from_settings(settings: &EngineSettings) -> Result<CpuBackend, BackendError> {
        let unit = settings.cpu_unit.unwrap_or_else(VectorUnit::detect);
        CpuBackend::with_unit(settings.threads, unit)
    }

    /// A backend restricted to the vector unit `unit` (for comparisons).
    pub fn with_unit(threads: usize, unit: VectorUnit) -> Result<CpuBackend, BackendError> {
        if !unit.available() {
            return Err(BackendError::Unsupported(format!(
                "this processor has no {} unit",
                unit.name()
            )));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(thread_count(threads)?)
            .build()
            .map_err(|e| BackendError::Unsupported(format!("cannot start threads: {e}")))?;
        Ok(CpuBackend {
            pool,
            unit,
            previous: None,
            previous_separation: None,
        })
    }

    /// Threads the engine runs on.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The vector unit it integrates with.
    pub fn unit(&self) -> VectorUnit {
        self.unit
    }
}

impl Backend for CpuBackend {
    fn ride(
        &mut self,
        stage: &crate::ensemble::RideStage,
        progress: &dyn Progress,
    ) -> Result<Vec<crate::ensemble::RideRecord>, BackendError> {
        super::ride::check(stage)?;
        // Full batches of LANES members on the lanes, the rest one lane each.
        let n = stage.members.len();
        let full = n - n % LANES;
        let unit = self.unit;
        let (s, members) = (&stage.schedule, &stage.members);
        let mut parts: Vec<(usize, usize)> = (0..full).step_by(LANES).map(|b| (b, LANES)).collect();
        parts.extend((full..n).map(|b| (b, 1)));
        let records: Vec<Vec<crate::ensemble::RideRecord>> = self.pool.install(|| {
            parts
                .par_iter()
                .map(|&(b, size)| {
                    let chunk = &members[b..b + size];
                    if size == LANES {
                        super::units::ride_batch::<LANES>(chunk, s, progress, unit)
                    } else {
                        super::units::ride_batch::<1>(chunk, s, progress, unit)
                    }
                })
                .collect()
        });
        Ok(records.into_iter().flatten().collect())
    }

    fn describe(&self) -> String {
        format!("cpu f64 ({} threads, {})", self.threads(), self.unit.name())
    }

    fn precision(&self) -> Precision {
        Precision::F64
    }

    fn run(
        &mut self,
        stage: &Stage,
        progress: &dyn Progress,
    ) -> Result<EnsembleResult, BackendError> {
        stage.check()?;
        let n = stage.len();
        let initial = stage.initial.states(self.previous.as_deref(), n)?;
        // A continuation also continues the exponents, as on the GPU (whose
        // shadows stay on the device).
        let separation = match (&stage.separation, &stage.initial) {
            (Some(s), _) => Some(s.as_slice()),
            (None, Initial::Continue) => self.previous_separation.as_deref(),
            (None, Initial::Given(_)) => None,
        };
        let lengths: Vec<u32> = (0..n).map(|m| stage.length(m)).collect();
        let periods = stage.schedule.recorded as usize;
        let work: Vec<u64> = (0..n)
            .map(|m| member_steps_of(&stage.params[m], &stage.schedule, lengths[m]))
            .collect();
        let batches = pack(&work, self.threads());
        let run_batch = |members: &Vec<usize>| -> Result<(Vec<Summary>, Buffers), BackendError> {
            let pick = |v: &[State]| members.iter().map(|&m| v[m]).collect::<Vec<_>>();
            let params: Vec<_> = members.iter().map(|&m| stage.params[m]).collect();
            let y0 = pick(initial);
            let sep = separation.map(pick);
            let lens: Vec<u32> = members.iter().map(|&m| lengths[m]).collect();
            let mut buf = Buffers::new(members.len(), periods, stage.record);
            let batch = Batch {
                params: &params,
                y0: &y0,
                separation: sep.as_deref(),
                lengths: &lens,
                schedule: &stage.schedule,
                record: stage.record,
                out: buf.records(periods),
            };
            let s = if members.len() == 1 {
                integrate_batch::<1>(batch, self.unit)?
            } else {
                integrate_batch::<LANES>(batch, self.unit)?
            };
            progress.advance(members.iter().map(|&m| work[m]).sum());
            Ok((s, buf))
        };
        let done: Vec<Result<(Vec<Summary>, Buffers), BackendError>> = self
            .pool
            .install(|| batches.par_iter().with_max_len(1).map(run_batch).collect());
        // Back into member order.
        let slots = |on: bool| if on { n * periods } else { 0 };
        let mut points = vec![[0.0; 14]; slots(stage.record.poincare)];
        let mut max_abs = vec![[0.0; DOF]; slots(stage.record.max_abs)];
        let mut growth = vec![0.0; slots(stage.record.lyapunov)];
        let mut summaries: Vec<Option<Summary>> = vec![None; n];
        for (members, out) in batches.iter().zip(done) {
            let (s, buf) = out?;
            for (i, (&m, s)) in members.iter().zip(s).enumerate() {
                let (from, to) = (
                    i * periods..(i + 1) * periods,
                    m * periods..(m + 1) * periods,
                );
                if stage.record.poincare {
                    points[to.clone()].copy_from_slice(&buf.points[from.clone()]);
                }
                if stage.record.max_abs {
                    max_abs[to.clone()].copy_from_slice(&buf.max_abs[from.clone()]);
                }
                if stage.record.lyapunov {
                    growth[to].copy_from_slice(&buf.growth[from]);
                }
                summaries[m] = Some(s);
            }
        }
        let summaries: Vec<Summary> = summaries
            .into_iter()
            .map(|s| s.expect("every member in one batch"))
            .collect();
        let final_state: Vec<State> = summaries.iter().map(|s| s.final_state).collect();
        let final_separation: Vec<State> = if stage.record.lyapunov {
            summaries.iter().map(|s| s.separation).collect()
        } else {
            Vec::new()
        };
        self.previous = Some(final_state.clone());
        self.previous_separation = stage.record.lyapunov.then(|| final_separation.clone());
        Ok(EnsembleResult {
            status: summaries.iter().map(|s| s.status).collect(),
            failed_at: summaries.iter().map(|s| s.failed_at).collect(),
            final_state,
            periods,
            recorded: summaries.iter().map(|s| s.recorded).collect(),
            max_abs,
            poincare: points,
            growth,
            final_separation,
        })
    }
}
