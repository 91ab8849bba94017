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
        Stage {
            params: vec![self.params],
            initial: Initial::Given(vec![self.initial]),
            schedule: Schedule::new(self.transient, self.points, self.dt_max, self.min_steps),
            record: Record {
                max_abs: false,
                poincare: true,
                ..Default::default()
            },
        }
    }

    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
    ) -> Result<PoincareMap, BackendError> {
        let r = backend.run(&self.stage(), progress)?;
        let status = r.status[0];
        let valid = if status == Status::Ok {
            self.points as usize
        } else {
            (r.failed_at[0] as usize).saturating_sub(self.transient as usize)
        };
        Ok(PoincareMap {
            points: r.points(0)[..valid.min(r.points_per_member)].to_vec(),
            status,
        })
    }
}
