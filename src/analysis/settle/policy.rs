//! How members settle: the step rule and transient, the window tested, the
//! period budget, when exponents are computed, and the memory a call may use.

use crate::analysis::rounding::{Floor, FLOOR_F32, FLOOR_F64};
use crate::analysis::steps::Steps;
use crate::ensemble::{BackendError, Precision};
use crate::model::{DOF, STATE_LEN};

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

/// The rounding floor of returns on an engine of `precision`.
pub(super) fn floor(precision: Precision) -> Floor {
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
pub(super) const SLOT_BYTES: usize = (STATE_LEN + DOF + 1) * 8;
