//! Pseudo-arclength continuation of a period-k orbit over one parameter,
//! through folds, so the unstable branches between a sweep's jumps appear;
//! with the fold, period-doubling and Neimark–Sacker points along it.
//!
//! The unknowns are the orbit's state at phase zero and the parameter value
//! λ; the equations are P^k_λ(y) − y = 0 (the k-period map of the RK4 grid)
//! and the arclength condition. ∂/∂y is the exact monodromy of the discrete
//! map; ∂/∂λ a central difference of the map (relative step
//! [`PARAM_STEP`]). Each step predicts along the tangent and corrects by
//! Newton; the step grows after an easy correction and halves after a
//! failed one. A branch ends with a stated reason, never silently, and
//! where it would retrace itself (`retrace`: an even-period orbit meeting
//! the orbit of half its period, a closed curve back at its start) it
//! ends, so each bifurcation on it is listed once.
//!
//! Bifurcations are read from the multipliers at consecutive points (see
//! `tests_of`): where the number outside the unit circle changes, a sign
//! change of det(M − I) is a fold (or a branch point), of det(M + I) a
//! period doubling, and neither a Neimark–Sacker point. Each is then located by bisection in arclength until the
//! parameter is known to [`LOCATE_REL`] relative.
//!
//! Parts: [`branch`] (the request and what a branch holds), `corrector`
//! (Newton on the extended system, the tangent, each point's multipliers),
//! `locate` (the crossings between points and their bisection), `retrace`
//! (where a branch would go back over itself) and
//! `switch` (onto the period-2k branch at a doubling); here, the walk
//! along the branch.

pub mod branch;
mod corrector;
mod grid;
mod locate;
mod retrace;
mod switch;

pub use branch::{
    critical_of, decimals_for, quote, Bifurcation, Branch, BranchPoint, ContinuationError,
    ContinuationRequest, End, GridError, Heading, Kind, DISTINCT_REL, LOCATE_REL, MAX_CORRECTOR,
    PARAM_STEP, REAL_TOL,
};
pub use switch::DOUBLING_TRANSIENT;

use corrector::{join, split};
use locate::crossings;
use retrace::Watch;

use crate::analysis::judging::{with_judges, Judges, Slot};
use crate::analysis::maps::{ExactMaps, PeriodMaps};
use crate::analysis::orbit::sup;
use crate::model::STATE_LEN;
use nalgebra::DVector;

impl ContinuationRequest {
    /// Follows the branch from `start` at the base value, first the way
    /// `heading` says, on the f64 reference with the exact monodromy.
    pub fn run(&self) -> Result<Branch, ContinuationError> {
        self.run_with(&ExactMaps)
    }

    /// [`ContinuationRequest::run`] with the maps integrated by `maps`.
    /// Each point is judged by the orbit's stated test beside the
    /// continuation where `maps` allows (`super::judging`).
    pub fn run_with(&self, maps: &dyn PeriodMaps) -> Result<Branch, ContinuationError> {
        let (traced, verdicts) = with_judges(maps, |judges| self.trace(maps, judges));
        let mut branch = traced?;
        for (slot, stability) in verdicts {
            let point = match slot {
                Slot::Point(i) => branch.points.get_mut(i),
                Slot::Bifurcation(i) => branch.bifurcations.get_mut(i).map(|b| &mut b.point),
            };
            if let Some(point) = point {
                point.stability = stability;
            }
        }
        Ok(branch)
    }

