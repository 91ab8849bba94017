//! The rotation number of a closed-curve Poincaré section, by weighted
//! Birkhoff averages, and the test that excludes phase locking before a
//! member is called quasi-periodic.
//!
//! The section's displacements are projected on the plane of their two
//! leading principal axes; each period's turn about the centroid is
//! averaged with the weight exp(−1/(t(1 − t))) over the window's time t.
//! On a smooth torus such an average converges faster than any power of
//! the window's length (Das, Saiki, Sander & Yorke 2016), so the window's
//! two halves agree to many digits; a locked orbit still sliding along the
//! curve to its cycle has a rational rotation number p/q, and chaos has no
//! steady one. Locking of period up to [`LOCK_MAX_PERIOD`] is excluded when
//! no fraction with that denominator lies within the estimate's error.

use crate::model::{State, DOF};
use nalgebra::{SMatrix, SymmetricEigen};

/// Longest locked period the torus test excludes, and the longest period
/// the period test searches in a torus candidate's long window.
pub const LOCK_MAX_PERIOD: usize = 256;
/// Points in a torus candidate's long window: three times
/// [`LOCK_MAX_PERIOD`], so such a cycle repeats twice in it.
pub const LOCK_WINDOW: usize = 3 * LOCK_MAX_PERIOD;
/// The two halves' rotation numbers must agree within this (turns per
/// period) for the rotation number to count as measured: tori at 3.4 Hz
/// measured 7e-9 to 4e-7 over 768 periods, a curve that is not yet one (or
/// not one at all) 4e-5.
pub const ROTATION_CONVERGED: f64 = 1e-6;
/// The error ascribed to the whole window's rotation number, as a multiple
/// of its halves' difference (the halves, each half as long, converge less
/// far: this only widens the interval searched for a fraction).
pub const ROTATION_ERROR_FACTOR: f64 = 4.0;
/// A turn within this (radians) of half a turn from the mean turn makes
/// the projected angle ambiguous: the rotation is not measured.
pub const CUT_MARGIN: f64 = 0.1;

/// A section's rotation number (turns per period) and its error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    /// The whole window's weighted average, in absolute value (the
    /// projection's axes have no orientation).
    pub turns: f64,
    /// [`ROTATION_ERROR_FACTOR`] times the halves' difference (at least 1e-12).
    pub error: f64,
}

/// What the rotation test says of a closed-curve section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Locking {
    /// No fraction with denominator up to [`LOCK_MAX_PERIOD`] lies within
    /// the rotation number's error: locking up to that period is excluded.
    Excluded(Rotation),
    /// The rotation number is p/q within its error, q ≤ [`LOCK_MAX_PERIOD`]:
    /// the member may be locked onto (or still sliding to) a period-q cycle.
    Possible {
        /// Turns per q periods.
        p: i64,
        /// The period.
        q: u64,
    },
    /// The rotation number is not measured: too few points, a turn on the
    /// projection's cut, halves that disagree by more than
    /// [`ROTATION_CONVERGED`], or no turn about the centroid.
    Unmeasured,
}

/// The weighted Birkhoff average of `values` (weights exp(−1/(t(1 − t)))).
pub fn weighted_average(values: &[f64]) -> f64 {
    let n = values.len() as f64;
    let (mut sum, mut weights) = (0.0, 0.0);
    for (j, v) in values.iter().enumerate() {
        let t = (j as f64 + 0.5) / n;
        let w = (-1.0 / (t * (1.0 - t))).exp();
        sum += w * v;
        weights += w;
    }
    sum / weights
}

