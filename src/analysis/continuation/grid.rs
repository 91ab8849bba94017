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

use super::branch::{ContinuationRequest, GridError, Kind, REAL_TOL};
use super::corrector::split;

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
            Some((split(&c.x).1, critical(kind, &mu)))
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
        let (h, l1, l2) = hs.iter().find_map(|&h| {
            let on = |factor: u32| self.finer(factor).fitted(maps, kind, near, h);
            Some((h, on(1)?, on(2)?))
        })?;
        let on = |factor: u32| self.finer(factor).fitted(maps, kind, near, h);
        let d12 = (l1 - l2).abs();
        let quarter = if d12 > 2.0 * width {
            Some(on(4)?)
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

/// The vertex (arclength, parameter) of the parabola through three
/// samples (None where they lie on a line).
fn vertex(samples: [(f64, f64); 3]) -> Option<(f64, f64)> {
    let [(s0, l0), (s1, l1), (s2, l2)] = samples;
    let a = (l1 - l0) / (s1 - s0);
    let b = ((l2 - l1) / (s2 - s1) - a) / (s2 - s0);
    let s = 0.5 * (s0 + s1 - a / b);
    let value = l0 + a * (s - s0) + b * (s - s0) * (s - s1);
    (s.is_finite() && value.is_finite()).then_some((s, value))
}

/// |μ| − 1 of the multiplier a `kind` bifurcation's test watches: the real
/// one nearest −1 at a period doubling, the complex one nearest the unit
/// circle at a Neimark–Sacker point (None at a fold, or where there is
/// none).
fn critical(kind: Kind, mu: &[nalgebra::Complex<f64>]) -> Option<f64> {
    let real = |m: &&nalgebra::Complex<f64>| m.im.abs() <= REAL_TOL * m.norm();
    let nearest = |a: &&nalgebra::Complex<f64>, b: &&nalgebra::Complex<f64>, to: f64| {
        (a.norm() - to).abs().total_cmp(&(b.norm() - to).abs())
    };
    match kind {
        Kind::Fold => None,
        Kind::PeriodDoubling => mu
            .iter()
            .filter(real)
            .filter(|m| m.re < 0.0)
            .min_by(|a, b| (a.re + 1.0).abs().total_cmp(&(b.re + 1.0).abs()))
            .map(|m| m.norm() - 1.0),
        Kind::NeimarkSacker => mu
            .iter()
            .filter(|m| !real(m))
            .min_by(|a, b| nearest(a, b, 1.0))
            .map(|m| m.norm() - 1.0),
    }
}

#[cfg(test)]
mod tests {
    use super::vertex;
    use crate::analysis::continuation::decimals_for;

    #[test]
    fn a_parabolas_vertex_lies_where_the_parameter_turns() {
        let l = |s: f64| 2.0 - 0.5 * (s + 0.3) * (s + 0.3);
        let (s, v) = vertex([(0.0, l(0.0)), (0.1, l(0.1)), (-0.1, l(-0.1))]).unwrap();
        assert!(
            (s + 0.3).abs() < 1e-12 && (v - 2.0).abs() < 1e-12,
            "{s} {v}"
        );
        assert_eq!(vertex([(0.0, 1.0), (1.0, 2.0), (2.0, 3.0)]), None);
    }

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
