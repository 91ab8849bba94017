//! Newton shooting for periodic orbits and their Floquet multipliers,
//! against independent evidence: a long plain run settles onto the stable
//! orbit shooting finds; the unforced car's only orbit is its rest state,
//! whose multipliers are exp(λT) of the linearisation's eigenvalues; in the
//! sweep's period-2 band the period-1 orbit exists but is unstable through a
//! multiplier beyond −1 (a period doubling), while the period-2 orbit is
//! stable.

use fullcar::analysis::orbit::{OrbitError, OrbitRequest, Stability};
use fullcar::analysis::Steps;
use fullcar::integrate::{rk4_period, StepGrid};
use fullcar::model::{Params, Vehicle, STATE_LEN};
use nalgebra::DMatrix;

fn request(params: Params, period: u32, transient: u32) -> OrbitRequest {
    OrbitRequest {
        params,
        initial: [0.0; STATE_LEN],
        steps: Steps::new(1e-3, 100, transient),
        period,
        max_iterations: 40,
    }
}

fn at(frequency: f64) -> Params {
    Params {
        frequency,
        ..Params::default()
    }
}

/// A plain run's state after many periods lies on the stable orbit within
/// the orbit's contraction over that run (measured: 2 Hz contracts by
/// orders of magnitude over 400 periods).
const SETTLED_TOL: f64 = 1e-9;

#[test]
fn a_long_run_settles_onto_the_stable_orbit_shooting_finds() {
    let p = at(2.0);
    let orbit = request(p, 1, 20).run().unwrap();
    assert_eq!(
        orbit.stability,
        Stability::Stable,
        "{:?}",
        orbit.multipliers
    );
    assert!(orbit.residual <= 1e-10, "{}", orbit.residual);
    assert!(orbit.multipliers.iter().all(|m| m.modulus < 1.0));
    let v = Vehicle::new(&p);
    let grid = StepGrid::new(2.0, 1e-3, 100).unwrap();
    let mut y = [0.0; STATE_LEN];
    for _ in 0..400 {
        rk4_period(&v, &grid, &mut y, |_, _| {});
    }
    let far = (0..STATE_LEN)
        .map(|i| (y[i] - orbit.fixed_point[i]).abs())
        .fold(0.0, f64::max);
    assert!(far <= SETTLED_TOL, "plain run {far:e} from the fixed point");
    // The contraction per period is the largest multiplier's modulus.
    assert!(
        orbit.multipliers[0].modulus < 0.99,
        "{:?}",
        orbit.multipliers[0]
    );
    // The dt/2 grid's orbit is within RK4's error of this one: small against
    // the orbit's size (rates included).
    let size = orbit.fixed_point.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(
        orbit.fixed_point_error < 1e-3 * size,
        "{} of {size}",
        orbit.fixed_point_error
    );
}

#[test]
fn the_rest_state_of_the_unforced_car_has_the_linearisations_multipliers() {
    let p = Params {
        amplitude: 0.0,
        c_sdf: 1000.0,
        c_sdr: 1000.0,
        ..at(2.0)
    };
    let orbit = request(p, 1, 0).run().unwrap();
    assert!(
        orbit.fixed_point.iter().all(|x| x.abs() < 1e-12),
        "{:?}",
        orbit.fixed_point
    );
    let v = Vehicle::new(&p);
    let a = v.jacobian(0.0, &[0.0; STATE_LEN]);
    let a = DMatrix::from_fn(STATE_LEN, STATE_LEN, |i, k| a[i][k]);
    let mut moduli: Vec<f64> = a
        .complex_eigenvalues()
        .iter()
        .map(|l| (l.re * 0.5).exp()) // |exp(λT)| = exp(Re λ · T), T = 0.5 s
        .collect();
    moduli.sort_by(|x, y| y.total_cmp(x));
    for (m, want) in orbit.multipliers.iter().zip(&moduli) {
        // RK4's stability polynomial against exp over 500 steps (see tangent.rs).
        assert!((m.modulus - want).abs() < 1e-4, "{} vs {want}", m.modulus);
    }
    assert_eq!(orbit.stability, Stability::Stable);
}

#[test]
fn in_the_period_two_band_period_one_is_unstable_by_a_period_doubling() {
    // 4.6 Hz lies in the sweep's period-2 band (4.40-4.95 Hz up and down).
    let p = at(4.6);
    let two = request(p, 2, 300).run().unwrap();
    assert_eq!(two.stability, Stability::Stable, "{:?}", two.multipliers);
    let one = request(p, 1, 300).run().unwrap();
    assert_eq!(one.stability, Stability::Unstable, "{:?}", one.multipliers);
    let flip = one.multipliers[0];
    assert!(
        flip.value.re < -1.0 && flip.value.im.abs() < 1e-9,
        "the leading multiplier is real and beyond -1: {flip:?}"
    );
    // A longer run says the same: started 1e-9 from the period-1 orbit it
    // leaves it (by the leading multiplier's rate), and settles on a
    // 2-cycle, not on the period-1 orbit.
    let v = Vehicle::new(&p);
    let grid = StepGrid::new(4.6, 1e-3, 100).unwrap();
    let mut y = one.fixed_point;
    y[0] += 1e-9;
    let dist = |a: &[f64; STATE_LEN], b: &[f64; STATE_LEN]| {
        (0..STATE_LEN)
            .map(|i| (a[i] - b[i]).abs())
            .fold(0.0, f64::max)
    };
    for _ in 0..1000 {
        rk4_period(&v, &grid, &mut y, |_, _| {});
    }
    assert!(
        dist(&y, &one.fixed_point) > 1e-3,
        "the run stays on the 'unstable' orbit"
    );
    let mut once = y;
    rk4_period(&v, &grid, &mut once, |_, _| {});
    let mut twice = once;
    rk4_period(&v, &grid, &mut twice, |_, _| {});
    assert!(
        dist(&twice, &y) < 1e-6 && dist(&once, &y) > 1e-3,
        "a 2-cycle"
    );
    // The period-2 orbit's points are not the period-1 orbit's.
    let apart = (0..STATE_LEN)
        .map(|i| (two.fixed_point[i] - one.fixed_point[i]).abs())
        .fold(0.0, f64::max);
    assert!(apart > 1e-3, "{apart}");
}

#[test]
fn shooting_that_cannot_succeed_says_how_far_it_got() {
    let mut r = request(at(2.0), 1, 0);
    r.max_iterations = 1;
    r.initial[0] = 0.3;
    match r.run() {
        Err(OrbitError::NoConvergence {
            iterations,
            start,
            best,
            ..
        }) => {
            assert_eq!(iterations, 1);
            assert!(best < start, "{best} {start}");
        }
        other => panic!("expected no convergence, got {other:?}"),
    }
    assert!(
        request(at(2.0), 33, 0).run().is_err(),
        "longer than the verdicts test"
    );
    let e = request(at(2.0), 0, 0).run().unwrap_err();
    assert!(e.to_string().contains("must be 1 to 32"), "{e}");
}
