//! Frequency-response sweeps as continuations (MODEL.md): each frequency starts
//! from the state where the previous one ended, at phase zero; up and down
//! sweeps and any number of `--vary` values run side by side as ensemble
//! members, one stage per frequency.

use crate::ensemble::{
    member_steps_of, Backend, BackendError, Initial, Progress, Record, Schedule, Stage, Status,
};
use crate::model::{Params, DOF};

/// Sweep direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Up,
    Down,
}

impl Direction {
    pub fn name(self) -> &'static str {
        match self {
            Direction::Up => "up",
            Direction::Down => "down",
        }
    }
}

/// A validated sweep.
#[derive(Debug, Clone)]
pub struct SweepRequest {
    pub base: Params,
    /// Increasing frequencies; a down sweep visits them in reverse.
    pub frequencies: Vec<f64>,
    pub directions: Vec<Direction>,
    /// A parameter key and its values: one member per value and direction.
    pub vary: Option<(&'static str, Vec<f64>)>,
    pub transient: u32,
    pub record: u32,
    pub dt_max: f64,
    pub min_steps: u32,
    /// Only these members (a shard) of directions × values; all when None.
    pub slice: Option<std::ops::Range<usize>>,
}

/// One output row: a member at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepRow {
    pub direction: Direction,
    pub vary: Option<f64>,
    pub frequency: f64,
    pub max_abs: [f64; DOF],
    pub status: Status,
}

/// A jump in max |z_s| between two neighbouring frequencies of one sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jump {
    pub direction: Direction,
    pub vary: Option<f64>,
    pub f_before: f64,
    pub f_after: f64,
    pub before: f64,
    pub after: f64,
}

/// A jump step changes max |z_s| by more than this fraction of the larger value …
pub const JUMP_REL: f64 = 0.25;
/// … and by more than this many times either neighbouring change: a jump joins
/// two plateaus (a steep flank, or a chaotic band whose max |z_s| scatters
/// from frequency to frequency, changes as much beside it). Consecutive jump
/// steps are merged into one jump.
pub const JUMP_CONTRAST: f64 = 2.0;

/// A member of the sweep ensemble.
#[derive(Debug, Clone, Copy)]
struct Member {
    direction: Direction,
    vary: Option<f64>,
    params: Params,
}

impl SweepRequest {
    fn members(&self) -> Result<Vec<Member>, BackendError> {
        let values: Vec<Option<f64>> = match &self.vary {
            Some((_, v)) => v.iter().map(|x| Some(*x)).collect(),
            None => vec![None],
        };
        let mut out = Vec::new();
        for &direction in &self.directions {
            for &vary in &values {
                let mut params = self.base;
                if let (Some((key, _)), Some(v)) = (&self.vary, vary) {
                    params
                        .set(key, &crate::model::params::Value::Number(v))
                        .map_err(|e| BackendError::Shape(e.to_string()))?;
                }
                out.push(Member {
                    direction,
                    vary,
                    params,
                });
            }
        }
        Ok(match &self.slice {
            Some(r) => out[r.clone()].to_vec(),
            None => out,
        })
    }

    fn schedule(&self) -> Schedule {
        Schedule::new(self.transient, self.record, self.dt_max, self.min_steps)
    }

    fn frequency(&self, direction: Direction, stage: usize) -> f64 {
        match direction {
            Direction::Up => self.frequencies[stage],
            Direction::Down => self.frequencies[self.frequencies.len() - 1 - stage],
        }
    }

    /// Ensemble members of the whole run (values × directions).
    pub fn total_members(&self) -> usize {
        self.directions.len() * self.vary.as_ref().map_or(1, |(_, v)| v.len())
    }

    /// Members this run integrates (a shard's slice, or all).
    pub fn member_count(&self) -> usize {
        self.slice
            .as_ref()
            .map_or(self.total_members(), |r| r.len())
    }

    /// Member-steps of the whole sweep, for progress.
    pub fn total_member_steps(&self) -> u64 {
        let schedule = self.schedule();
        let per_frequency: u64 = self
            .frequencies
            .iter()
            .map(|&f| {
                member_steps_of(
                    &Params {
                        frequency: f,
                        ..self.base
                    },
                    &schedule,
                )
            })
            .sum();
        per_frequency * self.member_count() as u64
    }

    /// Runs every frequency as one stage; rows by member, then in sweep order.
    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
    ) -> Result<Vec<SweepRow>, BackendError> {
        let members = self.members()?;
        let n = members.len();
        let mut per_member: Vec<Vec<SweepRow>> =
            vec![Vec::with_capacity(self.frequencies.len()); n];
        for s in 0..self.frequencies.len() {
            let params = members
                .iter()
                .map(|m| Params {
                    frequency: self.frequency(m.direction, s),
                    ..m.params
                })
                .collect::<Vec<_>>();
            let stage = Stage {
                params,
                initial: if s == 0 {
                    Initial::Given(vec![[0.0; 14]; n])
                } else {
                    Initial::Continue
                },
                schedule: self.schedule(),
                record: Record {
                    max_abs: true,
                    poincare: false,
                    ..Default::default()
                },
            };
            let result = backend.run(&stage, progress)?;
            for (i, m) in members.iter().enumerate() {
                per_member[i].push(SweepRow {
                    direction: m.direction,
                    vary: m.vary,
                    frequency: stage.params[i].frequency,
                    max_abs: result.max_abs[i],
                    status: result.status[i],
                });
            }
        }
        Ok(per_member.into_iter().flatten().collect())
    }
}

/// Jumps of max |z_s| within each member's sweep (rows as [`SweepRequest::run`] orders them).
pub fn detect_jumps(rows: &[SweepRow]) -> Vec<Jump> {
    let mut jumps = Vec::new();
    for run in rows.chunk_by(|a, b| a.direction == b.direction && a.vary == b.vary) {
        let ok: Vec<&SweepRow> = run.iter().filter(|r| r.status == Status::Ok).collect();
        let d: Vec<f64> = ok
            .windows(2)
            .map(|w| (w[1].max_abs[0] - w[0].max_abs[0]).abs())
            .collect();
        let mut last: Option<usize> = None;
        for i in 0..d.len() {
            let (a, b) = (ok[i].max_abs[0], ok[i + 1].max_abs[0]);
            let neighbour = [i.checked_sub(1).map(|j| d[j]), d.get(i + 1).copied()]
                .into_iter()
                .flatten()
                .fold(0.0, f64::max);
            if !(d[i] > JUMP_REL * a.max(b) && d[i] > JUMP_CONTRAST * neighbour) {
                continue;
            }
            match (last, jumps.last_mut()) {
                (Some(j), Some(prev)) if j + 1 == i => {
                    let prev: &mut Jump = prev;
                    prev.f_after = ok[i + 1].frequency;
                    prev.after = b;
                }
                _ => jumps.push(Jump {
                    direction: ok[i].direction,
                    vary: ok[i].vary,
                    f_before: ok[i].frequency,
                    f_after: ok[i + 1].frequency,
                    before: a,
                    after: b,
                }),
            }
            last = Some(i);
        }
    }
    jumps
}
