//! Many shootings and continuations at once through one `Backend`: each
//! task (a branch of `continue --vary`) runs its own sequential algorithm on
//! its own thread, and its period maps go to [`BatchedMaps`], which waits
//! until every live task has asked for its next maps and then integrates
//! all of them as one ensemble (one stage per step grid and period) — so a
//! Newton iteration of every branch is one ensemble, and the GPU serves it
//! when it pays. The monodromy comes from central differences (2 × 14
//! shadow members per tangent job, relative step [`FD_REL`]); the engine
//! must integrate in f64, as Newton's tolerance (1e-10) lies far below
//! f32's rounding.

use super::maps::{Job, Mapped, PeriodMaps};
use crate::ensemble::{
    Backend, BackendError, Initial, PerPeriod, Precision, Progress, Schedule, Stage, Status,
};
use crate::model::jacobian::Jacobian;
use crate::model::{State, STATE_LEN};
use std::collections::HashMap;
use std::sync::{Condvar, Mutex, MutexGuard};

/// Relative step of the central differences of the monodromy: entry j of
/// the state moves by this times max(|y_j|, 1e-3 |y|∞). Rounding in f64
/// gives an error of about 1e-16 / FD_REL relative to the map's size, the
/// truncation FD_REL²: both near 1e-10, far below the dt/2 grid's
/// differences that the stability test allows for (1e-5 and more).
pub const FD_REL: f64 = 1e-6;

#[derive(Default)]
struct Shared {
    /// Tasks still running.
    live: usize,
    /// Requests waiting for the next ensemble, by ticket.
    pending: Vec<(u64, Vec<Job>)>,
    /// Answers not yet taken, by ticket.
    done: HashMap<u64, Vec<Result<Mapped, Status>>>,
    next: u64,
    /// The backend's failure: every later request is answered with failed members.
    failure: Option<BackendError>,
}

/// Period maps of many tasks, integrated together (see the module's header).
pub struct BatchedMaps {
    shared: Mutex<Shared>,
    changed: Condvar,
}

impl BatchedMaps {
    fn lock(&self) -> MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl PeriodMaps for BatchedMaps {
    fn run(&self, jobs: &[Job]) -> Vec<Result<Mapped, Status>> {
        let mut s = self.lock();
        if s.failure.is_some() {
            return vec![Err(Status::NonFinite); jobs.len()];
        }
        let ticket = s.next;
        s.next += 1;
        s.pending.push((ticket, jobs.to_vec()));
        self.changed.notify_all();
        loop {
            if let Some(out) = s.done.remove(&ticket) {
                return out;
            }
            s = self.changed.wait(s).unwrap_or_else(|e| e.into_inner());
        }
    }
}

/// Counts a task out when it ends, even by a panic, so the batcher never
/// waits for it.
struct Leaving<'a>(&'a BatchedMaps);

impl Drop for Leaving<'_> {
    fn drop(&mut self) {
        self.0.lock().live -= 1;
        self.0.changed.notify_all();
    }
}

/// Runs every task on its own thread, their period maps integrated together
/// on `backend` (an f64 engine); the tasks' results in order, or the
/// backend's error.
pub fn run_tasks<T, F>(
    backend: &mut dyn Backend,
    progress: &dyn Progress,
    tasks: Vec<F>,
) -> Result<Vec<T>, BackendError>
where
    T: Send,
    F: FnOnce(&dyn PeriodMaps) -> T + Send,
{
    if backend.precision() != Precision::F64 {
        return Err(BackendError::Refused {
            why: "shooting and continuation need an f64 engine: Newton's tolerance (1e-10) lies below f32's rounding".into(),
            remedy: crate::ensemble::Remedy::F64,
        });
    }
    let maps = BatchedMaps {
        shared: Mutex::new(Shared {
            live: tasks.len(),
            ..Shared::default()
        }),
        changed: Condvar::new(),
    };
    let results = std::thread::scope(|scope| {
        let handles: Vec<_> = tasks
            .into_iter()
            .map(|task| {
                let maps = &maps;
                scope.spawn(move || {
                    let _leaving = Leaving(maps);
                    task(maps)
                })
            })
            .collect();
        serve(&maps, backend, progress);
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect::<Vec<T>>()
    });
    let failure = maps.lock().failure.take();
    match failure {
        Some(e) => Err(e),
        None => Ok(results),
    }
}

