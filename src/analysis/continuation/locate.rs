//! Bifurcations between consecutive points: which tests changed sign, and
//! the bisection in arclength that locates each to [`LOCATE_REL`].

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
        for _ in 0..60 {
            let width = (p_hi.value - p_lo.value).abs();
            if width <= LOCATE_REL * p_lo.value.abs().max(1e-12) {
                break;
            }
            let mid = 0.5 * (lo + hi);
            let (p, c) = at(mid)?;
            if count(&p) == n_lo {
                (lo, p_lo) = (mid, p);
            } else {
                (hi, p_hi, c_hi) = (mid, p, c);
            }
        }
        let point = self.point(maps, &c_hi).ok()?;
        let b = Bifurcation {
            kind,
            value: 0.5 * (p_lo.value + p_hi.value),
            width: (p_hi.value - p_lo.value).abs(),
            point,
            index: 0,
        };
        Some((b, c_hi))
    }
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
