//! Basins of attraction: a grid of initial states in two state entries, every
//! member settled and classified, attractors deduplicated, fractions counted.

/// The frequency `basin` maps unless told otherwise (Hz): 3.2 Hz, where the up and down sweeps disagree.
pub const FREQUENCY: f64 = 3.2;

use super::attractor::{deduplicate, Attractor};
use super::grid::Linspace;
use super::journal::{Journal, Resume, VerdictRecord};
use super::settle::{settle_with, Policy, Track, Verdict};
use super::verdict::Class;
use crate::ensemble::{Backend, BackendError, Progress};
use crate::model::{Params, State};

/// A validated basin run.
#[derive(Debug, Clone)]
pub struct BasinRequest {
    /// The vehicle and its forcing.
    pub params: Params,
    /// State indices and their ranges on the two axes.
    pub x: (usize, Linspace),
    /// The y axis: a state index and its range.
    pub y: (usize, Linspace),
    /// The other state entries.
    pub initial: State,
    /// How each cell settles.
    pub policy: Policy,
    /// Only these cells (a shard); all when None.
    pub slice: Option<std::ops::Range<usize>>,
}

/// Row-major in y: cell (i, j) at `j * nx + i`.
#[derive(Debug, Clone)]
pub struct Basin {
    /// The x axis's values.
    pub x: Vec<f64>,
    /// The y axis's values.
    pub y: Vec<f64>,
    /// Cell index of `labels[0]` (non-zero for a shard).
    pub first: usize,
    /// Each cell's attractor, an index into `attractors`.
    pub labels: Vec<usize>,
    /// Each cell's class.
    pub classes: Vec<Class>,
    /// Periods each cell ran, and its exponent where computed (1/s).
    pub periods: Vec<u32>,
    /// Each cell's exponent where it was computed (1/s).
    pub exponents: Vec<Option<f64>>,
    /// The distinct attractors found.
    pub attractors: Vec<Attractor>,
}

impl BasinRequest {
    /// A basin of `params` over state axes `x` and `y` (each a state index
    /// and its values), the other entries as in `initial`, every cell
    /// settled as `policy` says.
    pub fn new(
        params: Params,
        x: (usize, Linspace),
        y: (usize, Linspace),
        initial: State,
        policy: Policy,
    ) -> BasinRequest {
        BasinRequest {
            params,
            x,
            y,
            initial,
            policy,
            slice: None,
        }
    }

    /// Only cells `cells` (a shard).
    pub fn slice(self, cells: std::ops::Range<usize>) -> BasinRequest {
        BasinRequest {
            slice: Some(cells),
            ..self
        }
    }

    /// The cells' initial states (a shard's slice, or all): only the
    /// slice's cells are built.
    pub fn initial_states(&self) -> Vec<State> {
        let nx = self.x.1.count;
        let cells = self.slice.clone().unwrap_or(0..nx * self.y.1.count);
        cells
            .map(|c| {
                let mut s = self.initial;
                s[self.x.0] = self.x.1.value(c % nx);
                s[self.y.0] = self.y.1.value(c / nx);
                s
            })
            .collect()
    }

    /// Settles the cells and classifies them; also returns the verdicts.
    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
        journal: Option<&Journal>,
    ) -> Result<(Basin, Vec<Verdict>), BackendError> {
        let tracks: Vec<Track> = self
            .initial_states()
            .into_iter()
            .map(|initial| Track {
                points: vec![self.params],
                initial,
            })
            .collect();
        let resume = journal.map(|journal| Resume {
            journal,
            first_track: 0,
            first_point: 0,
        });
        let verdicts: Vec<Verdict> = settle_with(backend, &tracks, &self.policy, progress, resume)?
            .into_iter()
            .flatten()
            .collect();
        let mut basin = Basin::classify(self.x.1.values(), self.y.1.values(), &verdicts);
        basin.first = self.slice.as_ref().map_or(0, |s| s.start);
        Ok((basin, verdicts))
    }
}

/// Why basin shards cannot be merged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShardError {
    /// The shards' members do not fill their grid and manifests.
    #[error("the basin shards hold {held} members, their grid {nx} x {ny} and their manifests {members}")]
    Count {
        /// Members the shards hold.
        held: usize,
        /// The grid's columns.
        nx: usize,
        /// The grid's rows.
        ny: usize,
        /// Members the manifests name.
        members: usize,
    },
    /// A raw file that is not a list of verdict records.
    #[error("not a basin shard's raw file: {0}")]
    NotRaw(String),
    /// One member's record is malformed.
    #[error("member {0}: {1}")]
    Member(usize, super::journal::RecordError),
}

impl Basin {
    /// The whole basin of a run split by `--shard`: its shards' verdicts
    /// concatenated in shard order, refused unless they fill the x × y grid
    /// and the `members` the manifests name, then deduplicated exactly as a
    /// single run does.
    pub fn merge_shards(
        x: Vec<f64>,
        y: Vec<f64>,
        shards: Vec<Vec<Verdict>>,
        members: usize,
    ) -> Result<Basin, ShardError> {
        let all: Vec<Verdict> = shards.into_iter().flatten().collect();
        let cells = x.len().checked_mul(y.len());
        if all.len() != members || cells != Some(members) {
            return Err(ShardError::Count {
                held: all.len(),
                nx: x.len(),
                ny: y.len(),
                members,
            });
        }
        Ok(Basin::classify(x, y, &all))
    }

    /// The verdicts a basin shard's raw file holds (its JSON verdict records).
    pub fn shard_verdicts(text: &str) -> Result<Vec<Verdict>, ShardError> {
        let packed: Vec<VerdictRecord> =
            serde_json::from_str(text).map_err(|e| ShardError::NotRaw(e.to_string()))?;
        packed
            .iter()
            .enumerate()
            .map(|(i, p)| p.unpack().map_err(|e| ShardError::Member(i, e)))
            .collect()
    }

    /// Deduplicates the attractors of the members' verdicts (cells row-major in y).
    pub fn classify(x: Vec<f64>, y: Vec<f64>, verdicts: &[Verdict]) -> Basin {
        let (attractors, labels) = deduplicate(verdicts);
        Basin {
            x,
            y,
            first: 0,
            labels,
            classes: verdicts.iter().map(|v| v.class).collect(),
            periods: verdicts.iter().map(|v| v.periods).collect(),
            exponents: verdicts
                .iter()
                .map(|v| v.exponent.map(|e| e.value))
                .collect(),
            attractors,
        }
    }
}
