//! The stated tests behind every class fullcar reports (docs/VERDICTS.md
//! explains them): period-k from Poincaré returns against the integration
//! error, chaos and tori from the exponent's sign at a stated confidence, a
//! torus also by the uniform recurrence of its section. Pure functions of a
//! member's evidence; [`super::settle`] gathers the evidence.
//!
//! **Invariant.** Every class fullcar reports comes from a test here, on
//! evidence the settling gathered: no analysis classifies by a fixed
//! transient or a tolerance of its own, and "unsettled" is its own class.

use super::rounding::{descent, floor_distance};
pub use super::rounding::{Floor, FLOOR_F32, FLOOR_F64};
use crate::ensemble::Status;
use crate::integrate::lyapunov::{Estimate, CONFIDENCE_SIGMAS};
use crate::model::{State, DOF};
use std::fmt;

/// Longest period the period test looks for (forcing periods).
pub const MAX_PERIOD: usize = 32;
/// A period is a candidate once its returns are below this fraction of the
/// orbit's size; only then is the integration error measured for it.
pub const CANDIDATE_REL: f64 = 1e-3;
/// A candidate whose returns exceed the smallest return of any period by more
/// than this factor is passed over for that smaller-return period.
pub const CANDIDATE_SLACK: f64 = 4.0;
/// The integration error of k periods is this many times the difference
/// between them integrated at dt and at dt/2 (Richardson: 2^p/(2^p − 1) ≤ 2
/// for any order p ≥ 1; measured orders here are 1.5–4.6, the dampers' switch
/// and the tire's |d|^1.25 spoil RK4's fourth order).
pub const RICHARDSON_FACTOR: f64 = 2.0;
/// Exponents smaller than this (1/s) are zero at fullcar's resolution: an
/// e-folding in 50 s or more.
pub const EXPONENT_RESOLUTION: f64 = 0.02;
/// A torus section comes back within this fraction of its span, in every
/// displacement and uniformly along the window, after some q ≤ window/4
/// periods (a chaotic section does not: measured 0.3–0.6 at 3.4 Hz, tori 0.01–0.03).
pub const RECURRENCE_REL: f64 = 0.1;
/// Returns that shrink by more than this factor from the window's first half
/// to its second mean the member is still converging, not on a torus (and
/// returns that grow by more than its inverse, that it is escaping an
/// unstable orbit); tori at 3.4 Hz measure 0.94–1.03.
pub const CONTRACTION: f64 = 0.8;
/// A section that comes back closer than this fraction of its span is a
/// cycle longer than [`MAX_PERIOD`], not a torus.
pub const RECURRENCE_MIN: f64 = 1e-4;

/// What a member is, as far as its evidence decides.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// Settled onto a cycle of this many periods.
    Periodic(usize),
    /// Settled onto a torus: aperiodic, with its exponent's sign zero.
    QuasiPeriodic,
    /// Chaotic: aperiodic, with a positive exponent, for long enough to see through transient chaos.
    Chaotic,
    /// Not decided within the period budget (still converging, or the
    /// exponent's sign not resolved).
    Unsettled,
    /// The member failed.
    Failed(Status),
}

impl fmt::Display for Class {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Class::Periodic(k) => write!(f, "period-{k}"),
            Class::QuasiPeriodic => f.write_str("quasi-periodic"),
            Class::Chaotic => f.write_str("chaotic"),
            Class::Unsettled => f.write_str("unsettled"),
            Class::Failed(s) => f.write_str(s.name()),
        }
    }
}

impl Class {
    /// The period of a periodic class.
    pub fn period(self) -> Option<usize> {
        match self {
            Class::Periodic(k) => Some(k),
            _ => None,
        }
    }

    /// Whether the class is periodic.
    pub fn is_periodic(self) -> bool {
        self.period().is_some()
    }

    /// Quasi-periodic or chaotic.
    pub fn is_aperiodic(self) -> bool {
        matches!(self, Class::QuasiPeriodic | Class::Chaotic)
    }

