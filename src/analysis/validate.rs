//! `fullcar validate`: a built-in ensemble of periodic and chaotic members
//! settled on two backends and compared class by class: periodic members
//! orbit point by orbit point, aperiodic ones by statistics that are stable
//! for chaos (the exponent within combined errors, the distribution of the
//! Poincaré points), each against a named tolerance with its margin.

use super::settle::{settle, Exponents, Policy, Track, Verdict};
use super::steps::Steps;
use super::verdict::Class;
use crate::ensemble::{Backend, BackendError, Precision, Progress};
use crate::integrate::lyapunov::CONFIDENCE_SIGMAS;
use crate::model::{Params, State, DOF};

/// Periodic members: largest distance between the two orbits' points (m or
/// rad), per precision. Each backend's settled orbit lies within twice its
/// integration error of the grid's fixed point (up to about 1e-6 m at dt =
/// 1e-3 s), and f32 adds its rounding (measured on llvmpipe: GPU f64 within
/// 7e-16 m of the CPU, f32 within 1.2e-7 m).
pub const POINT_TOL_F64: f64 = 5e-6;
/// The f32 counterpart of [`POINT_TOL_F64`].
pub const POINT_TOL_F32: f64 = 2e-5;
/// Aperiodic groups: the largest Kolmogorov–Smirnov distance between the two
/// backends' pooled Poincaré values of any displacement. Two CPU runs of the
/// chaotic sets from other initial states differ by 0.02–0.04 (measured, 8
/// members × 256 points), and chaos makes every backend's run another one.
pub const KS_TOL: f64 = 0.12;
/// Initial states per parameter set, and the periods each member may settle for.
pub const DEFAULT_PER_GROUP: usize = 8;
/// Periods run before the first test.
pub const DEFAULT_TRANSIENT: u32 = 100;
/// Periods one member may run before it is unsettled.
pub const DEFAULT_MAX_PERIODS: u32 = 8192;

/// One member of the built-in ensemble.
#[derive(Debug, Clone)]
pub struct Case {
    /// Members with the same group share parameters (aperiodic ones are pooled by group).
    pub group: String,
    /// The vehicle.
    pub params: Params,
    /// The state at t = 0.
    pub initial: State,
}

/// The built-in ensemble: `per_group` initial states for each of several
/// parameter sets, some with periodic and some with chaotic responses.
pub fn builtin_cases(per_group: usize) -> Vec<Case> {
    let sets: [(&str, f64, f64); 6] = [
        ("f=1.0Hz", 1.0, 1.0),
        ("f=2.0Hz", 2.0, 1.0),
        ("f=6.0Hz", 6.0, 1.0),
        ("f=9.0Hz", 9.0, 1.0),
        ("f=3.4Hz d_n=1.0", 3.4, 1.0),
        ("f=3.4Hz d_n=0.6", 3.4, 0.6),
    ];
    let mut cases = Vec::new();
    for (group, f, d_n) in sets {
        let params = Params {
            frequency: f,
            d_n,
            ..Params::default()
        };
        for k in 0..per_group {
            let mut initial = [0.0; 14];
            initial[0] = 0.01 * k as f64;
            initial[2] = -0.002 * k as f64;
            initial[3] = 0.003 * k as f64;
            cases.push(Case {
                group: group.to_string(),
                params,
                initial,
            });
        }
    }
    cases
}

/// The settling policy of validation: exponents where no period shows, the
/// whole window kept for the distributions.
pub fn policy(steps: Steps, max_periods: u32) -> Policy {
    let mut p = Policy::new(steps, max_periods, Exponents::WhenAperiodic);
    p.keep = p.window as usize;
    p.chaos_min_periods = p.chaos_min_periods.min(max_periods);
    p
}

