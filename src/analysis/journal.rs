//! Verdicts written down as they are decided, so that a killed run started
//! again resumes where it stopped and ends with the same output: a track's
//! verdicts depend on nothing but the track (members are integrated
//! independently), so a track restarts at its first undecided point from
//! its last decided one, exactly as the uninterrupted run went on. The
//! journal is a file of JSON lines — a header naming the run, then one line
//! per verdict — appended and flushed as verdicts come, so it grows with the
//! verdicts, not with the integration.

use super::settle::{Start, Verdict};
use super::verdict::Class;
use crate::ensemble::BackendError;
use crate::integrate::lyapunov::Estimate;
use crate::model::{State, DOF, STATE_LEN};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A verdict with every f64 as its bits (exact, NaN-safe): the journal's
/// lines and basin shards' raw files.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VerdictRecord {
    class: String,
    periods: u32,
    /// value, se, drift, drift_se, recent, recent_se (empty: no exponent)
    /// and the intervals.
    exponent: Vec<u64>,
    intervals: u64,
    max_abs: Vec<u64>,
    points: Vec<u64>,
    final_state: Vec<u64>,
    #[serde(default)]
    start: String,
}

fn bits(v: impl IntoIterator<Item = f64>) -> Vec<u64> {
    v.into_iter().map(f64::to_bits).collect()
}

fn state_of(b: &[u64]) -> Option<State> {
    (b.len() == STATE_LEN).then(|| std::array::from_fn(|i| f64::from_bits(b[i])))
}

impl VerdictRecord {
    pub fn pack(v: &Verdict) -> VerdictRecord {
        let e = v.exponent;
        VerdictRecord {
            class: v.class.to_string(),
            periods: v.periods,
            exponent: e.map_or(Vec::new(), |e| {
                bits([e.value, e.se, e.drift, e.drift_se, e.recent, e.recent_se])
            }),
            intervals: e.map_or(0, |e| e.intervals),
            max_abs: bits(v.max_abs),
            points: bits(v.points.iter().flatten().copied()),
            final_state: bits(v.final_state),
            start: v.start.name().into(),
        }
    }

    /// The verdict back, or why the record is malformed.
    pub fn unpack(&self) -> Result<Verdict, String> {
        let class =
            Class::parse(&self.class).ok_or_else(|| format!("unknown class {:?}", self.class))?;
        let f = |i: usize| f64::from_bits(self.exponent[i]);
        let exponent = match self.exponent.len() {
            0 => None,
            6 => Some(Estimate {
                value: f(0),
                se: f(1),
                intervals: self.intervals,
                drift: f(2),
                drift_se: f(3),
                recent: f(4),
                recent_se: f(5),
            }),
            n => return Err(format!("{n} exponent fields, not 0 or 6")),
        };
        if self.max_abs.len() != DOF || !self.points.len().is_multiple_of(STATE_LEN) {
            return Err("records of the wrong length".into());
        }
        let start = match self.start.as_str() {
            "" | "initial" => Start::Initial,
            "continued" => Start::Continued,
            "predicted" => Start::Predicted,
            "restarted" => Start::Restarted,
            other => return Err(format!("unknown start {other:?}")),
        };
        Ok(Verdict {
            class,
            periods: self.periods,
            exponent,
            max_abs: std::array::from_fn(|i| f64::from_bits(self.max_abs[i])),
            points: self.points.chunks(STATE_LEN).filter_map(state_of).collect(),
            final_state: state_of(&self.final_state).ok_or("a final state of the wrong length")?,
            start,
        })
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct Header {
    run: String,
}

#[derive(Debug, Serialize, Deserialize)]
struct Line {
    track: usize,
    point: usize,
    verdict: VerdictRecord,
}

struct State_ {
    file: Option<std::fs::File>,
    done: BTreeMap<usize, Vec<Verdict>>,
}

/// The verdicts of one run, on disk.
pub struct Journal {
    path: PathBuf,
    run: String,
    state: Mutex<State_>,
    resumed: usize,
}

fn corrupt(path: &Path, what: String) -> BackendError {
    BackendError::Checkpoint(format!(
        "{} is not a usable checkpoint: {what}",
        path.display()
    ))
}

impl Journal {
    /// Opens the journal of run `run` at `path`: the verdicts it holds, or
    /// none if it does not exist. A journal of another run, or one whose
    /// lines are malformed or out of order, is refused naming the file (a
    /// last line cut short by a kill is dropped).
    pub fn open(path: PathBuf, run: String) -> Result<Journal, BackendError> {
        let mut done: BTreeMap<usize, Vec<Verdict>> = BTreeMap::new();
        let mut resumed = 0;
        match std::fs::read_to_string(&path) {
            Ok(text) => {
                let lines: Vec<&str> = text.split_inclusive('\n').collect();
                let header: Header = lines
                    .first()
                    .and_then(|l| serde_json::from_str(l).ok())
                    .ok_or_else(|| corrupt(&path, "no header line".into()))?;
                if header.run != run {
                    return Err(BackendError::Checkpoint(format!(
                        "{} belongs to another run (`{}`); remove it or use another file",
                        path.display(),
                        header.run
                    )));
                }
                for (n, l) in lines.iter().enumerate().skip(1) {
                    if !l.ends_with('\n') {
                        break;
                    }
                    let line: Line = serde_json::from_str(l)
                        .map_err(|e| corrupt(&path, format!("line {}: {e}", n + 1)))?;
                    let verdict = line
                        .verdict
                        .unpack()
                        .map_err(|e| corrupt(&path, format!("line {}: {e}", n + 1)))?;
                    let track = done.entry(line.track).or_default();
                    if line.point != track.len() {
                        return Err(corrupt(
                            &path,
                            format!(
                                "line {}: point {} of track {} out of order",
                                n + 1,
                                line.point,
                                line.track
                            ),
                        ));
                    }
                    track.push(verdict);
                    resumed += 1;
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(BackendError::Checkpoint(format!(
                    "cannot read {}: {e}",
                    path.display()
                )))
            }
        }
        Ok(Journal {
            path,
            run,
            state: Mutex::new(State_ { file: None, done }),
            resumed,
        })
    }

    /// Verdicts the journal held when opened.
    pub fn resumed(&self) -> usize {
        self.resumed
    }

    /// The decided verdicts of track `t`, in point order.
    pub fn decided(&self, t: usize) -> Vec<Verdict> {
        let state = self.state.lock().expect("journal lock");
        state.done.get(&t).cloned().unwrap_or_default()
    }

    /// Writes down the verdict of point `point` of track `t`.
    pub fn record(&self, t: usize, point: usize, v: &Verdict) -> Result<(), BackendError> {
        let err = |e: std::io::Error| {
            BackendError::Checkpoint(format!("cannot write {}: {e}", self.path.display()))
        };
        let mut state = self.state.lock().expect("journal lock");
        if state.file.is_none() {
            let mut file = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&self.path)
                .map_err(err)?;
            if file.metadata().map_err(err)?.len() == 0 {
                let header = serde_json::to_string(&Header {
                    run: self.run.clone(),
                })
                .expect("a header serialises");
                writeln!(file, "{header}").map_err(err)?;
            }
            state.file = Some(file);
        }
        let line = serde_json::to_string(&Line {
            track: t,
            point,
            verdict: VerdictRecord::pack(v),
        })
        .expect("a verdict serialises");
        let file = state.file.as_mut().expect("opened above");
        writeln!(file, "{line}").map_err(err)?;
        file.flush().map_err(err)
    }

    /// The run and its outputs are done: the journal is no longer needed.
    pub fn complete(self) -> Result<(), BackendError> {
        drop(self.state);
        match std::fs::remove_file(&self.path) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(BackendError::Checkpoint(format!(
                "cannot remove {}: {e}",
                self.path.display()
            ))),
        }
    }
}

/// Where a settling run's tracks sit in a journal: track `t` of the run is
/// the journal's track `first_track + t`, its point `i` the journal's point
/// `first_point + i` (a bifurcation streams its values in chunks).
#[derive(Clone, Copy)]
pub struct Resume<'a> {
    pub journal: &'a Journal,
    pub first_track: usize,
    pub first_point: usize,
}

