//! Lyapunov analyses: one member's exponent with its verdict, and
//! two-parameter chaos maps (every cell of a grid settled with its exponent,
//! as one ensemble). Runs last until the class and the exponent's sign are
//! decided, or the period budget ends.

use super::grid::Linspace;
use super::journal::{Journal, Resume};
use super::settle::{settle, settle_with, Exponents, Policy, Track, Verdict};
use super::steps::Steps;
use super::verdict::{Class, Sign};
use crate::ensemble::{Backend, BackendError, Progress};
use crate::integrate::lyapunov::Estimate;
use crate::model::params::Value;
use crate::model::{Params, State};

/// Periods an exponent run may take before its verdict is undecided: tori
/// need about 2000 for a zero exponent to be resolved (D_N 1.3 at 3.4 Hz,
/// measured), a chaotic verdict 4096 (transient chaos).
pub const MAX_PERIODS: u32 = 8192;
/// Chaos maps: the same.
pub const MAP_MAX_PERIODS: u32 = 8192;

/// The settling policy of exponent runs: the exponent from the start, and
/// decided even where a period settles first.
pub fn policy(steps: Steps, max_periods: u32) -> Policy {
    let mut p = Policy::new(steps, max_periods, Exponents::Always);
    p.decide_exponent = true;
    p.chaos_min_periods = p.chaos_min_periods.min(max_periods);
    p
}

/// One member's class and exponent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Its verdict.
    pub class: Class,
    /// Its largest Lyapunov exponent, where it was estimated.
    pub exponent: Option<Estimate>,
    /// Periods run.
    pub periods: u32,
}

impl Cell {
    /// The cell of a settled point.
    pub fn of(v: &Verdict) -> Cell {
        Cell {
            class: v.class,
            exponent: v.exponent,
            periods: v.periods,
        }
    }

    /// The sign of its exponent (undecided where none was estimated).
    pub fn sign(&self) -> Sign {
        self.exponent.as_ref().map_or(Sign::Undecided, Sign::of)
    }

    /// The exponent's value where it is finite and the member did not fail.
    pub fn value(&self) -> Option<f64> {
        match self.class {
            Class::Failed(_) => None,
            _ => self.exponent.map(|e| e.value).filter(|v| v.is_finite()),
        }
    }
}

/// Settles one member with its exponent.
pub fn exponent_of(
    backend: &mut dyn Backend,
    params: Params,
    initial: State,
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<Cell, BackendError> {
    Ok(exponents_of(backend, &[params], initial, policy, progress)?[0])
}

/// Settles members of the given parameters, all from `initial`, with their
/// exponents, as one ensemble.
pub fn exponents_of(
    backend: &mut dyn Backend,
    params: &[Params],
    initial: State,
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<Vec<Cell>, BackendError> {
    let tracks: Vec<Track> = params
        .iter()
        .map(|p| Track {
            points: vec![*p],
            initial,
        })
        .collect();
    let v = settle(backend, &tracks, policy, progress)?;
    Ok(v.iter().map(|v| Cell::of(&v[0])).collect())
}

/// A validated chaos map: classes and exponents over a grid of two keys.
#[derive(Debug, Clone)]
pub struct ChaosMapRequest {
    /// The vehicle; the two keys vary from it.
    pub base: Params,
    /// The x axis: a parameter key and its range.
    pub x: (&'static str, Linspace),
    /// The y axis: a parameter key and its range.
    pub y: (&'static str, Linspace),
    /// How each cell settles.
    pub policy: Policy,
    /// Only these cells (a shard); all when None.
    pub slice: Option<std::ops::Range<usize>>,
}

/// Row-major in y: cell (i, j) at `j * nx + i`; `cells[c]` is cell `first + c`.
#[derive(Debug, Clone)]
pub struct ChaosMap {
    /// The x axis's values.
    pub x: Vec<f64>,
    /// The y axis's values.
    pub y: Vec<f64>,
    /// The index of `cells[0]` (non-zero for a shard).
    pub first: usize,
    /// The cells settled, from `first` on.
    pub cells: Vec<Cell>,
}

impl ChaosMapRequest {
    /// A map of `base` over parameter axes `x` and `y` (each a key of the
    /// parameter table and its values), every cell settled as `policy` says.
    pub fn new(
        base: Params,
        x: (&'static str, Linspace),
        y: (&'static str, Linspace),
        policy: Policy,
    ) -> ChaosMapRequest {
        ChaosMapRequest {
            base,
            x,
            y,
            policy,
            slice: None,
        }
    }

    /// Only cells `cells` (a shard).
    pub fn slice(self, cells: std::ops::Range<usize>) -> ChaosMapRequest {
        ChaosMapRequest {
            slice: Some(cells),
            ..self
        }
    }

    /// Cells this run settles (a shard's slice, or all).
    pub fn cells(&self) -> std::ops::Range<usize> {
        self.slice
            .clone()
            .unwrap_or(0..self.x.1.count * self.y.1.count)
    }

    /// The parameters of cell `c`.
    pub fn params_of(&self, c: usize) -> Result<Params, BackendError> {
        let nx = self.x.1.count;
        let (xv, yv) = (self.x.1.value(c % nx), self.y.1.value(c / nx));
        let mut p = self.base;
        for (key, v) in [(self.x.0, xv), (self.y.0, yv)] {
            p.set(key, &Value::Number(v))?;
        }
        Ok(p)
    }

    /// Settles every cell of [`cells`](Self::cells) on `backend`, resuming from `journal`'s decided cells and recording new ones in it.
    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
        journal: Option<&Journal>,
    ) -> Result<ChaosMap, BackendError> {
        let tracks = self
            .cells()
            .map(|c| {
                Ok(Track {
                    points: vec![self.params_of(c)?],
                    initial: [0.0; 14],
                })
            })
            .collect::<Result<Vec<_>, BackendError>>()?;
        let resume = journal.map(|journal| Resume {
            journal,
            first_track: 0,
            first_point: 0,
        });
        let verdicts = settle_with(backend, &tracks, &self.policy, progress, resume)?;
        Ok(ChaosMap {
            x: self.x.1.values(),
            y: self.y.1.values(),
            first: self.cells().start,
            cells: verdicts.iter().map(|v| Cell::of(&v[0])).collect(),
        })
    }
}