/// Settles the cases on `backend`.
pub fn settle_cases(
    backend: &mut dyn Backend,
    cases: &[Case],
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<Vec<Verdict>, BackendError> {
    let tracks: Vec<Track> = cases
        .iter()
        .map(|c| Track {
            points: vec![c.params],
            initial: c.initial,
        })
        .collect();
    Ok(settle(backend, &tracks, policy, progress)?
        .into_iter()
        .flatten()
        .collect())
}

/// The comparison of one class of the reference's members.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassRow {
    /// The reference's class (a row per class and group).
    pub class: String,
    /// Members in the row.
    pub members: usize,
    /// Members whose class the tested backend reproduced.
    pub same_class: usize,
    /// Largest orbit-point distance (periodic rows) and its tolerance.
    pub point_dev: Option<f64>,
    /// The distance allowed (see [`POINT_TOL_F64`]).
    pub point_tol: Option<f64>,
    /// Largest exponent difference over the combined standard error, and the
    /// largest KS distance of any displacement (aperiodic rows).
    pub exponent_sigmas: Option<f64>,
    /// Largest KS distance of any displacement (aperiodic rows).
    pub ks: Option<f64>,
    /// Whether every test of the row passed.
    pub pass: bool,
    /// Why the row is not compared (e.g. unsettled on the reference).
    pub note: Option<&'static str>,
}

impl ClassRow {
    fn new(class: String, members: usize) -> ClassRow {
        ClassRow {
            class,
            members,
            same_class: 0,
            point_dev: None,
            point_tol: None,
            exponent_sigmas: None,
            ks: None,
            pass: false,
            note: None,
        }
    }
}

/// The orbit of a period-k verdict: its last k points.
fn orbit(v: &Verdict) -> &[State] {
    let k = v.class.period().unwrap_or(1).min(v.points.len());
    &v.points[v.points.len() - k..]
}

