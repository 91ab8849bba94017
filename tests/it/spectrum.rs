//! The Lyapunov spectrum by repeated QR against independent evidence: on a
//! stable periodic orbit the exponents are ln|μ|/T of the Floquet
//! multipliers shooting finds; in the paper's chaotic setting the largest
//! one is the exponent of the shadow-member method; always their sum is the
//! time average of the Jacobian's trace (Liouville).

use fullcar::analysis::orbit::OrbitRequest;
use fullcar::analysis::Steps;
use fullcar::integrate::lyapunov::{largest_lyapunov, CONFIDENCE_SIGMAS};
use fullcar::integrate::spectrum::lyapunov_spectrum;
use fullcar::integrate::StepGrid;
use fullcar::model::{Params, Vehicle, STATE_LEN};

/// How far the exponents' sum may lie from the trace's time average: the
/// discrete map's volume change is exact (Σ ln|R_ii| = ln|det M|) and RK4's
/// determinant matches exp ∫ tr J to its truncation error, but tr J jumps
/// where a damper switches between extension and compression, and the
/// trapezoid rule misplaces at most half a step of each jump. Two switches
/// per corner and period (a periodic or near-periodic response) bound the
/// error by 8 · dt/2 · (largest jump) per period (1/s). Measured: 1.1e-3 at
/// 3.4 Hz over 1500 periods and 1.5e-2 at 2 Hz over 400, within the bound.
fn sum_tolerance(v: &Vehicle, grid: &StepGrid) -> f64 {
    let p = &v.params;
    let jump = (0..4)
        .map(|c| {
            (v.c_ext[c] - v.c_comp[c]).abs()
                * (1.0 / p.m_s
                    + v.half_s * v.half_s / p.i_phi
                    + v.lon[c] * v.lon[c] / p.i_theta
                    + 1.0 / v.mu[c])
        })
        .fold(0.0, f64::max);
    8.0 * 0.5 * grid.dt * jump / grid.period
}

#[test]
fn on_a_stable_orbit_the_exponents_are_the_floquet_exponents() {
    let p = Params {
        frequency: 2.0,
        ..Params::default()
    };
    let orbit = OrbitRequest {
        params: p,
        initial: [0.0; STATE_LEN],
        steps: Steps::new(1e-3, 100, 20),
        period: 1,
        max_iterations: 40,
    }
    .run()
    .unwrap();
    let grid = StepGrid::new(2.0, 1e-3, 100).unwrap();
    let v = Vehicle::new(&p);
    let s = lyapunov_spectrum(&v, &grid, orbit.fixed_point, 50, 400, 10.0);
    assert_eq!(s.failed_at, None);
    assert_eq!(s.trace.len(), 400);
    let floquet: Vec<f64> = orbit
        .multipliers
        .iter()
        .map(|m| m.modulus.ln() / grid.period)
        .collect();
    // QR's exponents are the time averages of ln |R_ii|: a complex pair
    // turns the frame within its plane and two close exponents exchange
    // growth until the frame has separated them, which adds a bounded
    // amount to the sums, so only the sum of the leading k is compared, at
    // the k where the next exponent lies a gap g below with g·t ≥ 50 over
    // the recorded time t, allowing 1e-3 a unit plus 2/(g·t).
    let time = 400.0 * grid.period;
    let mut sums = (0.0, 0.0);
    let mut compared = 0;
    for k in 0..STATE_LEN {
        sums.0 += s.exponents[k].value;
        sums.1 += floquet[k];
        let gap = floquet
            .get(k + 1)
            .map_or(f64::INFINITY, |next| floquet[k] - next);
        if gap * time >= 50.0 {
            let allowed = 1e-3 * (k + 1) as f64 + 2.0 / (gap * time);
            assert!(
                (sums.0 - sums.1).abs() <= allowed,
                "the leading {} exponents sum to {} against Floquet's {} (allowed {allowed:e})",
                k + 1,
                sums.0,
                sums.1
            );
            compared += 1;
        }
    }
    assert!(compared >= 3, "{floquet:?}");
    let sum: f64 = s.exponents.iter().map(|e| e.value).sum();
    let tol = sum_tolerance(&v, &grid);
    assert!(
        (sum - s.trace_mean).abs() <= tol,
        "sum {sum} vs trace {} (allowed {tol})",
        s.trace_mean
    );
    assert!(s.exponents.iter().all(|e| e.value < 0.0));
}

#[test]
fn in_the_chaotic_setting_the_largest_is_the_shadow_methods_exponent() {
    let p = Params::default(); // 3.4 Hz, A = 0.08 m: chaotic (MODEL.md)
    let v = Vehicle::new(&p);
    let grid = StepGrid::new(p.frequency, 1e-3, 100).unwrap();
    let s = lyapunov_spectrum(&v, &grid, [0.0; STATE_LEN], 100, 1500, 10.0);
    assert_eq!(s.failed_at, None);
    let shadow = largest_lyapunov(
        &v,
        [0.0; STATE_LEN],
        grid.dt,
        grid.steps_per_period,
        100,
        1500,
        1e-8,
    );
    let top = s.exponents[0];
    let allowed = CONFIDENCE_SIGMAS * (top.se.powi(2) + shadow.se.powi(2)).sqrt();
    assert!(top.value > 0.0, "{top:?}");
    assert!(
        (top.value - shadow.value).abs() <= allowed,
        "QR {} ± {} vs shadow {} ± {}",
        top.value,
        top.se,
        shadow.value,
        shadow.se
    );
    let sum: f64 = s.exponents.iter().map(|e| e.value).sum();
    let tol = sum_tolerance(&v, &grid);
    assert!(
        (sum - s.trace_mean).abs() <= tol,
        "sum {sum} vs trace {} (allowed {tol})",
        s.trace_mean
    );
    eprintln!(
        "QR {top:?} shadow {shadow:?} sum {sum} trace {}",
        s.trace_mean
    );
}
