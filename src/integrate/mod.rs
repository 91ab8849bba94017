//! Integrators, generic over a small ODE trait so they can be tested on problems
//! with known answers: fixed-step RK4 on a whole-steps-per-period grid, and the
//! adaptive Dormand–Prince 5(4) reference.

pub mod dopri5;
pub mod grid;
pub mod lyapunov;
pub mod rk4;
pub mod spectrum;
pub mod tangent;

pub use dopri5::{Dopri5, Tolerances};
pub use grid::StepGrid;
pub use rk4::{rk4_period, rk4_step};

/// A first-order system y' = f(t, y) of fixed dimension `N`.
pub trait Ode<const N: usize> {
    /// Writes f(t, y) into `dy`.
    fn rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]);
}
