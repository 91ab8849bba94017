//! Lyapunov analyses: one member's exponent with a verdict, and two-parameter
//! chaos maps (the exponent in every cell of a grid, as one ensemble).

use super::attractor::{CHAOS_MIN_RATE, CHAOS_SIGMAS};
use super::grid::Linspace;
use crate::ensemble::{
    member_steps, Backend, BackendError, Initial, Progress, Record, Schedule, Stage, Status,
};
use crate::model::params::Value;
use crate::model::{Params, State};

/// A member's exponent, its standard error, and the verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exponent {
    pub value: f64,
    pub se: f64,
    pub status: Status,
}

impl Exponent {
    /// Chaotic when clearly positive: above 3 standard errors and 0.01/s.
    pub fn is_chaotic(&self) -> bool {
        self.status == Status::Ok
            && self.value > CHAOS_SIGMAS * self.se
            && self.value > CHAOS_MIN_RATE
    }

    pub fn verdict(&self) -> &'static str {
        if self.status != Status::Ok {
            "divergent"
        } else if self.is_chaotic() {
            "chaotic"
        } else if self.value < -CHAOS_SIGMAS * self.se {
            "regular (negative exponent)"
        } else {
            "not clearly chaotic (exponent near zero)"
        }
    }
}

/// The schedule and record of exponent runs.
pub fn exponent_stage(
    params: Vec<Params>,
    initial: Vec<State>,
    transient: u32,
    periods: u32,
    dt_max: f64,
    min_steps: u32,
) -> Stage {
    Stage {
        params,
        initial: Initial::Given(initial),
        schedule: Schedule {
            transient,
            recorded: periods,
            dt_max,
            min_steps,
            ..Schedule::default()
        },
        record: Record {
            max_abs: true,
            lyapunov: true,
            ..Default::default()
        },
    }
}

/// A validated chaos map: the exponent over a grid of two parameter keys.
#[derive(Debug, Clone)]
pub struct ChaosMapRequest {
    pub base: Params,
    pub x: (&'static str, Linspace),
    pub y: (&'static str, Linspace),
    pub transient: u32,
    pub periods: u32,
    pub dt_max: f64,
    pub min_steps: u32,
    /// Only these cells (a shard); all when None.
    pub slice: Option<std::ops::Range<usize>>,
}

/// Row-major in y: cell (i, j) at `j * nx + i`; `cells[c]` is cell `first + c`.
#[derive(Debug, Clone)]
pub struct ChaosMap {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub first: usize,
    pub cells: Vec<Exponent>,
}

impl ChaosMapRequest {
    pub fn stage(&self) -> Result<Stage, BackendError> {
        let (xs, ys) = (self.x.1.values(), self.y.1.values());
        let mut params = Vec::with_capacity(xs.len() * ys.len());
        for &yv in &ys {
            for &xv in &xs {
                let mut p = self.base;
                for (key, v) in [(self.x.0, xv), (self.y.0, yv)] {
                    p.set(key, &Value::Number(v))
                        .map_err(|e| BackendError::Shape(e.to_string()))?;
                }
                params.push(p);
            }
        }
        let params = match &self.slice {
            Some(r) => params[r.clone()].to_vec(),
            None => params,
        };
        let n = params.len();
        Ok(exponent_stage(
            params,
            vec![[0.0; 14]; n],
            self.transient,
            self.periods,
            self.dt_max,
            self.min_steps,
        ))
    }

    pub fn total_member_steps(&self) -> u64 {
        self.stage().map_or(0, |s| member_steps(&s))
    }

    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
    ) -> Result<ChaosMap, BackendError> {
        let stage = self.stage()?;
        let r = backend.run(&stage, progress)?;
        Ok(ChaosMap {
            x: self.x.1.values(),
            y: self.y.1.values(),
            first: self.slice.as_ref().map_or(0, |r| r.start),
            cells: (0..r.len())
                .map(|m| Exponent {
                    value: r.lyapunov[m],
                    se: r.lyapunov_se[m],
                    status: r.status[m],
                })
                .collect(),
        })
    }
}
