//! Settling: every member is integrated until its verdict is decided, not for
//! a fixed transient. A member is a track of parameter points (one point for
//! a bifurcation value or basin cell; a sweep's frequencies in order, each
//! starting where the previous ended). At stated check times its last
//! Poincaré points are tested ([`super::verdict`]): a candidate period gets
//! its integration error measured by re-integrating k periods at dt/2, and
//! is settled when the member's returns are within that error; members with
//! no period get their Lyapunov exponent, and are chaotic or quasi-periodic
//! once its sign is decided; the rest run on, in doubling (or, for a
//! converging orbit, predicted) lengths, until the period budget says
//! "unsettled". All members of a batch of tracks run as one ensemble per
//! call, so the engine (CPU lanes or GPU) sees them together.

use super::journal::Resume;
use super::orbit::{enclosed_orbit, keeps_away, Enclosed};
use super::steps::Steps;
use super::verdict::{
    aperiodic_class, block_returns, candidate, contraction, period_test, Class, Groups, PeriodTest,
    Sign, FLOOR_F32, FLOOR_F64, MAX_PERIOD, RICHARDSON_FACTOR,
};
use crate::analysis::outlook::Outlook;
use crate::ensemble::{
    Backend, BackendError, EnsembleResult, Initial, Precision, Progress, Record, Stage, Status,
    WorkLeft,
};
use crate::integrate::lyapunov::{Estimate, GrowthSeries};
use crate::model::{Params, State, DOF, STATE_LEN};
use std::collections::VecDeque;

/// When members compute their Lyapunov exponent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exponents {
    /// From the start (exponent analyses: every member reports one).
    Always,
    /// Only once a full window shows no period (the exponent doubles the
    /// work, and most members of sweeps and bifurcations are periodic).
    WhenAperiodic,
}

/// How members settle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Policy {
    /// The step rule, and the periods run before the first test at each point.
    pub steps: Steps,
    /// Periods after the transient before the first test.
    pub first: u32,
    /// Poincaré points kept and tested (3 × MAX_PERIOD finds every period).
    pub window: u32,
    /// Periods one member may run at one point before it is called unsettled.
    pub max_periods: u32,
    /// When the largest Lyapunov exponent is estimated.
    pub exponents: Exponents,
    /// A periodic member runs on (within the budget) until its exponent's
    /// sign is decided too.
    pub decide_exponent: bool,
    /// A chaotic verdict needs at least this many periods at the point (a
    /// transient chaos that ends sooner is seen through).
    pub chaos_min_periods: u32,
    /// Poincaré points each verdict keeps (the window's last ones).
    pub keep: usize,
    /// On a track, start a point from the secant through the two previous
    /// points' settled states where both are period-1 and change smoothly
    /// (see [`PREDICT_REL`]); else from where the previous point ended.
    pub predictor: bool,
}

/// The secant predictor is used only where the two previous settled states
/// differ by at most this fraction of their size in each group: on a smooth
/// branch, not next to a fold or a jump (where the paper's plain
/// continuation decides which branch is followed).
pub const PREDICT_REL: f64 = 0.01;

/// How a track point's integration started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// From the track's initial state (its first point).
    Initial,
    /// From where the previous point ended.
    Continued,
    /// From the secant through the two previous points' settled states.
    Predicted,
    /// From the track's initial state, because the previous point failed
    /// (its state was not finite or ran away).
    Restarted,
}

impl Start {
    /// The name written in outputs (`initial`, `continued`, `predicted`…).
    pub fn name(self) -> &'static str {
        match self {
            Start::Initial => "initial",
            Start::Continued => "continued",
            Start::Predicted => "predicted",
            Start::Restarted => "restarted",
        }
    }
}

/// The rounding floor of returns on an engine of `precision`.
fn floor(precision: Precision) -> f64 {
    match precision {
        Precision::F64 => FLOOR_F64,
        Precision::F32 => FLOOR_F32,
    }
}

