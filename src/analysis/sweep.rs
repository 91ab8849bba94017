//! Frequency-response sweeps as continuations (docs/MODEL.md): each frequency
//! starts from the state where the previous one ended, at phase zero, and
//! runs until its verdict is decided. Up and down sweeps and any number of
//! `--vary` values are tracks settled side by side. Jumps (between settled
//! periodic states of adjacent frequencies) and bands (stretches that are not
//! period-1) are read from the verdicts.

use super::grid::{param_key, GridSpecError};
use super::journal::{Journal, Resume};
use super::settle::{settle_parallel, settle_with, Exponents, Policy, Start, Track, Verdict};
use super::steps::Steps;
use super::verdict::Class;
use super::windows::{settle_windowed, WindowReport};
use crate::ensemble::{Backend, BackendError, Progress};
use crate::integrate::lyapunov::Estimate;
use crate::model::params::Value;
use crate::model::{Params, DOF};

/// Sweep direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Increasing frequency.
    Up,
    /// Decreasing frequency.
    Down,
}

impl Direction {
    /// `up` or `down`, as written in outputs.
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
    /// The vehicle; its frequency is swept.
    pub base: Params,
    /// Increasing frequencies; a down sweep visits them in reverse.
    pub frequencies: Vec<f64>,
    /// The sweep directions run, each a track (per `vary` value).
    pub directions: Vec<Direction>,
    /// A parameter key and its values: one track per value and direction.
    pub vary: Option<(&'static str, Vec<f64>)>,
    /// How each frequency settles.
    pub policy: Policy,
    /// Only these tracks (a shard) of directions × values; all when None.
    pub slice: Option<std::ops::Range<usize>>,
}

impl SweepRequest {
    /// A sweep of `base` over `frequencies` (increasing), up and then down,
    /// settling each as `policy` says; [`vary`](Self::vary),
    /// [`directions`](Self::directions) and [`slice`](Self::slice) change it.
    pub fn new(base: Params, frequencies: Vec<f64>, policy: Policy) -> SweepRequest {
        SweepRequest {
            base,
            frequencies,
            directions: vec![Direction::Up, Direction::Down],
            vary: None,
            policy,
            slice: None,
        }
    }

    /// Only these directions.
    pub fn directions(self, directions: Vec<Direction>) -> SweepRequest {
        SweepRequest { directions, ..self }
    }

    /// One track per direction and value of parameter `key`; refused if the
    /// key is not in the parameter table.
    pub fn vary(self, key: &str, values: Vec<f64>) -> Result<SweepRequest, GridSpecError> {
        let key = param_key(key)?;
        Ok(SweepRequest {
            vary: Some((key, values)),
            ..self
        })
    }

    /// Only tracks `tracks` of directions × values (a shard).
    pub fn slice(self, tracks: std::ops::Range<usize>) -> SweepRequest {
        SweepRequest {
            slice: Some(tracks),
            ..self
        }
    }
}

/// Periods one sweep frequency may run before it is unsettled.
pub const MAX_PERIODS: u32 = 2048;
/// A sweep row is chaotic after at least this many periods of chaos at its
/// frequency: shorter than the single-point analyses' 4096, since a sweep
/// visits thousands of frequencies; a chaotic transient longer than this
/// reads as chaos at that step of the sweep.
pub const CHAOS_MIN_PERIODS: u32 = 1024;
/// The first test comes this many periods after a frequency step: a settled
/// neighbour is often within the integration error after a few periods, and
/// the period-1 test needs nine points (two blocks of four returns).
pub const FIRST_TEST: u32 = 9;

/// The settling policy of sweeps: no transient beyond the settling itself,
/// an early first test, exponents only where no period shows.
pub fn policy(steps: Steps, max_periods: u32) -> Policy {
    let mut p = Policy::new(steps, max_periods, Exponents::WhenAperiodic);
    p.first = FIRST_TEST;
    p.predictor = true;
    p.chaos_min_periods = CHAOS_MIN_PERIODS.min(max_periods);
    p
}

/// One output row: a track at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepRow {
    /// The track's direction.
    pub direction: Direction,
    /// The track's value of the varied key, if one varies.
    pub vary: Option<f64>,
    /// Forcing frequency (Hz).
    pub frequency: f64,
    /// The class decided.
    pub class: Class,
    /// Periods run at this frequency.
    pub periods: u32,
    /// max |q| per displacement: over the orbit for periodic rows, over the
    /// window for the others.
    pub max_abs: [f64; DOF],
    /// The largest Lyapunov exponent, where it was estimated.
    pub exponent: Option<Estimate>,
    /// Where this frequency's integration started.
    pub start: Start,
}