/// Largest distance from a point of `a` to the nearest point of `b`, both ways.
fn orbit_distance(a: &[State], b: &[State]) -> f64 {
    let one_way = |a: &[State], b: &[State]| {
        a.iter()
            .map(|p| {
                b.iter()
                    .map(|q| (0..DOF).fold(0.0f64, |m, i| m.max((p[i] - q[i]).abs())))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0f64, f64::max)
    };
    one_way(a, b).max(one_way(b, a))
}

/// The two-sample Kolmogorov–Smirnov distance.
pub fn ks_distance(a: &[f64], b: &[f64]) -> f64 {
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    if a.is_empty() || b.is_empty() {
        return 1.0;
    }
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0, 0, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

fn periodic_row(
    k: usize,
    members: &[usize],
    reference: &[Verdict],
    test: &[Verdict],
    precision: Precision,
) -> ClassRow {
    let mut row = ClassRow::new(format!("period-{k}"), members.len());
    // The member whose deviation is the largest share of its tolerance.
    let (mut dev, mut tol, mut worst) = (0.0f64, point_tol(precision, &test[members[0]]), 0.0f64);
    for &m in members {
        let t = point_tol(precision, &test[m]);
        let d = if test[m].class == reference[m].class {
            orbit_distance(orbit(&reference[m]), orbit(&test[m]))
        } else {
            f64::INFINITY
        };
        if d / t > worst || d.is_nan() {
            (dev, tol, worst) = (d, t, d / t);
        }
        if test[m].class == reference[m].class {
            row.same_class += 1;
        }
    }
    row.point_dev = Some(dev);
    row.point_tol = Some(tol);
    row.pass = row.same_class == members.len() && worst <= 1.0;
    row
}

/// The tolerance on a tested member's orbit: [`POINT_TOL_F64`], or in f32
/// [`POINT_TOL_F32`] widened to twice the member's stated distance from its
/// cycle on top of the f64 tolerance, where that is larger: at the f32
/// floor the member lies up to r / (1 − ρ) from the engine's rounded cycle,
/// and that cycle as far again from the exact one (its rounding each
/// period, at most r, piled up at the same rate).
pub fn point_tol(precision: Precision, tested: &Verdict) -> f64 {
    match precision {
        Precision::F64 => POINT_TOL_F64,
        Precision::F32 => {
            let stated = tested.distance.map_or(0.0, |d| d[0]);
            POINT_TOL_F32.max(POINT_TOL_F64 + 2.0 * stated)
        }
    }
}

/// A parameter set's members: its name and member indices.
type Group = (String, Vec<usize>);

/// Mean exponent and its pooled standard error over members (None if any lacks one).
fn pooled(verdicts: &[&Verdict]) -> Option<(f64, f64)> {
    let n = verdicts.len() as f64;
    let mut sum = 0.0;
    let mut se_sq = 0.0;
    for v in verdicts {
        let e = v.exponent?;
        sum += e.value;
        se_sq += e.se * e.se;
    }
    Some((sum / n, se_sq.sqrt() / n))
}

fn aperiodic_row(
    class: Class,
    groups: &[(String, Vec<usize>)],
    reference: &[Verdict],
    test: &[Verdict],
) -> ClassRow {
    let count = groups.iter().map(|g| g.1.len()).sum();
    let mut row = ClassRow::new(class.to_string(), count);
    let (mut sigmas, mut ks) = (0.0f64, 0.0f64);
    for (_, members) in groups {
        row.same_class += members.iter().filter(|&&m| test[m].class == class).count();
        let r: Vec<&Verdict> = members.iter().map(|&m| &reference[m]).collect();
        let t: Vec<&Verdict> = members.iter().map(|&m| &test[m]).collect();
        sigmas = sigmas.max(match (pooled(&r), pooled(&t)) {
            (Some(a), Some(b)) => (a.0 - b.0).abs() / (a.1 * a.1 + b.1 * b.1).sqrt(),
            _ => f64::INFINITY,
        });
        for i in 0..DOF {
            let values = |vs: &[&Verdict]| -> Vec<f64> {
                vs.iter()
                    .flat_map(|v| v.points.iter().map(move |p| p[i]))
                    .collect()
            };
            ks = ks.max(ks_distance(&values(&r), &values(&t)));
        }
    }
    row.exponent_sigmas = Some(sigmas);
    row.ks = Some(ks);
    row.pass = row.same_class == count && sigmas <= CONFIDENCE_SIGMAS && ks <= KS_TOL;
    row
}

/// Compares the tested verdicts with the reference's, class by class of the
/// reference. Members the reference lost are a failure; members it left
/// unsettled are listed but not compared.
pub fn compare(
    cases: &[Case],
    reference: &[Verdict],
    test: &[Verdict],
    precision: Precision,
) -> Vec<ClassRow> {
    let mut periodic: Vec<(usize, Vec<usize>)> = Vec::new();
    let mut aperiodic: Vec<(Class, Vec<Group>)> = Vec::new();
    let (mut unsettled, mut lost) = (0, 0);
    for (m, case) in cases.iter().enumerate() {
        match reference[m].class {
            Class::Periodic(k) => match periodic.iter_mut().find(|(p, _)| *p == k) {
                Some((_, v)) => v.push(m),
                None => periodic.push((k, vec![m])),
            },
            c @ (Class::Chaotic | Class::QuasiPeriodic) => {
                let groups = match aperiodic.iter_mut().find(|(k, _)| *k == c) {
                    Some((_, g)) => g,
                    None => {
                        aperiodic.push((c, Vec::new()));
                        &mut aperiodic.last_mut().expect("just pushed").1
                    }
                };
                match groups.iter_mut().find(|(g, _)| *g == case.group) {
                    Some((_, v)) => v.push(m),
                    None => groups.push((case.group.clone(), vec![m])),
                }
            }
            Class::Unsettled => unsettled += 1,
            Class::Failed(_) => lost += 1,
        }
    }
    periodic.sort_by_key(|(k, _)| *k);
    let mut rows: Vec<ClassRow> = periodic
        .iter()
        .map(|(k, members)| periodic_row(*k, members, reference, test, precision))
        .collect();
    rows.extend(
        aperiodic
            .iter()
            .map(|(c, g)| aperiodic_row(*c, g, reference, test)),
    );
    if unsettled > 0 {
        let mut row = ClassRow::new("unsettled on the reference".into(), unsettled);
        row.pass = true;
        row.note = Some("not compared: the reference did not decide them");
        rows.push(row);
    }
    if lost > 0 {
        rows.push(ClassRow::new("failed on the reference".into(), lost));
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ks_distance_of_known_samples() {
        assert_eq!(ks_distance(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), 0.0);
        assert_eq!(ks_distance(&[1.0, 2.0], &[3.0, 4.0]), 1.0);
        let a: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let b: Vec<f64> = (0..100).map(|i| i as f64 + 10.0).collect();
        assert!((ks_distance(&a, &b) - 0.1).abs() < 1e-12);
    }
}
