//! The tangent dynamics against known answers: the analytic Jacobian against
//! central finite differences at random states (both contact modes, general
//! exponents), the monodromy of the discrete period map against finite
//! differences of the map, and — at the equilibrium of the unforced car,
//! where the variational equation has the constant matrix A = ∂f/∂y — against
//! the closed form exp(A·T).

use super::common::Rng;
use fullcar::integrate::tangent::rk4_period_tangent;
use fullcar::integrate::{rk4_period, StepGrid};
use fullcar::model::jacobian::Jacobian;
use fullcar::model::params::TireContact;
use fullcar::model::{Params, State, Vehicle, STATE_LEN};
use nalgebra::DMatrix;

/// Largest difference of a finite-difference Jacobian entry from the
/// analytic one, relative to its row's largest entry: the central
/// difference's error is about h²·f‴ (h of 1e-6 of the state's scale), far
/// below this; a wrong term is of the row's own size.
const JACOBIAN_TOL: f64 = 1e-6;
/// The monodromy against finite differences of the period map: the same
/// measure over a whole period of 500 steps.
const MONODROMY_FD_TOL: f64 = 1e-5;
/// RK4's monodromy at the equilibrium against exp(A·T): the stability
/// polynomial of RK4 matches exp(hλ) to (hλ)⁵/120 a step; at h = 1 ms and the
/// wheel-hop rate |λ| ≈ 80 1/s that is 3e-8 a step, 2e-5 over 500 steps.
const MONODROMY_EXP_TOL: f64 = 1e-4;

/// Per-entry scale of the state, for perturbations.
fn scale(s: usize) -> f64 {
    match s {
        1 | 2 => 0.2,
        0 | 3..=6 => 0.1,
        8 | 9 => 2.0,
        _ => 1.0,
    }
}

fn random_case(rng: &mut Rng, i: usize) -> (Vehicle, f64, State) {
    let mut p = Params {
        frequency: 0.5 + 10.0 * rng.unit(),
        d_n: 0.3 + 1.5 * rng.unit(),
        ..Params::default()
    };
    if i % 2 == 1 {
        p.tire_contact = TireContact::Unilateral;
    }
    if i % 3 == 1 {
        (p.n_sf, p.n_sr, p.n_usf, p.n_usr) = (
            1.0 + rng.unit(),
            1.0 + rng.unit(),
            1.0 + rng.unit(),
            1.0 + rng.unit(),
        );
    }
    let y: State = std::array::from_fn(|s| rng.within(scale(s)));
    (Vehicle::new(&p), 2.0 * rng.unit(), y)
}

/// Whether a perturbation of `h` per unit scale would cross a point where
/// the right-hand side switches branch (a damper's rate or a gated tire's
/// force at zero) or a power law's slope changes fast (deflection near zero).
fn near_a_switch(v: &Vehicle, t: f64, y: &State) -> bool {
    let trig = fullcar::model::rhs::BodyTrig::of(y);
    let (d, d_dot) = v.deflections(&trig, y);
    let (r, r_dot) = v.road(v.road_phase(t));
    (0..4).any(|c| {
        let w = y[3 + c] - r[c] - v.delta_t[c];
        let tire = v.kt[c] * fullcar::model::rhs::signed_pow(w, v.nt[c])
            + v.ct[c] * (y[10 + c] - r_dot[c]);
        d_dot[c].abs() < 1e-3
            || (d[c] - v.delta_s[c]).abs() < 1e-3
            || w.abs() < 1e-3
            || (v.unilateral && tire.abs() < 1.0)
    })
}

fn rhs(v: &Vehicle, t: f64, y: &State) -> State {
    let mut dy = [0.0; STATE_LEN];
    v.derivative(t, y, &mut dy);
    dy
}

/// ∂f/∂y at `y` by central differences, each entry stepped by 1e-6 of its scale.
fn central_difference(y: &State, f: impl Fn(&State) -> State) -> Jacobian {
    let mut fd = [[0.0; STATE_LEN]; STATE_LEN];
    for k in 0..STATE_LEN {
        let h = 1e-6 * scale(k);
        let (mut up, mut down) = (*y, *y);
        up[k] += h;
        down[k] -= h;
        let (a, b) = (f(&up), f(&down));
        for r in 0..STATE_LEN {
            fd[r][k] = (a[r] - b[r]) / (2.0 * h);
        }
    }
    fd
}