/// Each period's turn (radians) about the centroid in the plane of the
/// displacements' two leading principal axes, each taken within half a turn
/// of the mean turn; None where a turn lies within [`CUT_MARGIN`] of that cut.
pub fn turns(points: &[State]) -> Option<Vec<f64>> {
    let n = points.len();
    if n < 16 {
        return None;
    }
    let mut c = [0.0; DOF];
    for p in points {
        for i in 0..DOF {
            c[i] += p[i] / n as f64;
        }
    }
    let mut cov = SMatrix::<f64, DOF, DOF>::zeros();
    for p in points {
        let y = SMatrix::<f64, DOF, 1>::from_fn(|i, _| p[i] - c[i]);
        cov += y * y.transpose();
    }
    let eig = SymmetricEigen::new(cov);
    let mut order: Vec<usize> = (0..DOF).collect();
    order.sort_by(|a, b| eig.eigenvalues[*b].total_cmp(&eig.eigenvalues[*a]));
    let (u, v) = (
        eig.eigenvectors.column(order[0]),
        eig.eigenvectors.column(order[1]),
    );
    let angle = |p: &State| {
        let (mut x, mut y) = (0.0, 0.0);
        for i in 0..DOF {
            x += u[i] * (p[i] - c[i]);
            y += v[i] * (p[i] - c[i]);
        }
        y.atan2(x)
    };
    let raw: Vec<f64> = points
        .windows(2)
        .map(|w| angle(&w[1]) - angle(&w[0]))
        .collect();
    let (s, co) = raw
        .iter()
        .fold((0.0, 0.0), |(s, c), d| (s + d.sin(), c + d.cos()));
    let mean = s.atan2(co);
    let tau = std::f64::consts::TAU;
    let mut out = Vec::with_capacity(raw.len());
    for d in raw {
        // d within half a turn of the mean turn
        let w = (d - mean + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI;
        if std::f64::consts::PI - w.abs() < CUT_MARGIN {
            return None;
        }
        out.push(mean + w);
    }
    Some(out)
}

/// The section's rotation number, where its halves agree within
/// [`ROTATION_CONVERGED`].
pub fn rotation(points: &[State]) -> Option<Rotation> {
    let d = turns(points)?;
    let tau = std::f64::consts::TAU;
    let half = d.len() / 2;
    let whole = weighted_average(&d) / tau;
    let (a, b) = (
        weighted_average(&d[..half]) / tau,
        weighted_average(&d[d.len() - half..]) / tau,
    );
    let diff = (a - b).abs();
    // The projection's axes have no orientation: only |turns| is measured.
    (diff <= ROTATION_CONVERGED).then_some(Rotation {
        turns: whole.abs(),
        error: (ROTATION_ERROR_FACTOR * diff).max(1e-12),
    })
}

/// The fraction of smallest denominator q ≤ `max_q` in [lo, hi], if any.
pub fn simplest_fraction(lo: f64, hi: f64, max_q: u64) -> Option<(i64, u64)> {
    (1..=max_q).find_map(|q| {
        let p = (lo * q as f64).ceil();
        (p <= hi * q as f64).then_some((p as i64, q))
    })
}

/// The rotation test of a closed-curve section (see [`Locking`]).
pub fn locking(points: &[State]) -> Locking {
    let Some(r) = rotation(points) else {
        return Locking::Unmeasured;
    };
    match simplest_fraction(r.turns - r.error, r.turns + r.error, LOCK_MAX_PERIOD as u64) {
        // No turn about the centroid: the angle does not measure the rotation.
        Some((0, 1)) => Locking::Unmeasured,
        Some((p, q)) => Locking::Possible { p, q },
        None => Locking::Excluded(r),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::STATE_LEN;

    /// Points on a smooth closed curve turned by `omega` a period.
    fn curve(omega: f64, n: usize) -> Vec<State> {
        (0..n)
            .map(|j| {
                let a = std::f64::consts::TAU * omega * j as f64;
                let mut s = [0.0; STATE_LEN];
                s[0] = 0.1 + 0.02 * a.cos() + 0.004 * (2.0 * a).sin();
                s[3] = 0.05 + 0.01 * a.sin();
                s[5] = 0.003 * (3.0 * a).cos();
                s
            })
            .collect()
    }

    #[test]
    fn an_irrational_rotation_is_measured_to_many_digits_and_excludes_locking() {
        let omega = (5f64.sqrt() - 1.0) / 2.0 - 0.5; // 0.118…
        match locking(&curve(omega, LOCK_WINDOW)) {
            Locking::Excluded(r) => {
                assert!((r.turns - omega).abs() < 1e-7, "{r:?}");
                assert!(r.error < ROTATION_CONVERGED, "{r:?}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_locked_rotation_is_its_fraction() {
        // a period-76 cycle turning 9/76 a period, and one sliding to it
        assert_eq!(
            locking(&curve(9.0 / 76.0, LOCK_WINDOW)),
            Locking::Possible { p: 9, q: 76 }
        );
        assert_eq!(
            locking(&curve(-2.0 / 19.0, LOCK_WINDOW)),
            Locking::Possible { p: 2, q: 19 }
        );
    }

    #[test]
    fn noise_and_a_curve_that_does_not_wind_are_unmeasured() {
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let noise: Vec<State> = (0..LOCK_WINDOW)
            .map(|_| {
                let mut s = [0.0; STATE_LEN];
                s[0] = next();
                s[1] = next();
                s
            })
            .collect();
        assert_eq!(locking(&noise), Locking::Unmeasured);
        // back and forth along an arc: no turn about its centroid
        let arc: Vec<State> = (0..LOCK_WINDOW)
            .map(|j| {
                let a = 0.5 * (0.37 * j as f64).sin();
                let mut s = [0.0; STATE_LEN];
                s[0] = a.cos();
                s[1] = a.sin();
                s
            })
            .collect();
        assert_eq!(locking(&arc), Locking::Unmeasured);
    }

    #[test]
    fn the_simplest_fraction_in_an_interval() {
        assert_eq!(simplest_fraction(0.33, 0.34, 100), Some((1, 3)));
        assert_eq!(simplest_fraction(-0.0834, -0.0833, 100), Some((-1, 12)));
        assert_eq!(simplest_fraction(0.1180339, 0.1180341, 100), None);
    }
}