    /// The class names a CSV or summary may hold, for documentation and parsing.
    pub fn parse(text: &str) -> Option<Class> {
        Some(match text {
            "quasi-periodic" => Class::QuasiPeriodic,
            "chaotic" => Class::Chaotic,
            "unsettled" => Class::Unsettled,
            "non-finite" => Class::Failed(Status::NonFinite),
            "runaway" => Class::Failed(Status::Runaway),
            _ => Class::Periodic(
                text.strip_prefix("period-")?
                    .parse()
                    .ok()
                    .filter(|k| *k >= 1)?,
            ),
        })
    }
}

/// Largest |Δ| of the displacements and of the rates: the two groups are
/// compared separately because their units differ.
pub type Groups = [f64; 2];

fn group_max(a: &State, b: &State) -> Groups {
    let mut g = [0.0f64; 2];
    for i in 0..2 * DOF {
        let d = (a[i] - b[i]).abs();
        let slot = &mut g[i / DOF];
        // NaN never passes a test: it is carried, not dropped (f64::max drops it).
        *slot = if d.is_nan() || slot.is_nan() {
            f64::NAN
        } else {
            slot.max(d)
        };
    }
    g
}

/// The largest k-period return over the last `pairs` returns of `points`.
fn returns_over(points: &[State], k: usize, pairs: usize) -> Groups {
    let n = points.len();
    let first = n - k - pairs;
    let mut g = [0.0f64; 2];
    for j in first..n - k {
        let r = group_max(&points[j], &points[j + k]);
        for (a, b) in g.iter_mut().zip(r) {
            *a = if b.is_nan() || a.is_nan() {
                f64::NAN
            } else {
                a.max(b)
            };
        }
    }
    g
}

/// The k-period return of the window's end: over its last 2k returns (so
/// every point of the last orbit is seen to repeat twice).
pub fn returns(points: &[State], k: usize) -> Option<Groups> {
    (points.len() >= 3 * k).then(|| returns_over(points, k, 2 * k))
}

/// Returns per block when judging period k: at least two orbits' worth, and
/// at least four periods, so an oscillating approach (complex multipliers)
/// is not mistaken for steady returns within one block.
pub fn block_len(k: usize) -> usize {
    (2 * k).max(4)
}

/// The largest k-period return of block `b` back from the window's end (0:
/// the last `block_len(k)` returns), or None where the window is too short.
pub fn block_returns(points: &[State], k: usize, b: usize) -> Option<Groups> {
    let len = block_len(k);
    let n = points.len();
    (n >= k + (b + 1) * len).then(|| returns_over(&points[..n - b * len], k, len))
}

/// The k-map's contraction per application from the ratio of the last
/// block's returns to those `b` blocks earlier.
pub fn k_map_rate(ratio: f64, k: usize, b: usize) -> f64 {
    ratio.powf(k as f64 / (b * block_len(k)) as f64)
}

/// Blocks compared with the last when estimating the contraction.
const EARLIER_BLOCKS: usize = 3;

/// How much the k-map contracts per k periods, judged conservatively from
/// the last block of returns against each of up to three earlier ones: the
/// slowest rate any pair shows, and 1 where an earlier block's returns are
/// no larger than the last's (steady or oscillating returns prove no
/// contraction). None where fewer than two blocks fit in the window.
pub fn contraction(points: &[State], k: usize) -> Option<f64> {
    let last = block_returns(points, k, 0)?;
    let mut rho: Option<f64> = None;
    for b in 1..=EARLIER_BLOCKS {
        let Some(earlier) = block_returns(points, k, b) else {
            break;
        };
        let mut ratio = 0.0f64;
        for (l, e) in last.iter().zip(earlier) {
            if *l > 0.0 {
                ratio = ratio.max(if e > 0.0 { l / e } else { f64::INFINITY });
            }
        }
        let r = if ratio >= 1.0 || ratio.is_nan() {
            1.0
        } else {
            k_map_rate(ratio, k, b)
        };
        rho = Some(rho.map_or(r, |x: f64| x.max(r)));
    }
    rho
}

