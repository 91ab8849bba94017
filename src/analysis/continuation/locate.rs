//! Bifurcations between consecutive points: which tests changed sign, and
//! the bisection in arclength that locates each to [`LOCATE_REL`]. At a
//! fold the parameter turns, so both ends of a bracket lie on one side of
//! the fold's value and their difference says nothing of the distance to
//! it: there the value is the vertex of the parabola through the last
//! three samples, and the bisection goes on until the bracket about it
//! that holds both ends is [`LOCATE_REL`] wide.

use crate::analysis::maps::PeriodMaps;
use nalgebra::DVector;

use super::branch::{tests_of, Bifurcation, BranchPoint, ContinuationRequest, Kind, LOCATE_REL};
use super::corrector::Corrected;

impl ContinuationRequest {
    /// Locates a `kind` crossing between the point at `x` and the one an
    /// arclength `ds` along `tangent` (`ends`: those two points, already
    /// corrected), by bisection in arclength.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn locate(
        &self,
        maps: &dyn PeriodMaps,
        kind: Kind,
        x: &DVector<f64>,
        tangent: &DVector<f64>,
        scale: &DVector<f64>,
        ds: f64,
        (p_lo, (p_hi, c_hi)): (BranchPoint, (BranchPoint, Corrected)),
    ) -> Option<(Bifurcation, Corrected)> {
        let count = |p: &BranchPoint| {
            let (outside, minus, plus) = tests_of(&p.multipliers);
            match kind {
                Kind::Fold => usize::from(minus),
                Kind::PeriodDoubling => usize::from(plus),
                Kind::NeimarkSacker => outside,
            }
        };
        let at = |s: f64| -> Option<(BranchPoint, Corrected)> {
            let predicted = x + tangent.component_mul(scale) * s;
            let c = self.correct(maps, &predicted, tangent, scale).ok()?;
            Some((self.point(maps, &c).ok()?, c))
        };
        let (mut lo, mut hi) = (0.0, ds);
        let (mut p_lo, mut p_hi, mut c_hi) = (p_lo, p_hi, c_hi);
        let n_lo = count(&p_lo);
        // The sample each end replaced last: a fold's parabola needs three.
        let mut third: Option<(f64, f64)> = None;
        let mut turn = None;
        for _ in 0..60 {
            let width = (p_hi.value - p_lo.value).abs();
            let tol = LOCATE_REL * p_lo.value.abs().max(1e-12);
            turn = third.and_then(|t| {
                turning_point([(lo, p_lo.value), (hi, p_hi.value), t])
                    .filter(|_| kind == Kind::Fold)
            });
            let settled = match turn {
                Some(v) => 2.0 * (v - p_lo.value).abs().max((v - p_hi.value).abs()) <= tol,
                None => width <= tol,
            };
            if settled {
                break;
            }
            let mid = 0.5 * (lo + hi);
            let (p, c) = at(mid)?;
            if count(&p) == n_lo {
                third = Some((lo, p_lo.value));
                (lo, p_lo) = (mid, p);
            } else {
                third = Some((hi, p_hi.value));
                (hi, p_hi, c_hi) = (mid, p, c);
            }
        }
        let point = self.point(maps, &c_hi).ok()?;
        let (value, width) = match turn {
            // The parameter turns at a fold: the parabola's vertex, and a
            // bracket about it that holds both ends.
            Some(v) => (v, 2.0 * (v - p_lo.value).abs().max((v - p_hi.value).abs())),
            None => (
                0.5 * (p_lo.value + p_hi.value),
                (p_hi.value - p_lo.value).abs(),
            ),
        };
        let b = Bifurcation {
            kind,
            value,
            width,
            point,
            index: 0,
            grid: None,
        };
        Some((b, c_hi))
    }
}

/// Within this of the unit circle in modulus, a multiplier may cross it
/// and come back within a step whose ends show nothing.
pub const NEAR_CIRCLE: f64 = 0.2;
/// The most a step may change the modulus of a multiplier within
/// [`NEAR_CIRCLE`] of the unit circle (the moduli compared in order of
/// size): far enough from a crossing and back for both ends to show it.
pub const MODULUS_STEP: f64 = 0.05;

