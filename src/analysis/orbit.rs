//! Periodic orbits of the forced car by Newton shooting, and their Floquet
//! multipliers. A period-k orbit is a fixed point of the k-period map P^k of
//! the RK4 grid (the map every engine integrates); Newton's method solves
//! P^k(y) − y = 0 with the exact Jacobian of the discrete map (the monodromy
//! matrix M from [`rk4_period_tangent`](crate::integrate::tangent::rk4_period_tangent)), and the multipliers are M's
//! eigenvalues.
//!
//! The stability verdict rests on a stated test tied to the integration
//! error: the orbit is found again on the grid of half the step, and each
//! multiplier's modulus may be off by the difference between the two grids'
//! (Richardson: at most twice it). Stable when every modulus is below 1 by
//! more than that error, unstable when one is above 1 by more; otherwise
//! undecided.

use super::maps::{ExactMaps, PeriodMaps};
use super::steps::Steps;
use crate::ensemble::Status;
use crate::model::jacobian::Jacobian;
use crate::model::{Params, State, STATE_LEN};
use nalgebra::{Complex, DMatrix, DVector};

/// Newton has converged when the residual |P^k(y) − y|∞ is below this many
/// times the orbit's size |y|∞ (or 1): far above f64 rounding over a few
/// thousand steps (1e-13), far below any integration error (1e-7).
pub const NEWTON_TOL: f64 = 1e-10;
/// The longest orbit shot for, in forcing periods: the longest period the
/// verdicts test ([`MAX_PERIOD`](crate::analysis::verdict::MAX_PERIOD)).
pub const MAX_ORBIT_PERIOD: u32 = crate::analysis::verdict::MAX_PERIOD as u32;
/// Newton iterations before giving up.
pub const MAX_ITERATIONS: u32 = 40;
/// The integration error of a multiplier's modulus is this many times the
/// difference between the dt and dt/2 grids' (Richardson, as for periods).
pub const RICHARDSON_FACTOR: f64 = 2.0;
/// A modulus must clear 1 by at least this much beyond its error to decide:
/// the eigenvalue solver's own rounding on a 14 × 14 matrix.
pub const MODULUS_FLOOR: f64 = 1e-9;

/// What to shoot for.
#[derive(Debug, Clone)]
pub struct OrbitRequest {
    /// The vehicle and its forcing.
    pub params: Params,
    /// Where Newton starts, after `steps.transient` periods from here.
    pub initial: State,
    /// The step rule, and the periods run before Newton starts.
    pub steps: Steps,
    /// The orbit's period in forcing periods (k ≥ 1).
    pub period: u32,
    /// Newton iterations allowed.
    pub max_iterations: u32,
}

/// One Floquet multiplier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Multiplier {
    /// The eigenvalue of the monodromy matrix.
    pub value: Complex<f64>,
    /// Its modulus.
    pub modulus: f64,
    /// The modulus's integration error (from the dt/2 grid).
    pub error: f64,
}

/// The stability of an orbit, by the test in the module's header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stability {
    /// Every multiplier inside the unit circle beyond its error.
    Stable,
    /// A multiplier outside beyond its error.
    Unstable,
    /// A multiplier within its error of the unit circle.
    Undecided,
}

impl Stability {
    /// `stable`, `unstable` or `undecided`.
    pub fn name(self) -> &'static str {
        match self {
            Stability::Stable => "stable",
            Stability::Unstable => "unstable",
            Stability::Undecided => "undecided",
        }
    }
}

/// A periodic orbit found by shooting.
#[derive(Debug, Clone)]
pub struct Orbit {
    /// The state at phase zero on the orbit.
    pub fixed_point: State,
    /// |P^k(y) − y|∞ at the fixed point.
    pub residual: f64,
    /// Period in forcing periods.
    pub period: u32,
    /// Newton iterations used, and the residual after each.
    pub history: Vec<f64>,
    /// The multipliers, largest modulus first.
    pub multipliers: Vec<Multiplier>,
    /// The verdict on them.
    pub stability: Stability,
    /// The fixed point's distance to the dt/2 grid's (its integration error).
    pub fixed_point_error: f64,
}

