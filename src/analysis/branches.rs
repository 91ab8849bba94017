//! A continued branch and the branches born at its period doublings,
//! followed together (`--follow-doublings`), and the *landmarks* on them:
//! each bifurcation with the stability of the branch on either side, the
//! facts a sweep's jumps and bands are explained by (`explain`).
//!
//! A doubling is followed only where the period-k orbit is stable on one
//! side of it: there the 2k-cycle born at it is found by letting a
//! trajectory leave the orbit. A doubling between two unstable stretches
//! gives no attracting cycle there (a trajectory would go to whatever else
//! attracts), so it is reported as skipped, not followed to a wrong cycle.

use super::continuation::{
    quote, Bifurcation, Branch, BranchPoint, ContinuationError, ContinuationRequest, End, Kind,
};
use super::maps::{ExactMaps, PeriodMaps};
use super::orbit::{OrbitRequest, Stability};

/// A continued branch, its period, the doubling it was born at, and the
/// range it was followed over.
#[derive(Debug, Clone)]
pub struct Followed {
    /// The orbit's period in forcing periods.
    pub period: u32,
    /// The parameter of the doubling it was born at (None: the branch asked for).
    pub born_at: Option<f64>,
    /// That doubling's step grid's error, where measured.
    pub born_error: Option<f64>,
    /// The range it was followed over.
    pub range: (f64, f64),
    /// The branch.
    pub branch: Branch,
}

/// Why a period doubling was not followed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SkipReason {
    /// Unstable on both sides: no attracting cycle is born there.
    UnstableBothSides,
    /// No attracting 2k-cycle was found next to it (a subcritical doubling's
    /// cycle repels).
    NoCycle,
    /// The 2k-branch born here is one already followed: the branch born at
    /// the doubling `at` ended here, meeting the period-k orbit (the two
    /// doublings bound one period-doubling bubble).
    Joined {
        /// The doubling that branch was born at.
        at: f64,
        /// Its step grid's error, where measured.
        at_error: Option<f64>,
    },
}

/// A period doubling that was not followed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skipped {
    /// The period of the branch it lies on.
    pub period: u32,
    /// The parameter there.
    pub value: f64,
    /// Its step grid's error, where measured.
    pub error: Option<f64>,
    /// Why.
    pub reason: SkipReason,
}

impl Skipped {
    /// One sentence for the user.
    pub fn describe(&self) -> String {
        let k = self.period;
        let here = quote(self.value, self.error, "");
        match self.reason {
            SkipReason::UnstableBothSides => format!(
                "the period-{k} orbit is unstable on both sides of the doubling at {here}: no attracting period-{} cycle is born there, so none is followed",
                2 * k
            ),
            SkipReason::NoCycle => format!(
                "no period-{} orbit found next to the doubling at {here} (a subcritical doubling's cycle repels)",
                2 * k
            ),
            SkipReason::Joined { at, at_error } => format!(
                "the period-{} branch born at the doubling at {here} is the one born at {}, which ends there: followed once",
                2 * k,
                quote(at, at_error, "")
            ),
        }
    }
}

/// The branches of one continuation run.
#[derive(Debug, Clone, Default)]
pub struct Family {
    /// The branch asked for first, then those born at doublings, in the order found.
    pub branches: Vec<Followed>,
    /// The doublings not followed.
    pub skipped: Vec<Skipped>,
}

impl Branch {
    /// The parameters of its bifurcations of `kind`, in arclength order.
    pub fn values_of(&self, kind: Kind) -> Vec<f64> {
        self.bifurcations
            .iter()
            .filter(|b| b.kind == kind)
            .map(|b| b.value)
            .collect()
    }

    /// The branch's points on either side of `b` (in arclength order).
    pub fn sides(&self, b: &Bifurcation) -> Option<(&BranchPoint, &BranchPoint)> {
        Some((self.points.get(b.index)?, self.points.get(b.index + 1)?))
    }

    /// Whether the branch is stable below `b`'s parameter (else above),
    /// where exactly one side is stable: on each side, the first point
    /// whose stability is decided (points right next to a bifurcation have
    /// a multiplier within its error of the unit circle, so are undecided),
    /// before any other bifurcation.
    pub fn stable_below(&self, b: &Bifurcation) -> Option<bool> {
        let j = self.stable_side(b)?;
        Some(far_end(&stretch_to(self, b, j), b.value) < b.value)
    }