impl ContinuationRequest {
    /// Whether the step from `a` (real tangent `t_a`) to `b` (real tangent
    /// `t_b`) may hide an even number of crossings, which no test's sign
    /// would show:
    /// - two folds: the parameter's secant runs against its tangent at
    ///   both ends, so it turned twice;
    /// - a multiplier near the unit circle moved by more than
    ///   [`MODULUS_STEP`] in modulus, enough to have crossed and come back.
    ///
    /// Such a step is taken again at half its length, until none is hidden
    /// or the step is the smallest.
    pub(super) fn hides_crossings(
        (a, b): (&BranchPoint, &BranchPoint),
        (t_a, t_b): (&DVector<f64>, &DVector<f64>),
    ) -> bool {
        let l = crate::model::STATE_LEN;
        let secant = b.value - a.value;
        if secant * t_a[l] < 0.0 && secant * t_b[l] < 0.0 {
            return true;
        }
        let moduli = |p: &BranchPoint| {
            let mut m: Vec<f64> = p.multipliers.iter().map(|m| m.norm()).collect();
            m.sort_by(|x, y| y.total_cmp(x));
            m
        };
        let near = |m: f64| (m - 1.0).abs() <= NEAR_CIRCLE;
        moduli(a)
            .iter()
            .zip(moduli(b))
            .any(|(&x, y)| (near(x) || near(y)) && (x - y).abs() > MODULUS_STEP)
    }
}

/// Where the parameter turns, from three samples (arclength, parameter)
/// of the branch about a fold: the vertex of the parabola through them,
/// where that vertex lies between the outer two in arclength (None where
/// the parameter does not turn there: a branch point, through which it
/// goes on).
fn turning_point(samples: [(f64, f64); 3]) -> Option<f64> {
    let (s, value) = vertex(samples)?;
    let arclengths = samples.map(|x| x.0);
    let low = arclengths.iter().copied().fold(f64::INFINITY, f64::min);
    let high = arclengths.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (low..=high).contains(&s).then_some(value)
}

/// The vertex (arclength, parameter) of the parabola through three samples
/// (None where they lie on a line).
pub(super) fn vertex(samples: [(f64, f64); 3]) -> Option<(f64, f64)> {
    let [(s0, l0), (s1, l1), (s2, l2)] = samples;
    // Newton's divided differences: λ = l0 + a(s − s0) + b(s − s0)(s − s1),
    // so dλ/ds = a + b(2s − s0 − s1) = 0 at the vertex.
    let a = (l1 - l0) / (s1 - s0);
    let b = ((l2 - l1) / (s2 - s1) - a) / (s2 - s0);
    let s = 0.5 * (s0 + s1 - a / b);
    let value = l0 + a * (s - s0) + b * (s - s0) * (s - s1);
    (s.is_finite() && value.is_finite()).then_some((s, value))
}

/// The kinds whose counts outside the unit circle differ between `a` and `b`.
pub(super) fn crossings(a: &BranchPoint, b: &BranchPoint) -> Vec<Kind> {
    let (x, y) = (tests_of(&a.multipliers), tests_of(&b.multipliers));
    if x.0 == y.0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    if x.1 != y.1 {
        out.push(Kind::Fold);
    }
    if x.2 != y.2 {
        out.push(Kind::PeriodDoubling);
    }
    if out.is_empty() {
        out.push(Kind::NeimarkSacker);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::{turning_point, vertex};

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
    fn a_folds_value_is_the_vertex_even_where_both_ends_agree() {
        // λ = 4 − 2(s − 0.3)²: ends at s = 0.1 and 0.5 have one value.
        let l = |s: f64| 4.0 - 2.0 * (s - 0.3) * (s - 0.3);
        let v = turning_point([(0.1, l(0.1)), (0.5, l(0.5)), (0.2, l(0.2))]).unwrap();
        assert!((v - 4.0).abs() < 1e-12, "{v}");
        // Through a branch point the parameter goes on: no vertex inside.
        let m = |s: f64| 1.0 + s + 0.1 * s * s;
        assert_eq!(
            turning_point([(0.0, m(0.0)), (1.0, m(1.0)), (0.5, m(0.5))]),
            None
        );
        // Three samples on a line: none.
        assert_eq!(turning_point([(0.0, 1.0), (1.0, 2.0), (0.5, 1.5)]), None);
    }
}
