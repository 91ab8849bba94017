//! Verdicts written down as they are decided, so that a killed run started
//! again resumes where it stopped and ends with the same output: a track's
//! verdicts depend on nothing but the track (members are integrated
//! independently), so a track restarts at its first undecided point from
//! its last decided one, exactly as the uninterrupted run went on. The
//! journal is a file of JSON lines — a header naming the run, then one line
//! per verdict — appended and flushed as verdicts come, so it grows with the
//! verdicts, not with the integration.

use super::identity::{sha256_hex, Identity, FORMAT};
use super::settle::member::{Start, Verdict};
use super::verdict::Class;
use crate::ensemble::checkpoint::CheckpointError;
use crate::ensemble::BackendError;
use crate::integrate::lyapunov::Estimate;
use crate::model::{State, DOF, STATE_LEN};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::{Seek, Write};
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
    /// The Lyapunov separation's direction (empty in journals written
    /// before it was kept: zeros).
    #[serde(default)]
    separation: Vec<u64>,
    #[serde(default)]
    start: String,
    /// A periodic verdict's stated distance per group (empty: none, or a
    /// record written before it was kept).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    distance: Vec<u64>,
}

fn bits(v: impl IntoIterator<Item = f64>) -> Vec<u64> {
    v.into_iter().map(f64::to_bits).collect()
}

fn state_of(b: &[u64]) -> Option<State> {
    (b.len() == STATE_LEN).then(|| std::array::from_fn(|i| f64::from_bits(b[i])))
}

/// Why a verdict record (a journal line's, a basin shard's) is malformed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecordError {
    /// A class name none of the classes has.
    #[error("unknown class {0:?}")]
    Class(String),
    /// An exponent of neither none nor six fields.
    #[error("{0} exponent fields, not 0 or 6")]
    ExponentFields(usize),
    /// A field of the wrong length.
    #[error("{0} of the wrong length")]
    Length(&'static str),
    /// A start none of the starts has.
    #[error("unknown start {0:?}")]
    Start(String),
}

impl VerdictRecord {
    /// The record of verdict `v`.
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
            separation: bits(v.separation),
            start: v.start.name().into(),
            distance: v.distance.map_or(Vec::new(), bits),
        }
    }

    /// The verdict back, or why the record is malformed.
    pub fn unpack(&self) -> Result<Verdict, RecordError> {
        let class =
            Class::parse(&self.class).ok_or_else(|| RecordError::Class(self.class.clone()))?;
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
            n => return Err(RecordError::ExponentFields(n)),
        };
        if self.max_abs.len() != DOF || !self.points.len().is_multiple_of(STATE_LEN) {
            return Err(RecordError::Length("records"));
        }
        let start = match self.start.as_str() {
            "" | "initial" => Start::Initial,
            "continued" => Start::Continued,
            "predicted" => Start::Predicted,
            "restarted" => Start::Restarted,
            other => return Err(RecordError::Start(other.to_string())),
        };
        Ok(Verdict {
            class,
            periods: self.periods,
            exponent,
            max_abs: std::array::from_fn(|i| f64::from_bits(self.max_abs[i])),
            points: self.points.chunks(STATE_LEN).filter_map(state_of).collect(),
            final_state: state_of(&self.final_state).ok_or(RecordError::Length("a final state"))?,
            separation: match self.separation.len() {
                0 => [0.0; STATE_LEN],
                _ => state_of(&self.separation).ok_or(RecordError::Length("a separation"))?,
            },
            start,
            distance: match self.distance.len() {
                0 => None,
                2 => Some([
                    f64::from_bits(self.distance[0]),
                    f64::from_bits(self.distance[1]),
                ]),
                _ => return Err(RecordError::Length("a distance")),
            },
        })
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct Header {
    format: u32,
    identity: Identity,
}

#[derive(Debug, Serialize, Deserialize)]
struct Line {
    track: usize,
    point: usize,
    verdict: VerdictRecord,
    /// SHA-256 of the run's identity hash and the line's content: a flipped
    /// bit, or a line of another run's journal, does not match.
    sum: String,
}

fn checksum(identity: &Identity, track: usize, point: usize, v: &VerdictRecord) -> String {
    let body = serde_json::to_string(&(track, point, v)).expect("a verdict serialises");
    sha256_hex(format!("{}\n{body}", identity.hash).as_bytes())
}

struct State_ {
    file: Option<std::fs::File>,
    done: BTreeMap<usize, Vec<Verdict>>,
    /// Bytes through the last complete line: a line cut short by a kill is
    /// cut off before the next one is appended.
    valid: u64,
}

/// The verdicts of one run, on disk.
pub struct Journal {
    path: PathBuf,
    identity: Identity,
    state: Mutex<State_>,
    resumed: usize,
}

fn corrupt(path: &Path, why: String) -> BackendError {
    CheckpointError::Corrupt {
        path: path.to_path_buf(),
        why,
    }
    .into()
}

