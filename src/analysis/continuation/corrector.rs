//! The corrector: Newton on the extended system (the k-period map's fixed
//! point and the arclength condition), the branch's tangent, and each
//! corrected point's multipliers and stated verdict.

use crate::analysis::judging::{Case, Judges, Slot};
use crate::analysis::maps::{Job, PeriodMaps};
use crate::analysis::orbit::{eigenvalues, sup, Stability, NEWTON_TOL};
use crate::analysis::steps::Steps;
use crate::ensemble::Status;
use crate::model::jacobian::Jacobian;
use crate::model::params::Value;
use crate::model::{Params, State, STATE_LEN};
use nalgebra::{DMatrix, DVector};

use super::branch::{
    BranchPoint, ContinuationError, ContinuationRequest, MAX_CORRECTOR, PARAM_STEP,
};

impl ContinuationRequest {
    /// The step rule (no transient).
    pub(super) fn steps(&self) -> Steps {
        Steps::new(self.dt_max, self.min_steps, 0)
    }

    /// The parameters at `value` of the key.
    pub(super) fn params_at(&self, value: f64) -> Result<Params, ContinuationError> {
        let mut p = self.base;
        p.set(self.key, &Value::Number(value))
            .map_err(|e| ContinuationError::Invalid(e.to_string()))?;
        self.steps()
            .grid(p.frequency)
            .map_err(|e| ContinuationError::Invalid(e.to_string()))?;
        Ok(p)
    }

    /// P^k(y) at `value`, without the tangent.
    pub(super) fn plain(
        &self,
        maps: &dyn PeriodMaps,
        value: f64,
        y: &State,
    ) -> Result<State, Status> {
        let p = self.params_at(value).map_err(|_| Status::NonFinite)?;
        Ok(maps.plain(&p, &self.steps(), self.period, y)?.0)
    }

    /// G = P(y) − y, ∂G/∂y = M − I and ∂G/∂λ at (y, λ): the map with its
    /// monodromy and the two maps of the central difference, run together.
    pub(super) fn system(
        &self,
        maps: &dyn PeriodMaps,
        x: &DVector<f64>,
    ) -> Result<(DVector<f64>, DMatrix<f64>, Jacobian), Status> {
        let (y, value) = split(x);
        let h = PARAM_STEP * value.abs().max(1e-3);
        let at = |v: f64| self.params_at(v).map_err(|_| Status::NonFinite);
        let (p, p_up, p_down) = (at(value)?, at(value + h)?, at(value - h)?);
        let (steps, k) = (self.steps(), self.period);
        let out = maps.run(&[
            Job::tangent(&p, &steps, k, &y),
            Job::plain(&p_up, &steps, k, &y),
            Job::plain(&p_down, &steps, k, &y),
        ]);
        let [Ok(m), Ok(up), Ok(down)] = <[_; 3]>::try_from(out).map_err(|_| Status::NonFinite)?
        else {
            return Err(Status::NonFinite);
        };
        let (end, mono) = (m.end, m.monodromy.ok_or(Status::NonFinite)?);
        let (up, down) = (up.end, down.end);
        let g = DVector::from_fn(STATE_LEN, |i, _| end[i] - y[i]);
        let jac = DMatrix::from_fn(STATE_LEN, STATE_LEN + 1, |i, j| {
            if j < STATE_LEN {
                mono[i][j] - f64::from(u8::from(i == j))
            } else {
                (up[i] - down[i]) / (2.0 * h)
            }
        });
        Ok((g, jac, mono))
    }

