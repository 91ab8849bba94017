//! The step grid of MODEL.md: a whole number of steps per forcing period, so that
//! period boundaries fall exactly on steps.

/// The default largest step (s).
pub const DEFAULT_DT_MAX: f64 = 1e-3;
/// The default fewest steps per period.
pub const DEFAULT_MIN_STEPS: u32 = 100;

/// Why a step grid could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// `dt_max` not finite and positive.
    #[error("the largest step dt_max = {0} s must be finite and > 0")]
    DtMax(f64),
    /// `min_steps` of zero.
    #[error("the fewest steps per period min_steps = {0} must be at least 1")]
    MinSteps(u32),
    /// A frequency not finite and positive.
    #[error("frequency = {0} must be finite and > 0")]
    Frequency(f64),
    /// More steps per period than a `u32` holds.
    #[error("{0} steps per period is too many (the largest step dt_max is too small for this frequency)")]
    TooMany(f64),
}

/// n = max(n_min, ceil(T / dt_max)) steps of dt = T/n per forcing period T.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepGrid {
    /// The forcing period T = 1/f (s).
    pub period: f64,
    /// Steps per period n.
    pub steps_per_period: u32,
    /// The step dt = T/n (s).
    pub dt: f64,
}

impl StepGrid {
    /// Builds the grid for forcing frequency `frequency` (Hz).
    pub fn new(frequency: f64, dt_max: f64, min_steps: u32) -> Result<StepGrid, GridError> {
        if !(dt_max.is_finite() && dt_max > 0.0) {
            return Err(GridError::DtMax(dt_max));
        }
        if min_steps == 0 {
            return Err(GridError::MinSteps(min_steps));
        }
        if !(frequency.is_finite() && frequency > 0.0) {
            return Err(GridError::Frequency(frequency));
        }
        let period = 1.0 / frequency;
        let needed = (period / dt_max).ceil();
        if needed > u32::MAX as f64 / 4.0 {
            return Err(GridError::TooMany(needed));
        }
        let n = (needed as u32).max(min_steps);
        Ok(StepGrid {
            period,
            steps_per_period: n,
            dt: period / n as f64,
        })
    }

    /// Local time within the period of step `k`'s start plus `frac` of a step.
    /// The forcing phase comes from the step index, never an accumulated time.
    #[inline(always)]
    pub fn local_time(&self, k: u32, frac: f64) -> f64 {
        (k as f64 + frac) * self.dt
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_steps_per_period() {
        let g = StepGrid::new(6.0, 1e-3, 100).unwrap();
        assert_eq!(g.steps_per_period, 167);
        assert!((g.dt * 167.0 - 1.0 / 6.0).abs() < 1e-15);
        assert_eq!(StepGrid::new(0.5, 1e-1, 100).unwrap().steps_per_period, 100);
        assert!(StepGrid::new(-1.0, 1e-3, 100).is_err());
        assert!(StepGrid::new(1.0, 0.0, 100).is_err());
    }
}