    /// The index of the nearest point on the side of `b` where the branch
    /// is stable, if exactly one side is (see [`Branch::stable_below`]).
    pub fn stable_side(&self, b: &Bifurcation) -> Option<usize> {
        let decided = |forward: bool| -> Option<usize> {
            let mut j = if forward { b.index + 1 } else { b.index };
            loop {
                let p = self.points.get(j)?;
                if p.stability != Stability::Undecided {
                    return Some(j);
                }
                // Stop where another bifurcation lies before the next point.
                let next = if forward { j + 1 } else { j.checked_sub(1)? };
                let gap = next.min(j);
                if self.bifurcations.iter().any(|y| y.index == gap) {
                    return None;
                }
                j = next;
            }
        };
        let stable =
            |j: Option<usize>| j.filter(|&j| self.points[j].stability == Stability::Stable);
        match (stable(decided(false)), stable(decided(true))) {
            (Some(j), None) | (None, Some(j)) => Some(j),
            _ => None,
        }
    }
}

/// The branch of `request`, and those born at its period doublings with a
/// stable side, `depth` doublings deep, on the f64 reference.
pub fn follow(request: ContinuationRequest, depth: u32) -> Result<Family, ContinuationError> {
    follow_with(request, depth, &ExactMaps)
}

/// The start orbit of `orbit` (its fixed point replaces `request.start`),
/// then [`follow_with`]: one branch of a `continue --vary` run.
pub fn start_and_follow(
    orbit: &OrbitRequest,
    request: ContinuationRequest,
    depth: u32,
    maps: &dyn PeriodMaps,
) -> Result<Family, ContinuationError> {
    let start = orbit.run_with(maps).map_err(ContinuationError::Start)?;
    let request = ContinuationRequest {
        start: start.fixed_point,
        ..request
    };
    follow_with(request, depth, maps)
}

/// [`follow`] with the maps integrated by `maps`: the branches in the
/// order found (each doubling's in the order of the doublings along its
/// parent). A period-doubling bubble's 2k-branch is followed once: a
/// doubling where an already followed 2k-branch of the same parent ended,
/// meeting the period-k orbit ([`End::Collapsed`]), is skipped as
/// [`SkipReason::Joined`].
pub fn follow_with(
    request: ContinuationRequest,
    depth: u32,
    maps: &dyn PeriodMaps,
) -> Result<Family, ContinuationError> {
    let mut queue = std::collections::VecDeque::from([(request, None, None, 0, None)]);
    let mut family = Family::default();
    while let Some((req, born_at, born_error, level, parent)) = queue.pop_front() {
        if let (Some(value), Some(parent)) = (born_at, parent) {
            if let Some(other) = joined(&family, parent, req.period, value) {
                let (at, at_error) = (other.born_at.unwrap_or(value), other.born_error);
                family.skipped.push(Skipped {
                    period: req.period / 2,
                    value,
                    error: born_error,
                    reason: SkipReason::Joined { at, at_error },
                });
                continue;
            }
        }
        let branch = req.run_with(maps)?;
        let index = family.branches.len();
        if level < depth {
            for pd in branch
                .bifurcations
                .iter()
                .filter(|b| b.kind == Kind::PeriodDoubling)
            {
                let error = pd.grid.map(|g| g.error);
                let skip = |reason| Skipped {
                    period: req.period,
                    value: pd.value,
                    error,
                    reason,
                };
                if branch.stable_side(pd).is_none() {
                    family.skipped.push(skip(SkipReason::UnstableBothSides));
                    continue;
                }
                match req.doubled_with(maps, pd) {
                    Some(next) => {
                        queue.push_back((next, Some(pd.value), error, level + 1, Some(index)))
                    }
                    None => family.skipped.push(skip(SkipReason::NoCycle)),
                }
            }
        }
        family.branches.push(Followed {
            period: req.period,
            born_at,
            born_error,
            range: req.range,
            branch,
        });
    }
    Ok(family)
}

