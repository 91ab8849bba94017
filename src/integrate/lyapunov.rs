//! Benettin's method for the largest Lyapunov exponent: a shadow trajectory at
//! a small separation, renormalised after every interval; the exponent is the
//! mean log growth per unit time. Its standard error comes from batch means,
//! because successive intervals' growths are correlated (measured at 3.4 Hz:
//! the naive per-interval error is three to four times the batch-means one).
//! Generic over the ODE trait.

use super::{rk4_step, Ode};

/// Direction of the default initial separation: all components equal.
pub fn perturbed<const N: usize>(y: &[f64; N], d0: f64) -> [f64; N] {
    let e = d0 / (N as f64).sqrt();
    std::array::from_fn(|i| y[i] + e)
}

/// The shadow of `y` at distance `d0` along `direction` (any length), or the
/// default direction when it is absent or zero.
pub fn shadow_along<const N: usize>(
    y: &[f64; N],
    direction: Option<&[f64; N]>,
    d0: f64,
) -> [f64; N] {
    let norm = direction.map_or(0.0, |d| d.iter().map(|x| x * x).sum::<f64>().sqrt());
    match direction {
        Some(d) if norm > 0.0 && norm.is_finite() => {
            let s = d0 / norm;
            std::array::from_fn(|i| y[i] + d[i] * s)
        }
        _ => perturbed(y, d0),
    }
}

/// The unit direction from `y` to its shadow (zero if they coincide).
pub fn direction<const N: usize>(y: &[f64; N], shadow: &[f64; N]) -> [f64; N] {
    let d = separation(y, shadow);
    if d > 0.0 && d.is_finite() {
        std::array::from_fn(|i| (shadow[i] - y[i]) / d)
    } else {
        [0.0; N]
    }
}

/// Euclidean distance between two states.
pub fn separation<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Pulls the shadow back to distance `d0` along the current separation;
/// returns the growth factor d / d0 since the last renormalisation.
pub fn renormalize<const N: usize>(y: &[f64; N], shadow: &mut [f64; N], d0: f64) -> f64 {
    let d = separation(y, shadow);
    if d > 0.0 && d.is_finite() {
        let s = d0 / d;
        for i in 0..N {
            shadow[i] = y[i] + (shadow[i] - y[i]) * s;
        }
    } else {
        *shadow = perturbed(y, d0);
    }
    d / d0
}

/// Smallest growth factor taken into the logs (a collapsed shadow would give −∞).
pub const MIN_GROWTH: f64 = 1e-300;

/// ln of a growth factor, bounded below.
pub fn log_growth(growth: f64) -> f64 {
    growth.max(MIN_GROWTH).ln()
}

/// Standard errors a decided exponent keeps from its threshold.
pub const CONFIDENCE_SIGMAS: f64 = 3.0;
/// An exponent has converged where its run's two halves agree within this
/// many combined standard errors (about 95 % of converged runs pass one
/// check; a drift of 2.3 of them, a transient still in the mean, does not).
pub const CONVERGED_SIGMAS: f64 = 2.0;
/// Fewest batches a standard error is computed from; shorter runs have none.
pub const MIN_BATCHES: usize = 8;
/// Fewest batches of each half for the convergence check and the second
/// half's own exponent: a transient chaos that dies out (D_N 0.375 at
/// 3.4 Hz: chaotic for several hundred periods, then period 1) passed a
/// check from five batches a half, measured.
pub const MIN_HALF_BATCHES: usize = 8;

/// Per-interval log growths, kept as sums over blocks of [`GrowthSeries::BLOCK`]
/// intervals (a long run in little memory).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GrowthSeries {
    blocks: Vec<f64>,
    open_sum: f64,
    open_len: u32,
}