/// A jump: adjacent frequencies of one sweep whose settled periodic states
/// differ by more than the branch's own change nearby.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jump {
    /// The track's direction.
    pub direction: Direction,
    /// The track's value of the varied key, if one varies.
    pub vary: Option<f64>,
    /// The last frequency before the jump (Hz).
    pub f_before: f64,
    /// The first frequency after it (Hz).
    pub f_after: f64,
    /// Settled max |z_s| before and after (m), and the classes.
    pub before: f64,
    /// Settled max |z_s| after the jump (m).
    pub after: f64,
    /// The class before the jump.
    pub class_before: Class,
    /// The class after it.
    pub class_after: Class,
}

/// A band: a maximal stretch of adjacent frequencies none of which settled
/// to period-1, with its composition.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// The track's direction.
    pub direction: Direction,
    /// The track's value of the varied key, if one varies.
    pub vary: Option<f64>,
    /// First and last frequency in sweep order.
    pub from: f64,
    /// The last frequency (Hz).
    pub to: f64,
    /// Rows per class, most frequent first.
    pub classes: Vec<(Class, usize)>,
}

impl Band {
    /// The band's dominant class, or "mixed" when none holds most of its rows.
    pub fn label(&self) -> String {
        let total: usize = self.classes.iter().map(|c| c.1).sum();
        match self.classes.first() {
            Some((c, n)) if 2 * n > total => c.to_string(),
            _ => "mixed".into(),
        }
    }

    /// "chaotic 120, quasi-periodic 30".
    pub fn composition(&self) -> String {
        self.classes
            .iter()
            .map(|(c, n)| format!("{c} {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Rows in the band.
    pub fn rows(&self) -> usize {
        self.classes.iter().map(|c| c.1).sum()
    }
}

/// A jump step changes settled max |z_s| by more than this fraction of the
/// larger value …
pub const JUMP_REL: f64 = 0.1;
/// … and by more than this many times either neighbouring step's change (a
/// settled branch changes by about 0.1% a 0.001 Hz step, more on a fold's
/// flank, never by a step this much larger than its neighbours').
pub const JUMP_CONTRAST: f64 = 3.0;

/// A track of the sweep ensemble.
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
                    params.set(key, &Value::Number(v))?;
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

    fn order(&self, direction: Direction) -> Vec<f64> {
        let mut f = self.frequencies.clone();
        if direction == Direction::Down {
            f.reverse();
        }
        f
    }

    /// Tracks of the whole run (values × directions).
    pub fn total_members(&self) -> usize {
        self.directions.len() * self.vary.as_ref().map_or(1, |(_, v)| v.len())
    }

    /// Tracks this run settles (a shard's slice, or all).
    pub fn member_count(&self) -> usize {
        self.slice
            .as_ref()
            .map_or(self.total_members(), |r| r.len())
    }

    /// Rows this run produces (for progress).
    pub fn total_points(&self) -> u64 {
        (self.member_count() * self.frequencies.len()) as u64
    }

    fn tracks(&self) -> Result<(Vec<Member>, Vec<Track>), BackendError> {
        let members = self.members()?;
        let tracks = members
            .iter()
            .map(|m| Track {
                points: self
                    .order(m.direction)
                    .into_iter()
                    .map(|f| Params {
                        frequency: f,
                        ..m.params
                    })
                    .collect(),
                initial: [0.0; 14],
            })
            .collect();
        Ok((members, tracks))
    }

    fn rows(&self, members: &[Member], verdicts: Vec<Vec<Verdict>>) -> Vec<SweepRow> {
        let mut rows = Vec::new();
        for (m, vs) in members.iter().zip(verdicts) {
            for (f, v) in self.order(m.direction).into_iter().zip(vs) {
                rows.push(SweepRow {
                    direction: m.direction,
                    vary: m.vary,
                    frequency: f,
                    class: v.class,
                    periods: v.periods,
                    max_abs: v.max_abs,
                    exponent: v.exponent,
                    start: v.start,
                });
            }
        }
        rows
    }

    /// Settles every track on one engine; rows by track, then in sweep order.
    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
    ) -> Result<Vec<SweepRow>, BackendError> {
        self.run_with(backend, progress, None)
    }

    /// [`SweepRequest::run`], resuming from and recording to `journal`.
    pub fn run_with(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
        journal: Option<&Journal>,
    ) -> Result<Vec<SweepRow>, BackendError> {
        let (members, tracks) = self.tracks()?;
        let verdicts = settle_with(backend, &tracks, &self.policy, progress, resume(journal))?;
        Ok(self.rows(&members, verdicts))
    }

    /// Settles every track in windows side by side on one engine
    /// ([`super::windows`]): the serial sweep's verdicts (periodic rows within
    /// the settling tolerance, aperiodic ones in class and statistics) at
    /// the width of many windows; rows as [`SweepRequest::run`] orders them.
    pub fn run_windowed(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
        journal: Option<&Journal>,
    ) -> Result<(Vec<SweepRow>, WindowReport), BackendError> {
        let (members, tracks) = self.tracks()?;
        let (verdicts, report) =
            settle_windowed(backend, &tracks, &self.policy, progress, resume(journal))?;
        Ok((self.rows(&members, verdicts), report))
    }

    /// Settles the tracks of several sweeps as windows together on one
    /// engine: each sweep's rows are those [`SweepRequest::run_windowed`]
    /// gives it alone (a track's windows depend on that track only), and
    /// one report covers them all. The sweeps must share their policy.
    pub fn run_windowed_together(
        requests: &[SweepRequest],
        backend: &mut dyn Backend,
        progress: &dyn Progress,
    ) -> Result<(Vec<Vec<SweepRow>>, WindowReport), BackendError> {
        let Some(first) = requests.first() else {
            return Ok((Vec::new(), WindowReport::default()));
        };
        if let Some(other) = requests.iter().find(|r| r.policy != first.policy) {
            return Err(BackendError::Shape(format!(
                "sweeps settled together share one policy: {:?} and {:?}",
                first.policy, other.policy
            )));
        }
        let mut parts = Vec::with_capacity(requests.len());
        let mut tracks = Vec::new();
        for r in requests {
            let (members, t) = r.tracks()?;
            parts.push((members, t.len()));
            tracks.extend(t);
        }
        let (verdicts, report) = settle_windowed(backend, &tracks, &first.policy, progress, None)?;
        let mut verdicts = verdicts.into_iter();
        let rows = requests
            .iter()
            .zip(parts)
            .map(|(r, (members, n))| r.rows(&members, verdicts.by_ref().take(n).collect()))
            .collect();
        Ok((rows, report))
    }

    /// Settles the tracks split over several engines at once, one thread
    /// each (tracks `i`, `i + n`, … on engine `i`): an up and a down sweep
    /// visit their frequencies in opposite orders, so on one engine the
    /// cheap high-frequency steps of one would wait for the costly
    /// low-frequency ones of the other.
    pub fn run_parallel(
        &self,
        backends: Vec<Box<dyn Backend + Send>>,
        progress: &dyn Progress,
        journal: Option<&Journal>,
    ) -> Result<Vec<SweepRow>, BackendError> {
        let (members, tracks) = self.tracks()?;
        let verdicts = settle_parallel(backends, &tracks, &self.policy, progress, resume(journal))?;
        Ok(self.rows(&members, verdicts))
    }
}

/// A journal's tracks in run order.
fn resume(journal: Option<&Journal>) -> Option<Resume<'_>> {
    journal.map(|journal| Resume {
        journal,
        first_track: 0,
        first_point: 0,
    })
}