/// The batcher's loop: whenever every live task waits, one ensemble.
fn serve(maps: &BatchedMaps, backend: &mut dyn Backend, progress: &dyn Progress) {
    loop {
        let batch = {
            let mut s = maps.lock();
            while s.live > 0 && s.pending.len() < s.live {
                s = maps.changed.wait(s).unwrap_or_else(|e| e.into_inner());
            }
            if s.live == 0 {
                return;
            }
            std::mem::take(&mut s.pending)
        };
        let answers = integrate(backend, progress, &batch);
        let mut s = maps.lock();
        match answers {
            Ok(a) => s.done.extend(batch.iter().map(|(t, _)| *t).zip(a)),
            Err(e) => {
                s.failure.get_or_insert(e);
                for (t, jobs) in &batch {
                    s.done.insert(*t, vec![Err(Status::NonFinite); jobs.len()]);
                }
            }
        }
        maps.changed.notify_all();
    }
}

/// Where a job's members lie in its stage, and its central-difference steps.
struct Placed {
    stage: usize,
    first: usize,
    steps: Option<[f64; STATE_LEN]>,
}

/// The central-difference steps h_j of a tangent job at `y`, whose members
/// are y, then y ± h_j e_j for each j.
fn shadow_steps(y: &State) -> [f64; STATE_LEN] {
    let size = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    std::array::from_fn(|j| FD_REL * y[j].abs().max(1e-3 * size).max(1e-12))
}

/// One ensemble per step grid and period for every job of `batch`, and
/// each request's answers.
fn integrate(
    backend: &mut dyn Backend,
    progress: &dyn Progress,
    batch: &[(u64, Vec<Job>)],
) -> Result<Vec<Vec<Result<Mapped, Status>>>, BackendError> {
    let mut keys: Vec<(u32, u64, u32)> = Vec::new();
    let mut stages: Vec<(Vec<crate::model::Params>, Vec<State>)> = Vec::new();
    let mut placed: Vec<Vec<Placed>> = Vec::new();
    for (_, jobs) in batch {
        let mut mine = Vec::new();
        for job in jobs {
            let key = (job.k, job.steps.dt_max.to_bits(), job.steps.min_steps);
            let stage = keys.iter().position(|k| *k == key).unwrap_or_else(|| {
                keys.push(key);
                stages.push((Vec::new(), Vec::new()));
                keys.len() - 1
            });
            let (params, states) = &mut stages[stage];
            let first = params.len();
            params.push(job.params);
            states.push(job.y);
            let steps = job.tangent.then(|| shadow_steps(&job.y));
            if let Some(h) = steps {
                for j in 0..STATE_LEN {
                    for sign in [1.0, -1.0] {
                        let mut y = job.y;
                        y[j] += sign * h[j];
                        params.push(job.params);
                        states.push(y);
                    }
                }
            }
            mine.push(Placed {
                stage,
                first,
                steps,
            });
        }
        placed.push(mine);
    }
    let mut results = Vec::with_capacity(stages.len());
    for ((k, dt, min_steps), (params, states)) in keys.iter().zip(stages) {
        let stage = Stage::new(
            params,
            Initial::Given(states),
            Schedule::new(0, *k, f64::from_bits(*dt), *min_steps),
            PerPeriod {
                max_abs: true,
                ..PerPeriod::default()
            },
        );
        results.push(backend.run(&stage, progress)?);
    }
    Ok(placed
        .iter()
        .map(|mine| {
            mine.iter()
                .map(|p| {
                    let r = &results[p.stage];
                    let ok = |m: usize| match r.status[m] {
                        Status::Ok => Ok(r.final_state[m]),
                        s => Err(s),
                    };
                    let end = ok(p.first)?;
                    let Some(h) = p.steps else {
                        return Ok(Mapped {
                            end,
                            monodromy: None,
                            max_abs: Some(r.max_abs_of(p.first)),
                        });
                    };
                    let mut m: Jacobian = [[0.0; STATE_LEN]; STATE_LEN];
                    for j in 0..STATE_LEN {
                        let plus = ok(p.first + 1 + 2 * j)?;
                        let minus = ok(p.first + 2 + 2 * j)?;
                        for i in 0..STATE_LEN {
                            m[i][j] = (plus[i] - minus[i]) / (2.0 * h[j]);
                        }
                    }
                    Ok(Mapped {
                        end,
                        monodromy: Some(m),
                        max_abs: None,
                    })
                })
                .collect()
        })
        .collect())
}