/// The orbit's size: the largest |q| over the window's displacements.
fn size(points: &[State]) -> f64 {
    group_size(points)[0]
}

/// The largest |entry| of each group over the window.
fn group_size(points: &[State]) -> Groups {
    let mut g = [0.0f64; 2];
    for p in points {
        for (i, v) in p.iter().enumerate() {
            g[i / DOF] = g[i / DOF].max(v.abs());
        }
    }
    g
}

/// The period worth measuring the integration error for: the smallest k whose
/// displacement returns are below [`CANDIDATE_REL`] of the orbit's size and
/// within [`CANDIDATE_SLACK`] of the best k's.
pub fn candidate(points: &[State]) -> Option<usize> {
    candidate_within(points, MAX_PERIOD)
}

/// [`candidate`] among periods up to `longest` (a torus candidate's long
/// window searches further, see [`crate::analysis::rotation`]).
pub fn candidate_within(points: &[State], longest: usize) -> Option<usize> {
    let longest = longest.min(points.len() / 3);
    let r: Vec<(usize, f64)> = (1..=longest)
        .filter_map(|k| returns(points, k).map(|g| (k, g[0])))
        .collect();
    let best = r.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    let limit = CANDIDATE_REL * size(points);
    r.into_iter()
        .find(|&(_, x)| x <= limit && x <= CANDIDATE_SLACK * best)
        .map(|x| x.0)
}

/// The member's estimated distance to its k-cycle in each group, where it
/// settles: its last block of k-returns r over (1 − ρ) within
/// [`RICHARDSON_FACTOR`] times `error`; or, where the returns have reached
/// the engine's rounding floor and stopped shrinking, the distance
/// [`floor_distance`] states there, with ρ the slowest of the window's
/// descent and `orbit` (the k-map's contraction from the orbit's exponent).
pub fn settled_distance(
    points: &[State],
    k: usize,
    error: Groups,
    floor: Floor,
    orbit: Option<f64>,
) -> Distance {
    let Some(rho) = contraction(points, k) else {
        return Distance::Not;
    };
    let Some(last) = block_returns(points, k, 0) else {
        return Distance::Not;
    };
    let sizes = group_size(points);
    let within = |g: usize| last[g] <= RICHARDSON_FACTOR * error[g] * (1.0 - rho);
    if (0..2).all(within) {
        return Distance::Settled(last.map(|r| r / (1.0 - rho)));
    }
    let at_floor = |g: usize| last[g] <= floor.rel * sizes[g];
    if !(0..2).all(|g| within(g) || at_floor(g)) {
        return Distance::Not;
    }
    // Returns still shrinking at an amplified floor bring the member
    // closer: it runs on until they stop.
    if floor.amplified && rho < 1.0 {
        return Distance::Not;
    }
    let shown = match (descent(points, k), orbit) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    };
    let Some(at) = floor_distance(floor, last, shown) else {
        return Distance::Unbounded;
    };
    let mut d = [0.0; 2];
    for g in 0..2 {
        d[g] = if at_floor(g) {
            at[g]
        } else {
            last[g] / (1.0 - rho)
        };
    }
    Distance::Settled(d)
}

/// How far a member is from its k-cycle, as far as its window shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distance {
    /// Settled, this far from the cycle in each group.
    Settled(Groups),
    /// At an amplified rounding floor with no contraction shown: the
    /// orbit's exponent must bound ρ before a distance can be stated.
    Unbounded,
    /// Not settled.
    Not,
}

/// What the period test says of a candidate k.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeriodTest {
    /// The member has settled onto a cycle of this (smallest) period.
    Settled(usize),
    /// Settled onto a k-cycle, but a shorter period's split lies between the
    /// integration error and [`SPLIT_MARGIN`] times it: a cycle just past a
    /// period doubling cannot yet be told from a slowly decaying flip of
    /// the shorter one.
    Ambiguous,
    /// At an amplified rounding floor with no contraction shown
    /// ([`Distance::Unbounded`]).
    Unbounded,
    /// Not settled onto the k-cycle.
    No,
}