/// Rows of one track (sweep order), grouped as [`SweepRequest::run`] orders them.
fn tracks_of(rows: &[SweepRow]) -> impl Iterator<Item = &[SweepRow]> {
    rows.chunk_by(|a, b| a.direction == b.direction && a.vary == b.vary)
}

/// Bands: maximal stretches of rows that did not settle to period-1.
pub fn detect_bands(rows: &[SweepRow]) -> Vec<Band> {
    let mut bands = Vec::new();
    for run in tracks_of(rows) {
        for stretch in
            run.chunk_by(|a, b| (a.class == Class::Periodic(1)) == (b.class == Class::Periodic(1)))
        {
            if stretch[0].class == Class::Periodic(1) {
                continue;
            }
            let mut classes: Vec<(Class, usize)> = Vec::new();
            for r in stretch {
                match classes.iter_mut().find(|c| c.0 == r.class) {
                    Some(c) => c.1 += 1,
                    None => classes.push((r.class, 1)),
                }
            }
            classes.sort_by_key(|c| std::cmp::Reverse(c.1));
            bands.push(Band {
                direction: stretch[0].direction,
                vary: stretch[0].vary,
                from: stretch[0].frequency,
                to: stretch[stretch.len() - 1].frequency,
                classes,
            });
        }
    }
    bands
}

/// Most unsettled rows a jump may span: a jump's landing can take longer to
/// settle than the budget allows, on a step or two.
pub const JUMP_MAX_GAP: usize = 3;

