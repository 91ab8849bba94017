//! Tracks as ensembles: a track of parameter points (a sweep's
//! frequencies) settled as many windows side by side instead of one point
//! after another, with the serial track's verdicts.
//!
//! 1. A coarse pass settles every track at every `stride`-th point, in
//!    order, each from where the last ended (a sweep with a coarser step,
//!    settled as the track is): a state on the attractor the serial track
//!    is likely on there, its class, and how dear its points are.
//! 2. The track is cut into windows: one per coarse interval, and inside
//!    aperiodic bands (both coarse ends chaotic or quasi-periodic) pieces of
//!    about equal cost, down to one point of their own.
//!    Window k covers its points and the first point of window k + 1 (the
//!    overlap); window 0 starts from the track's own initial state, the
//!    others from the coarse state before them. All windows of all tracks
//!    run as one call of [`settle_after`], so the engine sees them together.
//! 3. Junctions are checked in order. Window k − 1's verdict at the
//!    overlap is the serial track's (it went on from the serial state);
//!    window k's own verdict there must be the same attractor
//!    ([`junction`]): the same period-k orbit within [`JUNCTION_REL`] of
//!    its size, or the same aperiodic class with max |q| per degree of
//!    freedom within [`STATISTICS_REL`]. Then window k's later points are
//!    kept. Otherwise window k is run again from the serial state (window
//!    k − 1's last two verdicts, as the serial track goes on from them:
//!    its state, its exponent's direction, the secant predictor), exactly
//!    as the serial track runs it, and the next junction is checked against
//!    that. Reruns of all tracks run together, one per track per round.
//!
//! So a periodic stretch is the serial track's within the settling
//! tolerance; an aperiodic one entered over a statistical junction has its
//! class and statistics but another trajectory on the attractor. Which
//! windows were kept, checked statistically or run again is counted
//! ([`WindowReport`]). Every decision depends only on the track, so a run
//! resumed from a journal (which holds the final verdicts in order)
//! reproduces the uninterrupted run's verdicts bit for bit.

use super::journal::Resume;
use super::settle::{settle_after, Policy, Track, Verdict};
use super::verdict::Class;
use crate::ensemble::{Backend, BackendError, Progress};
use crate::model::{State, DOF};
use std::sync::atomic::{AtomicU64, Ordering};

/// Two settled states are one periodic orbit when they agree within this
/// fraction of the orbit's size in each group (positions, rates): far above
/// what two settlings of one orbit differ by (their returns agree within the
/// integration error, 1e-9 to 1e-6 of the size here), far below the
/// distance between the coexisting orbits of this car (10 % and more).
pub const JUNCTION_REL: f64 = 1e-3;
/// Two aperiodic verdicts of one class are one attractor when their max |q|
/// per degree of freedom over the window agree within this fraction.
pub const STATISTICS_REL: f64 = 0.1;
/// Windows of one track, at most. Each track's windows depend on that track
/// alone (its points and its coarse pass), never on the tracks beside it,
/// so shards and `--vary` values settle as they would alone.
pub const MAX_WINDOWS: usize = 1024;
/// Points a window holds at least (its overlap included): dear stretches
/// (aperiodic rows run a thousand periods and more) are cut into windows of
/// one point of their own, the most width they can give.
pub const MIN_WINDOW_POINTS: usize = 2;

/// How a windowed settling went.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct WindowReport {
    /// Windows over all tracks.
    pub windows: usize,
    /// Points the coarse pass settled.
    pub coarse_points: usize,
    /// Junctions where both sides are one periodic orbit.
    pub held: usize,
    /// Junctions where both sides are one aperiodic class with the same
    /// statistics (the window is kept, its trajectory not the serial one).
    pub statistical: usize,
    /// Windows run again from the serial state (their junction failed).
    pub rerun: usize,
    /// Calls of windows: the first, and one per round of reruns.
    pub rounds: usize,
}

