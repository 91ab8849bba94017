//! The vehicle model against known answers: equilibrium, RK4 convergence to
//! the adaptive reference, linear natural frequencies, symmetry and energy.

use super::common::*;
use fullcar::integrate::{rk4_period, Dopri5, StepGrid, Tolerances};
use fullcar::model::{State, Vehicle};
use nalgebra::{DMatrix, SymmetricEigen};

/// A = 0 from rest: the static deflections cancel gravity term by term.
const REST_TOL: f64 = 1e-12;
/// Roll and left-right differences when the problem is left-right symmetric.
const SYMMETRY_TOL: f64 = 1e-12;
/// Relative energy drift of RK4 without damping or forcing.
const ENERGY_TOL: f64 = 1e-6;
/// Linear natural frequencies from the free response against nalgebra.
const FREQUENCY_TOL: f64 = 0.005;
/// RK4 is fourth order: halving dt divides the error by 16 ± 3.
const CONVERGENCE_RATIO: (f64, f64) = (13.0, 19.0);
/// RK4 at default dt_max against the adaptive reference at 6 Hz.
const RK4_VS_ADAPTIVE_TOL: f64 = 1e-6;

#[test]
fn rest_stays_at_rest_without_road_input() {
    let p = params_with(&[("amplitude", 0.0)]);
    let grid = StepGrid::new(p.frequency, 1e-3, 100).unwrap();
    let periods = (100.0 * p.frequency) as u32;
    let v = Vehicle::new(&p);
    let mut y = [0.0; 14];
    let mut worst: f64 = 0.0;
    for _ in 0..periods {
        rk4_period(&v, &grid, &mut y, |_, y| {
            worst = worst.max(y.iter().fold(0.0, |m, x| m.max(x.abs())));
        });
    }
    assert!(periods as f64 / p.frequency >= 100.0 - 1e-9);
    assert!(worst < REST_TOL, "drifted by {worst:e}");
}

fn adaptive_period_ends(p: &fullcar::model::Params, y0: State, periods: u32) -> Vec<State> {
    let v = Vehicle::new(p);
    let mut solver = Dopri5::new(Tolerances::REFERENCE);
    let mut y = y0;
    let mut out = vec![y];
    for k in 0..periods {
        let t = p.period();
        solver
            .integrate(&v, k as f64 * t, (k + 1) as f64 * t, &mut y)
            .unwrap();
        out.push(y);
    }
    out
}

#[test]
fn rk4_converges_at_fourth_order() {
    // A smooth period-1 case: 2 Hz and a 5 mm road, so no spring deflection
    // reaches zero (where |d|^n is not smooth), one damping coefficient per axle
    // (the tension/compression switch makes the force's derivative jump), and
    // linear suspension springs beside the 1.25-power tires: with both power
    // laws on, two error terms nearly cancel and the ratio reaches 16 only
    // below dt = 1e-3 (measured: 12, 13, 15 for n = 100, 200, 400).
    let p = params_with(&[
        ("frequency", 2.0),
        ("amplitude", 0.005),
        ("c_sdf", 1000.0),
        ("c_sdr", 1000.0),
        ("n_sf", 1.0),
        ("n_sr", 1.0),
    ]);
    let periods = 10;
    let reference = adaptive_period_ends(&p, [0.0; 14], periods);
    let error = |n: u32| {
        let grid = StepGrid::new(2.0, 1.0, n).unwrap();
        let ends = rk4_period_ends(&p, &grid, [0.0; 14], periods);
        ends.iter()
            .zip(&reference)
            .map(|(a, b)| max_displacement_diff(a, b))
            .fold(0.0, f64::max)
    };
    let (coarse, fine) = (error(100), error(200));
    let ratio = coarse / fine;
    assert!(
        ratio > CONVERGENCE_RATIO.0 && ratio < CONVERGENCE_RATIO.1,
        "errors {coarse:e} and {fine:e}: ratio {ratio}"
    );
}

#[test]
fn rk4_at_defaults_agrees_with_adaptive_at_6hz() {
    let p = params_with(&[("frequency", 6.0)]);
    let grid = StepGrid::new(6.0, 1e-3, 100).unwrap();
    let rk4 = rk4_period_ends(&p, &grid, [0.0; 14], 20);
    let reference = adaptive_period_ends(&p, [0.0; 14], 20);
    let worst = rk4
        .iter()
        .zip(&reference)
        .map(|(a, b)| max_displacement_diff(a, b))
        .fold(0.0, f64::max);
    assert!(worst < RK4_VS_ADAPTIVE_TOL, "RK4 differs by {worst:e} m");
}

