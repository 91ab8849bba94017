//! Benettin's method for the largest Lyapunov exponent: a shadow trajectory at
//! a small separation, renormalised after every interval; the exponent is the
//! mean log growth per unit time. Generic over the ODE trait.

use super::{rk4_step, Ode};

/// Direction of the initial separation: all components equal.
pub fn perturbed<const N: usize>(y: &[f64; N], d0: f64) -> [f64; N] {
    let e = d0 / (N as f64).sqrt();
    std::array::from_fn(|i| y[i] + e)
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

/// Running statistics of ln(growth) per interval.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GrowthStats {
    pub n: u64,
    sum: f64,
    sum_sq: f64,
}

/// Smallest growth factor taken into the logs (a collapsed shadow would give −∞).
pub const MIN_GROWTH: f64 = 1e-300;

impl GrowthStats {
    pub fn add(&mut self, growth: f64) {
        let l = growth.max(MIN_GROWTH).ln();
        self.n += 1;
        self.sum += l;
        self.sum_sq += l * l;
    }

    /// (exponent, its standard error) in 1/time for intervals of length `interval`.
    pub fn rate(&self, interval: f64) -> (f64, f64) {
        if self.n == 0 {
            return (f64::NAN, f64::NAN);
        }
        let n = self.n as f64;
        let mean = self.sum / n;
        let var = (self.sum_sq / n - mean * mean).max(0.0);
        (mean / interval, (var / n).sqrt() / interval)
    }
}

/// The largest exponent of an autonomous or periodic system by RK4 with step
/// `dt`, renormalising every `steps` steps, skipping `transient` intervals and
/// averaging over `intervals`. Returns (exponent, standard error).
#[allow(clippy::too_many_arguments)]
pub fn largest_lyapunov<const N: usize, S: Ode<N>>(
    sys: &S,
    y0: [f64; N],
    dt: f64,
    steps: u32,
    transient: u32,
    intervals: u32,
    d0: f64,
) -> (f64, f64) {
    let mut y = y0;
    let mut shadow = perturbed(&y, d0);
    let mut stats = GrowthStats::default();
    let mut t = 0.0;
    for k in 0..transient + intervals {
        for _ in 0..steps {
            rk4_step(sys, t, dt, &mut y);
            rk4_step(sys, t, dt, &mut shadow);
            t += dt;
        }
        let g = renormalize(&y, &mut shadow, d0);
        if k >= transient {
            stats.add(g);
        }
    }
    stats.rate(dt * steps as f64)
}
