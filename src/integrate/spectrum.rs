//! All N Lyapunov exponents by repeated QR of the tangent vectors (Benettin
//! et al.; Shimada and Nagashima): the tangent of the RK4 period map carries
//! an orthonormal frame one forcing period, a QR decomposition renormalises
//! it, and exponent i is the mean of ln |R_ii| per unit time. Each exponent
//! has the batch-means error of [`GrowthSeries`]; their sum is checked
//! against the time average of the Jacobian's trace along the trajectory
//! (Liouville: phase volume grows as exp ∫ tr J dt).

use super::lyapunov::{Estimate, GrowthSeries};
use super::tangent::{rk4_step_tangent, TangentOde};
use super::StepGrid;
use nalgebra::DMatrix;

/// The spectrum of one run.
#[derive(Debug, Clone)]
pub struct Spectrum {
    /// The exponents (1/s), largest first, each with its error.
    pub exponents: Vec<Estimate>,
    /// The time average of tr ∂f/∂y along the recorded periods (1/s),
    /// by the trapezoid rule on the steps.
    pub trace_mean: f64,
    /// The running exponents after each recorded period (the convergence
    /// trace), in the frame's column order: largest first once the frame has
    /// converged.
    pub trace: Vec<Vec<f64>>,
    /// A state entry left f64 or the runaway bound: the run stopped there.
    pub failed_at: Option<u32>,
}

fn trace_of<const N: usize>(j: &[[f64; N]; N]) -> f64 {
    (0..N).map(|i| j[i][i]).sum()
}

/// The spectrum of the T-periodic `sys` from `y0` on `grid`: `transient`
/// periods to align the frame, then `periods` recorded; a state beyond
/// `runaway` (or non-finite) ends the run.
pub fn lyapunov_spectrum<const N: usize, S: TangentOde<N>>(
    sys: &S,
    grid: &StepGrid,
    y0: [f64; N],
    transient: u32,
    periods: u32,
    runaway: f64,
) -> Spectrum {
    let mut y = y0;
    let mut q = DMatrix::<f64>::identity(N, N);
    let mut series = vec![GrowthSeries::default(); N];
    let mut sums = vec![0.0; N];
    let mut trace = Vec::new();
    let (mut trace_integral, mut recorded_time) = (0.0, 0.0);
    let mut failed_at = None;
    let n = grid.steps_per_period;
    for p in 0..transient + periods {
        let recording = p >= transient;
        let mut m: [[f64; N]; N] = std::array::from_fn(|i| std::array::from_fn(|k| q[(i, k)]));
        for k in 0..n {
            let t = grid.local_time(k, 0.0);
            let start = if recording {
                trace_of(&sys.jacobian(t, &y))
            } else {
                0.0
            };
            rk4_step_tangent(sys, t, grid.dt, &mut y, &mut m);
            if recording {
                let end = trace_of(&sys.jacobian(grid.local_time(k + 1, 0.0), &y));
                trace_integral += 0.5 * (start + end) * grid.dt;
            }
        }
        if !y.iter().all(|v| v.is_finite() && v.abs() <= runaway) {
            failed_at = Some(p);
            break;
        }
        let w = DMatrix::from_fn(N, N, |i, k| m[i][k]);
        let qr = w.qr();
        let r = qr.r();
        q = qr.q();
        if recording {
            recorded_time += grid.period;
            let period = (p - transient + 1) as f64 * grid.period;
            for i in 0..N {
                let g = r[(i, i)].abs().ln();
                series[i].push(g);
                sums[i] += g;
            }
            trace.push(sums.iter().map(|s| s / period).collect());
        }
    }
    let mut exponents: Vec<Estimate> = series.iter().map(|s| s.estimate(grid.period)).collect();
    exponents.sort_by(|a, b| b.value.total_cmp(&a.value));
    Spectrum {
        exponents,
        trace_mean: if recorded_time > 0.0 {
            trace_integral / recorded_time
        } else {
            f64::NAN
        },
        trace,
        failed_at,
    }
}