/// Jumps of settled max |z_s| between periodic rows of each track that are
/// adjacent, or separated only by up to [`JUMP_MAX_GAP`] unsettled rows;
/// never inside a band (where both rows are periodic but not period-1, a
/// change is the band's own structure) or across quasi-periodic or chaotic rows.
pub fn detect_jumps(rows: &[SweepRow]) -> Vec<Jump> {
    let mut jumps = Vec::new();
    for run in tracks_of(rows) {
        // The periodic row after `i` reachable over unsettled rows only.
        let next = |i: usize| -> Option<usize> {
            let j = (i + 1..run.len()).find(|&j| run[j].class != Class::Unsettled)?;
            (run[j].class.is_periodic() && j - i - 1 <= JUMP_MAX_GAP).then_some(j)
        };
        let change = |i: usize, j: usize| (run[j].max_abs[0] - run[i].max_abs[0]).abs();
        let adjacent_step = |i: usize| -> Option<f64> {
            let (a, b) = (run.get(i)?, run.get(i + 1)?);
            (a.class.is_periodic() && b.class.is_periodic()).then(|| change(i, i + 1))
        };
        for i in 0..run.len() {
            if !run[i].class.is_periodic() {
                continue;
            }
            let Some(j) = next(i) else { continue };
            let (a, b) = (&run[i], &run[j]);
            let d = change(i, j);
            let inside_band = a.class != Class::Periodic(1) && b.class != Class::Periodic(1);
            let neighbour = [i.checked_sub(1).and_then(adjacent_step), adjacent_step(j)]
                .into_iter()
                .flatten()
                .fold(0.0, f64::max);
            if inside_band
                || d <= JUMP_REL * a.max_abs[0].max(b.max_abs[0])
                || d <= JUMP_CONTRAST * neighbour
            {
                continue;
            }
            jumps.push(Jump {
                direction: a.direction,
                vary: a.vary,
                f_before: a.frequency,
                f_after: b.frequency,
                before: a.max_abs[0],
                after: b.max_abs[0],
                class_before: a.class,
                class_after: b.class,
            });
        }
    }
    jumps
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(f: f64, class: Class, z: f64) -> SweepRow {
        SweepRow {
            direction: Direction::Down,
            vary: None,
            frequency: f,
            class,
            periods: 10,
            max_abs: [z; DOF],
            exponent: None,
            start: Start::Continued,
        }
    }

    #[test]
    fn a_settled_jump_is_found_once_and_band_edges_are_not_jumps() {
        let p1 = Class::Periodic(1);
        let rows = vec![
            row(5.0, p1, 0.100),
            row(4.999, p1, 0.101),
            row(4.998, p1, 0.102),
            row(4.997, p1, 0.300),
            row(4.996, p1, 0.301),
            row(4.995, Class::Chaotic, 0.9),
            row(4.994, Class::Periodic(3), 0.5),
            row(4.993, Class::Periodic(5), 0.2),
            row(4.992, Class::QuasiPeriodic, 0.4),
            row(4.991, p1, 0.31),
            row(4.990, p1, 0.311),
        ];
        let jumps = detect_jumps(&rows);
        assert_eq!(jumps.len(), 1, "{jumps:?}");
        assert_eq!((jumps[0].f_before, jumps[0].f_after), (4.998, 4.997));
        assert_eq!((jumps[0].before, jumps[0].after), (0.102, 0.300));
        let bands = detect_bands(&rows);
        assert_eq!(bands.len(), 1);
        assert_eq!(
            (bands[0].from, bands[0].to, bands[0].rows()),
            (4.995, 4.992, 4)
        );
        assert_eq!(bands[0].label(), "mixed");
    }

    #[test]
    fn a_jump_over_unsettled_steps_is_reported_once_but_not_over_a_band() {
        let p1 = Class::Periodic(1);
        let rows = vec![
            row(4.940, p1, 0.0395),
            row(4.939, p1, 0.0396),
            row(4.938, Class::Unsettled, 0.05),
            row(4.937, Class::Unsettled, 0.06),
            row(4.936, Class::Periodic(2), 0.0658),
            row(4.935, Class::Periodic(2), 0.0690),
            row(4.934, Class::Chaotic, 0.3),
            row(4.933, p1, 0.5),
        ];
        let jumps = detect_jumps(&rows);
        assert_eq!(jumps.len(), 1, "{jumps:?}");
        assert_eq!((jumps[0].f_before, jumps[0].f_after), (4.939, 4.936));
        assert_eq!(jumps[0].class_after, Class::Periodic(2));
    }

    #[test]
    fn a_steep_but_smooth_flank_is_not_a_jump() {
        let p1 = Class::Periodic(1);
        let rows: Vec<SweepRow> = (0..20)
            .map(|i| row(4.0 + 0.001 * i as f64, p1, 0.1 * 1.15f64.powi(i)))
            .collect();
        assert!(detect_jumps(&rows).is_empty());
    }
}
