//! Memory and disk guards: a run whose records would not fit in memory, or
//! whose output would not fit on the output's disk, is refused before it
//! starts, with the estimate and what to change.

use anyhow::{bail, Result};
use std::path::Path;

/// Refuse runs estimated above this share of the memory available now.
pub const MEMORY_SHARE: f64 = 0.8;

/// Bytes of memory available to new allocations (Linux: MemAvailable);
/// None where the platform does not say (the memory check is then skipped).
pub fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kib: u64 = info
        .lines()
        .find(|l| l.starts_with("MemAvailable:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    Some(kib * 1024)
}

/// Free bytes on the file system holding `path`'s directory (any platform
/// `fs4` supports; None if it cannot tell, and the disk check is skipped).
pub fn available_disk(path: &Path) -> Option<u64> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    fs4::available_space(dir).ok()
}

fn human(bytes: f64) -> String {
    let units = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = bytes;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < units.len() {
        v /= 1024.0;
        u += 1;
    }
    format!("{v:.1} {}", units[u])
}

/// Refuses a run whose records need more than the memory available.
pub fn check_memory(bytes: f64, what: &str, hint: &str) -> Result<()> {
    if let Some(free) = available_memory() {
        if bytes > MEMORY_SHARE * free as f64 {
            bail!(
                "{what} needs about {} of memory but {} is available; {hint}",
                human(bytes),
                human(free as f64)
            );
        }
    }
    Ok(())
}

/// Refuses a run whose output would not fit on the disk it is written to.
pub fn check_disk(path: &Path, bytes: f64, hint: &str) -> Result<()> {
    if let Some(free) = available_disk(path) {
        if bytes > free as f64 {
            bail!(
                "{} would be about {} but its disk has {} free; {hint}",
                path.display(),
                human(bytes),
                human(free as f64)
            );
        }
    }
    Ok(())
}

/// Host bytes of an ensemble's parameters, states and records.
pub fn ensemble_bytes(members: usize, points_per_member: usize, lyapunov: usize) -> f64 {
    let per_member = std::mem::size_of::<fullcar::model::Params>()
        + 4 * std::mem::size_of::<fullcar::model::State>()
        + 128
        + points_per_member * std::mem::size_of::<fullcar::model::State>()
        + lyapunov * 8;
    members as f64 * per_member as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_machine_reports_memory_and_disk() {
        assert!(available_memory().unwrap_or(1) > 0);
        assert!(available_disk(Path::new("Cargo.toml")).unwrap_or(1) > 0);
        assert!(check_memory(1e30, "x", "y").is_err() || available_memory().is_none());
        assert!(
            check_disk(Path::new("x.csv"), 1e30, "y").is_err()
                || available_disk(Path::new(".")).is_none()
        );
        assert_eq!(human(2048.0), "2.0 KiB");
    }
}

/// The most integration work (member-steps: one RK4 step of one member) a
/// run may plan before it is refused: 1e11, about 45 minutes of this
/// project's 2-core Xeon at `bench --members 16000`'s 3.6e7 member-steps/s
/// (measured 2026-12-18). `FULLCAR_MAX_WORK` raises or lowers it.
pub const WORK_CEILING: f64 = 1e11;

/// The share of [`WORK_CEILING`] one trajectory on the scalar f64
/// reference (with its tangent: `orbit`, `continue`, `lyapunov`) may plan.
/// That path ran 4.9e6 member-steps/s (an orbit at 0.01 Hz, its 14 tangent
/// directions counted) beside the bench's 3.6e7, 7× slower; at a
/// twentieth, its ceiling of 5e9 is about 17 minutes there.
pub const SCALAR_SHARE: f64 = 20.0;

/// Which engine path a run's work takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorkPath {
    /// Members side by side on the vector lanes and threads.
    Ensemble,
    /// One trajectory on the scalar f64 reference.
    Scalar,
}

/// Refuses a run planning more than the work ceiling (`FULLCAR_MAX_WORK`,
/// else [`WORK_CEILING`], over [`SCALAR_SHARE`] on the scalar path) in
/// member-steps, at most (`steps`, an upper bound from its budgets), with
/// what to change.
pub fn check_work(steps: f64, path: WorkPath, what: &str, hint: &str) -> Result<()> {
    let ceiling = super::env::max_work()?.unwrap_or(WORK_CEILING)
        / if path == WorkPath::Scalar {
            SCALAR_SHARE
        } else {
            1.0
        };
    if steps.is_nan() || steps > ceiling {
        bail!(
            "{what} may take about {steps:.2e} member-steps, more than the work ceiling of {ceiling:.1e}; {hint} (or raise the ceiling with FULLCAR_MAX_WORK={:.0e})",
            steps.max(ceiling) * 2.0
        );
    }
    Ok(())
}

/// RK4 steps in one forcing period at `frequency` under `--dt-max` and
/// `--min-steps` (for work estimates; a bad schedule is refused elsewhere).
pub fn steps_per_period(common: &super::args::CommonArgs, frequency: f64) -> f64 {
    fullcar::integrate::StepGrid::new(frequency, common.run.dt_max, common.run.min_steps)
        .map_or(f64::INFINITY, |g| g.steps_per_period as f64)
}

/// Member-steps one Newton iteration of a period-`period` orbit costs: the
/// orbit and its 14 tangent directions, at the step and at half of it.
pub fn newton_steps(period: u32) -> f64 {
    f64::from(period) * 15.0 * 3.0
}

/// Mean RK4 steps per forcing period over frequencies spread evenly from
/// `from` to `to` Hz: the grid's own rule integrated over the range on
/// geometrically spaced nodes (the steps grow as 1/f at low frequency, so an
/// even sampling would miss the range's dear end).
pub fn mean_steps_per_period(common: &super::args::CommonArgs, from: f64, to: f64) -> f64 {
    let (lo, hi) = (from.min(to), from.max(to));
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return steps_per_period(common, hi.max(lo));
    }
    let n = 400;
    let ratio = (hi / lo).powf(1.0 / f64::from(n));
    let mut sum = 0.0;
    let (mut f, mut s) = (lo, steps_per_period(common, lo));
    for _ in 0..n {
        let next = f * ratio;
        let t = steps_per_period(common, next);
        sum += 0.5 * (s + t) * (next - f);
        (f, s) = (next, t);
    }
    sum / (hi - lo)
}

/// Refuses a settling ensemble whose every member, run to its budget, would
/// take more than the work ceiling: `points` points of at most `max_periods`
/// periods each, at `per_period` steps a period on average.
pub fn check_settling(points: f64, max_periods: u32, per_period: f64, what: &str) -> Result<()> {
    check_work(
        points * f64::from(max_periods) * per_period,
        WorkPath::Ensemble,
        what,
        "give fewer points or --max-periods, higher frequencies or a larger --dt-max",
    )
}

/// Mean RK4 steps per forcing period of `steps`' grid over the points at
/// `frequencies` (each at its own whole steps per period).
pub fn mean_grid_steps(
    steps: &fullcar::analysis::Steps,
    frequencies: impl ExactSizeIterator<Item = f64>,
) -> f64 {
    let n = frequencies.len().max(1) as f64;
    frequencies
        .map(|f| {
            steps
                .grid(f)
                .map_or(f64::INFINITY, |g| f64::from(g.steps_per_period))
        })
        .sum::<f64>()
        / n
}