/// A k-cycle's split after a shorter period d must exceed this many times
/// the tolerance, and stay steady — its d-returns now and [`SPLIT_SPAN`]
/// periods earlier within [`SPLIT_DRIFT`] of each other — to count as a
/// real split (see [`PeriodTest::Ambiguous`]): next to a period doubling a
/// slowly decaying flip looks steady over a few periods (at 4.94 Hz the
/// period-1 returns held at 1.1e-5 m over 16 periods, and the frequency
/// settled to period 1 after 365), but not over 64.
pub const SPLIT_MARGIN: f64 = 10.0;
/// Periods between the two windows compared (see [`SPLIT_MARGIN`]).
pub const SPLIT_SPAN: usize = 64;
/// Relative change allowed between them (see [`SPLIT_MARGIN`]).
pub const SPLIT_DRIFT: f64 = 0.1;

/// Whether the d-returns of a k-cycle's window end match those
/// [`SPLIT_SPAN`] periods earlier within [`SPLIT_DRIFT`] (None: the window
/// is too short). Each side takes the largest d-return over whole cycles
/// (at least [`block_len`]`(d)` returns, a multiple of k): a block shorter
/// than the cycle sees other points of it at each end, and its largest
/// return changes with the phase although nothing drifts (a period-24
/// cycle's 1-returns over blocks of 4 differ by the cycle's shape).
fn split_steady(points: &[State], d: usize, k: usize) -> Option<bool> {
    let len = block_len(d).div_ceil(k) * k;
    let n = points.len();
    let far = SPLIT_SPAN.div_ceil(len) * len;
    if n < d + far + len {
        return None;
    }
    let now = returns_over(points, d, len);
    let then = returns_over(&points[..n - far], d, len);
    Some((0..2).all(|g| {
        if then[g] == 0.0 {
            return now[g] == 0.0;
        }
        let ratio = now[g] / then[g];
        (1.0 / (1.0 + SPLIT_DRIFT)..=1.0 + SPLIT_DRIFT).contains(&ratio)
    }))
}

/// Period-k holds when the member's distance to its k-cycle, estimated as
/// its k-period return r over (1 − ρ) with ρ the k-map's contraction
/// ([`contraction`]), is within [`RICHARDSON_FACTOR`] times `error` (the
/// difference of k periods integrated at dt and dt/2 from the same state),
/// in both groups, or r is at the rounding floor and stopped shrinking
/// there (its distance then as [`settled_distance`] states it; `orbit` is
/// the k-map's contraction from the orbit's exponent, where measured): the
/// member is then closer
/// to its cycle than the integration is to the true one, so a longer
/// transient would change its points by less than they are known. The
/// contraction matters next to a bifurcation, where returns shrink slowly
/// although the member is still far from its cycle. The period reported is
/// the cycle's smallest: the least divisor d of k whose cycle points may
/// coincide within the same error (the member's d-returns exceed the
/// cycle's own d-split by at most twice its distance; a cycle whose points
/// differ by less than the integration error has the shorter period, as far
/// as the integration can tell); and every shorter period must be split by
/// [`SPLIT_MARGIN`] times that, else the test is [`PeriodTest::Ambiguous`].
pub fn period_test(
    points: &[State],
    k: usize,
    error: Groups,
    floor: Floor,
    orbit: Option<f64>,
) -> PeriodTest {
    period_and_distance(points, k, error, floor, orbit).0
}

/// [`period_test`], with the member's distance from its k-cycle where
/// [`settled_distance`] states one.
pub fn period_and_distance(
    points: &[State],
    k: usize,
    error: Groups,
    floor: Floor,
    orbit: Option<f64>,
) -> (PeriodTest, Option<Groups>) {
    let distance = match settled_distance(points, k, error, floor, orbit) {
        Distance::Settled(d) => d,
        Distance::Unbounded => return (PeriodTest::Unbounded, None),
        Distance::Not => return (PeriodTest::No, None),
    };
    (
        split_test(points, k, error, floor, distance),
        Some(distance),
    )
}

