//! Reading a member's Poincaré sequence: is it periodic, and with what period.

use crate::model::{State, DOF};

/// The smallest k ≤ `max_period` with |p[j+k] − p[j]| ≤ `tol` in every
/// displacement for all j, or None (not settled to a period ≤ max_period).
pub fn period_of(points: &[State], max_period: usize, tol: f64) -> Option<usize> {
    (1..=max_period.min(points.len().saturating_sub(1))).find(|&k| {
        points
            .iter()
            .zip(&points[k..])
            .all(|(a, b)| (0..DOF).all(|i| (a[i] - b[i]).abs() <= tol))
    })
}

/// Per-displacement (min, max) over a set of points.
pub fn bounding_box<'a>(points: impl IntoIterator<Item = &'a State>) -> [(f64, f64); DOF] {
    let mut bx = [(f64::INFINITY, f64::NEG_INFINITY); DOF];
    for p in points {
        for (b, q) in bx.iter_mut().zip(p) {
            *b = (b.0.min(*q), b.1.max(*q));
        }
    }
    bx
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(v: f64) -> State {
        let mut s = [0.0; 14];
        s[0] = v;
        s
    }

    #[test]
    fn finds_the_smallest_period() {
        let two: Vec<State> = (0..10)
            .map(|j| pt(if j % 2 == 0 { 1.0 } else { 2.0 }))
            .collect();
        assert_eq!(period_of(&two, 8, 1e-9), Some(2));
        let one: Vec<State> = (0..10).map(|_| pt(0.5)).collect();
        assert_eq!(period_of(&one, 8, 1e-9), Some(1));
        let drift: Vec<State> = (0..10).map(|j| pt(j as f64)).collect();
        assert_eq!(period_of(&drift, 8, 1e-9), None);
    }
}
