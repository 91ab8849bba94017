//! Where a branch would retrace itself, so that it ends there and each of
//! its bifurcations is listed once:
//! - an orbit of even period k meets the orbit of half its period at one
//!   of that orbit's period doublings (the far end of a period-doubling
//!   bubble): its split P^{k/2}(y) − y goes through zero, and past it the
//!   corrector follows the same orbit shifted by half its period back
//!   over the stretch already traced;
//! - a closed curve comes back to its first point, heading the way it
//!   left.

use crate::analysis::maps::PeriodMaps;
use crate::analysis::orbit::sup;
use crate::ensemble::Status;
use crate::model::{State, STATE_LEN};
use nalgebra::DVector;

use super::branch::{Bifurcation, BranchPoint, ContinuationRequest, End, Kind, DISTINCT_REL};

/// The branch's first point is back within this many of the last step's
/// lengths (scaled units), heading within this cosine of the way it left,
/// after having been at least [`CLOSED_AWAY`] steps away: a closed curve.
const CLOSED_NEAR: f64 = 1.5;
/// See [`CLOSED_NEAR`].
const CLOSED_AWAY: f64 = 4.0;
/// See [`CLOSED_NEAR`].
const CLOSED_COSINE: f64 = 0.9;

/// What the walk remembers to see a retrace coming.
pub(super) struct Watch {
    /// The last point's split P^{k/2}(y) − y and parameter, while the
    /// orbit is a genuine period-k orbit of even k.
    split: Option<(State, f64)>,
    /// The first point, its unit tangent (both scaled by `scale`), and the
    /// scale.
    first: (DVector<f64>, DVector<f64>, DVector<f64>),
    /// The farthest the branch has been from its first point (scaled).
    away: f64,
}

impl ContinuationRequest {
    /// P^{k/2}(y) − y at `value`, for even k (None for odd k).
    fn half_split(
        &self,
        maps: &dyn PeriodMaps,
        value: f64,
        y: &State,
    ) -> Result<Option<State>, Status> {
        if !self.period.is_multiple_of(2) {
            return Ok(None);
        }
        let p = self.params_at(value).map_err(|_| Status::NonFinite)?;
        let (half, _) = maps.plain(&p, &self.steps(), self.period / 2, y)?;
        Ok(Some(std::array::from_fn(|i| half[i] - y[i])))
    }
}

/// Whether `split` tells a genuine orbit of its period from one of half it.
fn distinct(split: &State, y: &State) -> bool {
    sup(split) > DISTINCT_REL * sup(y).max(1e-6)
}

impl Watch {
    /// The watch from the branch's first point `x` (its unit tangent in
    /// real units `tangent`, arclength scale `scale`).
    pub(super) fn new(
        req: &ContinuationRequest,
        maps: &dyn PeriodMaps,
        first: &BranchPoint,
        x: &DVector<f64>,
        tangent: &DVector<f64>,
        scale: &DVector<f64>,
    ) -> Result<Watch, Status> {
        let split = req
            .half_split(maps, first.value, &first.state)?
            .filter(|s| distinct(s, &first.state))
            .map(|s| (s, first.value));
        let t = tangent.component_div(scale).normalize();
        Ok(Watch {
            split,
            first: (x.component_div(scale), t, scale.clone()),
            away: 0.0,
        })
    }

    /// How the branch ends at `point` (corrected at `x`, unit tangent
    /// `tangent` in real units, reached by a step of scaled length `ds`),
    /// if it would retrace itself from there; None to go on.
    pub(super) fn check(
        &mut self,
        req: &ContinuationRequest,
        maps: &dyn PeriodMaps,
        point: &BranchPoint,
        x: &DVector<f64>,
        tangent: &DVector<f64>,
        ds: f64,
    ) -> Result<Option<End>, Status> {
        if let Some((previous, value)) = self.split {
            let split = req
                .half_split(maps, point.value, &point.state)?
                .ok_or(Status::NonFinite)?;
            let along = dot(&split, &previous) / dot(&previous, &previous).sqrt();
            if along <= 0.0 || !distinct(&split, &point.state) {
                let before = dot(&previous, &previous).sqrt();
                return Ok(Some(End::Collapsed {
                    value: meeting((value, before), (point.value, along)),
                }));
            }
            self.split = Some((split, point.value));
        }
        let (first, heading, scale) = &self.first;
        let distance = (x.component_div(scale) - first).norm();
        self.away = self.away.max(distance);
        let cosine = tangent.component_div(scale).normalize().dot(heading);
        let closed = distance <= CLOSED_NEAR * ds
            && self.away >= CLOSED_AWAY * ds
            && cosine >= CLOSED_COSINE;
        Ok(closed.then_some(End::Closed))
    }
}

/// Where a branch of `points` points ends by meeting the orbit of half its
/// period (`end`), a fold located in its last interval is that meeting
/// itself, not a fold of the branch: there the k-period map has a
/// multiplier of +1 by construction (the doubling orbit's −1, squared), and
/// a last point that lands on the meeting sees it within rounding on
/// either side. Such folds are dropped.
pub(super) fn drop_meeting(bifurcations: &mut Vec<Bifurcation>, end: &End, points: usize) {
    if !matches!(end, End::Collapsed { .. }) || points < 2 {
        return;
    }
    while bifurcations
        .last()
        .is_some_and(|b| b.kind == Kind::Fold && b.index + 2 == points)
    {
        bifurcations.pop();
    }
}

