//! Adaptive embedded Dormand–Prince 5(4) with standard error control: the f64
//! reference the fixed-step integrators are measured against.

use super::Ode;

/// Relative and absolute error tolerances per component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance per component.
    pub rtol: f64,
    /// Absolute tolerance per component.
    pub atol: f64,
}

impl Tolerances {
    /// The reference setting used in tests and `--method adaptive`.
    pub const REFERENCE: Tolerances = Tolerances {
        rtol: 1e-12,
        atol: 1e-14,
    };
}

/// Why an adaptive integration stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AdaptiveError {
    /// A component became NaN or infinite.
    #[error("state became non-finite at t = {t}")]
    NonFinite {
        /// The time (s).
        t: f64,
    },
    /// The step size fell below what f64 can resolve.
    #[error("step size {h:e} underflowed at t = {t} (the problem is too stiff or singular)")]
    StepTooSmall {
        /// The time (s).
        t: f64,
        /// The step (s).
        h: f64,
    },
    /// The step budget ran out.
    #[error("more than {0} steps without reaching the end time")]
    TooManySteps(u64),
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order solution minus embedded fourth-order solution.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// The adaptive integrator: keeps its step size and counters between calls.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    /// Its tolerances.
    pub tol: Tolerances,
    /// Accepted and rejected steps and right-hand-side evaluations so far.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
    /// Most steps one integration may take.
    pub max_steps: u64,
    h: f64,
}

impl Dopri5 {
    /// An integrator with tolerances `tol`.
    pub fn new(tol: Tolerances) -> Dopri5 {
        Dopri5 {
            tol,
            accepted: 0,
            rejected: 0,
            evaluations: 0,
            max_steps: 100_000_000,
            h: 0.0,
        }
    }

    /// Integrates `y` from `t0` to exactly `t1` (> t0).
    pub fn integrate<const N: usize, S: Ode<N>>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64; N],
    ) -> Result<(), AdaptiveError> {
        let mut t = t0;
        if self.h <= 0.0 {
            self.h = ((t1 - t0) * 1e-3).max(1e-9);
        }
        let mut k = [[0.0; N]; 7];
        sys.rhs(t, y, &mut k[0]);
        self.evaluations += 1;
        let start_steps = self.accepted + self.rejected;
        while t < t1 {
            if self.accepted + self.rejected - start_steps > self.max_steps {
                return Err(AdaptiveError::TooManySteps(self.max_steps));
            }
            let last = t + self.h >= t1;
            let h = if last { t1 - t } else { self.h };
            let (y_new, err) = self.try_step(sys, t, h, y, &mut k);
            if !err.is_finite() {
                if h < 1e-14 * t.abs().max(1.0) {
                    return Err(AdaptiveError::NonFinite { t });
                }
                self.h = 0.25 * h;
                self.rejected += 1;
                continue;
            }
            let factor = (0.9 * err.powf(-0.2)).clamp(0.2, 5.0);
            if err <= 1.0 {
                t = if last { t1 } else { t + h };
                *y = y_new;
                k[0] = k[6];
                self.accepted += 1;
                if !last {
                    self.h = h * factor;
                }
            } else {
                self.rejected += 1;
                self.h = h * factor.min(1.0);
            }
            if self.h < 1e-15 * t.abs().max(1.0) {
                return Err(AdaptiveError::StepTooSmall { t, h: self.h });
            }
        }
        Ok(())
    }

    /// One trial step; returns the fifth-order solution and the scaled error norm.
    fn try_step<const N: usize, S: Ode<N>>(
        &mut self,
        sys: &S,
        t: f64,
        h: f64,
        y: &[f64; N],
        k: &mut [[f64; N]; 7],
    ) -> ([f64; N], f64) {
        let mut stage = [0.0; N];
        for s in 1..7 {
            for i in 0..N {
                let mut acc = 0.0;
                for (j, kj) in k.iter().enumerate().take(s) {
                    acc += A[s][j] * kj[i];
                }
                stage[i] = y[i] + h * acc;
            }
            sys.rhs(t + C[s] * h, &stage, &mut k[s]);
        }
        self.evaluations += 6;
        // Stage 7 is evaluated at the fifth-order solution (FSAL), so `stage` is y_new.
        let mut sum = 0.0;
        for i in 0..N {
            let mut e = 0.0;
            for (s, ks) in k.iter().enumerate() {
                e += E[s] * ks[i];
            }
            let scale = self.tol.atol + self.tol.rtol * y[i].abs().max(stage[i].abs());
            let r = h * e / scale;
            sum += r * r;
        }
        (stage, (sum / N as f64).sqrt())
    }
}
