//! The work a settling run has left, as the clock a user reads: member-steps
//! still to run, estimated from each undecided member's budget and the
//! lengths of the points decided so far — not from the share of points
//! decided, which says "4 days" while the quick points go and "0 s" while
//! the slow ones remain.
//!
//! The estimate: a point that has run `t` periods of its budget `B` needs
//! the mean of `T − t` over the decided points that took `T > t` periods
//! (the empirical remaining life, capped at `B − t`). That mean is only
//! evidence where it is complete: with fewer than [`MIN_EVIDENCE`] such
//! points, or with fewer of them than points still running past `t` (whose
//! lengths are not yet known, and are the long ones), there is nothing to
//! go on but its next test: the periods to it count, and the estimate is a
//! lower bound (the clock says a range up to the budget's). A point not yet started needs the mean decided
//! length (a lower bound of the periods to its first test before
//! [`MIN_EVIDENCE`] are decided). Each is weighted by its steps per period.
//! The most is every undecided point run to its budget.
//! Reported to [`Progress::work_left`] as changes, so the estimates of
//! batches that run side by side add up.

use crate::ensemble::{Progress, WorkLeft};

/// Decided points needed before their lengths stand for the rest.
pub const MIN_EVIDENCE: usize = 5;

/// What has been decided, and what was last reported left.
#[derive(Debug, Default)]
pub struct Outlook {
    /// Periods each decided point took, sorted.
    lengths: Vec<u32>,
    /// What was last reported.
    reported: WorkLeft,
}

impl Outlook {
    /// Notes a point decided after `periods` periods.
    pub fn decided(&mut self, periods: u32) {
        let at = self.lengths.partition_point(|&l| l <= periods);
        self.lengths.insert(at, periods);
    }

    /// Expected further periods of a point that has run `t` of `budget`
    /// and tests next at `next`; the flag says the figure is only a lower
    /// bound (too few decided points took longer than `t`).
    /// `running` is how many points still running have run longer than `t`.
    pub fn extra(&self, t: u32, next: u32, budget: u32, running: usize) -> (f64, bool) {
        let left = f64::from(budget.saturating_sub(t));
        let longer = &self.lengths[self.lengths.partition_point(|&l| l <= t)..];
        if longer.len() < MIN_EVIDENCE.max(running) {
            return (f64::from(next.saturating_sub(t)).min(left), true);
        }
        let mean = longer.iter().map(|&l| f64::from(l - t)).sum::<f64>() / longer.len() as f64;
        (mean.min(left), false)
    }

    /// Expected periods of a point not yet started, whose first test is at
    /// `first` (see [`Outlook::extra`]).
    pub fn fresh(&self, first: u32, budget: u32, running: usize) -> (f64, bool) {
        self.extra(0, first, budget, running)
    }

    /// Reports what is left now (the change since the last report).
    pub fn report(&mut self, now: WorkLeft, progress: &dyn Progress) {
        progress.work_left(now.minus(self.reported));
        self.reported = now;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn remaining_life_follows_the_decided_lengths_and_the_budget() {
        let mut o = Outlook::default();
        assert_eq!(
            o.extra(100, 116, 1000, 0),
            (16.0, true),
            "no evidence: to the next test"
        );
        for l in [120, 130, 140, 150, 160, 900] {
            o.decided(l);
        }
        // Past 100: 20, 30, 40, 50, 60, 800 more; mean 1000/6.
        let (e, bound) = o.extra(100, 116, 1000, 3);
        assert!((e - 1000.0 / 6.0).abs() < 1e-9 && !bound);
        // More points still running past 100 than decided ones: the decided
        // are the short ones, and say only a lower bound.
        assert_eq!(o.extra(100, 116, 1000, 7), (16.0, true));
        // Past 150 only two points took longer: too little evidence.
        assert_eq!(o.extra(150, 166, 1000, 0), (16.0, true));
        assert!((o.fresh(116, 1000, 0).0 - 1600.0 / 6.0).abs() < 1e-9);
        assert_eq!(
            o.extra(995, 1016, 1000, 0),
            (5.0, true),
            "never past the budget"
        );
    }
}