/// The already followed period-`period` branch of branch `parent` that
/// ended at its doubling at `value` (it was born at another). The end's estimate is matched to the nearest of the
/// parent's doublings, and only if it lies nearer to `value` than to any
/// other.
fn joined(family: &Family, parent: usize, period: u32, value: f64) -> Option<&Followed> {
    let doublings = family.branches[parent]
        .branch
        .values_of(Kind::PeriodDoubling);
    let nearest = |x: f64| {
        doublings
            .iter()
            .copied()
            .min_by(|a, b| (a - x).abs().total_cmp(&(b - x).abs()))
    };
    family.branches.iter().find(|f| match f.branch.end {
        End::Collapsed { value: end } => {
            f.period == period
                && f.born_at.is_some_and(|b| doublings.contains(&b))
                && nearest(end) == Some(value)
        }
        _ => false,
    })
}

/// A bifurcation where a branch loses or gains stability: stable on one
/// side, not on the other.
#[derive(Debug, Clone)]
pub struct Landmark<'a> {
    /// Which branch of the family (its index) it lies on.
    pub branch: usize,
    /// That branch's period.
    pub period: u32,
    /// The bifurcation.
    pub bifurcation: &'a Bifurcation,
    /// The parameter at the far end of the stable stretch next to it.
    pub stable_value: f64,
    /// The stable stretch of the branch that ends at it, as (parameter,
    /// max |z_s|), in parameter order, the bifurcation's own point included.
    pub stretch: Vec<(f64, f64)>,
}

impl Landmark<'_> {
    /// Its kind.
    pub fn kind(&self) -> Kind {
        self.bifurcation.kind
    }

    /// Its parameter.
    pub fn value(&self) -> f64 {
        self.bifurcation.value
    }

    /// Whether the branch is stable below the landmark's parameter (else above).
    pub fn stable_below(&self) -> bool {
        self.stable_value < self.value()
    }

    /// max |z_s| of the stable stretch at `value`, linearly interpolated,
    /// where the stretch covers it.
    pub fn amplitude_at(&self, value: f64) -> Option<f64> {
        interpolate(&self.stretch, value)
    }
}

/// Linear interpolation in `points` sorted by their first entry.
pub(crate) fn interpolate(points: &[(f64, f64)], x: f64) -> Option<f64> {
    let i = points.windows(2).position(|w| w[0].0 <= x && x <= w[1].0)?;
    let (a, b) = (points[i], points[i + 1]);
    let t = if b.0 > a.0 {
        (x - a.0) / (b.0 - a.0)
    } else {
        0.0
    };
    Some(a.1 + t * (b.1 - a.1))
}

/// The stable stretches of a branch, each as sorted (parameter, max |z_s|),
/// with the bifurcation points that bound them (so a stretch reaches up to
/// where the orbit loses stability, not only to its last point).
pub fn stable_stretches(branch: &Branch) -> Vec<Vec<(f64, f64)>> {
    let points = &branch.points;
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        if p.stability != Stability::Stable {
            continue;
        }
        match runs.last_mut() {
            Some(r) if r.1 + 1 == i => r.1 = i,
            _ => runs.push((i, i)),
        }
    }
    runs.iter()
        .map(|&(a, z)| {
            let mut s: Vec<(f64, f64)> = points[a..=z]
                .iter()
                .map(|p| (p.value, p.max_abs[0]))
                .collect();
            for x in &branch.bifurcations {
                if branch.stable_side(x).is_some_and(|j| j == a || j == z) {
                    s.push((x.value, x.point.max_abs[0]));
                }
            }
            s.sort_by(|p, q| p.0.total_cmp(&q.0));
            s
        })
        .collect()
}

impl Family {
    /// Every bifurcation with exactly one stable side, on every branch.
    pub fn landmarks(&self) -> Vec<Landmark<'_>> {
        let mut out = Vec::new();
        for (i, f) in self.branches.iter().enumerate() {
            let b = &f.branch;
            for x in &b.bifurcations {
                let Some(stable) = b.stable_side(x) else {
                    continue;
                };
                let stretch = stretch_to(b, x, stable);
                let far = far_end(&stretch, x.value);
                out.push(Landmark {
                    branch: i,
                    period: f.period,
                    bifurcation: x,
                    stable_value: far,
                    stretch,
                });
            }
        }
        out
    }
}