/// An exponent estimate (1/time): the mean, its batch-means standard error,
/// the drift between the run's two halves with that drift's error, and the
/// second half's own exponent and error (a transient that dies out shows
/// there first).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The exponent (1/time).
    pub value: f64,
    /// Infinite when the run is too short for [`MIN_BATCHES`] batches.
    pub se: f64,
    /// Renormalisation intervals it averages.
    pub intervals: u64,
    /// Second half's exponent minus the first half's.
    pub drift: f64,
    /// The drift's standard error.
    pub drift_se: f64,
    /// The second half's exponent.
    pub recent: f64,
    /// Its standard error.
    pub recent_se: f64,
}

impl Estimate {
    /// The halves agree within [`CONVERGED_SIGMAS`] combined standard errors.
    pub fn converged(&self) -> bool {
        self.drift_se.is_finite() && self.drift.abs() <= CONVERGED_SIGMAS * self.drift_se
    }
}

/// Mean and batch-means standard error (per interval) of equal blocks, in
/// √n batches (no error below `min_batches`).
fn batch_means(blocks: &[f64], block: f64, min_batches: usize) -> (f64, f64) {
    let n = blocks.len();
    let mean = blocks.iter().sum::<f64>() / (n as f64 * block);
    let batches = (n as f64).sqrt().floor() as usize;
    if batches < min_batches {
        return (mean, f64::INFINITY);
    }
    let size = n / batches;
    let used = &blocks[n - batches * size..];
    let means: Vec<f64> = used
        .chunks_exact(size)
        .map(|c| c.iter().sum::<f64>() / (size as f64 * block))
        .collect();
    let m = means.iter().sum::<f64>() / batches as f64;
    let var = means.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (batches - 1) as f64;
    (mean, (var / batches as f64).sqrt())
}

impl GrowthSeries {
    /// Intervals per block.
    pub const BLOCK: u32 = 4;

    /// Adds one interval's ln(d/d0).
    pub fn push(&mut self, log_growth: f64) {
        self.open_sum += log_growth;
        self.open_len += 1;
        if self.open_len == Self::BLOCK {
            self.blocks.push(self.open_sum);
            (self.open_sum, self.open_len) = (0.0, 0);
        }
    }

    /// Adds several intervals' ln(d/d0).
    pub fn extend(&mut self, logs: &[f64]) {
        for &l in logs {
            self.push(l);
        }
    }

    /// Intervals taken in.
    pub fn intervals(&self) -> u64 {
        self.blocks.len() as u64 * Self::BLOCK as u64 + self.open_len as u64
    }

    /// The exponent for intervals of length `interval` (NaN when empty).
    pub fn estimate(&self, interval: f64) -> Estimate {
        let n = self.intervals();
        let total = self.blocks.iter().sum::<f64>() + self.open_sum;
        let block = Self::BLOCK as f64;
        let none = (f64::NAN, f64::INFINITY);
        let (se, [first, second]) = if self.blocks.is_empty() {
            (f64::INFINITY, [none, none])
        } else {
            let (_, se) = batch_means(&self.blocks, block, MIN_BATCHES);
            let half = self.blocks.len() / 2;
            if half == 0 {
                (se, [none, none])
            } else {
                let halves = [
                    &self.blocks[..half],
                    &self.blocks[self.blocks.len() - half..],
                ];
                (se, halves.map(|h| batch_means(h, block, MIN_HALF_BATCHES)))
            }
        };
        let drift_se = (first.1 * first.1 + second.1 * second.1).sqrt();
        Estimate {
            value: if n == 0 {
                f64::NAN
            } else {
                total / (n as f64 * interval)
            },
            se: se / interval,
            intervals: n,
            drift: if drift_se.is_finite() {
                (second.0 - first.0) / interval
            } else {
                0.0
            },
            drift_se: drift_se / interval,
            recent: second.0 / interval,
            recent_se: second.1 / interval,
        }
    }
}