/// What a junction's two verdicts at one point say.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Junction {
    /// One periodic orbit.
    Held,
    /// One aperiodic class with the same statistics.
    Statistical,
    /// Not shown to be one attractor.
    Failed,
}

/// Whether `b` (a window's own verdict at its first point) is on the
/// attractor of `a` (the serial verdict there); see the module's header.
/// `in_band`: the junction lies between two aperiodic coarse points, where
/// an undecided row beside an aperiodic one of the same statistics is the
/// band's attractor met by two trajectories (the serial track's own rows
/// there change between chaotic, quasi-periodic and undecided from one
/// point to the next).
pub fn junction(a: &Verdict, b: &Verdict, in_band: bool) -> Junction {
    let loose = |c: Class| matches!(c, Class::Chaotic | Class::QuasiPeriodic | Class::Unsettled);
    match (a.class, b.class) {
        (x, y) if in_band && loose(x) && loose(y) => {
            if close(&a.max_abs, &b.max_abs, STATISTICS_REL) {
                Junction::Statistical
            } else {
                Junction::Failed
            }
        }
        (Class::Periodic(k), Class::Periodic(j)) if k == j => {
            let same = if k == 1 {
                close(&a.final_state, &b.final_state, JUNCTION_REL)
            } else {
                close(&a.max_abs, &b.max_abs, JUNCTION_REL)
            };
            if same {
                Junction::Held
            } else {
                Junction::Failed
            }
        }
        (Class::Chaotic, Class::Chaotic) | (Class::QuasiPeriodic, Class::QuasiPeriodic) => {
            if close(&a.max_abs, &b.max_abs, STATISTICS_REL) {
                Junction::Statistical
            } else {
                Junction::Failed
            }
        }
        // Neither decided, but both end at one state: what the serial track
        // goes on from, within the tolerance of a periodic junction.
        (Class::Unsettled, Class::Unsettled)
            if close(&a.final_state, &b.final_state, JUNCTION_REL) =>
        {
            Junction::Statistical
        }
        _ => Junction::Failed,
    }
}

/// Whether `a` and `b` agree within `rel` of their size in each group of
/// [`DOF`] entries (positions and rates of a state; a single group of
/// maxima).
fn close<const N: usize>(a: &[f64; N], b: &[f64; N], rel: f64) -> bool {
    a.chunks(DOF).zip(b.chunks(DOF)).all(|(x, y)| {
        let size = x.iter().chain(y).fold(0.0f64, |m, v| m.max(v.abs()));
        let gap = x
            .iter()
            .zip(y)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        gap <= rel * size.max(f64::MIN_POSITIVE)
    })
}

/// One window: points `start..=end` of track `track` (`end` the next
/// window's first point, or the track's last), started from `guess`, the
/// state of coarse point `coarse` of its track; `in_band` where it lies
/// between two aperiodic coarse points.
#[derive(Debug, Clone)]
struct Window {
    track: usize,
    start: usize,
    end: usize,
    guess: State,
    coarse: usize,
    in_band: bool,
}

/// Every `stride`-th point of a track of `n` points is a coarse point.
fn stride(n: usize) -> usize {
    ((n as f64).sqrt().ceil() as usize).max(2 * MIN_WINDOW_POINTS)
}

/// Periods a point next to coarse verdict `v` is expected to take.
fn cost(v: &Verdict, policy: &Policy) -> f64 {
    match v.class {
        Class::Periodic(_) => v.periods.clamp(16, 64) as f64,
        Class::Chaotic | Class::QuasiPeriodic => policy.chaos_min_periods.max(64) as f64,
        Class::Unsettled | Class::Failed(_) => policy.max_periods as f64,
    }
}