fn io(what: &'static str, path: &Path, source: std::io::Error) -> BackendError {
    CheckpointError::Io {
        what,
        path: path.to_path_buf(),
        source,
    }
    .into()
}

/// Decided verdicts by track, in point order.
type Decided = BTreeMap<usize, Vec<Verdict>>;

/// The verdicts of a journal's text, checked line by line; also the bytes
/// through the last complete line.
fn parse(
    path: &Path,
    text: &str,
    identity: &Identity,
) -> Result<(Decided, usize, u64), BackendError> {
    let mut done: BTreeMap<usize, Vec<Verdict>> = BTreeMap::new();
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let header: Header = lines
        .first()
        .filter(|l| l.ends_with('\n'))
        .and_then(|l| serde_json::from_str(l).ok())
        .ok_or_else(|| corrupt(path, "no header line of a fullcar checkpoint".into()))?;
    if header.format != FORMAT {
        return Err(corrupt(
            path,
            format!("format {}, this fullcar writes {FORMAT}", header.format),
        ));
    }
    identity
        .require_same(&header.identity, path)
        .map_err(|e| BackendError::Checkpoint(e.into()))?;
    let mut valid = lines[0].len() as u64;
    let mut resumed = 0;
    for (n, l) in lines.iter().enumerate().skip(1) {
        if !l.ends_with('\n') {
            break;
        }
        let at = |what: String| corrupt(path, format!("line {}: {what}", n + 1));
        let line: Line = serde_json::from_str(l).map_err(|e| at(e.to_string()))?;
        if checksum(identity, line.track, line.point, &line.verdict) != line.sum {
            return Err(at(
                "its checksum does not match (the line was altered, or comes from another run)"
                    .into(),
            ));
        }
        let verdict = line.verdict.unpack().map_err(|e| at(e.to_string()))?;
        let track = done.entry(line.track).or_default();
        if line.point != track.len() {
            return Err(at(format!(
                "point {} of track {} where point {} was due (a repeated or missing line)",
                line.point,
                line.track,
                track.len()
            )));
        }
        track.push(verdict);
        resumed += 1;
        valid += l.len() as u64;
    }
    Ok((done, resumed, valid))
}

impl Journal {
    /// Opens the journal of the run `identity` at `path`: the verdicts it
    /// holds, or none if it does not exist. A journal of another run (said
    /// with what differs), or one with a malformed, altered, repeated or
    /// out-of-order line, is refused naming the file; a last line cut short
    /// by a kill is dropped.
    pub fn open(path: PathBuf, identity: Identity) -> Result<Journal, BackendError> {
        let (done, resumed, valid) = match std::fs::read(&path) {
            Ok(bytes) => {
                let text = String::from_utf8(bytes)
                    .map_err(|_| corrupt(&path, "it is not text".into()))?;
                parse(&path, &text, &identity)?
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => (BTreeMap::new(), 0, 0),
            Err(e) => return Err(io("read", &path, e)),
        };
        Ok(Journal {
            path,
            identity,
            state: Mutex::new(State_ {
                file: None,
                done,
                valid,
            }),
            resumed,
        })
    }

    /// Verdicts the journal held when opened.
    pub fn resumed(&self) -> usize {
        self.resumed
    }

    /// The decided verdicts of track `t`, in point order.
    pub fn decided(&self, t: usize) -> Vec<Verdict> {
        let state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        state.done.get(&t).cloned().unwrap_or_default()
    }

    /// Writes down the verdict of point `point` of track `t`.
    pub fn record(&self, t: usize, point: usize, v: &Verdict) -> Result<(), BackendError> {
        let err = |e: std::io::Error| io("write", &self.path, e);
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let verdict = VerdictRecord::pack(v);
        let line = serde_json::to_string(&Line {
            track: t,
            point,
            sum: checksum(&self.identity, t, point, &verdict),
            verdict,
        })
        .expect("a verdict serialises");
        if state.file.is_none() && state.valid == 0 {
            // A new journal comes into being whole: its header and first
            // line under a temporary name, then renamed into place, so a
            // kill never leaves a checkpoint without its header.
            let header = serde_json::to_string(&Header {
                format: FORMAT,
                identity: self.identity.clone(),
            })
            .expect("a header serialises");
            let name = self
                .path
                .file_name()
                .map_or("checkpoint".into(), |n| n.to_string_lossy().to_string());
            let temp = self
                .path
                .with_file_name(format!(".{name}.partial-{}", std::process::id()));
            let written = std::fs::write(&temp, format!("{header}\n{line}\n"))
                .and_then(|()| std::fs::rename(&temp, &self.path));
            if let Err(e) = written {
                let _ = std::fs::remove_file(&temp);
                return Err(err(e));
            }
            let file = std::fs::OpenOptions::new()
                .append(true)
                .open(&self.path)
                .map_err(err)?;
            state.file = Some(file);
            return Ok(());
        }
        if state.file.is_none() {
            let mut file = std::fs::OpenOptions::new()
                .write(true)
                .open(&self.path)
                .map_err(err)?;
            // Cut off a last line a kill left short, then append.
            file.set_len(state.valid).map_err(err)?;
            file.seek(std::io::SeekFrom::End(0)).map_err(err)?;
            state.file = Some(file);
        }
        let file = state.file.as_mut().expect("opened above");
        // One write per line: a kill leaves at most its end cut short.
        file.write_all(format!("{line}\n").as_bytes())
            .map_err(err)?;
        file.flush().map_err(err)
    }

    /// The run and its outputs are done: the journal is no longer needed.
    pub fn complete(self) -> Result<(), BackendError> {
        drop(self.state);
        match std::fs::remove_file(&self.path) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(io("remove", &self.path, e)),
        }
    }
}

