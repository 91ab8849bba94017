//! One member being settled: its track, where it is on it, its window of
//! Poincaré points, its exponent, and the tests that decide each point's
//! verdict ([`Verdict`]) and where its next point starts ([`Start`]).

use super::policy::{Exponents, Policy, ALIGN, CHECK_GROWTH, PREDICT_REL};
use crate::analysis::orbit::{enclosed_orbit, keeps_away, Enclosed};
use crate::analysis::rotation::{locking, Locking, LOCK_MAX_PERIOD, LOCK_WINDOW};
use crate::analysis::rounding::{from_exponent, Floor};
use crate::analysis::verdict::{
    aperiodic_class, block_returns, candidate_within, contraction, period_and_distance, Class,
    Groups, PeriodTest, Sign, MAX_PERIOD, RICHARDSON_FACTOR,
};
use crate::ensemble::{EnsembleResult, Status};
use crate::integrate::lyapunov::{Estimate, GrowthSeries, CONFIDENCE_SIGMAS};
use crate::model::{Params, State, DOF, STATE_LEN};
use std::collections::VecDeque;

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
    /// A periodic verdict's stated distance from its cycle per group
    /// (displacements, rates), as the period test estimated it; None for
    /// other classes and in records written before it was kept.
    pub distance: Option<Groups>,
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
pub(super) struct Member<'a> {
    pub(super) track: &'a Track,
    pub(super) at: usize,
    pub(super) y: State,
    pub(super) separation: State,
    pub(super) periods: u32,
    pub(super) next_check: u32,
    pub(super) window: VecDeque<State>,
    /// Points the window holds: the policy's, or [`LOCK_WINDOW`] once the
    /// member is a torus candidate (to search long periods and its rotation).
    pub(super) cap: usize,
    pub(super) maxes: VecDeque<[f64; DOF]>,
    pub(super) growth: GrowthSeries,
    /// Periods since the exponent started (None: not computed).
    pub(super) lyap: Option<u32>,
    /// The integration error measured for period k.
    pub(super) error: Option<(usize, Groups)>,
    /// A settled class waiting for its exponent's sign (its exponent
    /// restarted on the orbit when it settled).
    pub(super) settled: Option<Class>,
    /// The settled class's distance from its cycle.
    pub(super) distance: Option<Groups>,
    /// The exponent restarted where the returns reached an amplified
    /// rounding floor with no contraction shown, to bound it.
    pub(super) floor_exponent: bool,
    /// The period-1 orbit the section winds around, once a torus candidate
    /// asked for it at this point.
    pub(super) enclosed: Enclosure,
    pub(super) start: Start,
    pub(super) verdicts: Vec<Verdict>,
}

/// The period-1 orbit a torus candidate's section winds around, looked
/// for once per point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Enclosure {
    /// Not looked for yet at this point.
    Unasked,
    /// Looked for: none found inside the section.
    NoneFound,
    /// Found, with its stability.
    Found(Enclosed),
}

/// What a test asks for next.
pub(super) enum Next {
    Check(usize),
    RunTo(u32),
    Decide(Class),
}