/// The windows of every track, from its coarse points (index, verdict).
fn layout(tracks: &[Track], coarse: &[Vec<(usize, Verdict)>], policy: &Policy) -> Vec<Window> {
    let mut windows = Vec::new();
    for (t, (track, c)) in tracks.iter().zip(coarse).enumerate() {
        for (start, end, guess, coarse) in track_layout(track, c, policy) {
            let band = |i: usize| c.get(i).is_some_and(|x| aperiodic(&x.1));
            windows.push(Window {
                track: t,
                start,
                end,
                guess,
                coarse,
                in_band: band(coarse) && band(coarse + 1),
            });
        }
    }
    windows
}

/// Whether a coarse verdict lies inside an aperiodic band.
fn aperiodic(v: &Verdict) -> bool {
    matches!(v.class, Class::Chaotic | Class::QuasiPeriodic)
}

/// One track's windows as (start, end, guess, coarse point), from its
/// coarse points `coarse` (in order, the first at point 0).
fn track_layout(
    track: &Track,
    coarse: &[(usize, Verdict)],
    policy: &Policy,
) -> Vec<(usize, usize, State, usize)> {
    let n = track.points.len();
    let wanted = (n / MIN_WINDOW_POINTS).clamp(1, MAX_WINDOWS);
    // Each coarse interval's points and expected cost per point.
    let intervals: Vec<(usize, usize, f64)> = (0..coarse.len())
        .map(|i| {
            let (a, b) = (coarse[i].0, coarse.get(i + 1).map_or(n, |c| c.0));
            let here = cost(&coarse[i].1, policy);
            let next = coarse.get(i + 1).map_or(here, |v| cost(&v.1, policy));
            (a, b, here.max(next))
        })
        .collect();
    let total: f64 = intervals.iter().map(|&(a, b, c)| (b - a) as f64 * c).sum();
    let per_window = (total / wanted as f64).max(1.0);
    let mut starts: Vec<(usize, State, usize)> = Vec::new();
    for (i, &(a, b, c)) in intervals.iter().enumerate() {
        let len = b - a;
        // A stretch between two aperiodic coarse points (inside a chaotic or
        // quasi-periodic band) is cut for width, each piece started from the
        // coarse state before it: any state on the attractor starts a piece
        // as well as another. Any other stretch is one window from its
        // coarse state: a window started further on from that state would
        // meet its orbit late (measured: unsettled within the budget where
        // the response beats, or near a torus), and a band's edge is then
        // crossed one point after another, as the serial track does.
        let dear = aperiodic(&coarse[i].1) && coarse.get(i + 1).is_some_and(|c| aperiodic(&c.1));
        let most = if dear {
            (len / MIN_WINDOW_POINTS).max(1)
        } else {
            1
        };
        let count = (((len as f64 * c) / per_window).ceil() as usize).clamp(1, most);
        let guess = match coarse[i].1.class {
            Class::Failed(_) => track.initial,
            _ => coarse[i].1.final_state,
        };
        for j in 0..count {
            starts.push((a + j * len / count, guess, i));
        }
    }
    starts[0].1 = track.initial;
    // A last window too short to hold its own points joins the one before.
    while starts.len() > 1 && n - starts[starts.len() - 1].0 < 2 {
        starts.pop();
    }
    (0..starts.len())
        .map(|k| {
            let (start, guess, coarse) = starts[k];
            let end = starts.get(k + 1).map_or(n - 1, |s| s.0);
            (start, end, guess, coarse)
        })
        .collect()
}

/// Coarse intervals no shorter than twice this are halved where either end
/// is not periodic or took more than [`DEAR_PERIODS`], until every band,
/// unsettled stretch and slowly settling stretch has coarse points at most
/// this far apart: its windows then start where a coarse point settled
/// (a window started further on from a coarse state meets its orbit late
/// where the response settles slowly, measured: unsettled within the budget
/// where it beats, 7.4-7.6 Hz).
pub const REFINE_POINTS: usize = 8;
/// A periodic coarse point that took more periods than this marks a slowly
/// settling stretch (a sweep's neighbouring points settle in a few dozen).
pub const DEAR_PERIODS: u32 = 256;

