//! The rounding floor of an engine's Poincaré returns, and the distance a
//! member whose returns sit at that floor may be stated to have from its
//! cycle. Returns stop shrinking at the floor, so they no longer show how
//! far the member is: a cycle that attracts at ρ per k periods holds the
//! member (and the engine's own rounded cycle) about r / (1 − ρ) from the
//! exact cycle on the grid. In f32 that factor is what matters (an orbit
//! with |μ| = 0.94 multiplies its floor by 17); in f64 the floor is 1e-12 of
//! the orbit, far below any integration error, and is stated as it is.

use super::verdict::{block_returns, k_map_rate, Groups};
use crate::model::State;

/// Where an engine's returns stop shrinking, relative to the orbit's size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floor {
    /// Returns at or below this fraction of a group's size are at the floor.
    pub rel: f64,
    /// Whether a member at the floor is stated r / (1 − ρ) from its cycle
    /// (and so needs ρ), or r (a floor far below any integration error).
    pub amplified: bool,
}

/// f64: 1e-12 of the orbit's size (rounding at 1.1e-16 over a few hundred
/// steps stays well below it), stated as it is.
pub const FLOOR_F64: Floor = Floor {
    rel: 1e-12,
    amplified: false,
};
/// f32: 1e-5 of the orbit's size (rounding at 1.2e-7 accumulates about √n
/// of that over a period of n steps), amplified by the orbit's 1/(1 − ρ).
pub const FLOOR_F32: Floor = Floor {
    rel: 1e-5,
    amplified: true,
};

/// An earlier block shows the descent to the floor where its returns are
/// at least this many times the last block's: the last block's rounding
/// then inflates the ratio of the two by at most its own share, so the
/// contraction read from them can only be overstated.
pub const DESCENT_MARGIN: f64 = 10.0;

/// The k-map's contraction shown by the window's descent to the floor: the
/// slowest rate between the last block of returns and any earlier block
/// whose returns are [`DESCENT_MARGIN`] times larger in a group. None where
/// no block in the window is that far above the last (the member reached
/// the floor before the window began).
pub fn descent(points: &[State], k: usize) -> Option<f64> {
    let last = block_returns(points, k, 0)?;
    let mut rho: Option<f64> = None;
    let mut b = 1;
    while let Some(earlier) = block_returns(points, k, b) {
        for (l, e) in last.iter().zip(earlier) {
            if e.is_finite() && e > 0.0 && e >= DESCENT_MARGIN * l {
                let r = k_map_rate(l / e, k, b);
                rho = Some(rho.map_or(r, |x: f64| x.max(r)));
            }
        }
        b += 1;
    }
    rho
}

/// The k-map's contraction from the orbit's largest Lyapunov exponent
/// measured on it: exp(λ_upper k T), with λ_upper its upper confidence
/// bound; None unless that bound is negative (the orbit is not shown to
/// attract).
pub fn from_exponent(upper: f64, k: usize, period: f64) -> Option<f64> {
    (upper < 0.0).then(|| (upper * k as f64 * period).exp())
}

/// How far a member at the floor is from its cycle, per group: r / (1 − ρ)
/// for an amplified floor, with ρ the slowest of what the window's descent
/// and the orbit's exponent show (`orbit`); r for one that is not. None
/// where the floor is amplified and neither shows ρ.
pub fn floor_distance(floor: Floor, last: Groups, rho: Option<f64>) -> Option<Groups> {
    if !floor.amplified {
        return Some(last);
    }
    let rho = rho.filter(|r| *r < 1.0)?;
    Some(last.map(|r| r / (1.0 - rho)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::STATE_LEN;

    /// A member descending at ρ per period onto a cycle at 0.1, its
    /// returns flattening at `noise`.
    fn descending(rho: f64, n: usize, noise: f64) -> Vec<State> {
        (0..n)
            .map(|j| {
                let mut s = [0.0; STATE_LEN];
                let wobble = if j % 2 == 0 { noise } else { -noise };
                s[0] = 0.1 + 1e-3 * rho.powi(j as i32) + wobble;
                s[7] = 0.2;
                s
            })
            .collect()
    }

    #[test]
    fn the_descent_shows_the_contraction_and_never_understates_it() {
        let rho = 0.94;
        let p = descending(rho, 300, 1e-9);
        let seen = descent(&p, 1).expect("the descent is in the window");
        assert!(seen >= rho - 1e-9 && seen < 0.99, "{seen}");
    }

    #[test]
    fn a_member_at_the_floor_throughout_shows_no_contraction() {
        let flat = descending(0.0, 64, 1e-9);
        assert_eq!(descent(&flat, 1), None);
        assert_eq!(floor_distance(FLOOR_F32, [1e-9, 0.0], None), None);
        // f64's floor is stated as it is.
        assert_eq!(
            floor_distance(FLOOR_F64, [1e-9, 0.0], None),
            Some([1e-9, 0.0])
        );
    }

    #[test]
    fn an_amplified_floor_follows_the_orbits_contraction() {
        let d = floor_distance(FLOOR_F32, [1e-7, 2e-7], Some(0.94)).unwrap();
        assert!((d[0] - 1e-7 / 0.06).abs() < 1e-12 && (d[1] - 2e-7 / 0.06).abs() < 1e-12);
        assert_eq!(floor_distance(FLOOR_F32, [1e-7, 0.0], Some(1.0)), None);
    }

    #[test]
    fn only_a_negative_exponent_bounds_the_contraction() {
        let rho = from_exponent(-0.2, 2, 0.25).unwrap();
        assert!((rho - (-0.1f64).exp()).abs() < 1e-15);
        assert_eq!(from_exponent(0.0, 1, 0.25), None);
        assert_eq!(from_exponent(0.01, 1, 0.25), None);
    }
}