    /// The branch, its points' verdicts asked of `judges`.
    fn trace(
        &self,
        maps: &dyn PeriodMaps,
        judges: &dyn Judges,
    ) -> Result<Branch, ContinuationError> {
        let (from, to) = self.range;
        let increasing = from < to && from.is_finite() && to.is_finite();
        let period_ok = (1..=2 * crate::analysis::orbit::MAX_ORBIT_PERIOD).contains(&self.period);
        if !increasing || !period_ok || self.max_points < 2 {
            return Err(ContinuationError::Invalid(format!(
                "the range {from} to {to} must be increasing, the period 1 to {} and the points at least 2", 2 * crate::analysis::orbit::MAX_ORBIT_PERIOD
            )));
        }
        let v0 = self
            .base
            .get(self.key)
            .ok_or_else(|| ContinuationError::Invalid(format!("unknown key `{}`", self.key)))?;
        if !(from..=to).contains(&v0) {
            return Err(ContinuationError::Invalid(format!(
                "the start {} = {v0} lies outside the range {from} to {to}",
                self.key
            )));
        }
        let direction = self.heading.sign();
        let mut x = join(&self.start, v0);
        // Arclength is measured in scaled coordinates: the state in units of
        // the current orbit's size, the parameter in units of the range.
        let scale_at = |x: &DVector<f64>| {
            let size = sup(&split(x).0).max(1e-6);
            DVector::from_fn(
                STATE_LEN + 1,
                |i, _| if i < STATE_LEN { size } else { to - from },
            )
        };
        let scale = scale_at(&x);
        let mut tangent = DVector::zeros(STATE_LEN + 1);
        tangent[STATE_LEN] = direction;
        // The first point: correct at fixed λ (the arclength condition with
        // the tangent along λ holds it there).
        let c0 = self
            .correct(maps, &x, &tangent, &scale)
            .map_err(ContinuationError::NoStart)?;
        // The tangent is kept in real units between steps (each step scales it anew).
        let mut real_tangent = Self::tangent(&c0.jac, &tangent, &scale)
            .ok_or(ContinuationError::NoStart(0.0))?
            .component_mul(&scale);
        let first = self.point(maps, &c0).map_err(ContinuationError::Failed)?;
        let first = self.judged(judges, Slot::Point(0), first, &c0);
        let mut watch = Watch::new(self, maps, &first, &c0.x, &real_tangent, &scale)
            .map_err(ContinuationError::Failed)?;
        x = c0.x;
        let mut points = vec![first];
        let mut bifurcations = Vec::new();
        let (mut ds, ds_min, ds_max) = self.ds;
        let end = loop {
            if points.len() >= self.max_points {
                break End::MaxPoints;
            }
            let scale = scale_at(&x);
            let tangent = real_tangent.component_div(&scale).normalize();
            let predicted = &x + tangent.component_mul(&scale) * ds;
            match self.correct(maps, &predicted, &tangent, &scale) {
                Ok(c) => {
                    let point = match self.point(maps, &c) {
                        Ok(p) => p,
                        Err(s) => break End::Failed(s),
                    };
                    let next = Self::tangent(&c.jac, &tangent, &scale).unwrap_or(tangent.clone());
                    let next = next.component_mul(&scale);
                    let previous = points.last().expect("a first point");
                    if ds / 2.0 >= ds_min
                        && Self::hides_crossings((previous, &point), (&real_tangent, &next))
                    {
                        ds /= 2.0;
                        continue;
                    }
                    let point = self.judged(judges, Slot::Point(points.len()), point, &c);
                    match watch.check(self, maps, &point, &c.x, &next, ds) {
                        Ok(Some(end)) => {
                            retrace::drop_meeting(&mut bifurcations, &end, points.len());
                            break end;
                        }
                        Ok(None) => {}
                        Err(s) => break End::Failed(s),
                    }
                    for kind in crossings(previous, &point) {
                        let ends = (previous.clone(), (point.clone(), c.clone()));
                        if let Some((b, c)) =
                            self.locate(maps, kind, &x, &tangent, &scale, ds, ends)
                        {
                            let slot = Slot::Bifurcation(bifurcations.len());
                            let at =
                                Self::tangent(&c.jac, &tangent, &scale).unwrap_or(tangent.clone());
                            let h = [(ds / 4.0).min(1e-4)];
                            let hs: &[f64] = if kind == Kind::Fold {
                                &grid::FOLD_WIDTHS
                            } else {
                                &h
                            };
                            let grid =
                                self.grid_error(maps, kind, (&c.x, &at, &scale), hs, b.width);
                            bifurcations.push(Bifurcation {
                                index: points.len() - 1,
                                point: self.judged(judges, slot, b.point, &c),
                                grid,
                                ..b
                            });
                        }
                    }
                    let value = point.value;
                    (x, real_tangent) = (c.x, next);
                    points.push(point);
                    if !(from..=to).contains(&value) {
                        break End::RangeEnd;
                    }
                    if c.iterations <= 4 {
                        ds = (ds * 1.5).min(ds_max);
                    }
                }
                Err(residual) => {
                    if ds / 2.0 < ds_min {
                        break End::NoConvergence { residual };
                    }
                    ds /= 2.0;
                }
            }
        };
        Ok(Branch {
            points,
            bifurcations,
            end,
        })
    }
}