impl<'a> Member<'a> {
    pub(super) fn new(track: &'a Track, policy: &Policy) -> Member<'a> {
        let mut m = Member {
            track,
            at: 0,
            y: track.initial,
            separation: [0.0; STATE_LEN],
            periods: 0,
            next_check: 0,
            window: VecDeque::new(),
            cap: policy.window as usize,
            maxes: VecDeque::new(),
            growth: GrowthSeries::default(),
            lyap: None,
            error: None,
            settled: None,
            distance: None,
            floor_exponent: false,
            enclosed: Enclosure::Unasked,
            start: Start::Initial,
            verdicts: Vec::with_capacity(track.points.len()),
        };
        m.start_point(policy);
        m
    }

    pub(super) fn done(&self) -> bool {
        self.at >= self.track.points.len()
    }

    pub(super) fn params(&self) -> &Params {
        &self.track.points[self.at]
    }

    pub(super) fn start_point(&mut self, policy: &Policy) {
        self.periods = 0;
        self.next_check = policy.steps.transient + policy.first;
        self.window.clear();
        self.cap = policy.window as usize;
        self.maxes.clear();
        self.growth = GrowthSeries::default();
        self.lyap = (policy.exponents == Exponents::Always).then_some(0);
        self.error = None;
        self.settled = None;
        self.distance = None;
        self.floor_exponent = false;
        self.enclosed = Enclosure::Unasked;
    }

    /// Takes in member `i` of a call's result.
    pub(super) fn absorb(&mut self, r: &EnsembleResult, i: usize, policy: &Policy) {
        let w = self.cap;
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

    /// Starts the exponent afresh from here (its separation's direction
    /// kept; the first [`ALIGN`] periods again not counted).
    fn restart_exponent(&mut self) {
        self.growth = GrowthSeries::default();
        self.lyap = Some(0);
    }

    pub(super) fn exponent(&self) -> Option<Estimate> {
        self.lyap?;
        (self.growth.intervals() > 0).then(|| self.growth.estimate(self.params().period()))
    }

    /// The test at a check time, on an engine whose returns have rounding floor `floor`.
    pub(super) fn test(&mut self, status: Status, policy: &Policy, floor: Floor) -> Next {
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
            // The exponent restarted on the settled orbit: a positive sign
            // contradicts its period (the trajectory is leaving a saddle
            // orbit, or the returns only looked periodic), so neither is
            // stated.
            match exponent.as_ref().map(Sign::of) {
                Some(Sign::Positive) => return Next::Decide(Class::Unsettled),
                Some(Sign::Negative | Sign::Zero) => return Next::Decide(class),
                _ if self.periods >= policy.max_periods => return Next::Decide(class),
                _ => return Next::RunTo(self.next_time(policy, None)),
            }
        }
        let longest = if self.cap > policy.window as usize {
            LOCK_MAX_PERIOD
        } else {
            MAX_PERIOD
        };
        let k = candidate_within(points, longest);
        if let Some(k) = k {
            match self.error {
                Some((ek, error)) if ek == k => {
                    let orbit = self.orbit_contraction(exponent.as_ref(), k);
                    let (test, distance) = period_and_distance(points, k, error, floor, orbit);
                    match test {
                        PeriodTest::Settled(d) => {
                            self.distance = distance;
                            return self.settle_on(Class::Periodic(d), policy);
                        }
                        PeriodTest::Ambiguous => return self.run_on(policy),
                        PeriodTest::Unbounded => {
                            // At the f32 floor with no contraction in sight:
                            // the orbit's exponent, measured from here, bounds it.
                            if !self.floor_exponent {
                                self.floor_exponent = true;
                                self.restart_exponent();
                            }
                            return self.run_on(policy);
                        }
                        PeriodTest::No => {}
                    }
                }
                _ => return Next::Check(k),
            }
        }
        // No period in sight: the exponent decides (it starts once the
        // window could have shown a period up to half the longest and shows
        // none, or is full).
        let full = points.len() == self.cap;
        if self.lyap.is_none() && (full || (k.is_none() && points.len() >= 3 * MAX_PERIOD / 2)) {
            self.lyap = Some(0);
        } else if full {
            let class = aperiodic_class(points, exponent.as_ref());
            let decided_negative = exponent.as_ref().map(Sign::of) == Some(Sign::Negative);
            // A closed curve around a stable orbit (or one within its error
            // of the unit circle) that does not keep away from it is a
            // slowly converging focus, not a torus.
            let slow_focus = class == Some(Class::QuasiPeriodic) && {
                if self.enclosed == Enclosure::Unasked {
                    self.enclosed = match enclosed_orbit(self.params(), &policy.steps, points) {
                        Some(e) => Enclosure::Found(e),
                        None => Enclosure::NoneFound,
                    };
                }
                matches!(&self.enclosed, Enclosure::Found(e) if !keeps_away(e, points))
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
                // A torus must exclude locking: its window grows to
                // LOCK_WINDOW, where periods up to LOCK_MAX_PERIOD are
                // searched and the rotation number must be irrational
                // within its error; until then it runs on.
                Some(Class::QuasiPeriodic) if self.cap < LOCK_WINDOW => {
                    self.cap = LOCK_WINDOW;
                    if self.periods >= policy.max_periods {
                        return Next::Decide(Class::Unsettled);
                    }
                    let more = (LOCK_WINDOW - points.len()) as u32;
                    return Next::RunTo((self.periods + more).min(policy.max_periods));
                }
                Some(Class::QuasiPeriodic) if !matches!(locking(points), Locking::Excluded(_)) => {}
                Some(class) => return Next::Decide(class),
                // Attracting (its exponent decided negative) with no period
                // up to MAX_PERIOD: a long cycle, searched for in the long window.
                None if decided_negative && self.cap < LOCK_WINDOW => self.cap = LOCK_WINDOW,
                None => {}
            }
        }
        if self.periods >= policy.max_periods {
            return Next::Decide(Class::Unsettled);
        }
        Next::RunTo(self.next_time(policy, k))
    }

    /// A period-k verdict once its points are kept: decided at once, or,
    /// where the policy decides exponents, after the orbit's own exponent
    /// (restarted here unless it already runs on the orbit) has its sign.
    fn settle_on(&mut self, class: Class, policy: &Policy) -> Next {
        let points = self.window.len();
        // A verdict keeps integrated points only: run on until the window
        // holds as many as it keeps.
        if points < policy.keep {
            let more = (policy.keep - points) as u32;
            return Next::RunTo(self.periods + more);
        }
        if !policy.decide_exponent {
            return Next::Decide(class);
        }
        // The exponent of a periodic verdict is the orbit's own: it starts
        // again here, where the member is on the orbit, so no transient is
        // averaged in.
        self.settled = Some(class);
        if !self.floor_exponent {
            self.restart_exponent();
        }
        Next::RunTo(self.next_time(policy, None))
    }

    /// Runs on to the next check, or ends unsettled where the budget is spent.
    fn run_on(&self, policy: &Policy) -> Next {
        if self.periods >= policy.max_periods {
            return Next::Decide(Class::Unsettled);
        }
        Next::RunTo(self.next_time(policy, None))
    }

    /// The k-map's contraction from the exponent restarted at the rounding
    /// floor, where its upper bound at [`CONFIDENCE_SIGMAS`] standard errors
    /// is negative (a bound needs no decided sign: the orbit's exponent
    /// only has to be shown below zero by this much).
    fn orbit_contraction(&self, exponent: Option<&Estimate>, k: usize) -> Option<f64> {
        let e = exponent.filter(|e| self.floor_exponent && e.se.is_finite())?;
        from_exponent(
            e.value + CONFIDENCE_SIGMAS * e.se,
            k,
            self.params().period(),
        )
    }

    /// The next check: for a converging candidate, when its returns are
    /// predicted to meet the error; else after [`CHECK_GROWTH`] times the
    /// periods run (at least `first` more), so no verdict comes more than
    /// that factor later than its evidence allowed.
    pub(super) fn next_time(&self, policy: &Policy, k: Option<usize>) -> u32 {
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
    pub(super) fn predicted(&self, k: usize, error: Groups) -> Option<u32> {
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
    pub(super) fn prediction(&self, policy: &Policy) -> Option<State> {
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

    /// Records the verdict at this point and moves to the next. A periodic
    /// verdict keeps an exponent only where it was measured on the orbit
    /// (restarted when it settled): one running since an aperiodic stretch
    /// before it would state that stretch's exponent beside the period.
    pub(super) fn decide(&mut self, class: Class, policy: &Policy) {
        self.window.make_contiguous();
        let exponent = match class {
            Class::Periodic(_) if self.settled.is_none() => None,
            _ => self.exponent(),
        };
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
            distance: match class {
                Class::Periodic(_) => self.distance,
                _ => None,
            },
        });
        self.begin_next(policy);
    }

    /// Moves to the point after the last verdict, from where that verdict
    /// leaves the member.
    pub(super) fn begin_next(&mut self, policy: &Policy) {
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
    pub(super) fn restore(&mut self, done: Vec<Verdict>, policy: &Policy) {
        if done.is_empty() {
            return;
        }
        self.verdicts = done;
        self.verdicts.truncate(self.track.points.len());
        self.begin_next(policy);
    }
}