/// The largest exponent of an autonomous or periodic system by RK4 with step
/// `dt`, renormalising every `steps` steps, skipping `transient` intervals and
/// averaging over `intervals`.
#[allow(clippy::too_many_arguments)]
pub fn largest_lyapunov<const N: usize, S: Ode<N>>(
    sys: &S,
    y0: [f64; N],
    dt: f64,
    steps: u32,
    transient: u32,
    intervals: u32,
    d0: f64,
) -> Estimate {
    let mut y = y0;
    let mut shadow = perturbed(&y, d0);
    let mut series = GrowthSeries::default();
    let mut t = 0.0;
    for k in 0..transient + intervals {
        for _ in 0..steps {
            rk4_step(sys, t, dt, &mut y);
            rk4_step(sys, t, dt, &mut shadow);
            t += dt;
        }
        let g = renormalize(&y, &mut shadow, d0);
        if k >= transient {
            series.push(log_growth(g));
        }
    }
    series.estimate(dt * steps as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An AR(1) series with coefficient −0.6: batch means must see through the
    /// correlation that a per-interval error would miss.
    fn ar1(n: usize, phi: f64, seed: u64) -> Vec<f64> {
        let mut state = 0x9E37_79B9_7F4A_7C15u64 ^ seed.wrapping_mul(0x2545_F491_4F6C_DD1D);
        let mut x: f64 = 0.0;
        (0..n)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                x = phi * x + u;
                0.5 + x
            })
            .collect()
    }

    #[test]
    fn batch_means_error_matches_the_spread_of_independent_runs() {
        // 40 independent runs of 4096 intervals: the spread of their means is
        // the true standard error; each run's batch-means estimate must be
        // within a factor of two of it on average.
        let runs: Vec<Estimate> = (0..40)
            .map(|r| {
                let mut s = GrowthSeries::default();
                s.extend(&ar1(4096, -0.6, r as u64 + 1));
                s.estimate(1.0)
            })
            .collect();
        let mean = runs.iter().map(|e| e.value).sum::<f64>() / 40.0;
        let spread = (runs.iter().map(|e| (e.value - mean).powi(2)).sum::<f64>() / 39.0).sqrt();
        let typical = runs.iter().map(|e| e.se).sum::<f64>() / 40.0;
        assert!(
            typical > spread / 2.0 && typical < spread * 2.0,
            "batch se {typical} vs spread {spread}"
        );
        assert!((mean - 0.5).abs() < 4.0 * spread);
    }

    #[test]
    fn short_runs_have_no_error_and_are_not_converged() {
        let mut s = GrowthSeries::default();
        s.extend(&[0.1; 100]);
        let e = s.estimate(0.5);
        assert_eq!(e.intervals, 100);
        assert!((e.value - 0.2).abs() < 1e-12);
        assert!(e.se.is_infinite());
        assert!(!e.converged());
    }

    #[test]
    fn a_drifting_series_is_not_converged() {
        let mut s = GrowthSeries::default();
        let noise = ar1(4096, 0.0, 7);
        s.extend(
            &noise
                .iter()
                .enumerate()
                .map(|(i, x)| x + i as f64 / 1000.0)
                .collect::<Vec<_>>(),
        );
        assert!(!s.estimate(1.0).converged());
        let mut flat = GrowthSeries::default();
        flat.extend(&noise);
        assert!(flat.estimate(1.0).converged());
    }

    #[test]
    fn shadows_along_a_direction_keep_their_distance() {
        let y = [1.0, 2.0, 3.0];
        let s = shadow_along(&y, Some(&[0.0, 3.0, 4.0]), 1e-3);
        assert!((separation(&y, &s) - 1e-3).abs() < 1e-15);
        let d = direction(&y, &s);
        assert!((d[1] - 0.6).abs() < 1e-9 && (d[2] - 0.8).abs() < 1e-9);
        assert_eq!(shadow_along(&y, Some(&[0.0; 3]), 1e-3), perturbed(&y, 1e-3));
    }
}