/// The coarse points of every track: every `stride`-th point settled in
/// order from the track's initial state, then, level by level, the
/// midpoints of the intervals that [`REFINE_POINTS`] asks to refine, each
/// settled from the coarse state before it, all tracks' midpoints of a
/// level as one call. Returns each track's (index, verdict) in order.
fn coarse_pass(
    backend: &mut dyn Backend,
    tracks: &[Track],
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<Vec<Vec<(usize, Verdict)>>, BackendError> {
    let strided: Vec<Track> = tracks
        .iter()
        .map(|t| Track {
            points: t
                .points
                .iter()
                .step_by(stride(t.points.len()))
                .copied()
                .collect(),
            initial: t.initial,
        })
        .collect();
    let none = vec![Vec::new(); tracks.len()];
    let settled = settle_after(backend, &strided, &none, policy, progress)?;
    let mut coarse: Vec<Vec<(usize, Verdict)>> = tracks
        .iter()
        .zip(settled)
        .map(|(t, vs)| {
            let g = stride(t.points.len());
            vs.into_iter()
                .enumerate()
                .map(|(i, v)| (i * g, v))
                .collect()
        })
        .collect();
    loop {
        // (track, index of the new point, the state it starts from).
        let mut mids: Vec<(usize, usize, State)> = Vec::new();
        for (t, c) in coarse.iter().enumerate() {
            let n = tracks[t].points.len();
            for i in 0..c.len() {
                let (a, va) = (c[i].0, &c[i].1);
                let (b, vb) = (c.get(i + 1).map_or(n, |x| x.0), c.get(i + 1).map(|x| &x.1));
                let cheap = |v: &Verdict| v.class.is_periodic() && v.periods <= DEAR_PERIODS;
                let plain = cheap(va) && vb.is_none_or(cheap);
                if b - a >= 2 * REFINE_POINTS && !plain {
                    let from = match va.class {
                        Class::Failed(_) => tracks[t].initial,
                        _ => va.final_state,
                    };
                    mids.push((t, (a + b) / 2, from));
                }
            }
        }
        if mids.is_empty() {
            return Ok(coarse);
        }
        let singles: Vec<Track> = mids
            .iter()
            .map(|&(t, m, from)| Track {
                points: vec![tracks[t].points[m]],
                initial: from,
            })
            .collect();
        let none = vec![Vec::new(); singles.len()];
        let out = settle_after(backend, &singles, &none, policy, progress)?;
        for (&(t, m, _), mut v) in mids.iter().zip(out) {
            let v = v.pop().expect("one verdict per single point");
            let at = coarse[t].partition_point(|c| c.0 < m);
            coarse[t].insert(at, (m, v));
        }
    }
}

/// The last point a rerun of window `by_track[at]` covers, after its
/// junction failed between the serial verdict `serial` and its own `own`:
/// where both are periodic, its guess lay on another orbit, and so do those
/// of the windows after it that start from the same coarse point: the rerun
/// goes on to the end of the last of them. Else (an aperiodic or undecided
/// side) only the window itself.
fn rerun_end(
    windows: &[Window],
    by_track: &[usize],
    at: usize,
    serial: &Verdict,
    own: &Verdict,
) -> usize {
    let w = &windows[by_track[at]];
    if !(serial.class.is_periodic() && own.class.is_periodic()) {
        return w.end;
    }
    by_track[at..]
        .iter()
        .map(|&k| &windows[k])
        .take_while(|k| k.coarse == w.coarse)
        .last()
        .map_or(w.end, |k| k.end)
}

/// Progress that passes member-steps and notices on, and points decided up
/// to `total` (windows decide some points twice: their overlaps, reruns).
struct Capped<'a> {
    inner: &'a dyn Progress,
    total: u64,
    done: AtomicU64,
}