/// The parameter of `stretch` farthest from `value`. At a fold both sides
/// lie on one side of it, and its located value is a bracket's midpoint:
/// which side is stable is read from the stable stretch's far end, not from
/// the nearest point.
fn far_end(stretch: &[(f64, f64)], value: f64) -> f64 {
    stretch
        .iter()
        .map(|p| p.0)
        .max_by(|a, c| (a - value).abs().total_cmp(&(c - value).abs()))
        .unwrap_or(value)
}

/// The stable stretch of `b` from `x`'s neighbour `stable` (an index) away
/// from `x`, with `x`'s own point, sorted by parameter.
fn stretch_to(b: &Branch, x: &Bifurcation, stable: usize) -> Vec<(f64, f64)> {
    let forward = stable > x.index;
    let mut out = vec![(x.value, x.point.max_abs[0])];
    let take =
        |p: &BranchPoint| (p.stability == Stability::Stable).then_some((p.value, p.max_abs[0]));
    if forward {
        out.extend(b.points[stable..].iter().map_while(take));
    } else {
        out.extend(b.points[..=stable].iter().rev().map_while(take));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::analysis::continuation::End;
    use nalgebra::Complex;

    pub(crate) fn point(value: f64, stability: Stability, z: f64) -> BranchPoint {
        BranchPoint {
            value,
            state: [0.0; 14],
            multipliers: vec![Complex::new(0.5, 0.0); 14],
            stability,
            max_abs: [z; 7],
        }
    }

    /// A fold at 2.0: stable from 1.0 up to it, unstable back from it.
    pub(crate) fn folded() -> Branch {
        use Stability::*;
        let points = vec![
            point(1.0, Stable, 0.10),
            point(1.5, Stable, 0.20),
            point(1.9, Stable, 0.40),
            point(1.95, Unstable, 0.60),
            point(1.5, Unstable, 0.70),
        ];
        let bifurcation = Bifurcation {
            kind: Kind::Fold,
            value: 2.0,
            width: 1e-6,
            point: point(2.0, Undecided, 0.5),
            index: 2,
            grid: None,
        };
        Branch {
            points,
            bifurcations: vec![bifurcation],
            end: End::RangeEnd,
        }
    }

    #[test]
    fn a_landmark_knows_its_stable_side_and_stretch() {
        let family = Family {
            branches: vec![Followed {
                period: 1,
                born_at: None,
                born_error: None,
                range: (1.0, 3.0),
                branch: folded(),
            }],
            skipped: vec![],
        };
        let marks = family.landmarks();
        assert_eq!(marks.len(), 1);
        let m = &marks[0];
        assert!(m.stable_below());
        assert_eq!(m.stretch.len(), 4, "{:?}", m.stretch);
        assert!((m.amplitude_at(1.25).unwrap() - 0.15).abs() < 1e-12);
        assert!((m.amplitude_at(1.95).unwrap() - 0.45).abs() < 1e-12);
        assert_eq!(m.amplitude_at(2.5), None);
        // The branch's stable stretch reaches up to the fold, not to its last point.
        let stretches = stable_stretches(&family.branches[0].branch);
        assert_eq!(stretches.len(), 1);
        assert_eq!(stretches[0].last(), Some(&(2.0, 0.5)));
    }

    #[test]
    fn an_undecided_neighbour_defers_to_the_next_decided_point() {
        let mut b = folded();
        b.points[2].stability = Stability::Undecided;
        assert_eq!(b.stable_side(&b.bifurcations[0]), Some(1));
        let stretches = stable_stretches(&b);
        assert_eq!(stretches, vec![vec![(1.0, 0.1), (1.5, 0.2), (2.0, 0.5)]]);
        // Undecided on the unstable side too: still one stable side.
        b.points[3].stability = Stability::Undecided;
        assert_eq!(b.stable_side(&b.bifurcations[0]), Some(1));
    }

    #[test]
    fn a_bifurcation_between_unstable_stretches_is_no_landmark() {
        let mut b = folded();
        for p in &mut b.points {
            p.stability = Stability::Unstable;
        }
        let family = Family {
            branches: vec![Followed {
                period: 1,
                born_at: None,
                born_error: None,
                range: (1.0, 3.0),
                branch: b,
            }],
            skipped: vec![],
        };
        assert!(family.landmarks().is_empty());
    }
}