fn dot(a: &State, b: &State) -> f64 {
    (0..STATE_LEN).map(|i| a[i] * b[i]).sum()
}

/// The parameter where the split vanishes, from two points (parameter,
/// signed split along the first one's direction) on either side of it:
/// near a doubling the parameter is a parabola in the split, λ = λ* + c·a²
/// (a pitchfork of the k-period map), so λ* follows from the two; where
/// the two splits have one size (no parabola to fit), their mean.
fn meeting((l1, a1): (f64, f64), (l2, a2): (f64, f64)) -> f64 {
    let denominator = a1 * a1 - a2 * a2;
    if denominator.abs() <= 1e-9 * (a1 * a1 + a2 * a2) {
        return 0.5 * (l1 + l2);
    }
    let c = (l1 - l2) / denominator;
    l1 - c * a1 * a1
}

#[cfg(test)]
mod tests {
    use super::{meeting, Watch};
    use crate::analysis::continuation::{BranchPoint, ContinuationRequest, End, Heading};
    use crate::analysis::maps::ExactMaps;
    use crate::analysis::orbit::Stability;
    use crate::model::{Params, STATE_LEN};
    use nalgebra::DVector;

    /// A period-1 branch on the circle (y₀ − 1)² + (λ − 2)² = 0.25 at
    /// angle `a`: its point, its place and its unit tangent.
    fn on_circle(a: f64) -> (BranchPoint, DVector<f64>, DVector<f64>) {
        let (y0, value) = (1.0 + 0.5 * a.cos(), 2.0 + 0.5 * a.sin());
        let mut state = [0.0; STATE_LEN];
        state[0] = y0;
        let mut x = DVector::zeros(STATE_LEN + 1);
        (x[0], x[STATE_LEN]) = (y0, value);
        let mut t = DVector::zeros(STATE_LEN + 1);
        (t[0], t[STATE_LEN]) = (-a.sin(), a.cos());
        let point = BranchPoint {
            value,
            state,
            multipliers: Vec::new(),
            stability: Stability::Undecided,
            max_abs: [0.0; 7],
        };
        (point, x, t)
    }

    #[test]
    fn a_closed_curve_ends_once_round_and_an_open_one_goes_on() {
        let req = ContinuationRequest {
            base: Params::default(),
            key: "frequency",
            range: (1.0, 3.0),
            heading: Heading::Up,
            start: [0.0; STATE_LEN],
            period: 1,
            dt_max: 1e-3,
            min_steps: 100,
            ds: (0.05, 1e-6, 0.05),
            max_points: 1000,
        };
        let scale = DVector::from_element(STATE_LEN + 1, 1.0);
        let (p, x, t) = on_circle(0.0);
        let mut watch = Watch::new(&req, &ExactMaps, &p, &x, &t, &scale).unwrap();
        // Steps of 0.1 rad: 0.05 of arclength on a circle of radius 0.5.
        let ds = 0.05;
        let mut ended = None;
        for i in 1..100 {
            let (p, x, t) = on_circle(0.1 * f64::from(i));
            if let Some(end) = watch.check(&req, &ExactMaps, &p, &x, &t, ds).unwrap() {
                ended = Some((i, end));
                break;
            }
        }
        // Round once: 2π / 0.1 = 62.8 steps, so the first point is back
        // within 1.5 steps at step 62 (0.2 rad short) or 63.
        let (i, end) = ended.expect("the closed curve ends");
        assert_eq!(end, End::Closed);
        assert!((62..=63).contains(&i), "ended at step {i}");
        // A branch that turns back through its start the other way (a
        // fold) is not closed.
        let mut watch = Watch::new(&req, &ExactMaps, &p, &x, &t, &scale).unwrap();
        for i in 1..=10 {
            let (p, x, t) = on_circle(0.1 * f64::from(i));
            assert_eq!(watch.check(&req, &ExactMaps, &p, &x, &t, ds).unwrap(), None);
        }
        for i in (-10..10).rev() {
            let (p, x, t) = on_circle(0.1 * f64::from(i));
            let back = -t;
            assert_eq!(
                watch.check(&req, &ExactMaps, &p, &x, &back, ds).unwrap(),
                None
            );
        }
    }

    #[test]
    fn the_meeting_point_follows_from_two_points_on_the_pitchforks_arms() {
        // λ = 2 + 3a²: the points a = 0.1 and a = −0.2.
        let (l1, l2) = (2.0 + 3.0 * 0.01, 2.0 + 3.0 * 0.04);
        assert!((meeting((l1, 0.1), (l2, -0.2)) - 2.0).abs() < 1e-12);
        // Equal sizes: the mean.
        assert_eq!(meeting((1.0, 0.1), (1.2, -0.1)), 1.1);
    }
}
