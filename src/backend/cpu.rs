//! The CPU backend: f64 RK4 on each member's period grid, rayon across batches
//! of `LANES` members that are integrated together (see [`super::lanes`]).
//! Batches are fixed by member index, so results are bit-identical for any
//! thread count, and every vector unit rounds alike (see [`super::units`]).

use super::batch::Batch;
use super::lanes::LANES;
use super::units::integrate_batch;
pub use super::units::VectorUnit;
use crate::ensemble::{Backend, BackendError, EnsembleResult, Precision, Progress, Stage};
use crate::model::State;
use rayon::prelude::*;

/// f64 reference engine; keeps the last stage's final states for continuations.
pub struct CpuBackend {
    pool: rayon::ThreadPool,
    unit: VectorUnit,
    previous: Option<Vec<State>>,
}

impl CpuBackend {
    /// A backend on `threads` threads (0: one per core).
    /// Uses the widest vector unit, or the one `FULLCAR_CPU_UNIT` names.
    pub fn new(threads: usize) -> Result<CpuBackend, BackendError> {
        let unit = VectorUnit::from_env().map_err(BackendError::Unsupported)?;
        CpuBackend::with_unit(threads, unit)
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
            .num_threads(threads)
            .build()
            .map_err(|e| BackendError::Unsupported(format!("cannot start threads: {e}")))?;
        Ok(CpuBackend {
            pool,
            unit,
            previous: None,
        })
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    pub fn unit(&self) -> VectorUnit {
        self.unit
    }
}

impl Backend for CpuBackend {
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
        let ppm = if stage.record.poincare {
            stage.schedule.recorded as usize
        } else {
            0
        };
        let mut poincare = vec![[0.0; 14]; n * ppm];
        // Full batches of LANES members run vectorised; the remainder one lane
        // per member (the same arithmetic, so grouping never changes a result).
        let mut units: Vec<(std::ops::Range<usize>, &mut [State])> = Vec::new();
        let mut rest: &mut [State] = &mut poincare;
        let mut begin = 0;
        while begin < n {
            let size = if n - begin >= LANES { LANES } else { 1 };
            let (mine, tail) = std::mem::take(&mut rest).split_at_mut(size * ppm);
            units.push((begin..begin + size, mine));
            rest = tail;
            begin += size;
        }
        let mut batches = Vec::with_capacity(units.len());
        let work = |(members, points): (std::ops::Range<usize>, &mut [State])| {
            let steps: u64 = stage.params[members.clone()]
                .iter()
                .map(|p| crate::ensemble::member_steps_of(p, &stage.schedule))
                .sum();
            let (params, y0) = (&stage.params[members.clone()], &initial[members.clone()]);
            let batch = Batch {
                params,
                y0,
                schedule: &stage.schedule,
                record: stage.record,
                points,
            };
            let s = if members.len() == LANES {
                integrate_batch::<LANES>(batch, self.unit)
            } else {
                integrate_batch::<1>(batch, self.unit)
            };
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
        let lyap: Vec<(f64, f64)> = if stage.record.lyapunov {
            summaries.iter().map(|s| s.growth.rate(s.period)).collect()
        } else {
            Vec::new()
        };
        self.previous = Some(final_state.clone());
        Ok(EnsembleResult {
            status: summaries.iter().map(|s| s.status).collect(),
            failed_at: summaries.iter().map(|s| s.failed_at).collect(),
            final_state,
            max_abs: if stage.record.max_abs {
                summaries.iter().map(|s| s.max_abs).collect()
            } else {
                Vec::new()
            },
            points_per_member: ppm,
            poincare,
            lyapunov: lyap.iter().map(|l| l.0).collect(),
            lyapunov_se: lyap.iter().map(|l| l.1).collect(),
        })
    }
}
