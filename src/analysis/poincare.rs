//! Poincaré maps (MODEL.md): the state once per forcing period at phase zero,
//! after transients, for one member.

use super::steps::Steps;
use crate::ensemble::{Backend, BackendError, Initial, PerPeriod, Progress, Stage, Status};
use crate::model::{Params, State};

/// A validated Poincaré run.
#[derive(Debug, Clone)]
pub struct PoincareRequest {
    /// The vehicle and its forcing.
    pub params: Params,
    /// The state at t = 0.
    pub initial: State,
    /// The step rule, and the periods run before the first point.
    pub steps: Steps,
    /// Points kept (one per period).
    pub points: u32,
}

/// The points (up to the failure, if the member failed) and the status.
#[derive(Debug, Clone)]
pub struct PoincareMap {
    /// The state at each period end after the transient (phase zero).
    pub points: Vec<State>,
    /// How the member ended.
    pub status: Status,
}

impl PoincareRequest {
    /// `points` points of `params` from `initial`, after `steps.transient` periods.
    pub fn new(params: Params, initial: State, steps: Steps, points: u32) -> PoincareRequest {
        PoincareRequest {
            params,
            initial,
            steps,
            points,
        }
    }

    /// The one-member stage this map runs.
    pub fn stage(&self) -> Stage {
        Stage::new(
            vec![self.params],
            Initial::Given(vec![self.initial]),
            self.steps.schedule(self.points),
            PerPeriod {
                poincare: true,
                ..Default::default()
            },
        )
    }

    /// Runs the map on `backend`.
    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
    ) -> Result<PoincareMap, BackendError> {
        let r = backend.run(&self.stage(), progress)?;
        Ok(PoincareMap {
            points: r.points(0).to_vec(),
            status: r.status[0],
        })
    }
}
