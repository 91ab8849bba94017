//! Per-member results: status, final state, and per-period records (max |q|,
//! Poincaré points, Lyapunov growth).

use crate::integrate::lyapunov::GrowthSeries;
use crate::model::{State, DOF};

/// How a member ended. Numeric codes are shared with the shaders.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Ran to the end.
    Ok,
    /// A state entry became NaN or infinite.
    NonFinite,
    /// A displacement exceeded the schedule's runaway bound.
    Runaway,
}

impl Status {
    /// [`Status::Ok`]'s code.
    pub const OK: u32 = 0;
    /// [`Status::NonFinite`]'s code.
    pub const NON_FINITE: u32 = 1;
    /// [`Status::Runaway`]'s code.
    pub const RUNAWAY: u32 = 2;

    /// The code the shaders write.
    pub fn code(self) -> u32 {
        match self {
            Status::Ok => Self::OK,
            Status::NonFinite => Self::NON_FINITE,
            Status::Runaway => Self::RUNAWAY,
        }
    }

    /// The status of a shader's code (unknown codes read as runaway).
    pub fn from_code(code: u32) -> Status {
        match code {
            Self::OK => Status::Ok,
            Self::NON_FINITE => Status::NonFinite,
            _ => Status::Runaway,
        }
    }

    /// `ok`, `non-finite` or `runaway`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NonFinite => "non-finite",
            Status::Runaway => "runaway",
        }
    }

    /// The status of a state at a period end.
    pub fn of_state(y: &State, runaway: f64) -> Status {
        if !y.iter().all(|v| v.is_finite()) {
            Status::NonFinite
        } else if y[..DOF].iter().any(|q| q.abs() > runaway) {
            Status::Runaway
        } else {
            Status::Ok
        }
    }
}

/// What a stage produced, member by member. The per-period records are
/// member-major with `periods` slots per member (the schedule's recorded
/// periods): member m's record of recorded period j is at `m * periods + j`,
/// valid for j < `recorded[m]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EnsembleResult {
    /// How each member ended.
    pub status: Vec<Status>,
    /// The period (0-based, counted from the stage start) at whose end a failed
    /// member was caught; `u32::MAX` for members that ran to the end.
    pub failed_at: Vec<u32>,
    /// Each member's state at the end (or when it failed).
    pub final_state: Vec<State>,
    /// Slots per member in the per-period records.
    pub periods: usize,
    /// Recorded periods each member completed (its length, or fewer if it failed).
    pub recorded: Vec<u32>,
    /// max |q| per displacement within each recorded period (empty if not recorded).
    pub max_abs: Vec<[f64; DOF]>,
    /// The state at each recorded period's end, phase zero (empty if not recorded).
    pub poincare: Vec<State>,
    /// ln(d/d0) of the Lyapunov separation over each recorded period (empty if not recorded).
    pub growth: Vec<f64>,
    /// Unit direction of each member's Lyapunov separation at the end, to
    /// continue the exponent in a later stage (empty if not recorded).
    pub final_separation: Vec<State>,
}

impl EnsembleResult {
    /// Members.
    pub fn len(&self) -> usize {
        self.status.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.status.is_empty()
    }

    fn slots(&self, m: usize) -> std::ops::Range<usize> {
        m * self.periods..m * self.periods + self.recorded[m] as usize
    }

    /// Poincaré points of member `m` (its completed recorded periods).
    pub fn points(&self, m: usize) -> &[State] {
        if self.poincare.is_empty() {
            return &[];
        }
        &self.poincare[self.slots(m)]
    }

    /// max |q| of member `m` in each completed recorded period.
    pub fn period_max(&self, m: usize) -> &[[f64; DOF]] {
        if self.max_abs.is_empty() {
            return &[];
        }
        &self.max_abs[self.slots(m)]
    }

    /// max |q| of member `m` over all its completed recorded periods.
    pub fn max_abs_of(&self, m: usize) -> [f64; DOF] {
        let mut out = [0.0f64; DOF];
        for q in self.period_max(m) {
            for (o, v) in out.iter_mut().zip(q) {
                *o = o.max(*v);
            }
        }
        out
    }

    /// ln growth of member `m`'s Lyapunov separation in each completed recorded period.
    pub fn growth_of(&self, m: usize) -> &[f64] {
        if self.growth.is_empty() {
            return &[];
        }
        &self.growth[self.slots(m)]
    }

    /// Member `m`'s growth record as a series for its exponent.
    pub fn growth_series(&self, m: usize) -> GrowthSeries {
        let mut s = GrowthSeries::default();
        s.extend(self.growth_of(m));
        s
    }
}
