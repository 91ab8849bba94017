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
        Schedule::new(self.transient, self.points, self.dt_max, self.min_steps)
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

    /// Runs all values and keeps every point.
    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
    ) -> Result<Bifurcation, BackendError> {
        let mut all = Bifurcation {
            key: self.key,
            values: Vec::new(),
            status: Vec::new(),
            points: Vec::new(),
        };
        self.run_chunked(backend, progress, usize::MAX, |b| {
            all.values.extend(&b.values);
            all.status.extend(&b.status);
            all.points.extend(b.points.iter().cloned());
            Ok(())
        })?;
        Ok(all)
    }

    /// Runs the values in visiting order, `chunk` values at a time, handing
    /// each finished chunk to `sink`: a diagram larger than memory streams to
    /// disk. Without continuation a chunk is one ensemble.
    pub fn run_chunked(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
        chunk: usize,
        mut sink: impl FnMut(&Bifurcation) -> Result<(), BackendError>,
    ) -> Result<(), BackendError> {
        let values = self.order();
        let mut first = true;
        for part in values.chunks(chunk.max(1)) {
            let mut out = Bifurcation {
                key: self.key,
                values: part.to_vec(),
                status: Vec::with_capacity(part.len()),
                points: Vec::with_capacity(part.len()),
            };
            let mut collect = |r: &crate::ensemble::EnsembleResult| {
                for m in 0..r.len() {
                    out.status.push(r.status[m]);
                    let ok = r.status[m] == Status::Ok;
                    out.points
                        .push(if ok { r.points(m).to_vec() } else { Vec::new() });
                }
            };
            if self.continuation.is_none() {
                let params = part
                    .iter()
                    .map(|&v| self.params_at(v))
                    .collect::<Result<_, _>>()?;
                let initial = Initial::Given(vec![self.initial; part.len()]);
                collect(&backend.run(&self.stage(params, initial), progress)?);
            } else {
                for &v in part {
                    let initial = if first {
                        Initial::Given(vec![self.initial])
                    } else {
                        Initial::Continue
                    };
                    first = false;
                    collect(
                        &backend.run(&self.stage(vec![self.params_at(v)?], initial), progress)?,
                    );
                }
            }
            sink(&out)?;
        }
        Ok(())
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

    /// The values and their periods.
    pub fn settled(&self) -> Settled {
        Settled {
            values: self.values.clone(),
            periods: self.periods(),
        }
    }
}

/// What a bifurcation run leaves when its points were streamed away: each
/// value's period.
#[derive(Debug, Clone, Default)]
pub struct Settled {
    pub values: Vec<f64>,
    pub periods: Vec<Option<usize>>,
}

impl Settled {
    /// The values (sorted) whose points do not settle to a period ≤ 16.
    pub fn unsettled_values(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .values
            .iter()
            .zip(&self.periods)
            .filter(|(_, p)| p.is_none())
            .map(|(v, _)| *v)
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }
}