    /// Newton on G = 0 and the arclength condition t·(x − x̂) = 0 from the
    /// prediction x̂; the corrected point, the system's Jacobian and the
    /// monodromy there, and the iterations used (Err: the smallest residual
    /// reached).
    pub(super) fn correct(
        &self,
        maps: &dyn PeriodMaps,
        predicted: &DVector<f64>,
        tangent: &DVector<f64>,
        scale: &DVector<f64>,
    ) -> Result<Corrected, f64> {
        let row = tangent.component_div(scale);
        let mut x = predicted.clone();
        let mut best = f64::INFINITY;
        for it in 0..MAX_CORRECTOR {
            let (g, jac, monodromy) = self.system(maps, &x).map_err(|_| best)?;
            let r = g.amax();
            best = best.min(r);
            let (y, _) = split(&x);
            if r <= NEWTON_TOL * sup(&y).max(1.0) {
                return Ok(Corrected {
                    x,
                    jac,
                    monodromy,
                    iterations: it,
                });
            }
            let mut a = DMatrix::zeros(STATE_LEN + 1, STATE_LEN + 1);
            a.view_mut((0, 0), (STATE_LEN, STATE_LEN + 1))
                .copy_from(&jac);
            for j in 0..=STATE_LEN {
                a[(STATE_LEN, j)] = row[j];
            }
            let mut rhs = DVector::zeros(STATE_LEN + 1);
            rhs.rows_mut(0, STATE_LEN).copy_from(&(-&g));
            rhs[STATE_LEN] = -row.dot(&(&x - predicted));
            let dx = a.lu().solve(&rhs).ok_or(best)?;
            x += dx;
        }
        Err(best)
    }

    /// The branch point of a correction, its stability not yet judged
    /// (Undecided): bisection points only count multipliers; the others
    /// are judged by [`Self::case`].
    pub(super) fn point(
        &self,
        maps: &dyn PeriodMaps,
        c: &Corrected,
    ) -> Result<BranchPoint, Status> {
        let (y, value) = split(&c.x);
        let multipliers = eigenvalues(&c.monodromy);
        let p = self.params_at(value).map_err(|_| Status::NonFinite)?;
        Ok(BranchPoint {
            value,
            state: y,
            multipliers,
            stability: Stability::Undecided,
            max_abs: maps.plain(&p, &self.steps(), self.period, &y)?.1,
        })
    }

    /// What judging `point` (of correction `c`) by the orbit's stated test
    /// needs: the dt/2 grid's multipliers as the error of its own.
    pub(super) fn case(&self, point: &BranchPoint, c: &Corrected) -> Result<Case, Status> {
        Ok(Case {
            params: self.params_at(point.value).map_err(|_| Status::NonFinite)?,
            steps: self.steps(),
            period: self.period,
            state: point.state,
            monodromy: c.monodromy,
        })
    }

    /// `point`, judged into `slot` (a point that cannot be judged stays
    /// Undecided).
    pub(super) fn judged(
        &self,
        judges: &dyn Judges,
        slot: Slot,
        point: BranchPoint,
        c: &Corrected,
    ) -> BranchPoint {
        if let Ok(case) = self.case(&point, c) {
            judges.ask(slot, case);
        }
        point
    }

    /// The unit tangent of the branch in scaled coordinates (the null
    /// vector of [∂G/∂y ∂G/∂λ], divided by `scale`), oriented along `previous`.
    pub(super) fn tangent(
        jac: &DMatrix<f64>,
        previous: &DVector<f64>,
        scale: &DVector<f64>,
    ) -> Option<DVector<f64>> {
        let mut a = DMatrix::zeros(STATE_LEN + 1, STATE_LEN + 1);
        a.view_mut((0, 0), (STATE_LEN, STATE_LEN + 1))
            .copy_from(jac);
        let row = previous.component_div(scale);
        for j in 0..=STATE_LEN {
            a[(STATE_LEN, j)] = row[j];
        }
        let mut rhs = DVector::zeros(STATE_LEN + 1);
        rhs[STATE_LEN] = 1.0;
        let t = a.lu().solve(&rhs)?.component_div(scale).normalize();
        Some(if t.dot(previous) < 0.0 { -t } else { t })
    }
}

/// A converged correction: the point, the system's Jacobian and the
/// monodromy there, and the Newton iterations it took.
#[derive(Clone)]
pub(super) struct Corrected {
    pub(super) x: DVector<f64>,
    pub(super) jac: DMatrix<f64>,
    pub(super) monodromy: Jacobian,
    pub(super) iterations: u32,
}

pub(super) fn join(y: &State, value: f64) -> DVector<f64> {
    DVector::from_fn(
        STATE_LEN + 1,
        |i, _| if i < STATE_LEN { y[i] } else { value },
    )
}

pub(super) fn split(x: &DVector<f64>) -> (State, f64) {
    (std::array::from_fn(|i| x[i]), x[STATE_LEN])
}
