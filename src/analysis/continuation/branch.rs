//! What to continue, and what a branch holds: its points with their
//! multipliers and stability, its located bifurcations, how it ended.

use crate::analysis::orbit::Stability;
use crate::ensemble::Status;
use crate::model::{Params, State};
use nalgebra::Complex;

/// Relative step of the central difference ∂P/∂λ.
pub const PARAM_STEP: f64 = 1e-6;
/// A located bifurcation's parameter is known to this relative width.
pub const LOCATE_REL: f64 = 1e-6;
/// An orbit of even period k is a genuine period-k orbit (not the
/// period-k/2 orbit traced twice) while P^{k/2}(y) − y exceeds this times
/// the orbit's size; the same bound tells a cycle found next to a doubling
/// from the orbit it doubles.
pub const DISTINCT_REL: f64 = 1e-6;
/// Corrector iterations per step.
pub const MAX_CORRECTOR: u32 = 12;
/// A multiplier counts as real when its imaginary part is below this
/// (relative to its modulus): the eigenvalue solver's rounding.
pub const REAL_TOL: f64 = 1e-9;

/// What to continue.
#[derive(Debug, Clone)]
pub struct ContinuationRequest {
    /// The vehicle at the start; `key` varies from it.
    pub base: Params,
    /// The parameter continued.
    pub key: &'static str,
    /// The branch is followed while the parameter lies in this range.
    pub range: (f64, f64),
    /// Which way along the parameter the branch is first followed from
    /// the base value.
    pub heading: Heading,
    /// A state on (or near) the orbit at `base`, phase zero.
    pub start: State,
    /// The orbit's period in forcing periods.
    pub period: u32,
    /// The step grid's rule.
    pub dt_max: f64,
    /// Fewest steps per period.
    pub min_steps: u32,
    /// First arclength step, and its bounds.
    pub ds: (f64, f64, f64),
    /// Most points on the branch.
    pub max_points: usize,
}

/// Which way a branch is first followed in its parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Heading {
    /// Towards larger values.
    Up,
    /// Towards smaller values.
    Down,
}

impl Heading {
    /// +1 up, −1 down.
    pub fn sign(self) -> f64 {
        match self {
            Heading::Up => 1.0,
            Heading::Down => -1.0,
        }
    }

    /// From `from` towards `to`.
    pub fn towards(from: f64, to: f64) -> Heading {
        if to < from {
            Heading::Down
        } else {
            Heading::Up
        }
    }
}

/// One point of a branch.
#[derive(Debug, Clone)]
pub struct BranchPoint {
    /// The parameter's value.
    pub value: f64,
    /// The orbit's state at phase zero.
    pub state: State,
    /// The multipliers, largest modulus first.
    pub multipliers: Vec<Complex<f64>>,
    /// Stable, unstable or undecided by the orbit's stated test (a modulus
    /// within its dt/2-grid error of 1 is undecided).
    pub stability: Stability,
    /// max |q| per degree of freedom over the orbit's k periods.
    pub max_abs: [f64; 7],
}

/// The kinds of bifurcation a branch can cross.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A real multiplier through +1.
    Fold,
    /// A real multiplier through −1.
    PeriodDoubling,
    /// A complex pair through the unit circle.
    NeimarkSacker,
}

impl Kind {
    /// `fold`, `period-doubling` or `neimark-sacker`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Fold => "fold",
            Kind::PeriodDoubling => "period-doubling",
            Kind::NeimarkSacker => "neimark-sacker",
        }
    }
}

/// A located bifurcation point.
#[derive(Debug, Clone)]
pub struct Bifurcation {
    /// What crosses the unit circle.
    pub kind: Kind,
    /// The parameter there.
    pub value: f64,
    /// The width of the bracket it was located in.
    pub width: f64,
    /// The point there (its multipliers include the critical one).
    pub point: BranchPoint,
    /// It lies between the branch's points `index` and `index + 1`.
    pub index: usize,
    /// Where the same fit puts it on finer step grids, and the error of
    /// `value` they show (None where a fit failed).
    pub grid: Option<GridError>,
}

/// A bifurcation's discretisation error (`continuation::grid`): its value
/// on the dt/2 grid (and the dt/4 grid where dt and dt/2 differ by more
/// than the location's width), the error of the value on the dt grid, and
/// the extrapolated value where three grids show the difference shrinking.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridError {
    /// On the dt/2 grid.
    pub half: f64,
    /// On the dt/4 grid.
    pub quarter: Option<f64>,
    /// The error of the dt grid's value (at least the location's width).
    pub error: f64,
    /// Richardson's extrapolation to dt → 0.
    pub extrapolated: Option<f64>,
}

impl GridError {
    /// The decimals a value with this error is quoted to: those down to
    /// the error's first significant digit.
    pub fn decimals(&self) -> usize {
        decimals_for(self.error)
    }
}