/// Why no orbit was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OrbitError {
    /// The request cannot be run.
    #[error("{0}")]
    Invalid(String),
    /// The trajectory failed before or during the shooting.
    #[error("the trajectory became {} {when}; try another initial state, a longer transient or gentler parameters", .status.name())]
    Failed {
        /// How it failed.
        status: Status,
        /// When ("during the transient", "in Newton iteration 3").
        when: String,
    },
    /// Newton's method did not converge.
    #[error("Newton shooting for a period-{period} orbit did not converge in {iterations} iterations: the residual went from {start:.3e} to {best:.3e} (needs {tol:.1e}); try another period, a longer transient or another initial state")]
    NoConvergence {
        /// The period sought.
        period: u32,
        /// Iterations run.
        iterations: u32,
        /// The residual at the start.
        start: f64,
        /// The smallest residual reached.
        best: f64,
        /// The residual needed.
        tol: f64,
    },
    /// M − I is singular at an iterate (a multiplier of exactly 1).
    #[error("the Newton matrix is singular at iteration {0} (a multiplier at 1: a fold?)")]
    Singular(u32),
}

pub(crate) fn sup(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// A fixed point Newton found: the state, its monodromy, the residual after
/// each iteration, and the residual at the state.
pub(crate) struct Shot {
    pub fixed: State,
    pub monodromy: Jacobian,
    pub history: Vec<f64>,
    pub residual: f64,
}

/// Newton on P^k(y) − y from `y`, at `params` on the grid of `steps`, the
/// maps integrated by `maps`.
pub(crate) fn shoot(
    maps: &dyn PeriodMaps,
    params: &Params,
    steps: &Steps,
    k: u32,
    mut y: State,
    max_iterations: u32,
) -> Result<Shot, OrbitError> {
    let period_map = |y: &State| maps.tangent(params, steps, k, y);
    let failed = |status, it: u32| OrbitError::Failed {
        status,
        when: format!("in Newton iteration {it}"),
    };
    let (mut end, mut m) = period_map(&y).map_err(|s| failed(s, 0))?;
    let residual = |y: &State, end: &State| {
        let d: State = std::array::from_fn(|i| end[i] - y[i]);
        sup(&d)
    };
    let mut r = residual(&y, &end);
    let (start, mut best, mut history) = (r, r, Vec::new());
    // Converged is tested before the first step and after each one.
    let mut it = 0;
    loop {
        it += 1;
        let tol = NEWTON_TOL * sup(&y).max(1.0);
        if r <= tol {
            return Ok(Shot {
                fixed: y,
                monodromy: m,
                history,
                residual: r,
            });
        }
        if it > max_iterations {
            return Err(OrbitError::NoConvergence {
                period: k,
                iterations: max_iterations,
                start,
                best,
                tol,
            });
        }
        let a = DMatrix::from_fn(STATE_LEN, STATE_LEN, |i, j| {
            m[i][j] - f64::from(u8::from(i == j))
        });
        let rhs = DVector::from_fn(STATE_LEN, |i, _| y[i] - end[i]);
        let step = a.lu().solve(&rhs).ok_or(OrbitError::Singular(it))?;
        // Damped Newton: halve the step until the residual falls (or give
        // the full step after eight halvings, to leave a bad basin).
        let mut scale = 1.0;
        let mut taken = None;
        for _ in 0..8 {
            let trial: State = std::array::from_fn(|i| y[i] + scale * step[i]);
            if let Ok((e, mt)) = period_map(&trial) {
                let rt = residual(&trial, &e);
                if rt < r {
                    taken = Some((trial, e, mt, rt));
                    break;
                }
            }
            scale *= 0.5;
        }
        let (ny, ne, nm, nr) = match taken {
            Some(t) => t,
            None => {
                let trial: State = std::array::from_fn(|i| y[i] + step[i]);
                let (e, mt) = period_map(&trial).map_err(|s| failed(s, it))?;
                let rt = residual(&trial, &e);
                (trial, e, mt, rt)
            }
        };
        (y, end, m, r) = (ny, ne, nm, nr);
        best = best.min(r);
        history.push(r);
    }
}

/// Eigenvalues of `m`, largest modulus first.
pub(crate) fn eigenvalues(m: &Jacobian) -> Vec<Complex<f64>> {
    let a = DMatrix::from_fn(STATE_LEN, STATE_LEN, |i, j| m[i][j]);
    let mut e: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    e.sort_by(|x, y| y.norm().total_cmp(&x.norm()));
    e
}

/// The multipliers of a fixed point and the stated test on them.
pub(crate) struct Judged {
    pub multipliers: Vec<Multiplier>,
    pub stability: Stability,
    pub fixed_point_error: f64,
}

/// The stability test of the module's header for the fixed point `fixed` of
/// P^k (monodromy `m`) at `params` on the grid of `steps`: the orbit is shot
/// for again on the grid of half the step, and each multiplier's modulus
/// carries twice the two grids' difference as its error.
pub(crate) fn judge(
    maps: &dyn PeriodMaps,
    params: &Params,
    steps: &Steps,
    k: u32,
    fixed: &State,
    m: &Jacobian,
) -> Result<Judged, OrbitError> {
    let fine = shoot(maps, params, &steps.halved(), k, *fixed, MAX_ITERATIONS)?;
    let (coarse_mu, fine_mu) = (eigenvalues(m), eigenvalues(&fine.monodromy));
    let multipliers: Vec<Multiplier> = coarse_mu
        .iter()
        .zip(&fine_mu)
        .map(|(c, f)| Multiplier {
            value: *c,
            modulus: c.norm(),
            error: RICHARDSON_FACTOR * (c.norm() - f.norm()).abs() + MODULUS_FLOOR,
        })
        .collect();
    let stability = if multipliers.iter().any(|m| m.modulus - m.error > 1.0) {
        Stability::Unstable
    } else if multipliers.iter().all(|m| m.modulus + m.error < 1.0) {
        Stability::Stable
    } else {
        Stability::Undecided
    };
    let e: State = std::array::from_fn(|i| fine.fixed[i] - fixed[i]);
    Ok(Judged {
        multipliers,
        stability,
        fixed_point_error: RICHARDSON_FACTOR * sup(&e),
    })
}

impl OrbitRequest {
    /// Finds the orbit and its multipliers on the f64 reference.
    pub fn run(&self) -> Result<Orbit, OrbitError> {
        self.run_with(&ExactMaps)
    }

    /// Finds the orbit and its multipliers, the maps integrated by `maps`.
    pub fn run_with(&self, maps: &dyn PeriodMaps) -> Result<Orbit, OrbitError> {
        if self.period == 0 || self.period > MAX_ORBIT_PERIOD {
            return Err(OrbitError::Invalid(format!(
                "the period {} must be 1 to {MAX_ORBIT_PERIOD}",
                self.period
            )));
        }
        self.params
            .validate()
            .map_err(|e| OrbitError::Invalid(e.to_string()))?;
        self.steps
            .grid(self.params.frequency)
            .map_err(|e| OrbitError::Invalid(e.to_string()))?;
        let y = if self.steps.transient == 0 {
            self.initial
        } else {
            maps.plain(
                &self.params,
                &self.steps,
                self.steps.transient,
                &self.initial,
            )
            .map_err(|status| OrbitError::Failed {
                status,
                when: "during the transient".into(),
            })?
            .0
        };
        let k = self.period;
        let shot = shoot(maps, &self.params, &self.steps, k, y, self.max_iterations)?;
        let judged = judge(
            maps,
            &self.params,
            &self.steps,
            k,
            &shot.fixed,
            &shot.monodromy,
        )?;
        Ok(Orbit {
            fixed_point: shot.fixed,
            residual: shot.residual,
            period: k,
            history: shot.history,
            multipliers: judged.multipliers,
            stability: judged.stability,
            fixed_point_error: judged.fixed_point_error,
        })
    }
}

/// The period-1 orbit a member's Poincaré section winds around.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Enclosed {
    /// Its stability by the stated test.
    pub stability: Stability,
    /// Its fixed point.
    pub fixed_point: State,
    /// Its largest multiplier's modulus.
    pub leading: f64,
}