/// The linearised mass and stiffness matrices, derived from the parameters
/// independently of the right-hand side.
fn linear_mass_stiffness(p: &fullcar::model::Params) -> (Vec<f64>, DMatrix<f64>) {
    let h = p.s / 2.0;
    let lat = [h, -h, h, -h];
    let lon = [-p.a, -p.a, p.b, p.b];
    let ks = [p.k_sf, p.k_sf, p.k_sr, p.k_sr];
    let kt = [p.k_usf, p.k_usf, p.k_usr, p.k_usr];
    let mut k = DMatrix::zeros(7, 7);
    for c in 0..4 {
        let mut g = [0.0; 7];
        g[0] = 1.0;
        g[1] = lat[c];
        g[2] = lon[c];
        g[3 + c] = -1.0;
        for i in 0..7 {
            for j in 0..7 {
                k[(i, j)] += ks[c] * g[i] * g[j];
            }
        }
        k[(3 + c, 3 + c)] += kt[c];
    }
    let m = vec![p.m_s, p.i_phi, p.i_theta, p.m_uf, p.m_uf, p.m_ur, p.m_ur];
    (m, k)
}

/// Mean period of the zero crossings of coordinate `j` in the free response.
fn measured_frequency(v: &Vehicle, grid: &StepGrid, y0: State, j: usize, periods: u32) -> f64 {
    let mut y = y0;
    let mut crossings = Vec::new();
    let mut prev = (0.0, y0[j]);
    for p in 0..periods {
        rk4_period(v, grid, &mut y, |k, y| {
            let t = p as f64 * grid.period + k as f64 * grid.dt;
            if prev.1.signum() != y[j].signum() && y[j] != 0.0 {
                crossings.push(prev.0 + (t - prev.0) * prev.1 / (prev.1 - y[j]));
            }
            prev = (t, y[j]);
        });
    }
    let n = crossings.len();
    assert!(n >= 10, "only {n} zero crossings");
    (n - 1) as f64 / (2.0 * (crossings[n - 1] - crossings[0]))
}

#[test]
fn linear_limit_natural_frequencies_match_eigenvalues() {
    let p = fullcar::model::Params {
        d_n: 0.0,
        amplitude: 0.0,
        frequency: 1.0,
        ..linear_params()
    };
    let (m, k) = linear_mass_stiffness(&p);
    let inv_sqrt_m = DMatrix::from_fn(7, 7, |i, j| if i == j { 1.0 / m[i].sqrt() } else { 0.0 });
    let eig = SymmetricEigen::new(&inv_sqrt_m * &k * &inv_sqrt_m);
    let v = Vehicle::new(&p);
    let grid = StepGrid::new(1.0, 2e-4, 100).unwrap();
    for mode in 0..7 {
        let expected = eig.eigenvalues[mode].sqrt() / (2.0 * std::f64::consts::PI);
        let shape = &inv_sqrt_m * eig.eigenvectors.column(mode);
        let j = shape.iamax();
        let scale = 1e-4 / shape[j].abs();
        let mut y0 = [0.0; 14];
        for i in 0..7 {
            y0[i] = scale * shape[i];
        }
        let periods = (30.0 / expected).ceil() as u32;
        let measured = measured_frequency(&v, &grid, y0, j, periods);
        let rel = (measured - expected).abs() / expected;
        assert!(
            rel < FREQUENCY_TOL,
            "mode {mode}: measured {measured} Hz, eigenvalue gives {expected} Hz"
        );
    }
}

#[test]
fn symmetric_road_and_state_keep_roll_at_zero() {
    let p = params_with(&[("beta", 0.0)]);
    let v = Vehicle::new(&p);
    let grid = StepGrid::new(p.frequency, 1e-3, 100).unwrap();
    let mut y = [0.0; 14];
    y[0] = 0.01;
    y[2] = 0.004;
    y[3] = 0.002;
    y[4] = 0.002;
    y[5] = -0.001;
    y[6] = -0.001;
    y[9] = 0.03;
    let mut worst: f64 = 0.0;
    for _ in 0..40 {
        rk4_period(&v, &grid, &mut y, |_, y| {
            let lr = [
                y[1],
                y[8],
                y[3] - y[4],
                y[5] - y[6],
                y[10] - y[11],
                y[12] - y[13],
            ];
            worst = lr.iter().fold(worst, |m, x| m.max(x.abs()));
        });
    }
    assert!(y[0].abs() > 1e-3, "the test must actually move the car");
    assert!(worst < SYMMETRY_TOL, "asymmetry {worst:e}");
}

#[test]
fn energy_is_conserved_without_damping_and_road() {
    let p = params_with(&[("d_n", 0.0), ("amplitude", 0.0), ("frequency", 1.0)]);
    let v = Vehicle::new(&p);
    let grid = StepGrid::new(1.0, 2e-4, 100).unwrap();
    let mut y = [0.0; 14];
    y[0] = 0.02;
    y[1] = 0.01;
    y[2] = -0.01;
    y[3] = 0.005;
    y[6] = -0.004;
    y[8] = 0.05;
    let e0 = v.energy(&y);
    assert!(e0 > 1.0, "displaced state has energy {e0}");
    let mut worst: f64 = 0.0;
    for _ in 0..10 {
        rk4_period(&v, &grid, &mut y, |_, y| {
            worst = worst.max((v.energy(y) - e0).abs() / e0);
        });
    }
    assert!(worst < ENERGY_TOL, "relative energy drift {worst:e}");
}
