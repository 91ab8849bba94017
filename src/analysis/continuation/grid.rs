//! The discretisation error of a located bifurcation. Its value is that of
//! the RK4 map on the step grid (dt_max, fewest steps); the map on a finer
//! grid has the bifurcation elsewhere. The same local fit locates it on the
//! dt grid, on the dt/2 grid and, where those two differ by more than the
//! location's width, on the dt/4 grid:
//! - a fold: the vertex of the parabola through three points of the
//!   branch on slices across its tangent there (arclength −h, 0, +h),
//!   centred again on the vertex until it lies within them; h from
//!   [`FOLD_WIDTHS`], the first that holds (a flat fold's parameter drops
//!   too little over a short h for the corrector's accuracy);
//! - a period doubling or a Neimark–Sacker point: the zero of the
//!   critical multiplier's |μ| − 1 along the branch, by secant steps from
//!   two slices ±h.
//!
//! The error of the stated value follows by Richardson's rule: with three
//! grids, from the observed order where the differences shrink with one
//! sign (their ratio at least [`MIN_RATIO`]), else as twice the largest
//! difference; with two, from RK4's fourth order (the factor 16/15); never
//! below the width. (On this model the observed ratios run from below 1 to
//! about 20, not RK4's 16: the dampers' |v|^n is not smooth at v = 0.)

use crate::analysis::maps::PeriodMaps;
use nalgebra::DVector;

use super::branch::{critical_of, ContinuationRequest, GridError, Kind};
use super::corrector::split;
use super::locate::vertex;

/// The differences between grids count as shrinking with the step where
/// each is at most 1/this of the one before (an observed order above 1).
pub const MIN_RATIO: f64 = 2.0;
/// The half-widths (scaled arclength) a fold's fit tries, in order.
pub const FOLD_WIDTHS: [f64; 3] = [1e-3, 4e-3, 1.6e-2];
/// Times a fold's three samples are centred again on their vertex.
const FOLD_RECENTRES: usize = 3;
/// Secant steps of the multiplier's zero.
const SECANT_STEPS: usize = 4;

impl ContinuationRequest {
    /// This request on a grid `factor` times finer.
    fn finer(&self, factor: u32) -> ContinuationRequest {
        ContinuationRequest {
            dt_max: self.dt_max / f64::from(factor),
            min_steps: self.min_steps.saturating_mul(factor),
            ..self.clone()
        }
    }

    /// The parameter on this request's grid of the `kind` bifurcation near
    /// `x` (scaled unit tangent `tangent` there, arclength scale `scale`),
    /// by the local fit with half-width `h`.
    fn fitted(
        &self,
        maps: &dyn PeriodMaps,
        kind: Kind,
        (x, tangent, scale): (&DVector<f64>, &DVector<f64>, &DVector<f64>),
        h: f64,
    ) -> Option<f64> {
        let at = |s: f64| {
            let predicted = x + tangent.component_mul(scale) * s;
            let c = self.correct(maps, &predicted, tangent, scale).ok()?;
            let mu = crate::analysis::orbit::eigenvalues(&c.monodromy);
            // |μ| − 1 of the multiplier the test watches (unused at a fold).
            let g = critical_of(kind, &mu).map(|m| m.norm() - 1.0);
            Some((split(&c.x).1, g))
        };
        if kind == Kind::Fold {
            // Centred again on the vertex until it lies within the samples.
            let mut centre = 0.0;
            for _ in 0..FOLD_RECENTRES {
                let samples = [centre - h, centre, centre + h].map(|s| at(s).map(|x| (s, x.0)));
                let [Some(a), Some(b), Some(c)] = samples else {
                    return None;
                };
                let (s, value) = vertex([a, b, c])?;
                if (s - centre).abs() <= h {
                    return Some(value);
                }
                centre = s;
            }
            return None;
        }
        let (mut a, mut b) = ((-h, at(-h)?), (h, at(h)?));
        for _ in 0..SECANT_STEPS {
            let (ga, gb) = (a.1 .1?, b.1 .1?);
            let s = b.0 - gb * (b.0 - a.0) / (gb - ga);
            if !s.is_finite() {
                return None;
            }
            let done = (s - b.0).abs() <= 1e-6 * h;
            (a, b) = (b, (s, at(s)?));
            if done {
                break;
            }
        }
        Some(b.1 .0)
    }

    /// The grid error of the `kind` bifurcation located to `width` near `x`
    /// (see the module's header), fitted with the first of the half-widths
    /// `hs` that holds on the dt and dt/2 grids; None where none does.
    pub(super) fn grid_error(
        &self,
        maps: &dyn PeriodMaps,
        kind: Kind,
        near: (&DVector<f64>, &DVector<f64>, &DVector<f64>),
        hs: &[f64],
        width: f64,
    ) -> Option<GridError> {
        // The first half-width at which the fit holds on both grids (one
        // half-width for all grids, so the fit's own bias cancels).
        let on = |factor: u32, h: f64| self.finer(factor).fitted(maps, kind, near, h);
        let (h, l1, l2) = hs.iter().find_map(|&h| Some((h, on(1, h)?, on(2, h)?)))?;
        let d12 = (l1 - l2).abs();
        let quarter = if d12 > 2.0 * width {
            Some(on(4, h)?)
        } else {
            None
        };
        let (error, extrapolated) = match quarter {
            None => (16.0 / 15.0 * d12, None),
            Some(l4) => {
                // Signed: differences that change sign do not converge.
                let ratio = (l1 - l2) / (l2 - l4);
                if ratio >= MIN_RATIO && ratio.is_finite() {
                    let e = d12 * ratio / (ratio - 1.0);
                    (e, Some(l1 + (l2 - l1) * ratio / (ratio - 1.0)))
                } else {
                    (2.0 * d12.max((l1 - l4).abs()), None)
                }
            }
        };
        Some(GridError {
            half: l2,
            quarter,
            error: error.max(width),
            extrapolated,
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::analysis::continuation::decimals_for;

    #[test]
    fn a_value_is_quoted_down_to_its_errors_first_digit() {
        assert_eq!(decimals_for(1.7e-3), 3);
        assert_eq!(decimals_for(3.1e-4), 4);
        assert_eq!(decimals_for(9.6e-5), 4); // rounds to 1e-4
        assert_eq!(decimals_for(5.1e-6), 6);
        assert_eq!(decimals_for(0.3), 1);
        assert_eq!(decimals_for(f64::NAN), 6);
    }
}
