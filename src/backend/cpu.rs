//! The CPU backend: f64 RK4 on each member's period grid, rayon across batches
//! of `LANES` members that are integrated together (see `backend::lanes`).
//! Batches are fixed by member index, so results are bit-identical for any
//! thread count, and every vector unit rounds alike (see `backend::units`).

use super::batch::{Batch, Records};
use super::lanes::LANES;
use super::settings::EngineSettings;
use super::units::integrate_batch;
pub use super::units::VectorUnit;
use crate::ensemble::{
    member_steps_of, Backend, BackendError, EnsembleResult, Initial, Precision, Progress, Stage,
};
use crate::model::{State, DOF};
use rayon::prelude::*;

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
        let slots = |on: bool| if on { n * periods } else { 0 };
        let mut points = vec![[0.0; 14]; slots(stage.record.poincare)];
        let mut max_abs = vec![[0.0; DOF]; slots(stage.record.max_abs)];
        let mut growth = vec![0.0; slots(stage.record.lyapunov)];
        // Full batches of LANES members run vectorised; the remainder one lane
        // per member (the same arithmetic, so grouping never changes a result).
        let mut units: Vec<(std::ops::Range<usize>, Records)> = Vec::new();
        let (mut p, mut q, mut g) = (&mut points[..], &mut max_abs[..], &mut growth[..]);
        let mut begin = 0;
        while begin < n {
            let size = if n - begin >= LANES { LANES } else { 1 };
            let take = |on: bool| if on { size * periods } else { 0 };
            let (p1, p2) = std::mem::take(&mut p).split_at_mut(take(stage.record.poincare));
            let (q1, q2) = std::mem::take(&mut q).split_at_mut(take(stage.record.max_abs));
            let (g1, g2) = std::mem::take(&mut g).split_at_mut(take(stage.record.lyapunov));
            let records = Records {
                periods,
                points: p1,
                max_abs: q1,
                growth: g1,
            };
            units.push((begin..begin + size, records));
            (p, q, g) = (p2, q2, g2);
            begin += size;
        }
        let mut batches = Vec::with_capacity(units.len());
        let work = |(members, out): (std::ops::Range<usize>, Records)| {
            let batch = Batch {
                params: &stage.params[members.clone()],
                y0: &initial[members.clone()],
                separation: separation.map(|s| &s[members.clone()]),
                lengths: &lengths[members.clone()],
                schedule: &stage.schedule,
                record: stage.record,
                out,
            };
            let s = if members.len() == LANES {
                integrate_batch::<LANES>(batch, self.unit)
            } else {
                integrate_batch::<1>(batch, self.unit)
            };
            let steps: u64 = members
                .map(|m| member_steps_of(&stage.params[m], &stage.schedule, lengths[m]))
                .sum();
            progress.advance(steps);
            s
        };
        self.pool.install(|| {
            units
                .into_par_iter()
                .map(work)
                .collect_into_vec(&mut batches)
        });
        let mut summaries = Vec::with_capacity(n);
        for b in batches {
            summaries.extend(b?);
        }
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