/// The smallest period of a k-cycle the member is `distance` from (see
/// [`period_test`]).
fn split_test(
    points: &[State],
    k: usize,
    error: Groups,
    floor: Floor,
    distance: Groups,
) -> PeriodTest {
    let sizes = group_size(points);
    // The largest ratio of a d-split to its tolerance, over the groups.
    let split = |d: usize| {
        block_returns(points, d, 0).map_or(f64::INFINITY, |r| {
            (0..2).fold(0.0f64, |a, g| {
                let tol = RICHARDSON_FACTOR * (error[g] + distance[g]) + floor.rel * sizes[g];
                a.max(if tol > 0.0 { r[g] / tol } else { f64::INFINITY })
            })
        })
    };
    let divisors: Vec<usize> = (1..k).filter(|d| k.is_multiple_of(*d)).collect();
    if let Some(&d) = divisors.iter().find(|&&d| split(d) <= 1.0) {
        return PeriodTest::Settled(d);
    }
    let real = |d: usize| split(d) >= SPLIT_MARGIN && split_steady(points, d, k) == Some(true);
    if !divisors.iter().all(|&d| real(d)) {
        return PeriodTest::Ambiguous;
    }
    PeriodTest::Settled(k)
}

/// The settled period of a candidate k, if [`period_test`] settles it.
pub fn settled_period(points: &[State], k: usize, error: Groups, floor: Floor) -> Option<usize> {
    match period_test(points, k, error, floor, None) {
        PeriodTest::Settled(d) => Some(d),
        _ => None,
    }
}

/// How a window's displacements come back: the best return time q ≤ n/4 and
/// its largest return over the whole window relative to each displacement's
/// span; and how that return changes from the window's first half to its second.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recurrence {
    /// The best return time (periods).
    pub q: usize,
    /// Its largest return relative to each displacement's span.
    pub ratio: f64,
    /// That return in the window's second half over its first.
    pub contraction: f64,
}

/// The uniform recurrence of a window (None for fewer than 8 points).
pub fn recurrence(points: &[State]) -> Option<Recurrence> {
    let n = points.len();
    if n < 8 {
        return None;
    }
    let mut span = [0.0f64; DOF];
    for (i, s) in span.iter_mut().enumerate() {
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
                (a.0.min(p[i]), a.1.max(p[i]))
            });
        *s = (hi - lo).max(f64::MIN_POSITIVE);
    }
    let rel =
        |a: &State, b: &State| (0..DOF).fold(0.0f64, |m, i| m.max((a[i] - b[i]).abs() / span[i]));
    let worst = |q: usize, js: std::ops::Range<usize>| {
        js.map(|j| rel(&points[j], &points[j + q]))
            .fold(0.0f64, f64::max)
    };
    let (q, ratio) = (1..=n / 4)
        .map(|q| (q, worst(q, 0..n - q)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    let half = (n - q) / 2;
    let (early, late) = (worst(q, 0..half), worst(q, half..n - q));
    Some(Recurrence {
        q,
        ratio,
        contraction: if early > 0.0 { late / early } else { 1.0 },
    })
}

/// The sign of an exponent, where its evidence decides it. The confidence
/// interval is the value ± [`CONFIDENCE_SIGMAS`] standard errors; a positive
/// or negative sign must hold in the run's second half too, on its own error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sign {
    /// The interval lies above zero and the value above [`EXPONENT_RESOLUTION`].
    Positive,
    /// The interval holds zero and is narrower than ±[`EXPONENT_RESOLUTION`].
    Zero,
    /// The interval lies below zero and the value below −[`EXPONENT_RESOLUTION`].
    Negative,
    /// Not converged (the halves disagree), too short for an error, or none
    /// of the above (e.g. a slow instability, 0 < λ < the resolution).
    Undecided,
}

