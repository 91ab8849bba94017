//! Branch switching at a period doubling: the period-2k orbit found next
//! to it, and the request that follows its branch.

use crate::analysis::maps::{ExactMaps, PeriodMaps};
use crate::analysis::orbit::{shoot, sup, MAX_ITERATIONS};
use crate::model::jacobian::Jacobian;
use crate::model::{State, STATE_LEN};
use nalgebra::{DMatrix, DVector};

use super::branch::{Bifurcation, ContinuationRequest, Heading, Kind, DISTINCT_REL, REAL_TOL};

/// Periods run from next to a doubling's orbit before shooting for the
/// 2k-cycle: at 1 % of the range past the doubling the period-k orbit's
/// multiplier lies a few per cent beyond −1, so a few hundred periods carry
/// a trajectory from 1 % of the orbit's size onto an attracting 2k-cycle.
pub const DOUBLING_TRANSIENT: u32 = 400;

/// The unit eigenvector of `m` for its real eigenvalue nearest `mu`, by
/// inverse iteration.
fn eigenvector_near(m: &Jacobian, mu: f64) -> Option<DVector<f64>> {
    let shift = mu + 1e-9 * mu.abs().max(1.0);
    let a = DMatrix::from_fn(STATE_LEN, STATE_LEN, |i, j| {
        m[i][j] - if i == j { shift } else { 0.0 }
    });
    let lu = a.lu();
    let mut v = DVector::from_element(STATE_LEN, 1.0).normalize();
    for _ in 0..8 {
        v = lu.solve(&v)?.normalize();
    }
    Some(v)
}

impl ContinuationRequest {
    /// The request that follows the period-2k branch born at the period
    /// doubling `b` of this branch, on the side where it exists: from the doubling's orbit displaced along the
    /// eigenvector of the multiplier at −1, just past the doubling, the
    /// trajectory runs [`DOUBLING_TRANSIENT`] periods and Newton shoots for
    /// the 2k-cycle; it is accepted only if it is not the period-k orbit
    /// itself (its k-period map moves it). So it finds the attracting
    /// 2k-cycle of a supercritical doubling; None where no such orbit is
    /// found (a subcritical doubling's cycle repels). The 2k-branch is
    /// followed over this branch's whole range, first away from the
    /// doubling: it may fold back past its start, and a period-doubling
    /// bubble's branch ends where it meets the period-k orbit at the
    /// bubble's other doubling.
    pub fn doubled(&self, b: &Bifurcation) -> Option<ContinuationRequest> {
        self.doubled_with(&ExactMaps, b)
    }

    /// [`ContinuationRequest::doubled`] with the maps integrated by `maps`.
    pub fn doubled_with(
        &self,
        maps: &dyn PeriodMaps,
        b: &Bifurcation,
    ) -> Option<ContinuationRequest> {
        if b.kind != Kind::PeriodDoubling {
            return None;
        }
        let (y, value) = (b.point.state, b.value);
        let steps = self.steps();
        let (_, m) = maps
            .tangent(&self.params_at(value).ok()?, &steps, self.period, &y)
            .ok()?;
        let critical = b
            .point
            .multipliers
            .iter()
            .filter(|m| m.im.abs() <= REAL_TOL * m.norm())
            .min_by(|a, b| (a.re + 1.0).abs().total_cmp(&(b.re + 1.0).abs()))?
            .re;
        let v = eigenvector_near(&m, critical)?;
        let size = sup(&y).max(1e-6);
        let k = 2 * self.period;
        let (from, to) = self.range;
        for offset in [1e-3, 1e-2] {
            for side in [1.0, -1.0] {
                let lambda = value + side * offset * (to - from);
                if !(from..=to).contains(&lambda) {
                    continue;
                }
                let p = self.params_at(lambda).ok()?;
                for sign in [1.0, -1.0] {
                    let guess: State = std::array::from_fn(|i| y[i] + sign * 1e-2 * size * v[i]);
                    // Newton from next to the period-k orbit goes back to it
                    // (it is a fixed point of the 2k-map too): let the
                    // trajectory leave it first, towards an attracting 2k-cycle.
                    let Ok((guess, _)) = maps.plain(&p, &steps, DOUBLING_TRANSIENT, &guess) else {
                        continue;
                    };
                    let Ok(shot) = shoot(maps, &p, &steps, k, guess, MAX_ITERATIONS) else {
                        continue;
                    };
                    let fixed = shot.fixed;
                    let Ok(once) = self.plain(maps, lambda, &fixed) else {
                        continue;
                    };
                    let split: State = std::array::from_fn(|i| once[i] - fixed[i]);
                    if sup(&split) <= DISTINCT_REL * size {
                        continue; // Newton went back to the period-k orbit
                    }
                    return Some(ContinuationRequest {
                        base: p,
                        heading: Heading::towards(value, lambda),
                        start: fixed,
                        period: k,
                        ..self.clone()
                    });
                }
            }
        }
        None
    }
}