/// Largest |a − b| of each row relative to that row's largest |b|.
fn worst_by_row(a: &Jacobian, b: &Jacobian) -> (f64, usize, usize) {
    let mut worst = (0.0, 0, 0);
    for i in 0..STATE_LEN {
        let row = b[i].iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
        for k in 0..STATE_LEN {
            let rel = (a[i][k] - b[i][k]).abs() / row;
            if rel.is_nan() || rel > worst.0 {
                worst = (rel, i, k);
            }
        }
    }
    worst
}

#[test]
fn the_jacobian_is_the_derivative_of_the_right_hand_side() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut checked = [0usize; 2];
    for i in 0..400 {
        let (v, t, y) = random_case(&mut rng, i);
        if near_a_switch(&v, t, &y) {
            continue;
        }
        let j = v.jacobian(t, &y);
        let fd = central_difference(&y, |x| rhs(&v, t, x));
        let (rel, r, k) = worst_by_row(&j, &fd);
        assert!(
            rel <= JACOBIAN_TOL,
            "case {i} ({:?}): entry ({r}, {k}) analytic {} finite-difference {} ({rel:e} of its row)",
            v.params.tire_contact,
            j[r][k],
            fd[r][k]
        );
        checked[v.unilateral as usize] += 1;
    }
    assert!(
        checked.iter().all(|&n| n >= 50),
        "too few cases away from a switch: {checked:?}"
    );
}

#[test]
fn the_monodromy_is_the_derivative_of_the_period_map() {
    let p = Params {
        frequency: 2.0,
        ..Params::default()
    };
    let v = Vehicle::new(&p);
    let grid = StepGrid::new(p.frequency, 1e-3, 100).unwrap();
    // A state on the forced response: a settled period-1 orbit's neighbourhood.
    let mut y = [0.0; STATE_LEN];
    for _ in 0..50 {
        rk4_period(&v, &grid, &mut y, |_, _| {});
    }
    let (end, m) = rk4_period_tangent(&v, &grid, &y);
    let mut plain = y;
    rk4_period(&v, &grid, &mut plain, |_, _| {});
    assert_eq!(
        end, plain,
        "the tangent integration moves the state as RK4 does"
    );
    let fd = central_difference(&y, |x| {
        let mut end = *x;
        rk4_period(&v, &grid, &mut end, |_, _| {});
        end
    });
    let (rel, r, k) = worst_by_row(&m, &fd);
    assert!(
        rel <= MONODROMY_FD_TOL,
        "({r}, {k}): {} vs {} ({rel:e})",
        m[r][k],
        fd[r][k]
    );
}

#[test]
fn at_the_equilibrium_the_monodromy_is_exp_of_a_t() {
    // The unforced car at rest; symmetric dampers, so the damper's switch at
    // zero rate does not matter; the linear limit (exponents 1) and the
    // paper's power laws.
    for exponents in [(1.0, 1.0), (1.5, 1.25)] {
        let p = Params {
            amplitude: 0.0,
            frequency: 2.0,
            c_sdf: 1000.0,
            c_sdr: 1000.0,
            n_sf: exponents.0,
            n_sr: exponents.0,
            n_usf: exponents.1,
            n_usr: exponents.1,
            ..Params::default()
        };
        let v = Vehicle::new(&p);
        let rest = [0.0; STATE_LEN];
        assert!(
            rhs(&v, 0.0, &rest).iter().all(|d| d.abs() < 1e-9),
            "rest is an equilibrium"
        );
        let grid = StepGrid::new(p.frequency, 1e-3, 100).unwrap();
        let (_, m) = rk4_period_tangent(&v, &grid, &rest);
        let a = v.jacobian(0.0, &rest);
        let a = DMatrix::from_fn(STATE_LEN, STATE_LEN, |i, k| a[i][k]);
        let exact = (a * grid.period).exp();
        let big = exact.iter().fold(0.0f64, |b, x| b.max(x.abs()));
        let worst = (0..STATE_LEN)
            .flat_map(|i| (0..STATE_LEN).map(move |k| (i, k)))
            .map(|(i, k)| (m[i][k] - exact[(i, k)]).abs() / big)
            .fold(0.0f64, f64::max);
        assert!(
            worst <= MONODROMY_EXP_TOL,
            "exponents {exponents:?}: {worst:e}"
        );
    }
}