/// Where a settling run's tracks sit in a journal: track `t` of the run is
/// the journal's track `first_track + t`, its point `i` the journal's point
/// `first_point + i` (a bifurcation streams its values in chunks).
#[derive(Clone, Copy)]
pub struct Resume<'a> {
    /// The journal.
    pub journal: &'a Journal,
    /// The journal's track of the run's track 0.
    pub first_track: usize,
    /// The journal's point of each track's point 0.
    pub first_point: usize,
}

impl Resume<'_> {
    /// The verdicts already decided for run track `t`.
    pub fn decided(&self, t: usize) -> Vec<Verdict> {
        let all = self.journal.decided(self.first_track + t);
        all.into_iter().skip(self.first_point).collect()
    }

    /// Records verdict `v` of run track `t`'s point `point`.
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
            separation: [z / 2.0; STATE_LEN],
            start: Start::Predicted,
            distance: Some([z / 4.0, z / 8.0]),
        }
    }

    fn id(d_n: f64) -> Identity {
        Identity::new("test", serde_json::json!({ "d_n": d_n }))
    }

    #[test]
    fn verdicts_survive_the_journal_and_another_run_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("j.json");
        let j = Journal::open(path.clone(), id(1.0)).unwrap();
        j.record(3, 0, &verdict(0.1)).unwrap();
        j.record(3, 1, &verdict(f64::NAN)).unwrap();
        drop(j);
        let again = Journal::open(path.clone(), id(1.0)).unwrap();
        assert_eq!(again.resumed(), 2);
        let d = again.decided(3);
        assert_eq!(d[0], verdict(0.1));
        assert!(d[1].max_abs[0].is_nan() && d[1].class == Class::Periodic(2));
        assert!(again.decided(0).is_empty());
        let other = Journal::open(path.clone(), id(1.2)).err().unwrap();
        assert!(
            other
                .to_string()
                .contains("another run: run.d_n: 1.2 here, 1.0 there"),
            "{other}"
        );
    }

    #[test]
    fn a_cut_line_is_dropped_and_overwritten_and_a_bad_one_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("j.json");
        let j = Journal::open(path.clone(), id(1.0)).unwrap();
        for p in 0..3 {
            j.record(0, p, &verdict(p as f64)).unwrap();
        }
        drop(j);
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let reopen = || Journal::open(path.clone(), id(1.0));
        // a kill cut the last line: dropped, and cut off before the next write
        std::fs::write(&path, &text[..text.len() - 10]).unwrap();
        let j = reopen().unwrap();
        assert_eq!(j.resumed(), 2);
        j.record(0, 2, &verdict(2.0)).unwrap();
        drop(j);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
        // a flipped digit, a repeated line, a line of another run
        let flipped = text.replacen("\"periods\":40", "\"periods\":41", 1);
        let repeated = format!("{}\n{}\n{}\n", lines[0], lines[1], lines[1]);
        let other_run = {
            let q = dir.path().join("q.json");
            let o = Journal::open(q.clone(), id(2.0)).unwrap();
            o.record(0, 0, &verdict(0.0)).unwrap();
            let theirs = std::fs::read_to_string(&q).unwrap();
            format!("{}\n{}", lines[0], theirs.lines().nth(1).unwrap())
        };
        for (bad, says) in [
            (flipped, "line 2: its checksum does not match"),
            (repeated, "line 3: point 0 of track 0 where point 1 was due"),
            (other_run + "\n", "line 2: its checksum does not match"),
            ("{}\n".to_string(), "no header line"),
            ("\u{0}\u{1}garbage".to_string(), "no header line"),
        ] {
            std::fs::write(&path, &bad).unwrap();
            let err = reopen().err().unwrap().to_string();
            assert!(err.contains(says) && err.contains("j.json"), "{err}");
        }
        std::fs::write(&path, &text).unwrap();
        reopen().unwrap().complete().unwrap();
        assert!(!path.exists());
    }
}