impl Sign {
    /// The sign an estimate decides at [`CONFIDENCE_SIGMAS`] standard errors (undecided where it is not resolved).
    pub fn of(e: &Estimate) -> Sign {
        let z = CONFIDENCE_SIGMAS * e.se;
        let zr = CONFIDENCE_SIGMAS * e.recent_se;
        if !(e.value.is_finite() && e.se.is_finite() && e.converged()) {
            Sign::Undecided
        } else if e.value > EXPONENT_RESOLUTION && e.value - z > 0.0 && e.recent - zr > 0.0 {
            Sign::Positive
        } else if e.value < -EXPONENT_RESOLUTION && e.value + z < 0.0 && e.recent + zr < 0.0 {
            Sign::Negative
        } else if e.value.abs() <= z && z <= EXPONENT_RESOLUTION {
            Sign::Zero
        } else {
            Sign::Undecided
        }
    }

    /// The name written in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Sign::Positive => "positive",
            Sign::Zero => "zero",
            Sign::Negative => "negative",
            Sign::Undecided => "undecided",
        }
    }
}

/// A torus's exponent must lie below this (1/s) with confidence: a thin
/// chaotic set can recur almost uniformly (D_N 0.66 at 3.4 Hz: 0.07 ± 0.03
/// 1/s after 1000 periods), and must not pass for a torus on a wide error.
pub const TORUS_EXPONENT_CEILING: f64 = 0.05;

/// An exponent whose error is known and whose halves agree, with zero
/// inside its confidence interval (a torus's exponent is zero, and its
/// finite-time estimate shrinks with its error) and the interval below
/// [`TORUS_EXPONENT_CEILING`].
pub fn consistent_with_zero(e: &Estimate) -> bool {
    let z = CONFIDENCE_SIGMAS * e.se;
    e.se.is_finite() && e.converged() && e.value.abs() <= z && e.value + z <= TORUS_EXPONENT_CEILING
}

