//! Per-member results: status, final state, max |q|, Poincaré points.

use crate::model::{State, DOF};

/// How a member ended. Numeric codes are shared with the shaders.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    /// A state entry became NaN or infinite.
    NonFinite,
    /// A displacement exceeded the schedule's runaway bound.
    Runaway,
}

impl Status {
    pub const OK: u32 = 0;
    pub const NON_FINITE: u32 = 1;
    pub const RUNAWAY: u32 = 2;

    pub fn code(self) -> u32 {
        match self {
            Status::Ok => Self::OK,
            Status::NonFinite => Self::NON_FINITE,
            Status::Runaway => Self::RUNAWAY,
        }
    }

    pub fn from_code(code: u32) -> Status {
        match code {
            Self::OK => Status::Ok,
            Self::NON_FINITE => Status::NonFinite,
            _ => Status::Runaway,
        }
    }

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

/// What a stage produced, member by member (vectors indexed by member).
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleResult {
    pub status: Vec<Status>,
    /// The period (0-based, counted from the stage start) at whose end a failed
    /// member was caught; `u32::MAX` for members that ran to the end.
    pub failed_at: Vec<u32>,
    pub final_state: Vec<State>,
    /// max |q| per displacement over the recorded periods (empty if not recorded).
    pub max_abs: Vec<[f64; DOF]>,
    /// Recorded periods per member in `poincare`.
    pub points_per_member: usize,
    /// Member-major: member m's point j is `poincare[m * points_per_member + j]`.
    pub poincare: Vec<State>,
    /// Largest Lyapunov exponent (1/s) and its standard error (empty if not recorded).
    pub lyapunov: Vec<f64>,
    pub lyapunov_se: Vec<f64>,
}

impl EnsembleResult {
    pub fn len(&self) -> usize {
        self.status.len()
    }

    pub fn is_empty(&self) -> bool {
        self.status.is_empty()
    }

    /// Poincaré points of member `m`.
    pub fn points(&self, m: usize) -> &[State] {
        let n = self.points_per_member;
        &self.poincare[m * n..(m + 1) * n]
    }
}