impl Policy {
    /// A policy with the given steps and transient, budget and
    /// exponents; a 128-point window, the first test 16 periods after the
    /// transient, no points kept.
    pub fn new(steps: Steps, max_periods: u32, exponents: Exponents) -> Policy {
        Policy {
            steps,
            first: 16,
            window: DEFAULT_WINDOW,
            max_periods,
            exponents,
            decide_exponent: false,
            chaos_min_periods: CHAOS_MIN_PERIODS,
            keep: 0,
            predictor: false,
        }
    }

    /// Refuses a policy that cannot decide anything (no first test, a window too short).
    pub fn check(&self) -> Result<(), BackendError> {
        let bad = |what: &str| Err(BackendError::Shape(format!("settling policy: {what}")));
        if self.first == 0 {
            return bad("the first test needs at least one period");
        }
        if self.window < 3 {
            return bad("the window needs at least 3 points");
        }
        if (self.keep as u64) > self.window as u64 {
            return bad("cannot keep more points than the window holds");
        }
        if self.max_periods < self.steps.transient.saturating_add(self.first) {
            return bad("the budget is shorter than the transient and the first test");
        }
        if self.chaos_min_periods > self.max_periods {
            return bad("a chaotic verdict would need more periods than the budget");
        }
        self.steps.with_transient(0).schedule(1).check()
    }
}

/// Poincaré points a window holds by default: 3 × 32 for the period test,
/// with room for the torus test's return times (tori at 3.4 Hz come back
/// after 32–53 periods, measured).
pub const DEFAULT_WINDOW: u32 = 256;
/// Periods of a new exponent's separation left out while it aligns with the
/// most expanding direction.
pub const ALIGN: u32 = 16;
/// Checks come at periods growing by this factor (or sooner where a
/// converging orbit's returns predict it).
pub const CHECK_GROWTH: f64 = 1.25;
/// By default a chaotic verdict needs the point to have run at least this
/// many periods: chaos can be a transient that ends in a cycle, and no
/// window shorter than the transient can tell. Measured at 3.4 Hz on the
/// CPU engine: D_N 0.425–0.455 are chaotic for 1000–4400 periods, then
/// period 1 (0.465 for 6400); D_N 0.46 and 0.47 stay chaotic over 12000.
pub const CHAOS_MIN_PERIODS: u32 = 4096;
/// Memory one integration call may use for its per-period records, and the
/// settling state of one batch of tracks (bytes).
pub const CALL_BYTES: usize = 256 << 20;
/// Memory the settling state of all tracks of one run may use (bytes).
pub const TRACK_BYTES: usize = 1 << 30;
/// Bytes per member and period of a call's records (point, max |q|, growth).
const SLOT_BYTES: usize = (STATE_LEN + DOF + 1) * 8;

/// A member's way through parameter points, each starting where the
/// previous ended, at forcing phase zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// The parameters of each point, in the order visited.
    pub points: Vec<Params>,
    /// The state the first point starts from.
    pub initial: State,
}

/// What settling decided at one point of a track.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The class decided.
    pub class: Class,
    /// Periods run at this point (the transient used is this less the window).
    pub periods: u32,
    /// The exponent where it was computed (1/s).
    pub exponent: Option<Estimate>,
    /// max |q| per displacement over the last k periods of a period-k
    /// member, else over the window.
    pub max_abs: [f64; DOF],
    /// The window's last `keep` Poincaré points.
    pub points: Vec<State>,
    /// The state at the end of the point's last period (where the next point starts).
    pub final_state: State,
    /// The direction of the Lyapunov separation there, from which the next
    /// point's exponent goes on (zeros where none was carried yet).
    pub separation: State,
    /// Where this point's integration started.
    pub start: Start,
}

impl Verdict {
    /// How the member ended at this point.
    pub fn status(&self) -> Status {
        match self.class {
            Class::Failed(s) => s,
            _ => Status::Ok,
        }
    }

    /// The exponent's sign, or None where no exponent was computed.
    pub fn sign(&self) -> Option<Sign> {
        self.exponent.as_ref().map(Sign::of)
    }
}

