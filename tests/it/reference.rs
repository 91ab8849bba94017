//! The independent reference trajectories of MODEL.md (adaptive 8th order,
//! rtol 1e-12) against our RK4 and our adaptive method.

use super::common::*;
use fullcar::integrate::{Dopri5, StepGrid, Tolerances};
use fullcar::model::Vehicle;

/// MODEL.md: RK4 at dt_max 1e-3 agrees with the references to about 1e-6 m.
const RK4_REFERENCE_TOL: f64 = 1e-6;
/// Our adaptive reference against theirs, both at rtol 1e-12.
const ADAPTIVE_REFERENCE_TOL: f64 = 1e-8;

fn check_rk4_against(file: &str, frequency: f64, periods: u32) {
    let (t, ys) = load_reference(file);
    let p = params_with(&[("frequency", frequency)]);
    let grid = StepGrid::new(frequency, 1e-3, 100).unwrap();
    let ends = rk4_period_ends(&p, &grid, [0.0; 14], periods);
    assert_eq!(t.len(), 10 * periods as usize + 1);
    let worst = (0..=periods as usize)
        .map(|k| max_displacement_diff(&ends[k], &ys[10 * k]))
        .fold(0.0, f64::max);
    assert!(
        worst < RK4_REFERENCE_TOL,
        "{file}: RK4 differs by {worst:e} m"
    );
}

#[test]
fn rk4_matches_reference_at_6hz() {
    check_rk4_against("trajectory_f6hz.csv", 6.0, 30);
}

#[test]
fn rk4_matches_reference_at_2hz() {
    check_rk4_against("trajectory_f2hz.csv", 2.0, 20);
}

#[test]
fn adaptive_matches_reference_at_every_row() {
    for (file, f) in [("trajectory_f6hz.csv", 6.0), ("trajectory_f2hz.csv", 2.0)] {
        let (t, ys) = load_reference(file);
        let v = Vehicle::new(&params_with(&[("frequency", f)]));
        let mut solver = Dopri5::new(Tolerances::REFERENCE);
        let mut y = [0.0; 14];
        let mut worst: f64 = 0.0;
        for i in 1..t.len() {
            solver.integrate(&v, t[i - 1], t[i], &mut y).unwrap();
            worst = worst.max(max_displacement_diff(&y, &ys[i]));
        }
        assert!(
            worst < ADAPTIVE_REFERENCE_TOL,
            "{file}: adaptive differs by {worst:e} m"
        );
    }
}
