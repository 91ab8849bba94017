//! Classical fixed-step fourth-order Runge–Kutta. The stepper owns no storage.

use super::{Ode, StepGrid};

/// Advances `y` by one RK4 step of size `dt` from time `t`.
#[inline(always)]
pub fn rk4_step<const N: usize, S: Ode<N>>(sys: &S, t: f64, dt: f64, y: &mut [f64; N]) {
    let mut k1 = [0.0; N];
    let mut k2 = [0.0; N];
    let mut k3 = [0.0; N];
    let mut k4 = [0.0; N];
    let mut tmp = [0.0; N];
    let h2 = 0.5 * dt;
    sys.rhs(t, y, &mut k1);
    for i in 0..N {
        tmp[i] = y[i] + h2 * k1[i];
    }
    sys.rhs(t + h2, &tmp, &mut k2);
    for i in 0..N {
        tmp[i] = y[i] + h2 * k2[i];
    }
    sys.rhs(t + h2, &tmp, &mut k3);
    for i in 0..N {
        tmp[i] = y[i] + dt * k3[i];
    }
    sys.rhs(t + dt, &tmp, &mut k4);
    let h6 = dt / 6.0;
    for i in 0..N {
        y[i] += h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

/// Integrates one forcing period of a T-periodic system on `grid`, calling
/// `after_step(k, y)` after each step k = 1..=n. Stage times are local to the
/// period (taken from the step index), which is exact because f(t) = f(t mod T).
#[inline]
pub fn rk4_period<const N: usize, S: Ode<N>>(
    sys: &S,
    grid: &StepGrid,
    y: &mut [f64; N],
    mut after_step: impl FnMut(u32, &[f64; N]),
) {
    for k in 0..grid.steps_per_period {
        rk4_step(sys, grid.local_time(k, 0.0), grid.dt, y);
        after_step(k + 1, y);
    }
}
