//! The integrators on problems with closed-form solutions, with pinned
//! evaluation counts.

use fullcar::integrate::{rk4_period, rk4_step, Dopri5, Ode, StepGrid, Tolerances};
use std::cell::Cell;

/// x'' = −ω² x, x(0) = 1, x'(0) = 0: x = cos ωt.
struct Oscillator {
    omega: f64,
    calls: Cell<u64>,
}

impl Ode<2> for Oscillator {
    fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        self.calls.set(self.calls.get() + 1);
        dy[0] = y[1];
        dy[1] = -self.omega * self.omega * y[0];
    }
}

/// y' = ω cos(ωt): y = sin ωt, a test that stage times are right.
struct Driven {
    omega: f64,
}

impl Ode<1> for Driven {
    fn rhs(&self, t: f64, _y: &[f64; 1], dy: &mut [f64; 1]) {
        dy[0] = self.omega * (self.omega * t).cos();
    }
}

fn rk4_error(dt: f64, steps: u32) -> f64 {
    let osc = Oscillator {
        omega: 2.0,
        calls: Cell::new(0),
    };
    let mut y = [1.0, 0.0];
    for k in 0..steps {
        rk4_step(&osc, k as f64 * dt, dt, &mut y);
    }
    assert_eq!(
        osc.calls.get(),
        4 * steps as u64,
        "RK4 makes 4 evaluations a step"
    );
    (y[0] - (2.0 * dt * steps as f64).cos()).abs()
}

#[test]
fn rk4_is_fourth_order_on_the_oscillator() {
    let coarse = rk4_error(0.01, 1000);
    let fine = rk4_error(0.005, 2000);
    assert!(coarse < 1e-6, "error {coarse:e}");
    let ratio = coarse / fine;
    assert!(
        (ratio - 16.0).abs() < 1.0,
        "halving dt divided the error by {ratio}"
    );
}

#[test]
fn rk4_stage_times_on_a_driven_problem() {
    let sys = Driven {
        omega: 2.0 * std::f64::consts::PI,
    };
    let grid = StepGrid::new(1.0, 1e-2, 10).unwrap();
    let mut y = [0.0];
    let mut seen = 0;
    rk4_period(&sys, &grid, &mut y, |k, y| {
        seen = k;
        let exact = (sys.omega * grid.local_time(k, 0.0)).sin();
        assert!((y[0] - exact).abs() < 1e-7, "step {k}: {} vs {exact}", y[0]);
    });
    assert_eq!(seen, 100);
}

#[test]
fn dopri5_meets_its_tolerance_on_the_oscillator() {
    let osc = Oscillator {
        omega: 2.0,
        calls: Cell::new(0),
    };
    let mut solver = Dopri5::new(Tolerances {
        rtol: 1e-10,
        atol: 1e-12,
    });
    let mut y = [1.0, 0.0];
    solver.integrate(&osc, 0.0, 10.0, &mut y).unwrap();
    assert!((y[0] - 20f64.cos()).abs() < 1e-8, "x(10) = {}", y[0]);
    assert!((y[1] + 2.0 * 20f64.sin()).abs() < 2e-8, "v(10) = {}", y[1]);
    // Six new evaluations per trial step plus one to start (FSAL).
    let trials = solver.accepted + solver.rejected;
    assert_eq!(osc.calls.get(), 6 * trials + 1);
    assert_eq!(solver.evaluations, osc.calls.get());
    assert!(
        solver.accepted > 100 && solver.accepted < 5000,
        "{} steps",
        solver.accepted
    );
}

#[test]
fn dopri5_hits_the_end_time_exactly_on_a_driven_problem() {
    let sys = Driven { omega: 3.0 };
    let mut solver = Dopri5::new(Tolerances::REFERENCE);
    let mut y = [0.0];
    let mut t = 0.0;
    for i in 1..=7 {
        let t1 = 0.37 * i as f64;
        solver.integrate(&sys, t, t1, &mut y).unwrap();
        t = t1;
    }
    assert!(
        (y[0] - (3.0 * t).sin()).abs() < 1e-11,
        "{} vs {}",
        y[0],
        (3.0 * t).sin()
    );
}