impl Progress for Capped<'_> {
    fn advance(&self, member_steps: u64) {
        self.inner.advance(member_steps);
    }

    fn decided(&self, points: u64) {
        let before = self
            .done
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |d| {
                Some((d + points).min(self.total.saturating_sub(1)))
            })
            .unwrap_or(0);
        let now = (before + points).min(self.total.saturating_sub(1));
        self.inner.decided(now.saturating_sub(before));
    }

    fn work_left(&self, change: crate::ensemble::WorkLeft) {
        self.inner.work_left(change);
    }

    fn notice(&self, message: &str) {
        self.inner.notice(message);
    }
}

/// Progress that passes only member-steps, the work left and notices on
/// (the coarse pass decides no point of the output). While it lives, the
/// work left is a lower bound: the windows after the coarse pass are not
/// yet known.
struct StepsOnly<'a>(&'a dyn Progress, std::sync::atomic::AtomicBool);

impl<'a> StepsOnly<'a> {
    fn new(inner: &'a dyn Progress) -> StepsOnly<'a> {
        StepsOnly(inner, std::sync::atomic::AtomicBool::new(false))
    }
}

impl Progress for StepsOnly<'_> {
    fn advance(&self, member_steps: u64) {
        self.0.advance(member_steps);
    }

    fn work_left(&self, mut change: crate::ensemble::WorkLeft) {
        let first = !self.1.swap(true, Ordering::Relaxed);
        change.unsure += i64::from(first);
        self.0.work_left(change);
    }

    fn notice(&self, message: &str) {
        self.0.notice(message);
    }
}

impl Drop for StepsOnly<'_> {
    fn drop(&mut self) {
        if self.1.load(Ordering::Relaxed) {
            self.0.work_left(crate::ensemble::WorkLeft {
                unsure: -1,
                ..Default::default()
            });
        }
    }
}

