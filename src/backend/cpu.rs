//! The CPU backend: f64 RK4 on each member's period grid, rayon across members.
//! Members are independent, so results are bit-identical for any thread count.

use crate::ensemble::lyapunov_separation;
use crate::ensemble::{
    Backend, BackendError, EnsembleResult, Initial, Precision, Progress, Record, Schedule, Stage,
    Status,
};
use crate::integrate::lyapunov::{perturbed, renormalize, GrowthStats};
use crate::integrate::rk4_period;
use crate::model::{Params, State, Vehicle, DOF};
use rayon::prelude::*;

/// f64 reference engine; keeps the last stage's final states for continuations.
pub struct CpuBackend {
    pool: rayon::ThreadPool,
    previous: Option<Vec<State>>,
}

/// One member's summary (its Poincaré points are written in place).
#[derive(Debug, Clone, Copy)]
struct Summary {
    status: Status,
    failed_at: u32,
    final_state: State,
    max_abs: [f64; DOF],
    growth: GrowthStats,
    period: f64,
}

impl CpuBackend {
    /// A backend on `threads` threads (0: one per core).
    pub fn new(threads: usize) -> Result<CpuBackend, BackendError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| BackendError::Unsupported(format!("cannot start threads: {e}")))?;
        Ok(CpuBackend {
            pool,
            previous: None,
        })
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
}

impl Backend for CpuBackend {
    fn describe(&self) -> String {
        format!("cpu f64 ({} threads)", self.threads())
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
        let initial: &[State] = match &stage.initial {
            Initial::Given(states) => states,
            Initial::Continue => match &self.previous {
                Some(prev) if prev.len() == n => prev,
                prev => {
                    return Err(BackendError::NoPrevious {
                        had: prev.as_ref().map_or(0, Vec::len),
                        want: n,
                    })
                }
            },
        };
        let ppm = if stage.record.poincare {
            stage.schedule.recorded as usize
        } else {
            0
        };
        let mut poincare = vec![[0.0; 14]; n * ppm];
        let mut summaries = Vec::with_capacity(n);
        let work = |(m, points): (usize, &mut [State])| {
            let s = integrate_member(
                &stage.params[m],
                &initial[m],
                &stage.schedule,
                stage.record,
                points,
            );
            progress.advance(crate::ensemble::member_steps_of(
                &stage.params[m],
                &stage.schedule,
            ));
            s
        };
        self.pool.install(|| {
            if ppm == 0 {
                (0..n)
                    .into_par_iter()
                    .map(|m| work((m, &mut [])))
                    .collect_into_vec(&mut summaries);
            } else {
                poincare
                    .par_chunks_mut(ppm)
                    .enumerate()
                    .map(work)
                    .collect_into_vec(&mut summaries);
            }
        });
        let summaries: Vec<Summary> = summaries.into_iter().collect::<Result<_, _>>()?;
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

fn abs_q(y: &State) -> [f64; DOF] {
    std::array::from_fn(|i| y[i].abs())
}

/// Integrates one member through the schedule, writing its Poincaré points.
fn integrate_member(
    params: &Params,
    y0: &State,
    schedule: &Schedule,
    record: Record,
    points: &mut [State],
) -> Result<Summary, BackendError> {
    let vehicle = Vehicle::new(params);
    let grid = schedule.grid(params.frequency)?;
    let d0 = lyapunov_separation(Precision::F64);
    let mut y = *y0;
    let mut shadow = perturbed(&y, d0);
    let mut summary = Summary {
        status: Status::Ok,
        failed_at: u32::MAX,
        final_state: y,
        max_abs: [0.0; DOF],
        growth: GrowthStats::default(),
        period: grid.period,
    };
    for period in 0..schedule.total_periods() {
        let recording = period >= schedule.transient;
        if period == schedule.transient {
            summary.max_abs = abs_q(&y);
        }
        if recording && record.max_abs {
            let max_abs = &mut summary.max_abs;
            rk4_period(&vehicle, &grid, &mut y, |_, y| {
                for (m, q) in max_abs.iter_mut().zip(y) {
                    *m = m.max(q.abs());
                }
            });
        } else {
            rk4_period(&vehicle, &grid, &mut y, |_, _| {});
        }
        if record.lyapunov {
            rk4_period(&vehicle, &grid, &mut shadow, |_, _| {});
            let g = renormalize(&y, &mut shadow, d0);
            if recording {
                summary.growth.add(g);
            }
        }
        let status = Status::of_state(&y, schedule.runaway);
        if status != Status::Ok {
            summary.status = status;
            summary.failed_at = period;
            break;
        }
        if recording && !points.is_empty() {
            points[(period - schedule.transient) as usize] = y;
        }
    }
    summary.final_state = y;
    Ok(summary)
}
