//! Bifurcation diagrams (MODEL.md): a parameter on a grid; for each value the
//! Poincaré points after transients. Without continuation every value starts
//! from the same state in one ensemble; with it, each value starts where the
//! previous one ended.

use super::classify::period_of;
use super::sweep::Direction;
use crate::ensemble::{
    member_steps_of, Backend, BackendError, Initial, Progress, Record, Schedule, Stage, Status,
};
use crate::model::params::Value;
use crate::model::{Params, State};

/// A validated bifurcation run.
#[derive(Debug, Clone)]
pub struct BifurcationRequest {
    pub base: Params,
    pub key: &'static str,
    pub values: Vec<f64>,
    pub transient: u32,
    pub points: u32,
    pub continuation: Option<Direction>,
    pub initial: State,
    pub dt_max: f64,
    pub min_steps: u32,
}

/// Points per value, in the order the values were visited.
#[derive(Debug, Clone)]
pub struct Bifurcation {
    pub key: &'static str,
    pub values: Vec<f64>,
    pub status: Vec<Status>,
    pub points: Vec<Vec<State>>,
}

/// A value whose points repeat within this (m or rad) has settled.
pub const SETTLE_TOL: f64 = 1e-6;
/// Longest period still counted as settled.
pub const SETTLE_MAX_PERIOD: usize = 16;

impl BifurcationRequest {
    fn params_at(&self, v: f64) -> Result<Params, BackendError> {
        let mut p = self.base;
        p.set(self.key, &Value::Number(v))
            .map_err(|e| BackendError::Shape(e.to_string()))?;
        Ok(p)
    }

    fn schedule(&self) -> Schedule {
        Schedule {
            transient: self.transient,
            recorded: self.points,
            dt_max: self.dt_max,
            min_steps: self.min_steps,
            ..Schedule::default()
        }
    }

    /// Values in visiting order.
    fn order(&self) -> Vec<f64> {
        let mut v = self.values.clone();
        if self.continuation == Some(Direction::Down) {
            v.reverse();
        }
        v
    }

    pub fn total_member_steps(&self) -> u64 {
        let s = self.schedule();
        self.values
            .iter()
            .map(|&v| self.params_at(v).map_or(0, |p| member_steps_of(&p, &s)))
            .sum()
    }

    fn stage(&self, params: Vec<Params>, initial: Initial) -> Stage {
        Stage {
            params,
            initial,
            schedule: self.schedule(),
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
    ) -> Result<Bifurcation, BackendError> {
        let values = self.order();
        let mut out = Bifurcation {
            key: self.key,
            values: values.clone(),
            status: Vec::new(),
            points: Vec::new(),
        };
        let mut collect = |r: &crate::ensemble::EnsembleResult| {
            for m in 0..r.len() {
                out.status.push(r.status[m]);
                out.points.push(if r.status[m] == Status::Ok {
                    r.points(m).to_vec()
                } else {
                    Vec::new()
                });
            }
        };
        if self.continuation.is_none() {
            let params = values
                .iter()
                .map(|&v| self.params_at(v))
                .collect::<Result<_, _>>()?;
            let r = backend.run(
                &self.stage(params, Initial::Given(vec![self.initial; values.len()])),
                progress,
            )?;
            collect(&r);
        } else {
            for (k, &v) in values.iter().enumerate() {
                let initial = if k == 0 {
                    Initial::Given(vec![self.initial])
                } else {
                    Initial::Continue
                };
                let r = backend.run(&self.stage(vec![self.params_at(v)?], initial), progress)?;
                collect(&r);
            }
        }
        Ok(out)
    }
}

impl Bifurcation {
    /// Period of each value's points (None: not settled to a period ≤ 16, or failed).
    pub fn periods(&self) -> Vec<Option<usize>> {
        self.points
            .iter()
            .map(|p| {
                if p.is_empty() {
                    None
                } else {
                    period_of(p, SETTLE_MAX_PERIOD, SETTLE_TOL)
                }
            })
            .collect()
    }

    /// The values (sorted) whose points do not settle to a period ≤ 16.
    pub fn unsettled_values(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .values
            .iter()
            .zip(self.periods())
            .filter(|(_, p)| p.is_none())
            .map(|(v, _)| *v)
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }
}