/// A section around a stable orbit is a torus only if it keeps its distance
/// from the orbit: the mean distance over the window's second half at least
/// this fraction of the first half's (tori at 3.4 Hz: 0.94–1.03, as
/// [`CONTRACTION`](crate::analysis::verdict::CONTRACTION) measures) …
pub const TORUS_STEADY: f64 = 0.9;
/// … while the orbit's own leading multiplier would have shrunk a spiral
/// into it to below this fraction over the same half window — else the run
/// cannot tell a torus from a slowly converging focus.
pub const FOCUS_SHRINK: f64 = 0.5;

/// The period-1 orbit a member's Poincaré section winds around, or None
/// where none is found inside it. A torus born at a Neimark–Sacker point
/// winds around an *unstable* orbit; a section that looks like a closed
/// curve around a *stable* one (or one within its error of the unit
/// circle) is, unless [`keeps_away`], a slowly converging focus — with
/// |μ| = 0.9996 its returns shrink by only 5 % over 128 periods — not a
/// torus. Newton shoots from the section's centroid; the orbit counts as
/// inside when it lies within the section's span of the centroid.
pub fn enclosed_orbit(params: &Params, steps: &Steps, points: &[State]) -> Option<Enclosed> {
    if points.is_empty() {
        return None;
    }
    let n = points.len() as f64;
    let centroid: State = std::array::from_fn(|i| points.iter().map(|p| p[i]).sum::<f64>() / n);
    let span = (0..STATE_LEN).fold(0.0f64, |m, i| {
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p[i]), h.max(p[i]))
            });
        m.max(hi - lo)
    });
    let shot = shoot(&ExactMaps, params, steps, 1, centroid, MAX_ITERATIONS).ok()?;
    let off: State = std::array::from_fn(|i| shot.fixed[i] - centroid[i]);
    if sup(&off) > span {
        return None;
    }
    let judged = judge(&ExactMaps, params, steps, 1, &shot.fixed, &shot.monodromy).ok()?;
    Some(Enclosed {
        stability: judged.stability,
        fixed_point: shot.fixed,
        leading: judged.multipliers.first().map_or(0.0, |m| m.modulus),
    })
}