impl Resume<'_> {
    /// The verdicts already decided for run track `t`.
    pub fn decided(&self, t: usize) -> Vec<Verdict> {
        let all = self.journal.decided(self.first_track + t);
        all.into_iter().skip(self.first_point).collect()
    }

    pub fn record(&self, t: usize, point: usize, v: &Verdict) -> Result<(), BackendError> {
        self.journal
            .record(self.first_track + t, self.first_point + point, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn verdict(z: f64) -> Verdict {
        Verdict {
            class: Class::Periodic(2),
            periods: 40,
            exponent: Some(Estimate {
                value: -0.1,
                se: 0.01,
                intervals: 200,
                drift: 0.0,
                drift_se: 0.02,
                recent: -0.1,
                recent_se: 0.014,
            }),
            max_abs: [z; DOF],
            points: vec![[z; STATE_LEN]; 3],
            final_state: [z; STATE_LEN],
            start: Start::Predicted,
        }
    }

    #[test]
    fn verdicts_survive_the_journal_and_another_run_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("j.json");
        let j = Journal::open(path.clone(), "run a".into()).unwrap();
        j.record(3, 0, &verdict(0.1)).unwrap();
        j.record(3, 1, &verdict(f64::NAN)).unwrap();
        drop(j);
        let again = Journal::open(path.clone(), "run a".into()).unwrap();
        assert_eq!(again.resumed(), 2);
        let d = again.decided(3);
        assert_eq!(d[0], verdict(0.1));
        assert!(d[1].max_abs[0].is_nan() && d[1].class == Class::Periodic(2));
        assert!(again.decided(0).is_empty());
        let other = Journal::open(path.clone(), "run b".into()).err().unwrap();
        assert!(other.to_string().contains("another run"), "{other}");
        // a last line cut short by a kill is dropped; a bad one in the middle refused
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, &text[..text.len() - 10]).unwrap();
        assert_eq!(
            Journal::open(path.clone(), "run a".into())
                .unwrap()
                .resumed(),
            1
        );
        let broken = text.replacen("\"track\":3", "\"track\":\"x\"", 1);
        std::fs::write(&path, broken).unwrap();
        let err = Journal::open(path.clone(), "run a".into()).err().unwrap();
        assert!(err.to_string().contains("line 2"), "{err}");
        Journal::open(path.clone(), "run a".into()).err();
        std::fs::write(&path, &text).unwrap();
        Journal::open(path.clone(), "run a".into())
            .unwrap()
            .complete()
            .unwrap();
        assert!(!path.exists());
    }
}
