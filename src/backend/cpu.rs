//! The CPU backend: f64 RK4 on each member's period grid, rayon across batches
//! of `LANES` members that are integrated together (see [`super::lanes`]).
//! Batches are fixed by member index, so results are bit-identical for any
//! thread count.

use super::lanes::{lane_of, phases_ahead, set_lane, LaneState, VehicleLanes, LANES, PHASE_ZERO};
use crate::ensemble::lyapunov_separation;
use crate::ensemble::{
    Backend, BackendError, EnsembleResult, Initial, Precision, Progress, Record, Schedule, Stage,
    Status,
};
use crate::integrate::lyapunov::{perturbed, renormalize, GrowthStats};
use crate::model::{Params, State, Vehicle, DOF, STATE_LEN};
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
                integrate_batch::<LANES>(batch)
            } else {
                integrate_batch::<1>(batch)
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

fn abs_q(y: &State) -> [f64; DOF] {
    std::array::from_fn(|i| y[i].abs())
}

/// Per-lane progress through the schedule.
struct Cursor<const L: usize> {
    k: [u32; L],
    period: [u32; L],
    active: [bool; L],
}

/// One batch of work: members, their initial states, and where their
/// Poincaré points go (`recorded` points per member).
struct Batch<'a> {
    params: &'a [Params],
    y0: &'a [State],
    schedule: &'a Schedule,
    record: Record,
    points: &'a mut [State],
}

type BatchResult = Result<Vec<Summary>, BackendError>;

/// Integrates up to `LANES` members together, compiled for the widest vector
/// instructions this processor has (checked at run time).
fn integrate_batch<const L: usize>(batch: Batch) -> BatchResult {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor supports AVX-512F, checked just above.
            return unsafe { batch_avx512::<L>(batch) };
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2, checked just above.
            return unsafe { batch_avx2::<L>(batch) };
        }
    }
    batch_generic::<L>(batch)
}

/// `batch_generic` compiled with more vector instructions enabled.
macro_rules! with_features {
    ($name:ident, $features:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        fn $name<const L: usize>(batch: Batch) -> BatchResult {
            batch_generic::<L>(batch)
        }
    };
}

with_features!(batch_avx512, "avx512f");
with_features!(batch_avx2, "avx2");

/// Integrates up to `LANES` members together through the schedule.
#[inline(always)]
fn batch_generic<const L: usize>(batch: Batch) -> BatchResult {
    let Batch {
        params,
        y0,
        schedule,
        record,
        points,
    } = batch;
    let m = params.len();
    let vehicles: Vec<Vehicle> = params.iter().map(Vehicle::new).collect();
    let grids = params
        .iter()
        .map(|p| schedule.grid(p.frequency))
        .collect::<Result<Vec<_>, _>>()?;
    let lanes = VehicleLanes::<L>::new(&vehicles);
    let pad = |l: usize| l.min(m - 1);
    let n: [u32; L] = std::array::from_fn(|l| grids[pad(l)].steps_per_period);
    let dt: [f64; L] = std::array::from_fn(|l| grids[pad(l)].dt);
    let d0 = lyapunov_separation(Precision::F64);
    let mut y: LaneState<L> = [[0.0; L]; STATE_LEN];
    let mut ys = y;
    for l in 0..L {
        set_lane(&mut y, l, &y0[pad(l)]);
        set_lane(&mut ys, l, &perturbed(&y0[pad(l)], d0));
    }
    let mut out: Vec<Summary> = (0..m)
        .map(|l| Summary {
            status: Status::Ok,
            failed_at: u32::MAX,
            final_state: y0[l],
            max_abs: if schedule.transient == 0 {
                abs_q(&y0[l])
            } else {
                [0.0; DOF]
            },
            growth: GrowthStats::default(),
            period: grids[l].period,
        })
        .collect();
    let mut cur = Cursor {
        k: [0; L],
        period: [0; L],
        active: std::array::from_fn(|l| l < m),
    };
    let ppm = points.len() / m.max(1);
    let (transient, total) = (schedule.transient, schedule.total_periods());
    let mut start = ([PHASE_ZERO.0; L], [PHASE_ZERO.1; L]);
    while cur.active.iter().any(|a| *a) {
        let [half, end] = phases_ahead(&cur.k, &n);
        let ph = [start, half, end];
        start = end;
        lanes.step(&ph, &dt, &mut y);
        if record.lyapunov {
            lanes.step(&ph, &dt, &mut ys);
        }
        for l in 0..m {
            if !cur.active[l] {
                continue;
            }
            if record.max_abs && cur.period[l] >= transient {
                for (i, q) in out[l].max_abs.iter_mut().enumerate() {
                    *q = q.max(y[i][l].abs());
                }
            }
            cur.k[l] += 1;
            if cur.k[l] < n[l] {
                continue;
            }
            // Period end: renormalise the shadow, check the status, record.
            let p = cur.period[l];
            let yl = lane_of(&y, l);
            let s = &mut out[l];
            if record.lyapunov {
                let mut shadow = lane_of(&ys, l);
                let g = renormalize(&yl, &mut shadow, d0);
                set_lane(&mut ys, l, &shadow);
                if p >= transient {
                    s.growth.add(g);
                }
            }
            let status = Status::of_state(&yl, schedule.runaway);
            if status != Status::Ok {
                (s.status, s.failed_at, s.final_state) = (status, p, yl);
                cur.active[l] = false;
                continue;
            }
            if p >= transient && ppm > 0 {
                points[l * ppm + (p - transient) as usize] = yl;
            }
            cur.k[l] = 0;
            (start.0[l], start.1[l]) = PHASE_ZERO;
            cur.period[l] = p + 1;
            if p + 1 == transient {
                s.max_abs = abs_q(&yl);
            }
            if p + 1 == total {
                s.final_state = yl;
                cur.active[l] = false;
            }
        }
    }
    Ok(out)
}