/// Whether the section `points` keeps away from the stable orbit `e` it
/// winds around, by the test of [`TORUS_STEADY`] and [`FOCUS_SHRINK`]: a
/// torus around a stable focus (outside its basin), not a spiral into it.
pub fn keeps_away(e: &Enclosed, points: &[State]) -> bool {
    let half = points.len() / 2;
    if half == 0 || e.stability == Stability::Unstable {
        return e.stability == Stability::Unstable;
    }
    let mean = |ps: &[State]| {
        ps.iter()
            .map(|p| {
                let d: State = std::array::from_fn(|i| p[i] - e.fixed_point[i]);
                sup(&d)
            })
            .sum::<f64>()
            / ps.len() as f64
    };
    let (first, second) = (mean(&points[..half]), mean(&points[points.len() - half..]));
    let spiral = e.leading.powi(half as i32);
    first > 0.0 && second >= TORUS_STEADY * first && spiral <= FOCUS_SHRINK
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sections winding around the origin: radius `r0 · shrink^j` at return j.
    fn section(n: usize, shrink: f64) -> Vec<State> {
        (0..n)
            .map(|j| {
                let (r, a) = (1e-2 * shrink.powi(j as i32), 0.4 * j as f64);
                let mut y = [0.0; STATE_LEN];
                (y[0], y[7]) = (r * a.cos(), r * a.sin());
                y
            })
            .collect()
    }

    fn around(stability: Stability, leading: f64) -> Enclosed {
        Enclosed {
            stability,
            fixed_point: [0.0; STATE_LEN],
            leading,
        }
    }

    #[test]
    fn a_section_keeps_away_only_where_a_spiral_would_have_closed_in() {
        // A steady curve around a focus that would have shrunk a spiral to
        // 0.99^128 = 0.28: a torus outside the focus's basin.
        assert!(keeps_away(
            &around(Stability::Stable, 0.99),
            &section(256, 1.0)
        ));
        // The spiral itself closes in: no torus.
        assert!(!keeps_away(
            &around(Stability::Stable, 0.99),
            &section(256, 0.99)
        ));
        // Around a focus of |μ| = 0.9996 a spiral shrinks by 5 % only: the
        // window cannot tell, so no torus either.
        assert!(!keeps_away(
            &around(Stability::Stable, 0.9996),
            &section(256, 1.0)
        ));
        assert!(!keeps_away(
            &around(Stability::Undecided, 1.0),
            &section(256, 1.0)
        ));
        // Around an unstable orbit any closed curve may be a torus.
        assert!(keeps_away(
            &around(Stability::Unstable, 1.01),
            &section(256, 1.0)
        ));
    }
}
