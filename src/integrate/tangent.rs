//! RK4 with its tangent: one step advances the state exactly as
//! [`rk4_step`](super::rk4_step) does and, beside it, the derivative of the
//! step's result with respect to the state it started from (each stage
//! differentiated with the system's Jacobian). Over a forcing period this is
//! the exact Jacobian of the discrete period map — the monodromy matrix
//! Newton shooting needs — rather than an approximation of the flow's.

use super::{Ode, StepGrid};

/// An ODE whose Jacobian ∂f/∂y is known.
pub trait TangentOde<const N: usize>: Ode<N> {
    /// ∂f/∂y at (t, y), row-major: `j[i][k]` = ∂f_i/∂y_k.
    fn jacobian(&self, t: f64, y: &[f64; N]) -> [[f64; N]; N];

    /// f(t, y) into `dy` and (∂f/∂y)·`m` into `out`: what [`Ode::rhs`] and
    /// [`TangentOde::jacobian`] give, the product formed as [`times_into`]
    /// forms it. A system may override it to share work between the two
    /// or use its Jacobian's structure, to the same bits.
    fn rhs_and_tangent(
        &self,
        t: f64,
        y: &[f64; N],
        dy: &mut [f64; N],
        m: &[[f64; N]; N],
        out: &mut [[f64; N]; N],
    ) {
        self.rhs(t, y, dy);
        times_into(&self.jacobian(t, y), m, out);
    }
}

/// `out` ← `j · m`: row by row, each row's terms added in column order from
/// zero, the zero entries of `j` skipped.
pub fn times_into<const N: usize>(j: &[[f64; N]; N], m: &[[f64; N]; N], out: &mut [[f64; N]; N]) {
    for (row, ji) in out.iter_mut().zip(j) {
        *row = [0.0; N];
        for (k, &jik) in ji.iter().enumerate() {
            if jik != 0.0 {
                for (o, mk) in row.iter_mut().zip(&m[k]) {
                    *o += jik * mk;
                }
            }
        }
    }
}

/// One RK4 step of size `dt` from time `t`: `y` as [`rk4_step`](super::rk4_step)
/// advances it (the same arithmetic, so the same bits), and `m` ← (∂y₁/∂y₀)·`m`.
#[inline(always)]
pub fn rk4_step_tangent<const N: usize, S: TangentOde<N>>(
    sys: &S,
    t: f64,
    dt: f64,
    y: &mut [f64; N],
    m: &mut [[f64; N]; N],
) {
    let mut k = [[0.0; N]; 4];
    let mut tmp = [0.0; N];
    let mut stage = [[0.0; N]; N];
    let h2 = 0.5 * dt;
    let stages = [(t, 0.0), (t + h2, h2), (t + h2, h2), (t + dt, dt)];
    let mut dk: [[[f64; N]; N]; 4] = [[[0.0; N]; N]; 4];
    sys.rhs_and_tangent(t, y, &mut k[0], m, &mut dk[0]);
    for s in 1..4 {
        let (ts, h) = stages[s];
        for i in 0..N {
            tmp[i] = y[i] + h * k[s - 1][i];
        }
        for (row, (a, b)) in stage.iter_mut().zip(m.iter().zip(&dk[s - 1])) {
            for (x, (a, b)) in row.iter_mut().zip(a.iter().zip(b)) {
                *x = a + h * b;
            }
        }
        sys.rhs_and_tangent(ts, &tmp, &mut k[s], &stage, &mut dk[s]);
    }
    let h6 = dt / 6.0;
    for i in 0..N {
        y[i] += h6 * (k[0][i] + 2.0 * (k[1][i] + k[2][i]) + k[3][i]);
    }
    for i in 0..N {
        for j in 0..N {
            m[i][j] += h6 * (dk[0][i][j] + 2.0 * (dk[1][i][j] + dk[2][i][j]) + dk[3][i][j]);
        }
    }
}

/// One forcing period on `grid` from `y`: the state at its end and the
/// monodromy matrix of the discrete period map, ∂y(T)/∂y(0).
pub fn rk4_period_tangent<const N: usize, S: TangentOde<N>>(
    sys: &S,
    grid: &StepGrid,
    y: &[f64; N],
) -> ([f64; N], [[f64; N]; N]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (just checked).
        return unsafe { period_avx2(sys, grid, y) };
    }
    period(sys, grid, y)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn period_avx2<const N: usize, S: TangentOde<N>>(
    sys: &S,
    grid: &StepGrid,
    y: &[f64; N],
) -> ([f64; N], [[f64; N]; N]) {
    period(sys, grid, y)
}

#[inline(always)]
fn period<const N: usize, S: TangentOde<N>>(
    sys: &S,
    grid: &StepGrid,
    y: &[f64; N],
) -> ([f64; N], [[f64; N]; N]) {
    let mut y = *y;
    let mut m: [[f64; N]; N] =
        std::array::from_fn(|i| std::array::from_fn(|k| f64::from(u8::from(i == k))));
    for k in 0..grid.steps_per_period {
        rk4_step_tangent(sys, grid.local_time(k, 0.0), grid.dt, &mut y, &mut m);
    }
    (y, m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::rk4_step;

    /// y' = A y + sin t, whose tangent is exp-like and exactly linear.
    struct Linear;
    impl Ode<2> for Linear {
        fn rhs(&self, t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = -4.0 * y[0] - 0.3 * y[1] + t.sin();
        }
    }
    impl TangentOde<2> for Linear {
        fn jacobian(&self, _: f64, _: &[f64; 2]) -> [[f64; 2]; 2] {
            [[0.0, 1.0], [-4.0, -0.3]]
        }
    }

    #[test]
    fn the_state_is_advanced_as_rk4_step_does_and_the_tangent_is_exact_for_a_linear_system() {
        let (mut a, mut b) = ([0.3, -0.2], [0.3, -0.2]);
        let mut m = [[1.0, 0.0], [0.0, 1.0]];
        rk4_step(&Linear, 0.1, 0.01, &mut a);
        rk4_step_tangent(&Linear, 0.1, 0.01, &mut b, &mut m);
        assert_eq!(a, b, "same bits");
        // For a linear system the step's derivative is the same for every
        // start: the difference of two stepped states over their difference.
        let (mut c, mut d) = ([1.3, -0.2], [0.3, 0.8]);
        rk4_step(&Linear, 0.1, 0.01, &mut c);
        rk4_step(&Linear, 0.1, 0.01, &mut d);
        for k in 0..2 {
            let col = [[1.3, -0.2], [0.3, 0.8]][k];
            let stepped = [c, d][k];
            for i in 0..2 {
                let fd = stepped[i] - a[i];
                let want = m[i][0] * (col[0] - 0.3) + m[i][1] * (col[1] + 0.2);
                assert!((fd - want).abs() < 1e-14, "{i},{k}: {fd} vs {want}");
            }
        }
    }
}
