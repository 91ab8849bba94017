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
//! failed one. A branch ends with a stated reason, never silently.
//!
//! Bifurcations are read from the multipliers at consecutive points (see
//! `tests_of`): where the number outside the unit circle changes, a sign
//! change of det(M − I) is a fold (or a branch point), of det(M + I) a
//! period doubling, and neither a Neimark–Sacker point. Each is then located by bisection in arclength until the
//! parameter is known to [`LOCATE_REL`] relative.

use super::judging::{with_judges, Case, Judges, Slot};
use super::maps::{ExactMaps, Job, PeriodMaps};
use super::orbit::{eigenvalues, shoot, sup, Stability, MAX_ITERATIONS, NEWTON_TOL};
use super::steps::Steps;
use crate::ensemble::Status;
use crate::model::jacobian::Jacobian;
use crate::model::params::Value;
use crate::model::{Params, State, STATE_LEN};
use nalgebra::{Complex, DMatrix, DVector};

/// Relative step of the central difference ∂P/∂λ.
pub const PARAM_STEP: f64 = 1e-6;
/// A located bifurcation's parameter is known to this relative width.
pub const LOCATE_REL: f64 = 1e-6;
/// Corrector iterations per step.
pub const MAX_CORRECTOR: u32 = 12;
/// A multiplier counts as real when its imaginary part is below this
/// (relative to its modulus): the eigenvalue solver's rounding.
pub const REAL_TOL: f64 = 1e-9;

/// What to continue.
#[derive(Debug, Clone)]
pub struct ContinuationRequest {
    /// The vehicle at the start; `key` varies from it.
    pub base: Params,
    /// The parameter continued.
    pub key: &'static str,
    /// The branch is followed while the parameter lies in this range.
    pub range: (f64, f64),
    /// A state on (or near) the orbit at `base`, phase zero.
    pub start: State,
    /// The orbit's period in forcing periods.
    pub period: u32,
    /// The step grid's rule.
    pub dt_max: f64,
    /// Fewest steps per period.
    pub min_steps: u32,
    /// First arclength step, and its bounds.
    pub ds: (f64, f64, f64),
    /// Most points on the branch.
    pub max_points: usize,
}

/// One point of a branch.
#[derive(Debug, Clone)]
pub struct BranchPoint {
    /// The parameter's value.
    pub value: f64,
    /// The orbit's state at phase zero.
    pub state: State,
    /// The multipliers, largest modulus first.
    pub multipliers: Vec<Complex<f64>>,
    /// Stable, unstable or undecided by the orbit's stated test (a modulus
    /// within its dt/2-grid error of 1 is undecided).
    pub stability: Stability,
    /// max |q| per degree of freedom over the orbit's k periods.
    pub max_abs: [f64; 7],
}

/// The kinds of bifurcation a branch can cross.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A real multiplier through +1.
    Fold,
    /// A real multiplier through −1.
    PeriodDoubling,
    /// A complex pair through the unit circle.
    NeimarkSacker,
}

impl Kind {
    /// `fold`, `period-doubling` or `neimark-sacker`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Fold => "fold",
            Kind::PeriodDoubling => "period-doubling",
            Kind::NeimarkSacker => "neimark-sacker",
        }
    }
}

/// A located bifurcation point.
#[derive(Debug, Clone)]
pub struct Bifurcation {
    /// What crosses the unit circle.
    pub kind: Kind,
    /// The parameter there.
    pub value: f64,
    /// The width of the bracket it was located in.
    pub width: f64,
    /// The point there (its multipliers include the critical one).
    pub point: BranchPoint,
    /// It lies between the branch's points `index` and `index + 1`.
    pub index: usize,
}

impl Bifurcation {
    /// The multiplier that crosses: nearest +1 at a fold, −1 at a period
    /// doubling, and the complex one nearest the unit circle at a
    /// Neimark–Sacker point.
    pub fn critical(&self) -> Complex<f64> {
        let distance = |m: &Complex<f64>| match self.kind {
            Kind::Fold => (m - Complex::new(1.0, 0.0)).norm(),
            Kind::PeriodDoubling => (m + Complex::new(1.0, 0.0)).norm(),
            Kind::NeimarkSacker if m.im.abs() > REAL_TOL * m.norm() => (m.norm() - 1.0).abs(),
            Kind::NeimarkSacker => f64::INFINITY,
        };
        self.point
            .multipliers
            .iter()
            .copied()
            .min_by(|a, b| distance(a).total_cmp(&distance(b)))
            .unwrap_or_default()
    }
}

/// Why a branch ended.
#[derive(Debug, Clone, PartialEq)]
pub enum End {
    /// The parameter left the range.
    RangeEnd,
    /// The point budget ran out.
    MaxPoints,
    /// The corrector failed with the smallest step.
    NoConvergence {
        /// The residual it reached.
        residual: f64,
    },
    /// The orbit's trajectory failed.
    Failed(Status),
}

/// A continued branch.
#[derive(Debug, Clone)]
pub struct Branch {
    /// Its points in arclength order.
    pub points: Vec<BranchPoint>,
    /// The bifurcations located between them, in arclength order.
    pub bifurcations: Vec<Bifurcation>,
    /// Why it ended.
    pub end: End,
}

/// Why no branch could be started.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContinuationError {
    /// The request cannot be run.
    #[error("{0}")]
    Invalid(String),
    /// The first orbit was not found.
    #[error("no orbit to start from: the corrector reached a residual of {0:.3e}; start from `fullcar orbit`'s fixed point or a longer transient")]
    NoStart(f64),
    /// The orbit's trajectory failed at the start.
    #[error("the trajectory became {} at the start", .0.name())]
    Failed(Status),
    /// The orbit to start from was not found by shooting.
    #[error("the orbit to start from: {0}")]
    Start(super::orbit::OrbitError),
}

