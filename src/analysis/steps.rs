//! The settings every analysis shares — the step grid's rule and the
//! transient — held once in [`Steps`] and handed to each request's policy or
//! constructor, rather than repeated field by field.

use crate::ensemble::Schedule;
use crate::integrate::grid::{GridError, StepGrid, DEFAULT_DT_MAX, DEFAULT_MIN_STEPS};

/// How an analysis integrates: a period T has max(`min_steps`, ⌈T/`dt_max`⌉)
/// RK4 steps, and `transient` periods run before the first test or record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steps {
    /// Largest step (s).
    pub dt_max: f64,
    /// Fewest steps per period.
    pub min_steps: u32,
    /// Periods run before the first test or record.
    pub transient: u32,
}

impl Default for Steps {
    /// 1 ms steps, at least 100 a period, no transient.
    fn default() -> Steps {
        Steps::new(DEFAULT_DT_MAX, DEFAULT_MIN_STEPS, 0)
    }
}

impl Steps {
    /// Steps of at most `dt_max`, at least `min_steps` a period, after
    /// `transient` periods.
    pub fn new(dt_max: f64, min_steps: u32, transient: u32) -> Steps {
        Steps {
            dt_max,
            min_steps,
            transient,
        }
    }

    /// The same steps after another transient.
    pub fn with_transient(self, transient: u32) -> Steps {
        Steps { transient, ..self }
    }

    /// The step grid at `frequency` (Hz).
    pub fn grid(&self, frequency: f64) -> Result<StepGrid, GridError> {
        StepGrid::new(frequency, self.dt_max, self.min_steps)
    }

    /// The ensemble schedule of this transient and `recorded` periods.
    pub fn schedule(&self, recorded: u32) -> Schedule {
        Schedule::new(self.transient, recorded, self.dt_max, self.min_steps)
    }

    /// These steps halved — half the largest step, twice the fewest — so a
    /// period has 2n or 2n − 1 steps where it had n: the finer run whose
    /// difference from this one estimates the integration error.
    pub fn halved(&self) -> Steps {
        Steps {
            dt_max: self.dt_max / 2.0,
            min_steps: self.min_steps.saturating_mul(2),
            ..*self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halving_about_doubles_the_steps_of_every_grid() {
        let s = Steps::new(1e-3, 100, 5);
        for f in [0.5, 1.0, 3.3, 15.0, 40.0] {
            let (a, b) = (s.grid(f).unwrap(), s.halved().grid(f).unwrap());
            let n = a.steps_per_period;
            assert!(
                [2 * n, 2 * n - 1].contains(&b.steps_per_period),
                "{f} Hz: {n} and {}",
                b.steps_per_period
            );
        }
        // 1 Hz: 1000 steps of 1 ms, then 2000; 40 Hz: the 100-step floor, then 200.
        assert_eq!(s.halved().grid(1.0).unwrap().steps_per_period, 2000);
        assert_eq!(s.halved().grid(40.0).unwrap().steps_per_period, 200);
        assert_eq!(s.halved().transient, 5);
        assert_eq!(s.schedule(7).total_periods(), 12);
    }
}
