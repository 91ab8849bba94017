//! The k-period maps that shooting and continuation integrate, behind one
//! trait, so one branch or many can run them: [`ExactMaps`] on the f64
//! reference, with the exact monodromy of the discrete map (the default for
//! one branch), or `batched::BatchedMaps` through any `Backend`, where the
//! maps of many branches run as one ensemble and the monodromy comes from
//! central differences.
//!
//! **Invariant.** Shooting and continuation integrate only through
//! `PeriodMaps`: no engine has a tangent path in its kernel.

use super::steps::Steps;
use crate::ensemble::{Schedule, Status};
use crate::integrate::rk4_period;
use crate::integrate::tangent::rk4_period_tangent;
use crate::model::jacobian::{identity, mat_mul, Jacobian};
use crate::model::{Params, State, Vehicle, DOF};

/// One k-period map to integrate: P^k(y) at `params` on the grid of
/// `steps` (its transient is not used).
#[derive(Debug, Clone, Copy)]
pub struct Job {
    /// The vehicle and its forcing.
    pub params: Params,
    /// The step rule.
    pub steps: Steps,
    /// Forcing periods.
    pub k: u32,
    /// The state at phase zero.
    pub y: State,
    /// Whether the monodromy (∂P^k/∂y) is wanted too.
    pub tangent: bool,
}

/// What a job gives back.
#[derive(Debug, Clone, Copy)]
pub struct Mapped {
    /// P^k(y).
    pub end: State,
    /// ∂P^k/∂y, for a job that asked for it.
    pub monodromy: Option<Jacobian>,
    /// max |q| per degree of freedom over the k periods, for a job that did not.
    pub max_abs: Option<[f64; DOF]>,
}

/// An engine for period maps. Jobs handed over together may run together.
pub trait PeriodMaps: Sync {
    /// Each job's map, or the status of its failed trajectory.
    fn run(&self, jobs: &[Job]) -> Vec<Result<Mapped, Status>>;

    /// Whether calls may come from several threads at once, each run on
    /// its own (false where calls are gathered into rounds).
    fn concurrent(&self) -> bool {
        false
    }

    /// One job's map.
    fn one(&self, job: Job) -> Result<Mapped, Status> {
        self.run(&[job]).pop().unwrap_or(Err(Status::NonFinite))
    }

    /// P^k(y) and its monodromy.
    fn tangent(
        &self,
        params: &Params,
        steps: &Steps,
        k: u32,
        y: &State,
    ) -> Result<(State, Jacobian), Status> {
        let m = self.one(Job::tangent(params, steps, k, y))?;
        Ok((m.end, m.monodromy.ok_or(Status::NonFinite)?))
    }

    /// P^k(y) and max |q| over the k periods.
    fn plain(
        &self,
        params: &Params,
        steps: &Steps,
        k: u32,
        y: &State,
    ) -> Result<(State, [f64; DOF]), Status> {
        let m = self.one(Job::plain(params, steps, k, y))?;
        Ok((m.end, m.max_abs.unwrap_or([0.0; DOF])))
    }
}

impl Job {
    /// P^k(y) with its monodromy.
    pub fn tangent(params: &Params, steps: &Steps, k: u32, y: &State) -> Job {
        Job {
            params: *params,
            steps: *steps,
            k,
            y: *y,
            tangent: true,
        }
    }

    /// P^k(y) with max |q| over the k periods.
    pub fn plain(params: &Params, steps: &Steps, k: u32, y: &State) -> Job {
        Job {
            tangent: false,
            ..Job::tangent(params, steps, k, y)
        }
    }
}

/// The f64 reference: `rk4_period`, and for the monodromy the exact
/// Jacobian of the discrete map (`rk4_period_tangent`); a job at a time.
pub struct ExactMaps;

impl PeriodMaps for ExactMaps {
    fn run(&self, jobs: &[Job]) -> Vec<Result<Mapped, Status>> {
        jobs.iter().map(exact).collect()
    }

    fn concurrent(&self) -> bool {
        true
    }
}

fn exact(job: &Job) -> Result<Mapped, Status> {
    let v = Vehicle::new(&job.params);
    let grid = job
        .steps
        .grid(job.params.frequency)
        .map_err(|_| Status::NonFinite)?;
    let (mut y, mut m, mut max) = (job.y, identity(), [0.0f64; DOF]);
    for _ in 0..job.k {
        if job.tangent {
            let (end, mp) = rk4_period_tangent(&v, &grid, &y);
            (y, m) = (end, mat_mul(&mp, &m));
        } else {
            rk4_period(&v, &grid, &mut y, |_, s| {
                for (a, q) in max.iter_mut().zip(s) {
                    *a = a.max(q.abs());
                }
            });
        }
        let status = Status::of_state(&y, Schedule::DEFAULT_RUNAWAY);
        if status != Status::Ok {
            return Err(status);
        }
    }
    Ok(Mapped {
        end: y,
        monodromy: job.tangent.then_some(m),
        max_abs: (!job.tangent).then_some(max),
    })
}