/// What the bifurcation tests read from a point's multipliers: how many lie
/// outside the unit circle (conjugates counted apart), and the signs of
/// det(M − I) = Π(μ − 1) and det(M + I) = Π(μ + 1). Something crossed the
/// circle where the count changes; a real multiplier crossed +1 where the
/// first sign changes (a fold), −1 where the second does (a period
/// doubling), and a complex pair where neither does (Neimark–Sacker). Two
/// real multipliers outside the circle that meet and turn complex change
/// none of these: no bifurcation.
fn tests_of(mu: &[Complex<f64>]) -> (usize, bool, bool) {
    let one = Complex::new(1.0, 0.0);
    let outside = mu.iter().filter(|m| m.norm() > 1.0).count();
    let minus: Complex<f64> = mu.iter().map(|m| m - one).product();
    let plus: Complex<f64> = mu.iter().map(|m| m + one).product();
    (outside, minus.re > 0.0, plus.re > 0.0)
}

impl ContinuationRequest {
    /// The step rule (no transient).
    fn steps(&self) -> Steps {
        Steps::new(self.dt_max, self.min_steps, 0)
    }

    /// The parameters at `value` of the key.
    fn params_at(&self, value: f64) -> Result<Params, ContinuationError> {
        let mut p = self.base;
        p.set(self.key, &Value::Number(value))
            .map_err(|e| ContinuationError::Invalid(e.to_string()))?;
        self.steps()
            .grid(p.frequency)
            .map_err(|e| ContinuationError::Invalid(e.to_string()))?;
        Ok(p)
    }

    /// P^k(y) at `value`, without the tangent.
    fn plain(&self, maps: &dyn PeriodMaps, value: f64, y: &State) -> Result<State, Status> {
        let p = self.params_at(value).map_err(|_| Status::NonFinite)?;
        Ok(maps.plain(&p, &self.steps(), self.period, y)?.0)
    }

    /// G = P(y) − y, ∂G/∂y = M − I and ∂G/∂λ at (y, λ): the map with its
    /// monodromy and the two maps of the central difference, run together.
    fn system(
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
    fn correct(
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
    fn point(&self, maps: &dyn PeriodMaps, c: &Corrected) -> Result<BranchPoint, Status> {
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
    fn case(&self, point: &BranchPoint, c: &Corrected) -> Result<Case, Status> {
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
    fn judged(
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
    fn tangent(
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

    /// Follows the branch from `start` at the base value upward in the
    /// parameter (or downward when the range lies below it), on the f64
    /// reference with the exact monodromy.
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
        let period_ok = (1..=2 * super::orbit::MAX_ORBIT_PERIOD).contains(&self.period);
        if !increasing || !period_ok || self.max_points < 2 {
            return Err(ContinuationError::Invalid(format!(
                "the range {from} to {to} must be increasing, the period 1 to {} and the points at least 2", 2 * super::orbit::MAX_ORBIT_PERIOD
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
        let direction = if v0 < to { 1.0 } else { -1.0 };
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
                        Ok(p) => self.judged(judges, Slot::Point(points.len()), p, &c),
                        Err(s) => break End::Failed(s),
                    };
                    let previous = points.last().expect("a first point");
                    for kind in crossings(previous, &point) {
                        let ends = (previous.clone(), (point.clone(), c.clone()));
                        if let Some((b, c)) =
                            self.locate(maps, kind, &x, &tangent, &scale, ds, ends)
                        {
                            let slot = Slot::Bifurcation(bifurcations.len());
                            bifurcations.push(Bifurcation {
                                index: points.len() - 1,
                                point: self.judged(judges, slot, b.point, &c),
                                ..b
                            });
                        }
                    }
                    let value = point.value;
                    let next = Self::tangent(&c.jac, &tangent, &scale).unwrap_or(tangent.clone());
                    (x, real_tangent) = (c.x, next.component_mul(&scale));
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

    /// Locates a `kind` crossing between the point at `x` and the one an
    /// arclength `ds` along `tangent` (`ends`: those two points, already
    /// corrected), by bisection in arclength.
    #[allow(clippy::too_many_arguments)]
    fn locate(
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
fn crossings(a: &BranchPoint, b: &BranchPoint) -> Vec<Kind> {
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

/// A converged correction: the point, the system's Jacobian and the
/// monodromy there, and the Newton iterations it took.
#[derive(Clone)]
struct Corrected {
    x: DVector<f64>,
    jac: DMatrix<f64>,
    monodromy: Jacobian,
    iterations: u32,
}

fn join(y: &State, value: f64) -> DVector<f64> {
    DVector::from_fn(
        STATE_LEN + 1,
        |i, _| if i < STATE_LEN { y[i] } else { value },
    )
}

fn split(x: &DVector<f64>) -> (State, f64) {
    (std::array::from_fn(|i| x[i]), x[STATE_LEN])
}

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
    /// doubling `b` of this branch, over the rest of the range on the side
    /// where it exists: from the doubling's orbit displaced along the
    /// eigenvector of the multiplier at −1, just past the doubling, the
    /// trajectory runs [`DOUBLING_TRANSIENT`] periods and Newton shoots for
    /// the 2k-cycle; it is accepted only if it is not the period-k orbit
    /// itself (its k-period map moves it). So it finds the attracting
    /// 2k-cycle of a supercritical doubling; None where no such orbit is
    /// found (a subcritical doubling's cycle repels).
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
                    if sup(&split) <= 1e-6 * size {
                        continue; // Newton went back to the period-k orbit
                    }
                    let range = if side > 0.0 {
                        (lambda, to)
                    } else {
                        (from, lambda)
                    };
                    return Some(ContinuationRequest {
                        base: p,
                        range,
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