/// `value` and its `unit` to the digits its step grid's `error` allows,
/// with that error ("4.24361 Hz ± 4e-6"); six decimals (the location's
/// width, 1e-6 relative) where no error was measured.
pub fn quote(value: f64, error: Option<f64>, unit: &str) -> String {
    match error {
        Some(e) => format!("{value:.*}{unit} ± {e:.0e}", decimals_for(e)),
        None => format!("{value:.6}{unit}"),
    }
}

/// The decimals down to the first significant digit of `error` (0 to 9).
pub fn decimals_for(error: f64) -> usize {
    if !(error.is_finite() && error > 0.0) {
        return 6;
    }
    let rounded: f64 = format!("{error:.0e}").parse().unwrap_or(error);
    (-rounded.log10().floor()).clamp(0.0, 9.0) as usize
}

impl Bifurcation {
    /// The multiplier that crosses: nearest +1 at a fold, −1 at a period
    /// doubling, and the complex one nearest the unit circle at a
    /// Neimark–Sacker point.
    pub fn critical(&self) -> Complex<f64> {
        critical_of(self.kind, &self.point.multipliers).unwrap_or_default()
    }
}

/// The multiplier of `mu` a `kind` bifurcation's test watches: nearest +1
/// at a fold, −1 at a period doubling, and the complex one nearest the unit
/// circle at a Neimark–Sacker point (None where there is none).
pub fn critical_of(kind: Kind, mu: &[Complex<f64>]) -> Option<Complex<f64>> {
    let distance = |m: &Complex<f64>| match kind {
        Kind::Fold => (m - Complex::new(1.0, 0.0)).norm(),
        Kind::PeriodDoubling => (m + Complex::new(1.0, 0.0)).norm(),
        Kind::NeimarkSacker if m.im.abs() > REAL_TOL * m.norm() => (m.norm() - 1.0).abs(),
        Kind::NeimarkSacker => f64::INFINITY,
    };
    mu.iter()
        .copied()
        .filter(|m| distance(m).is_finite())
        .min_by(|a, b| distance(a).total_cmp(&distance(b)))
}

/// Why a branch ended.
#[derive(Debug, Clone, PartialEq)]
pub enum End {
    /// The parameter left the range.
    RangeEnd,
    /// The point budget ran out.
    MaxPoints,
    /// The corrector failed with the smallest step.
    NoConvergence {
        /// The residual it reached.
        residual: f64,
    },
    /// The orbit's trajectory failed.
    Failed(Status),
    /// A period-k orbit (k even) met the period-k/2 orbit at one of its
    /// period doublings: P^{k/2}(y) − y went through zero between the last
    /// point and the next, which would be the same orbit shifted by half
    /// its period, so the branch would retrace itself from there.
    Collapsed {
        /// The parameter where the two orbits meet, estimated from the
        /// two points on either side (the split grows as the square root
        /// of the distance from it).
        value: f64,
    },
    /// The branch came back to its first point: a closed curve, followed
    /// once round.
    Closed,
}

/// A continued branch.
#[derive(Debug, Clone)]
pub struct Branch {
    /// Its points in arclength order.
    pub points: Vec<BranchPoint>,
    /// The bifurcations located between them, in arclength order.
    pub bifurcations: Vec<Bifurcation>,
    /// Why it ended.
    pub end: End,
}

/// Why no branch could be started.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContinuationError {
    /// The request cannot be run.
    #[error("{0}")]
    Invalid(String),
    /// The first orbit was not found.
    #[error("no orbit to start from: the corrector reached a residual of {0:.3e}; start from `fullcar orbit`'s fixed point or a longer transient")]
    NoStart(f64),
    /// The orbit's trajectory failed at the start.
    #[error("the trajectory became {} at the start", .0.name())]
    Failed(Status),
    /// The orbit to start from was not found by shooting.
    #[error("the orbit to start from: {0}")]
    Start(crate::analysis::orbit::OrbitError),
}

/// What the bifurcation tests read from a point's multipliers: how many lie
/// outside the unit circle (conjugates counted apart), and the signs of
/// det(M − I) = Π(μ − 1) and det(M + I) = Π(μ + 1). Something crossed the
/// circle where the count changes; a real multiplier crossed +1 where the
/// first sign changes (a fold), −1 where the second does (a period
/// doubling), and a complex pair where neither does (Neimark–Sacker). Two
/// real multipliers outside the circle that meet and turn complex change
/// none of these: no bifurcation.
pub(super) fn tests_of(mu: &[Complex<f64>]) -> (usize, bool, bool) {
    let one = Complex::new(1.0, 0.0);
    let outside = mu.iter().filter(|m| m.norm() > 1.0).count();
    let minus: Complex<f64> = mu.iter().map(|m| m - one).product();
    let plus: Complex<f64> = mu.iter().map(|m| m + one).product();
    (outside, minus.re > 0.0, plus.re > 0.0)
}
