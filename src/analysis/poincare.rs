//! Poincaré maps (MODEL.md): the state once per forcing period at phase zero,
//! after transients, for one member.

use crate::ensemble::{Backend, BackendError, Initial, Progress, Record, Schedule, Stage, Status};
use crate::model::{Params, State};

/// A validated Poincaré run.
#[derive(Debug, Clone)]
pub struct PoincareRequest {
    pub params: Params,
    pub initial: State,
    pub transient: u32,
    pub points: u32,
    pub dt_max: f64,
    pub min_steps: u32,
}

/// The points (up to the failure, if the member failed) and the status.
#[derive(Debug, Clone)]
pub struct PoincareMap {
    pub points: Vec<State>,
    pub status: Status,
}

impl PoincareRequest {
    pub fn stage(&self) -> Stage {
        Stage::new(
            vec![self.params],
            Initial::Given(vec![self.initial]),
            Schedule::new(self.transient, self.points, self.dt_max, self.min_steps),
            Record {
                poincare: true,
                ..Default::default()
            },
        )
    }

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
