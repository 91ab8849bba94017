//! How long members run and what is kept of them.

use super::BackendError;
use crate::integrate::StepGrid;

/// Transient then recorded periods; steps per period from dt_max and min_steps
/// (MODEL.md), per member since each member has its own frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    /// Periods run before any record.
    pub transient: u32,
    /// Periods recorded after the transient.
    pub recorded: u32,
    /// Largest step (s); see [`StepGrid`].
    pub dt_max: f64,
    /// Fewest steps per period.
    pub min_steps: u32,
    /// A member whose displacement (m or rad) exceeds this is a runaway.
    pub runaway: f64,
}

impl Default for Schedule {
    fn default() -> Self {
        Schedule {
            transient: 0,
            recorded: 1,
            dt_max: crate::integrate::grid::DEFAULT_DT_MAX,
            min_steps: crate::integrate::grid::DEFAULT_MIN_STEPS,
            runaway: Schedule::DEFAULT_RUNAWAY,
        }
    }
}

impl Schedule {
    /// Transient then recorded periods on the grid of `dt_max` and `min_steps`,
    /// with the default runaway bound.
    pub fn new(transient: u32, recorded: u32, dt_max: f64, min_steps: u32) -> Schedule {
        Schedule {
            transient,
            recorded,
            dt_max,
            min_steps,
            runaway: Schedule::DEFAULT_RUNAWAY,
        }
    }

    /// Ten metres (or radians): the paper's bilateral model reaches 2 m of heave
    /// near 3.8 Hz at A = 0.08 m (measured), so the bound must lie well above that.
    pub const DEFAULT_RUNAWAY: f64 = 10.0;

    /// Transient and recorded periods.
    pub fn total_periods(&self) -> u32 {
        self.transient + self.recorded
    }

    /// The step grid of a member at `frequency`.
    pub fn grid(&self, frequency: f64) -> Result<StepGrid, BackendError> {
        Ok(StepGrid::new(frequency, self.dt_max, self.min_steps)?)
    }

    /// Refuses a runaway bound that is not finite and positive, and a step grid that cannot be.
    pub fn check(&self) -> Result<(), BackendError> {
        if !(self.runaway.is_finite() && self.runaway > 0.0) {
            return Err(BackendError::Shape(format!(
                "runaway bound {} must be finite and > 0",
                self.runaway
            )));
        }
        self.grid(1.0).map(|_| ())
    }
}

/// What to keep per member and recorded period beyond status and final
/// state (once named `Record`, one of six types of that name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PerPeriod {
    /// max |q| of each displacement over the recorded periods.
    pub max_abs: bool,
    /// The state at each recorded period end (phase zero).
    pub poincare: bool,
    /// The largest Lyapunov exponent over the recorded periods (Benettin's
    /// method, renormalised every period; the transient aligns the separation).
    pub lyapunov: bool,
}

/// Initial separation of the Lyapunov shadow trajectory: small enough to stay
/// linear on attractors of 0.01–1 m, large enough to stay above rounding.
pub fn lyapunov_separation(precision: super::Precision) -> f64 {
    match precision {
        super::Precision::F64 => 1e-8,
        super::Precision::F32 => 1e-4,
    }
}

/// The old name of [`PerPeriod`].
#[deprecated(note = "renamed `PerPeriod`: what is kept per member and recorded period")]
pub type Record = PerPeriod;

#[cfg(test)]
mod tests {
    use super::*;

    /// Code written against the old name still builds the same value.
    #[test]
    #[allow(deprecated)]
    fn the_old_name_builds_the_same_value() {
        let old = Record {
            max_abs: true,
            ..Record::default()
        };
        assert_eq!(
            old,
            PerPeriod {
                max_abs: true,
                poincare: false,
                lyapunov: false
            }
        );
    }
}
