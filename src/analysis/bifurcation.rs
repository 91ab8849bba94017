//! Bifurcation diagrams (docs/MODEL.md): a parameter on a grid; for each value
//! the Poincaré points once the member has settled, and its verdict. Without
//! continuation every value starts from the same state and all values settle
//! as one ensemble; with it, the values form one track, each starting where
//! the previous one ended.

use super::grid::{param_key, GridSpecError};
use super::journal::{Journal, Resume};
use super::settle::{settle_with, Exponents, Policy, Track, Verdict};
use super::steps::Steps;
use super::sweep::Direction;
use super::verdict::Class;
use crate::ensemble::{Backend, BackendError, Progress};
use crate::model::params::Value;
use crate::model::{Params, State};

/// A validated bifurcation run.
#[derive(Debug, Clone)]
pub struct BifurcationRequest {
    /// The vehicle; `key` varies from it.
    pub base: Params,
    /// The parameter varied (a key of the parameter table).
    pub key: &'static str,
    /// Its values, in increasing order.
    pub values: Vec<f64>,
    /// Points written per value (the settled window's last ones).
    pub points: u32,
    /// Follow the attractor from value to value, upward or downward (None: each value starts afresh from `initial`).
    pub continuation: Option<Direction>,
    /// The state each value (or the first, under continuation) starts from.
    pub initial: State,
    /// How each value settles.
    pub policy: Policy,
}

/// Verdicts per value, in the order the values were visited.
#[derive(Debug, Clone)]
pub struct Bifurcation {
    /// The parameter varied.
    pub key: &'static str,
    /// Its values, in the order visited.
    pub values: Vec<f64>,
    /// The verdict at each value.
    pub verdicts: Vec<Verdict>,
}

/// Periods a bifurcation member may run per value before it is unsettled:
/// D_N 0.3 at 3.4 Hz needs about 600 (its orbit contracts by 3.5 % a
/// period, measured); a chaotic verdict needs 4096 (transient chaos), with
/// room after it.
pub const MAX_PERIODS: u32 = 8192;
/// Transient before the first test.
pub const TRANSIENT: u32 = 100;

/// The settling policy of bifurcation diagrams: exponents only where a
/// member shows no period, a window of at least `points` points.
pub fn policy(steps: Steps, max_periods: u32, points: u32) -> Policy {
    let mut p = Policy::new(steps, max_periods, Exponents::WhenAperiodic);
    p.window = p.window.max(points);
    p.keep = points as usize;
    p.chaos_min_periods = p.chaos_min_periods.min(max_periods);
    p
}

impl BifurcationRequest {
    /// A diagram of `base` over parameter `key`'s `values` (increasing), each
    /// value started afresh from `initial` and settled as `policy` (from
    /// [`policy`]) says, writing the `policy.keep` points it keeps. Refused if
    /// the key is not in the parameter table.
    pub fn new(
        base: Params,
        key: &str,
        values: Vec<f64>,
        initial: State,
        policy: Policy,
    ) -> Result<BifurcationRequest, GridSpecError> {
        Ok(BifurcationRequest {
            base,
            key: param_key(key)?,
            values,
            points: policy.keep as u32,
            continuation: None,
            initial,
            policy,
        })
    }

    /// Follows the attractor from value to value in `direction`.
    pub fn continuation(self, direction: Direction) -> BifurcationRequest {
        BifurcationRequest {
            continuation: Some(direction),
            ..self
        }
    }

    fn params_at(&self, v: f64) -> Result<Params, BackendError> {
        let mut p = self.base;
        p.set(self.key, &Value::Number(v))?;
        Ok(p)
    }

    /// Values in visiting order.
    fn order(&self) -> Vec<f64> {
        let mut v = self.values.clone();
        if self.continuation == Some(Direction::Down) {
            v.reverse();
        }
        v
    }

    /// Runs all values and keeps every verdict.
    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
    ) -> Result<Bifurcation, BackendError> {
        let mut all = Bifurcation {
            key: self.key,
            values: Vec::new(),
            verdicts: Vec::new(),
        };
        self.run_chunked(backend, progress, usize::MAX, None, |b| {
            all.values.extend(&b.values);
            all.verdicts.extend(b.verdicts.iter().cloned());
            Ok(())
        })?;
        Ok(all)
    }

    /// Runs the values in visiting order, `chunk` values at a time, handing
    /// each finished chunk to `sink`: a diagram larger than memory streams to
    /// disk. A continuation carries its state from chunk to chunk. With a
    /// journal, decided values are taken from it and new ones written down.
    pub fn run_chunked(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
        chunk: usize,
        journal: Option<&Journal>,
        mut sink: impl FnMut(&Bifurcation) -> Result<(), BackendError>,
    ) -> Result<(), BackendError> {
        let values = self.order();
        let mut state = self.initial;
        let chunk = chunk.max(1);
        for (c, part) in values.chunks(chunk).enumerate() {
            // Without continuation each value is a track; with it the values
            // are the points of one track.
            let resume = journal.map(|journal| match self.continuation {
                None => Resume {
                    journal,
                    first_track: c * chunk,
                    first_point: 0,
                },
                Some(_) => Resume {
                    journal,
                    first_track: 0,
                    first_point: c * chunk,
                },
            });
            let params = part
                .iter()
                .map(|&v| self.params_at(v))
                .collect::<Result<Vec<_>, _>>()?;
            let tracks: Vec<Track> = if self.continuation.is_some() {
                vec![Track {
                    points: params,
                    initial: state,
                }]
            } else {
                params
                    .into_iter()
                    .map(|p| Track {
                        points: vec![p],
                        initial: self.initial,
                    })
                    .collect()
            };
            let verdicts: Vec<Verdict> =
                settle_with(backend, &tracks, &self.policy, progress, resume)?
                    .into_iter()
                    .flatten()
                    .collect();
            if let Some(last) = verdicts.last() {
                state = last.final_state;
            }
            sink(&Bifurcation {
                key: self.key,
                values: part.to_vec(),
                verdicts,
            })?;
        }
        Ok(())
    }
}

/// Each value's class, for summaries of diagrams whose points were streamed away.
#[derive(Debug, Clone, Default)]
pub struct Classes {
    /// The values seen so far.
    pub values: Vec<f64>,
    /// The class at each.
    pub classes: Vec<Class>,
}

impl Classes {
    /// Adds the verdicts of `b`.
    pub fn extend(&mut self, b: &Bifurcation) {
        self.values.extend(&b.values);
        self.classes.extend(b.verdicts.iter().map(|v| v.class));
    }

    /// Stretches of consecutive (sorted) values with the same class:
    /// (first, last, count, class).
    pub fn stretches(&self) -> Vec<(f64, f64, usize, Class)> {
        let mut pairs: Vec<(f64, Class)> = self
            .values
            .iter()
            .copied()
            .zip(self.classes.iter().copied())
            .collect();
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut out: Vec<(f64, f64, usize, Class)> = Vec::new();
        for (v, c) in pairs {
            match out.last_mut() {
                Some(last) if last.3 == c => {
                    last.1 = v;
                    last.2 += 1;
                }
                _ => out.push((v, v, 1, c)),
            }
        }
        out
    }
}