/// The class of a member that has no settled period: chaotic when its
/// exponent is positive; quasi-periodic when its section is a closed curve —
/// it recurs uniformly within [`RECURRENCE_REL`] of its span (but not within
/// [`RECURRENCE_MIN`]: that is a long cycle), neither contracting nor
/// growing — and its exponent is consistent with zero; None while the
/// evidence does not decide.
pub fn aperiodic_class(points: &[State], exponent: Option<&Estimate>) -> Option<Class> {
    let e = exponent?;
    if Sign::of(e) == Sign::Positive {
        return Some(Class::Chaotic);
    }
    let r = recurrence(points)?;
    let steady = (CONTRACTION..=1.0 / CONTRACTION).contains(&r.contraction);
    let curve = (RECURRENCE_MIN..=RECURRENCE_REL).contains(&r.ratio) && steady;
    (curve && consistent_with_zero(e)).then_some(Class::QuasiPeriodic)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(z: f64, v: f64) -> State {
        let mut s = [0.0; 14];
        s[0] = z;
        s[7] = v;
        s
    }

    #[test]
    fn the_smallest_period_whose_returns_pass_is_reported() {
        let two: Vec<State> = (0..16)
            .map(|j| {
                if j % 2 == 0 {
                    pt(0.1, 1.0)
                } else {
                    pt(0.2, -1.0)
                }
            })
            .collect();
        assert_eq!(candidate(&two), Some(2));
        assert_eq!(
            settled_period(&two, 2, [1e-9, 1e-9], FLOOR_F64),
            None,
            "split not yet seen steady"
        );
        let long: Vec<State> = (0..80).map(|j| two[j % 2]).collect();
        assert_eq!(settled_period(&long, 2, [1e-9, 1e-9], FLOOR_F64), Some(2));
        assert_eq!(settled_period(&long, 1, [1e-9, 1e-9], FLOOR_F64), None);
        assert_eq!(settled_period(&long, 4, [1e-9, 1e-9], FLOOR_F64), Some(2));
    }

    #[test]
    fn the_distance_to_the_cycle_not_the_return_must_be_within_the_error() {
        // a converging orbit whose returns shrink by 0.9 a period: its
        // distance to the cycle is ten times its return
        let conv: Vec<State> = (0..40)
            .map(|j| pt(0.1 + 1e-4 * 0.9f64.powi(j), 0.0))
            .collect();
        assert_eq!(candidate(&conv), Some(1));
        let r = block_returns(&conv, 1, 0).unwrap()[0];
        assert_eq!(settled_period(&conv, 1, [r, 1.0], FLOOR_F64), None);
        assert_eq!(settled_period(&conv, 1, [r * 6.0, 1.0], FLOOR_F64), Some(1));
        // a rate that does not repeat keeps it unsettled
        let mut bad = conv.clone();
        bad[39][7] = 1.0;
        assert_eq!(settled_period(&bad, 1, [r * 6.0, 1e-6], FLOOR_F64), None);
    }

    #[test]
    fn a_split_near_the_error_or_drifting_is_ambiguous_not_period_two() {
        // a period-2 orbit of split 2s: with a tolerance of s/5 the split is
        // ten times it and steady, so period 2 stands
        let s = 1e-4;
        let two = |j: usize| pt(0.1 + s * if j.is_multiple_of(2) { 1.0 } else { -1.0 }, 0.0);
        let steady: Vec<State> = (0..90).map(two).collect();
        let tol = s / 10.0;
        // the tolerance is 2·(error + distance); the distance here is ~0
        assert_eq!(
            period_test(&steady, 2, [tol / 2.0, 1.0], FLOOR_F64, None),
            PeriodTest::Settled(2)
        );
        // the same split against a tolerance of 0.4 s: five times it
        assert_eq!(
            period_test(&steady, 2, [0.2 * s, 1.0], FLOOR_F64, None),
            PeriodTest::Ambiguous
        );
        // a split that shrinks by 30 % over 64 periods is not steady; the
        // test needs the window to reach that far back
        assert_eq!(split_steady(&steady, 1, 2), Some(true));
        let drifting: Vec<State> = (0..90)
            .map(|j| {
                pt(
                    0.1 + s * 0.9945f64.powi(j) * if j % 2 == 0 { 1.0 } else { -1.0 },
                    0.0,
                )
            })
            .collect();
        assert_eq!(split_steady(&drifting, 1, 2), Some(false));
        assert_eq!(split_steady(&drifting[..40], 1, 2), None);
    }

    #[test]
    fn a_long_cycle_whose_splits_vary_around_it_is_settled() {
        // a period-24 cycle on a closed curve (rotation 5/24): its 1-returns
        // over four points change with the place on the curve, not in time
        let at = |j: usize| {
            let a = std::f64::consts::TAU * (5 * j % 24) as f64 / 24.0;
            let mut s = pt(
                0.1 + 0.01 * a.cos() + 0.006 * (3.0 * a).cos(),
                0.2 + 0.05 * a.sin(),
            );
            s[1] = 0.02 * (2.0 * a).sin();
            s
        };
        let cycle: Vec<State> = (0..128).map(at).collect();
        assert_eq!(candidate(&cycle), Some(24));
        assert_eq!(
            period_test(&cycle, 24, [1e-6, 1e-6], FLOOR_F64, None),
            PeriodTest::Settled(24)
        );
    }

    #[test]
    fn a_decaying_flip_mode_is_not_a_period_two_orbit() {
        // period 1 approached with multiplier −0.98: period-2 returns are
        // tiny, but they shrink slowly, so the member is far from any cycle
        let flip: Vec<State> = (0..60)
            .map(|j| pt(0.1 + 1e-3 * (-0.98f64).powi(j), 0.0))
            .collect();
        let r2 = returns(&flip, 2).unwrap()[0];
        assert!(r2 < 1e-3 * 0.05);
        assert_eq!(settled_period(&flip, 2, [r2, 1.0], FLOOR_F64), None);
    }

    #[test]
    fn returns_at_the_rounding_floor_settle() {
        let flat: Vec<State> = (0..16)
            .map(|j| pt(0.1 + 1e-14 * (j % 3) as f64, 0.0))
            .collect();
        assert_eq!(settled_period(&flat, 1, [0.0, 0.0], FLOOR_F64), Some(1));
    }

    #[test]
    fn an_oscillating_approach_proves_no_contraction() {
        // returns that swing with a three-period rhythm and do not shrink
        let swing: Vec<State> = (0..40)
            .map(|j| pt(0.1 + 1e-6 * [1.0, -0.2, 0.5][j % 3], 0.0))
            .collect();
        assert_eq!(contraction(&swing, 1), Some(1.0));
        assert_eq!(settled_period(&swing, 1, [1.0, 1.0], FLOOR_F64), None);
    }

    #[test]
    fn nan_never_settles() {
        let mut p: Vec<State> = (0..10).map(|_| pt(0.1, 0.0)).collect();
        p[9][3] = f64::NAN;
        assert_eq!(settled_period(&p, 1, [1.0, 1.0], FLOOR_F64), None);
    }

    #[test]
    fn a_circle_rotation_recurs_uniformly_and_noise_does_not() {
        let rho = 0.5 * (5f64.sqrt() - 1.0) / 7.0;
        let circle: Vec<State> = (0..256)
            .map(|j| {
                let a = std::f64::consts::TAU * rho * j as f64;
                let mut s = [0.0; 14];
                (s[0], s[1]) = (a.cos(), a.sin());
                s
            })
            .collect();
        let r = recurrence(&circle).unwrap();
        assert!(r.ratio < 0.05 && r.contraction > 0.8, "{r:?}");
        let mut x = 0.3f64;
        let noise: Vec<State> = (0..256)
            .map(|_| {
                x = 3.99 * x * (1.0 - x);
                let mut s = [0.0; 14];
                (s[0], s[1]) = (x, (x * 7.0).fract());
                s
            })
            .collect();
        assert!(recurrence(&noise).unwrap().ratio > 0.3);
    }

    #[test]
    fn signs_need_convergence_an_error_and_the_resolution() {
        let e = |value: f64, se: f64, drift: f64| Estimate {
            value,
            se,
            intervals: 1000,
            drift,
            drift_se: se * 1.4,
            recent: value + drift / 2.0,
            recent_se: se * 1.4,
        };
        assert_eq!(Sign::of(&e(0.2, 0.02, 0.0)), Sign::Positive);
        assert_eq!(Sign::of(&e(0.2, 0.02, 0.2)), Sign::Undecided);
        assert_eq!(Sign::of(&e(0.2, f64::INFINITY, 0.0)), Sign::Undecided);
        assert_eq!(Sign::of(&e(0.015, 0.001, 0.0)), Sign::Undecided);
        assert_eq!(Sign::of(&e(0.004, 0.005, 0.0)), Sign::Zero);
        assert_eq!(Sign::of(&e(0.0, 0.01, 0.0)), Sign::Undecided);
        assert_eq!(Sign::of(&e(-0.3, 0.01, 0.0)), Sign::Negative);
        // chaos that is dying out: the second half alone is not positive
        let dying = Estimate {
            recent: 0.02,
            recent_se: 0.02,
            ..e(0.2, 0.02, 0.0)
        };
        assert_eq!(Sign::of(&dying), Sign::Undecided);
        assert_eq!(Sign::of(&e(0.03, 0.012, 0.0)), Sign::Undecided);
    }

    #[test]
    fn class_names_round_trip() {
        for c in [
            Class::Periodic(3),
            Class::QuasiPeriodic,
            Class::Chaotic,
            Class::Unsettled,
            Class::Failed(Status::Runaway),
            Class::Failed(Status::NonFinite),
        ] {
            assert_eq!(Class::parse(&c.to_string()), Some(c));
        }
    }
}