/// One member being settled.
struct Member<'a> {
    track: &'a Track,
    at: usize,
    y: State,
    separation: State,
    periods: u32,
    next_check: u32,
    window: VecDeque<State>,
    maxes: VecDeque<[f64; DOF]>,
    growth: GrowthSeries,
    /// Periods since the exponent started (None: not computed).
    lyap: Option<u32>,
    /// The integration error measured for period k.
    error: Option<(usize, Groups)>,
    /// A settled class waiting for its exponent's sign.
    settled: Option<Class>,
    /// The stability of the period-1 orbit the section winds around (None
    /// inside: none found), once a torus candidate asked for it at this point.
    enclosed: Option<Option<Enclosed>>,
    start: Start,
    verdicts: Vec<Verdict>,
}

/// What a test asks for next.
enum Next {
    Check(usize),
    RunTo(u32),
    Decide(Class),
}

impl<'a> Member<'a> {
    fn new(track: &'a Track, policy: &Policy) -> Member<'a> {
        let mut m = Member {
            track,
            at: 0,
            y: track.initial,
            separation: [0.0; STATE_LEN],
            periods: 0,
            next_check: 0,
            window: VecDeque::new(),
            maxes: VecDeque::new(),
            growth: GrowthSeries::default(),
            lyap: None,
            error: None,
            settled: None,
            enclosed: None,
            start: Start::Initial,
            verdicts: Vec::with_capacity(track.points.len()),
        };
        m.start_point(policy);
        m
    }

    fn done(&self) -> bool {
        self.at >= self.track.points.len()
    }

    fn params(&self) -> &Params {
        &self.track.points[self.at]
    }

    fn start_point(&mut self, policy: &Policy) {
        self.periods = 0;
        self.next_check = policy.steps.transient + policy.first;
        self.window.clear();
        self.maxes.clear();
        self.growth = GrowthSeries::default();
        self.lyap = (policy.exponents == Exponents::Always).then_some(0);
        self.error = None;
        self.settled = None;
        self.enclosed = None;
    }

    /// Takes in member `i` of a call's result.
    fn absorb(&mut self, r: &EnsembleResult, i: usize, policy: &Policy) {
        let w = policy.window as usize;
        let keep_from = policy.steps.transient.saturating_sub(self.periods) as usize;
        for (j, (p, q)) in r.points(i).iter().zip(r.period_max(i)).enumerate() {
            if j < keep_from {
                continue;
            }
            if self.window.len() == w {
                self.window.pop_front();
                self.maxes.pop_front();
            }
            self.window.push_back(*p);
            self.maxes.push_back(*q);
        }
        if let Some(age) = self.lyap.as_mut() {
            for &g in r.growth_of(i) {
                if *age >= ALIGN {
                    self.growth.push(g);
                }
                *age += 1;
            }
            self.separation = r.final_separation[i];
        }
        self.periods += r.recorded[i];
        self.y = r.final_state[i];
    }

    fn exponent(&self) -> Option<Estimate> {
        self.lyap?;
        (self.growth.intervals() > 0).then(|| self.growth.estimate(self.params().period()))
    }

    /// The test at a check time, on an engine whose returns have rounding floor `floor`.
    fn test(&mut self, status: Status, policy: &Policy, floor: f64) -> Next {
        if status != Status::Ok {
            return Next::Decide(Class::Failed(status));
        }
        self.window.make_contiguous();
        let exponent = self.exponent();
        let points = self.window.as_slices().0;
        let decided_sign = || {
            exponent
                .as_ref()
                .is_some_and(|e| Sign::of(e) != Sign::Undecided)
        };
        if let Some(class) = self.settled {
            if decided_sign() || self.periods >= policy.max_periods {
                return Next::Decide(class);
            }
            return Next::RunTo(self.next_time(policy, None));
        }
        let k = candidate(points);
        if let Some(k) = k {
            match self.error {
                Some((ek, error)) if ek == k => match period_test(points, k, error, floor) {
                    PeriodTest::Settled(d) => {
                        let class = Class::Periodic(d);
                        // A verdict keeps integrated points only: run on
                        // until the window holds as many as it keeps.
                        if points.len() < policy.keep {
                            let more = (policy.keep - points.len()) as u32;
                            return Next::RunTo(self.periods + more);
                        }
                        if !policy.decide_exponent || decided_sign() {
                            return Next::Decide(class);
                        }
                        self.settled = Some(class);
                        if self.lyap.is_none() {
                            self.lyap = Some(0);
                        }
                        return Next::RunTo(self.next_time(policy, None));
                    }
                    PeriodTest::Ambiguous => {
                        if self.periods >= policy.max_periods {
                            return Next::Decide(Class::Unsettled);
                        }
                        return Next::RunTo(self.next_time(policy, None));
                    }
                    PeriodTest::No => {}
                },
                _ => return Next::Check(k),
            }
        }
        // No period in sight: the exponent decides (it starts once the
        // window could have shown a period up to half the longest and shows
        // none, or is full).
        let full = points.len() == policy.window as usize;
        if self.lyap.is_none() && (full || (k.is_none() && points.len() >= 3 * MAX_PERIOD / 2)) {
            self.lyap = Some(0);
        } else if full {
            let class = aperiodic_class(points, exponent.as_ref());
            // A closed curve around a stable orbit (or one within its error
            // of the unit circle) that does not keep away from it is a
            // slowly converging focus, not a torus.
            let slow_focus = class == Some(Class::QuasiPeriodic) && {
                let enclosed = self
                    .enclosed
                    .unwrap_or_else(|| enclosed_orbit(self.params(), &policy.steps, points));
                self.enclosed = Some(enclosed);
                enclosed.is_some_and(|e| !keeps_away(&e, points))
            };
            match class {
                // Chaos may be a transient that ends in a cycle: it needs
                // the point to have run CHAOS_MIN_PERIODS.
                Some(Class::Chaotic) if self.periods < policy.chaos_min_periods => {}
                // The focus runs on: it settles, or the budget ends.
                Some(Class::QuasiPeriodic) if slow_focus => {}
                // A torus whose exponent must be decided runs on (its class
                // tested again at each check) until the sign is, or the budget ends.
                Some(_)
                    if policy.decide_exponent
                        && !decided_sign()
                        && self.periods < policy.max_periods => {}
                Some(class) => return Next::Decide(class),
                None => {}
            }
        }
        if self.periods >= policy.max_periods {
            return Next::Decide(Class::Unsettled);
        }
        Next::RunTo(self.next_time(policy, k))
    }

    /// The next check: for a converging candidate, when its returns are
    /// predicted to meet the error; else after [`CHECK_GROWTH`] times the
    /// periods run (at least `first` more), so no verdict comes more than
    /// that factor later than its evidence allowed.
    fn next_time(&self, policy: &Policy, k: Option<usize>) -> u32 {
        let growth = ((self.periods as f64 * (CHECK_GROWTH - 1.0)) as u32).max(policy.first);
        let ahead = k
            .zip(self.error)
            .and_then(|(k, (ek, error))| (ek == k).then(|| self.predicted(k, error)))
            .flatten()
            .map_or(growth, |p| p.clamp(1, growth));
        self.periods.saturating_add(ahead).min(policy.max_periods)
    }

    /// Periods until period-k returns meet the settling test, from how they
    /// shrink per k-map (None while they do not shrink).
    fn predicted(&self, k: usize, error: Groups) -> Option<u32> {
        let points: Vec<State> = self.window.iter().copied().collect();
        let last = block_returns(&points, k, 0)?;
        let rho = contraction(&points, k)?;
        if !(rho > 0.0 && rho < 1.0) {
            return None;
        }
        let target = |g: usize| RICHARDSON_FACTOR * error[g] * (1.0 - rho);
        let excess = (0..2).fold(0.0f64, |a, g| a.max(last[g] / target(g)));
        if !(excess > 1.0 && excess.is_finite()) {
            return None;
        }
        let maps = excess.ln() / -rho.ln();
        Some(
            (maps * k as f64 + 2.0 * k as f64)
                .ceil()
                .min(u32::MAX as f64) as u32,
        )
    }

    /// The secant through the last two verdicts' settled states, where the
    /// policy asks for it and both are period-1 and close (see [`PREDICT_REL`]).
    fn prediction(&self, policy: &Policy) -> Option<State> {
        let [.., a, b] = self.verdicts.as_slice() else {
            return None;
        };
        if !(policy.predictor && a.class == Class::Periodic(1) && b.class == Class::Periodic(1)) {
            return None;
        }
        let (x, y) = (&a.final_state, &b.final_state);
        for g in 0..2 {
            let range = g * DOF..(g + 1) * DOF;
            let size = range.clone().fold(0.0f64, |m, i| m.max(y[i].abs()));
            let change = range.fold(0.0f64, |m, i| m.max((y[i] - x[i]).abs()));
            if change.is_nan() || change > PREDICT_REL * size {
                return None;
            }
        }
        Some(std::array::from_fn(|i| 2.0 * y[i] - x[i]))
    }

    /// Records the verdict at this point and moves to the next.
    fn decide(&mut self, class: Class, policy: &Policy) {
        self.window.make_contiguous();
        let exponent = self.exponent();
        let points = self.window.as_slices().0;
        let last = match class {
            Class::Periodic(k) => k.min(self.maxes.len()),
            _ => self.maxes.len(),
        };
        let mut max_abs = [0.0f64; DOF];
        for q in self.maxes.iter().rev().take(last) {
            for (a, b) in max_abs.iter_mut().zip(q) {
                *a = a.max(*b);
            }
        }
        let keep = policy.keep.min(points.len());
        self.verdicts.push(Verdict {
            class,
            periods: self.periods,
            exponent,
            max_abs,
            points: points[points.len() - keep..].to_vec(),
            final_state: self.y,
            separation: self.separation,
            start: self.start,
        });
        self.begin_next(policy);
    }

    /// Moves to the point after the last verdict, from where that verdict
    /// leaves the member.
    fn begin_next(&mut self, policy: &Policy) {
        let last = self.verdicts.last().expect("a verdict to go on from");
        self.y = last.final_state;
        self.separation = last.separation;
        self.start = Start::Continued;
        if matches!(last.class, Class::Failed(_)) {
            // A failed state cannot be continued: the next point starts afresh.
            self.start = Start::Restarted;
            self.y = self.track.initial;
        } else if let Some(y) = self.prediction(policy) {
            self.start = Start::Predicted;
            self.y = y;
        }
        self.at = self.verdicts.len();
        if !self.done() {
            self.start_point(policy);
        }
    }

    /// Takes up a track whose first points were decided in an earlier run.
    fn restore(&mut self, done: Vec<Verdict>, policy: &Policy) {
        if done.is_empty() {
            return;
        }
        self.verdicts = done;
        self.verdicts.truncate(self.track.points.len());
        self.begin_next(policy);
    }
}

/// Settles every track on `backend`; returns each track's verdicts, one per
/// point. Tracks are settled in batches that fit [`TRACK_BYTES`].
pub fn settle(
    backend: &mut dyn Backend,
    tracks: &[Track],
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<Vec<Vec<Verdict>>, BackendError> {
    settle_with(backend, tracks, policy, progress, None)
}

/// [`settle`], taking up from and writing down to a journal: a track's
/// decided points are not integrated again, and each new verdict is
/// recorded as it comes.
pub fn settle_with(
    backend: &mut dyn Backend,
    tracks: &[Track],
    policy: &Policy,
    progress: &dyn Progress,
    resume: Option<Resume>,
) -> Result<Vec<Vec<Verdict>>, BackendError> {
    let ids: Vec<usize> = (0..tracks.len()).collect();
    settle_ids(backend, tracks, &ids, &[], policy, progress, resume)
}

/// Settles `tracks`, each taken up after the verdicts `done[i]` of its
/// first points, as a journal's are taken up: the track goes on from the
/// last of them (its state, its exponent's direction, the secant through
/// the last two) exactly as it would have. Returns each track's verdicts,
/// `done[i]` first.
pub fn settle_after(
    backend: &mut dyn Backend,
    tracks: &[Track],
    done: &[Vec<Verdict>],
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<Vec<Vec<Verdict>>, BackendError> {
    if done.len() != tracks.len() {
        return Err(BackendError::Shape(format!(
            "{} tracks, {} lists of their decided points",
            tracks.len(),
            done.len()
        )));
    }
    let ids: Vec<usize> = (0..tracks.len()).collect();
    settle_ids(backend, tracks, &ids, done, policy, progress, None)
}

/// `tracks[i]` is run track `ids[i]` (its place in the journal), taken up
/// after `done[i]` where `done` is not empty.
fn settle_ids(
    backend: &mut dyn Backend,
    tracks: &[Track],
    ids: &[usize],
    done: &[Vec<Verdict>],
    policy: &Policy,
    progress: &dyn Progress,
    resume: Option<Resume>,
) -> Result<Vec<Vec<Verdict>>, BackendError> {
    policy.check()?;
    if let Some((t, _)) = tracks.iter().enumerate().find(|(_, t)| t.points.is_empty()) {
        return Err(BackendError::Shape(format!("track {t} has no points")));
    }
    let per_track = policy.window as usize * (STATE_LEN + DOF) * 8;
    let batch = (TRACK_BYTES / per_track.max(1)).max(1);
    let mut out = Vec::with_capacity(tracks.len());
    for (i, (part, part_ids)) in tracks.chunks(batch).zip(ids.chunks(batch)).enumerate() {
        let part_done = done.get(i * batch..(i * batch + part.len()).min(done.len()));
        out.extend(settle_batch(
            backend,
            part,
            part_ids,
            part_done.unwrap_or(&[]),
            policy,
            progress,
            resume,
        )?);
    }
    Ok(out)
}

/// Settles the tracks on several engines at once, one thread each: engine
/// `i` takes tracks `i`, `i + n`, …. The verdicts are those [`settle`] gives
/// (each track's are independent of the others'), in track order.
pub fn settle_parallel(
    backends: Vec<Box<dyn Backend + Send>>,
    tracks: &[Track],
    policy: &Policy,
    progress: &dyn Progress,
    resume: Option<Resume>,
) -> Result<Vec<Vec<Verdict>>, BackendError> {
    let n = backends.len();
    if n == 0 {
        return Err(BackendError::Shape("no engine to settle on".into()));
    }
    let groups: Vec<(Vec<Track>, Vec<usize>)> = (0..n)
        .map(|g| {
            let ids: Vec<usize> = (g..tracks.len()).step_by(n).collect();
            (ids.iter().map(|&t| tracks[t].clone()).collect(), ids)
        })
        .collect();
    let results: Vec<Result<Vec<Vec<Verdict>>, BackendError>> = std::thread::scope(|s| {
        let handles: Vec<_> = backends
            .into_iter()
            .zip(&groups)
            .map(|(mut b, (g, ids))| {
                s.spawn(move || settle_ids(b.as_mut(), g, ids, &[], policy, progress, resume))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a settling thread panicked"))
            .collect()
    });
    let mut per_group = Vec::with_capacity(n);
    for r in results {
        per_group.push(r?.into_iter());
    }
    Ok((0..tracks.len())
        .map(|t| per_group[t % n].next().expect("one verdict list per track"))
        .collect())
}

fn settle_batch(
    backend: &mut dyn Backend,
    tracks: &[Track],
    ids: &[usize],
    done: &[Vec<Verdict>],
    policy: &Policy,
    progress: &dyn Progress,
    resume: Option<Resume>,
) -> Result<Vec<Vec<Verdict>>, BackendError> {
    let mut members: Vec<Member> = tracks.iter().map(|t| Member::new(t, policy)).collect();
    for (m, done) in members.iter_mut().zip(done) {
        m.restore(done.clone(), policy);
    }
    if let Some(r) = resume {
        for (m, &id) in members.iter_mut().zip(ids) {
            let done = r.decided(id);
            progress.decided(done.len() as u64);
            m.restore(done, policy);
        }
    }
    let floor = floor(backend.precision());
    let outlook = std::cell::RefCell::new(Outlook::default());
    // Acts on a test; returns the period whose error is still to be measured.
    let act = |member: &mut Member, id: usize, next: Next| -> Result<Option<usize>, BackendError> {
        match next {
            Next::Check(k) => return Ok(Some(k)),
            Next::RunTo(t) => member.next_check = t,
            Next::Decide(c) => {
                member.decide(c, policy);
                let taken = member.verdicts.last().expect("just decided").periods;
                outlook.borrow_mut().decided(taken);
                progress.decided(1);
                if let Some(r) = resume {
                    let last = member.verdicts.last().expect("just decided");
                    r.record(id, member.verdicts.len() - 1, last)?;
                }
            }
        }
        Ok(None)
    };
    loop {
        let active: Vec<usize> = (0..members.len()).filter(|&m| !members[m].done()).collect();
        let left = work_left(&members, &active, &outlook.borrow(), policy);
        outlook.borrow_mut().report(left, progress);
        if active.is_empty() {
            break;
        }
        let mut checks = Vec::new();
        for (r, group) in integrate(backend, &members, &active, policy, progress)? {
            for (i, &at) in group.iter().enumerate() {
                let m = active[at];
                let member = &mut members[m];
                member.absorb(&r, i, policy);
                if r.status[i] != Status::Ok || member.periods >= member.next_check {
                    let next = member.test(r.status[i], policy, floor);
                    if let Some(k) = act(member, ids[m], next)? {
                        checks.push((m, k));
                    }
                }
            }
        }
        checks.sort_unstable();
        if checks.is_empty() {
            continue;
        }
        measure_errors(backend, &mut members, &checks, policy, progress)?;
        for &(m, _) in &checks {
            let member = &mut members[m];
            let next = member.test(Status::Ok, policy, floor);
            let again = act(member, ids[m], next)?;
            assert!(
                again.is_none(),
                "the error of this period was just measured"
            );
        }
    }
    Ok(members.into_iter().map(|m| m.verdicts).collect())
}

/// Member-steps the `active` members have left, as `outlook` expects them
/// (the rest of each one's current point and its track's points after it),
/// the most they can take, and how many estimates are lower bounds.
fn work_left(members: &[Member], active: &[usize], outlook: &Outlook, policy: &Policy) -> WorkLeft {
    let budget = policy.max_periods;
    let first = policy.steps.transient + policy.first;
    let mut running: Vec<u32> = active.iter().map(|&m| members[m].periods).collect();
    running.sort_unstable();
    let past = |t: u32| running.len() - running.partition_point(|&p| p <= t);
    let (mut estimate, mut most, mut unsure) = (0.0, 0.0, 0);
    for &m in active {
        let member = &members[m];
        let per_period = policy
            .steps
            .grid(member.params().frequency)
            .map_or(0.0, |g| g.steps_per_period as f64);
        let after = (member.track.points.len() - member.at - 1) as f64;
        let (now, a) = outlook.extra(
            member.periods,
            member.next_check,
            budget,
            past(member.periods),
        );
        let (next, b) = outlook.fresh(first, budget, running.len());
        unsure += i64::from(a || (after > 0.0 && b));
        estimate += per_period * (now + after * next);
        most += per_period
            * (f64::from(budget.saturating_sub(member.periods)) + after * f64::from(budget));
    }
    let steps = |v: f64| {
        if v.is_finite() {
            v.max(0.0) as i64
        } else {
            i64::MAX / 4
        }
    };
    WorkLeft {
        estimate: steps(estimate),
        most: steps(most),
        unsure,
    }
}

/// Periods one call runs, at most, when its members want `wanted` periods
/// to their next checks: a call lasts as long as its longest member, and
/// the others wait in their lanes once at their checks, so members that
/// want more than the median (and [`MIN_CALL`]) go on in the next calls,
/// where the members decided meanwhile have made room for the rest. The
/// periods a member runs, its checks and its records are those of one long
/// call (a trajectory cut between calls is carried on exactly).
fn call_length(wanted: &[u32]) -> u32 {
    let mut sorted = wanted.to_vec();
    sorted.sort_unstable();
    sorted[sorted.len() / 2].max(MIN_CALL)
}

/// The fewest periods a call runs for its members that want more.
pub const MIN_CALL: u32 = 16;

/// One call: every active member runs towards its next check (or as far as
/// the call's memory and [`call_length`] allow). Members that compute their
/// exponent (and so integrate a shadow beside themselves) run as a stage of
/// their own, so the others do not integrate shadows for nothing; returns
/// each stage's result with the members of `active` (by position) it holds.
fn integrate(
    backend: &mut dyn Backend,
    members: &[Member],
    active: &[usize],
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<Vec<(EnsembleResult, Vec<usize>)>, BackendError> {
    let (with, without): (Vec<usize>, Vec<usize>) =
        (0..active.len()).partition(|&i| members[active[i]].lyap.is_some());
    let mut out = Vec::with_capacity(2);
    for group in [without, with] {
        if group.is_empty() {
            continue;
        }
        let chosen: Vec<usize> = group.iter().map(|&i| active[i]).collect();
        out.push((
            stage_of(backend, members, &chosen, policy, progress)?,
            group,
        ));
    }
    Ok(out)
}

/// One stage of `chosen` members, each towards its next check.
fn stage_of(
    backend: &mut dyn Backend,
    members: &[Member],
    chosen: &[usize],
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<EnsembleResult, BackendError> {
    let memory = (CALL_BYTES / (SLOT_BYTES * chosen.len())).max(1) as u32;
    let wanted: Vec<u32> = chosen
        .iter()
        .map(|&m| (members[m].next_check - members[m].periods).max(1))
        .collect();
    let cap = memory.min(call_length(&wanted));
    let lengths: Vec<u32> = wanted.iter().map(|&w| w.min(cap)).collect();
    let longest = *lengths.iter().max().expect("members to run");
    let lyapunov = chosen.iter().any(|&m| members[m].lyap.is_some());
    let stage = Stage {
        params: chosen.iter().map(|&m| *members[m].params()).collect(),
        initial: Initial::Given(chosen.iter().map(|&m| members[m].y).collect()),
        schedule: policy.steps.with_transient(0).schedule(longest),
        record: Record {
            max_abs: true,
            poincare: true,
            lyapunov,
        },
        lengths: Some(lengths),
        separation: lyapunov.then(|| chosen.iter().map(|&m| members[m].separation).collect()),
    };
    backend.run(&stage, progress)
}

/// Re-integrates period k of each `(member, k)` at half the step from the
/// window's point k periods before its last, and keeps the difference from
/// that last point as the member's integration error for k.
fn measure_errors(
    backend: &mut dyn Backend,
    members: &mut [Member],
    checks: &[(usize, usize)],
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<(), BackendError> {
    let longest = checks.iter().map(|c| c.1).max().unwrap_or(1) as u32;
    let start = |m: &Member, k: usize| m.window[m.window.len() - 1 - k];
    let stage = Stage {
        params: checks.iter().map(|&(m, _)| *members[m].params()).collect(),
        initial: Initial::Given(checks.iter().map(|&(m, k)| start(&members[m], k)).collect()),
        schedule: policy.steps.halved().with_transient(0).schedule(longest),
        record: Record {
            poincare: true,
            ..Record::default()
        },
        lengths: Some(checks.iter().map(|c| c.1 as u32).collect()),
        separation: None,
    };
    let r = backend.run(&stage, progress)?;
    for (i, &(m, k)) in checks.iter().enumerate() {
        let member = &mut members[m];
        let last = member.window[member.window.len() - 1];
        let error = match r.points(i).get(k - 1) {
            Some(fine) if r.status[i] == Status::Ok => group_error(fine, &last),
            _ => [f64::INFINITY; 2],
        };
        member.error = Some((k, error));
    }
    Ok(())
}

fn group_error(a: &State, b: &State) -> Groups {
    let mut g = [0.0f64; 2];
    for i in 0..2 * DOF {
        g[i / DOF] = g[i / DOF].max((a[i] - b[i]).abs());
    }
    g
}