/// Settles every track in windows (see the module's header); returns each
/// track's verdicts, one per point, and how the windows went. With a
/// journal, the final verdicts are recorded in order as they are known, and
/// those it holds are taken up.
pub fn settle_windowed(
    backend: &mut dyn Backend,
    tracks: &[Track],
    policy: &Policy,
    progress: &dyn Progress,
    resume: Option<Resume>,
) -> Result<(Vec<Vec<Verdict>>, WindowReport), BackendError> {
    policy.check()?;
    if let Some((t, _)) = tracks.iter().enumerate().find(|(_, t)| t.points.is_empty()) {
        return Err(BackendError::Shape(format!("track {t} has no points")));
    }
    let mut report = WindowReport::default();
    let coarse = coarse_pass(backend, tracks, policy, &StepsOnly::new(progress))?;
    report.coarse_points = coarse.iter().map(Vec::len).sum();
    let mut windows = layout(tracks, &coarse, policy);
    report.windows = windows.len();
    let total: u64 = tracks.iter().map(|t| t.points.len() as u64).sum();
    let counted = Capped {
        inner: progress,
        total,
        done: AtomicU64::new(0),
    };
    // The final verdicts so far, and how many of them the journal holds.
    let mut finals: Vec<Vec<Verdict>> = (0..tracks.len())
        .map(|t| resume.map_or(Vec::new(), |r| r.decided(t)))
        .collect();
    for (f, t) in finals.iter_mut().zip(tracks) {
        f.truncate(t.points.len());
        counted.decided(f.len() as u64);
    }
    let mut recorded: Vec<usize> = finals.iter().map(Vec::len).collect();
    // The first round: every window not yet decided, from its guess.
    let open: Vec<usize> = (0..windows.len())
        .filter(|&w| windows[w].end >= finals[windows[w].track].len())
        .collect();
    let guesses: Vec<Track> = open
        .iter()
        .map(|&w| {
            let win = &windows[w];
            Track {
                points: tracks[win.track].points[win.start..=win.end].to_vec(),
                initial: win.guess,
            }
        })
        .collect();
    let none = vec![Vec::new(); guesses.len()];
    let mut runs: Vec<Option<Vec<Verdict>>> = vec![None; windows.len()];
    for (&w, run) in open
        .iter()
        .zip(settle_after(backend, &guesses, &none, policy, &counted)?)
    {
        runs[w] = Some(run);
    }
    report.rounds = 1;
    let mut rerun = vec![false; windows.len()];
    let mut next: Vec<usize> = vec![0; tracks.len()];
    let by_track: Vec<Vec<usize>> = (0..tracks.len())
        .map(|t| {
            (0..windows.len())
                .filter(|&w| windows[w].track == t)
                .collect()
        })
        .collect();
    loop {
        // Windows to run again, each with the last point its rerun covers.
        let mut again: Vec<(usize, usize)> = Vec::new();
        for t in 0..tracks.len() {
            while let Some(&w) = by_track[t].get(next[t]) {
                let win = &windows[w];
                let have = finals[t].len();
                if win.end < have {
                    next[t] += 1;
                    continue;
                }
                let run = runs[w].as_ref().expect("every open window has run");
                if win.start > 0 && !rerun[w] {
                    match junction(&finals[t][win.start], &run[0], win.in_band) {
                        Junction::Held => report.held += 1,
                        Junction::Statistical => report.statistical += 1,
                        Junction::Failed => {
                            let end = rerun_end(
                                &windows,
                                &by_track[t],
                                next[t],
                                &finals[t][win.start],
                                &run[0],
                            );
                            again.push((w, end));
                            break;
                        }
                    }
                }
                finals[t].extend_from_slice(&run[have - win.start..]);
                next[t] += 1;
            }
            if let Some(r) = resume {
                for (i, v) in finals[t].iter().enumerate().skip(recorded[t]) {
                    r.record(t, i, v)?;
                }
            }
            recorded[t] = finals[t].len();
        }
        if again.is_empty() {
            break;
        }
        // Each failed window again from the serial state: its track's two
        // verdicts before its second point, taken up as decided.
        let (reruns, done): (Vec<Track>, Vec<Vec<Verdict>>) = again
            .iter()
            .map(|&(w, end)| {
                let win = &windows[w];
                let f = &finals[win.track];
                let track = Track {
                    points: tracks[win.track].points[win.start - 1..=end].to_vec(),
                    initial: tracks[win.track].initial,
                };
                (track, f[win.start - 1..=win.start].to_vec())
            })
            .unzip();
        let out = settle_after(backend, &reruns, &done, policy, &counted)?;
        for (&(w, end), run) in again.iter().zip(out) {
            // From the window's first point on (the verdict there is the one
            // it was taken up from), through `end`.
            let win = &mut windows[w];
            win.end = end;
            runs[w] = Some(run[1..].to_vec());
            rerun[w] = true;
        }
        report.rerun += again.len();
        report.rounds += 1;
    }
    counted
        .inner
        .decided(total.saturating_sub(counted.done.load(Ordering::Relaxed)));
    Ok((finals, report))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::settle::Start;
    use crate::model::STATE_LEN;

    fn verdict(class: Class, y: f64, max: f64) -> Verdict {
        Verdict {
            class,
            periods: 20,
            exponent: None,
            max_abs: [max; DOF],
            points: Vec::new(),
            final_state: [y; STATE_LEN],
            separation: [0.0; STATE_LEN],
            start: Start::Continued,
            distance: None,
        }
    }

    /// One orbit settled twice holds; another orbit of the same period, an
    /// aperiodic pair whose statistics differ, a period that differs and
    /// an unsettled side do not.
    #[test]
    fn junctions_hold_only_on_one_attractor() {
        let p1 = Class::Periodic(1);
        let a = verdict(p1, 0.5, 1.0);
        assert_eq!(
            junction(&a, &verdict(p1, 0.5 + 1e-7, 1.0), false),
            Junction::Held
        );
        assert_eq!(
            junction(&a, &verdict(p1, 0.55, 1.0), false),
            Junction::Failed
        );
        let p2 = Class::Periodic(2);
        assert_eq!(
            junction(&verdict(p2, 0.1, 1.0), &verdict(p2, 0.3, 1.0 + 1e-6), false),
            Junction::Held,
            "a period-2 orbit is compared by its maxima (another phase of it ends elsewhere)"
        );
        assert_eq!(
            junction(&verdict(p2, 0.1, 1.0), &verdict(p2, 0.1, 1.1), false),
            Junction::Failed
        );
        let c = Class::Chaotic;
        assert_eq!(
            junction(&verdict(c, 0.1, 1.0), &verdict(c, 0.7, 1.05), false),
            Junction::Statistical
        );
        assert_eq!(
            junction(&verdict(c, 0.1, 1.0), &verdict(c, 0.1, 1.3), false),
            Junction::Failed
        );
        assert_eq!(
            junction(&a, &verdict(p2, 0.5, 1.0), false),
            Junction::Failed
        );
        let u = Class::Unsettled;
        assert_eq!(
            junction(&verdict(u, 0.5, 1.0), &verdict(u, 0.5 + 1e-7, 1.0), false),
            Junction::Statistical,
            "undecided on both sides but at one state"
        );
        assert_eq!(
            junction(&verdict(u, 0.5, 1.0), &verdict(u, 0.6, 1.0), false),
            Junction::Failed
        );
        assert_eq!(junction(&verdict(u, 0.5, 1.0), &a, false), Junction::Failed);
        // Inside a band an undecided row beside a chaotic one of the same
        // statistics holds; outside, or with other statistics, it does not.
        let (ch, un) = (verdict(c, 0.1, 1.0), verdict(u, 0.7, 1.02));
        assert_eq!(junction(&ch, &un, true), Junction::Statistical);
        assert_eq!(junction(&ch, &un, false), Junction::Failed);
        assert_eq!(junction(&ch, &verdict(u, 0.7, 1.5), true), Junction::Failed);
        assert_eq!(
            junction(&ch, &a, true),
            Junction::Failed,
            "a periodic row is never loose"
        );
        assert_eq!(
            junction(
                &verdict(c, 0.1, 1.0),
                &verdict(Class::QuasiPeriodic, 0.1, 1.0),
                false
            ),
            Junction::Failed
        );
    }

    /// Windows cover every point once (each overlapping the next by one),
    /// the first starts from the track's state, and dear stretches get
    /// shorter windows.
    #[test]
    fn windows_tile_the_track_and_are_shorter_where_points_are_dear() {
        let p = crate::model::Params::default();
        let track = Track {
            points: vec![p; 400],
            initial: [0.25; STATE_LEN],
        };
        let policy = crate::analysis::sweep::policy(crate::analysis::steps::Steps::default(), 2048);
        let g = stride(400);
        let coarse: Vec<(usize, Verdict)> = (0..400_usize.div_ceil(g))
            .map(|i| {
                let class = if (3..6).contains(&i) {
                    Class::Chaotic
                } else {
                    Class::Periodic(1)
                };
                (i * g, verdict(class, i as f64, 1.0))
            })
            .collect();
        let w = layout(std::slice::from_ref(&track), &[coarse], &policy);
        assert_eq!(w[0].start, 0);
        assert_eq!(w[0].guess, track.initial);
        assert_eq!(w.last().unwrap().end, 399);
        for pair in w.windows(2) {
            assert_eq!(
                pair[0].end, pair[1].start,
                "each window ends on the next one's start"
            );
            assert!(pair[0].end > pair[0].start);
        }
        let len = |x: &Window| x.end - x.start;
        let dear = w
            .iter()
            .filter(|x| x.start >= 3 * g && x.end <= 5 * g)
            .map(len)
            .max()
            .unwrap();
        let cheap = w
            .iter()
            .filter(|x| x.start >= 7 * g)
            .map(len)
            .min()
            .unwrap();
        assert!(
            dear < cheap,
            "dear windows {dear} points, cheap ones {cheap}"
        );
    }
}
