//! `fullcar validate`: a built-in ensemble of periodic and chaotic members run
//! on two backends and compared class by class against named tolerances.

use super::classify::{bounding_box, period_of};
use crate::ensemble::{EnsembleResult, Initial, Record, Schedule, Stage, Status};
use crate::model::{Params, State, DOF};

/// Periodic members: largest relative deviation in max |q| (f32 GPU vs f64).
pub const PERIODIC_MAX_ABS_REL_TOL: f64 = 1e-3;
/// Periodic members: largest deviation of Poincaré points (m or rad).
pub const PERIODIC_POINT_TOL: f64 = 1e-4;
/// Chaotic members: largest relative deviation of the Poincaré cloud's bounding box.
pub const CHAOTIC_BOX_REL_TOL: f64 = 0.05;
/// A reference member is periodic if its points repeat within this (m or rad).
pub const PERIOD_DETECT_TOL: f64 = 1e-7;
pub const MAX_PERIOD: usize = 16;
/// Initial states per parameter set, transient and recorded periods of the
/// built-in run: aperiodic clouds are pooled over the members of a set, and
/// 8 × 400 points pin their bounding boxes to about 2% (measured).
pub const DEFAULT_PER_GROUP: usize = 8;
pub const DEFAULT_TRANSIENT: u32 = 100;
pub const DEFAULT_RECORDED: u32 = 400;

/// One member of the built-in ensemble.
#[derive(Debug, Clone)]
pub struct Case {
    /// Members with the same group share parameters (chaotic clouds are pooled by group).
    pub group: String,
    pub params: Params,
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

/// The stage that runs the cases.
pub fn stage(cases: &[Case], transient: u32, recorded: u32) -> Stage {
    Stage {
        params: cases.iter().map(|c| c.params).collect(),
        initial: Initial::Given(cases.iter().map(|c| c.initial).collect()),
        schedule: Schedule {
            transient,
            recorded,
            ..Schedule::default()
        },
        record: Record {
            max_abs: true,
            poincare: true,
            ..Default::default()
        },
    }
}

/// The comparison of one class of members.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassRow {
    pub class: String,
    pub members: usize,
    /// Largest relative deviation in max |q| (periodic only).
    pub max_abs_dev: Option<f64>,
    /// Largest Poincaré point deviation, m or rad (periodic only).
    pub point_dev: Option<f64>,
    /// Largest relative bounding-box deviation (chaotic only).
    pub box_dev: Option<f64>,
    pub pass: bool,
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(1e-6)
}

fn periodic_row(
    k: usize,
    members: &[usize],
    reference: &EnsembleResult,
    test: &EnsembleResult,
) -> ClassRow {
    let mut max_abs_dev: f64 = 0.0;
    let mut point_dev: f64 = 0.0;
    let mut ok = true;
    for &m in members {
        ok &= test.status[m] == Status::Ok;
        for i in 0..DOF {
            max_abs_dev = max_abs_dev.max(relative(reference.max_abs[m][i], test.max_abs[m][i]));
        }
        for (a, b) in reference.points(m).iter().zip(test.points(m)) {
            for i in 0..DOF {
                point_dev = point_dev.max((a[i] - b[i]).abs());
            }
        }
    }
    let max_abs_dev = if ok { max_abs_dev } else { f64::INFINITY };
    ClassRow {
        class: format!("period-{k}"),
        members: members.len(),
        max_abs_dev: Some(max_abs_dev),
        point_dev: Some(point_dev),
        box_dev: None,
        pass: ok && max_abs_dev <= PERIODIC_MAX_ABS_REL_TOL && point_dev <= PERIODIC_POINT_TOL,
    }
}

fn chaotic_row(
    groups: &[(String, Vec<usize>)],
    reference: &EnsembleResult,
    test: &EnsembleResult,
) -> ClassRow {
    let mut box_dev: f64 = 0.0;
    let mut ok = true;
    let mut count = 0;
    for (_, members) in groups {
        count += members.len();
        ok &= members.iter().all(|&m| test.status[m] == Status::Ok);
        let a = bounding_box(members.iter().flat_map(|&m| reference.points(m)));
        let b = bounding_box(members.iter().flat_map(|&m| test.points(m)));
        for i in 0..DOF {
            let span = (a[i].1 - a[i].0).max(1e-12);
            box_dev = box_dev.max((a[i].0 - b[i].0).abs() / span);
            box_dev = box_dev.max((a[i].1 - b[i].1).abs() / span);
        }
    }
    ClassRow {
        class: "aperiodic".into(),
        members: count,
        max_abs_dev: None,
        point_dev: None,
        box_dev: Some(box_dev),
        pass: ok && box_dev <= CHAOTIC_BOX_REL_TOL,
    }
}

/// Classifies members by the reference's Poincaré points and compares the test
/// backend class by class. Members the reference itself lost are a failure.
pub fn compare(cases: &[Case], reference: &EnsembleResult, test: &EnsembleResult) -> Vec<ClassRow> {
    let mut periodic: Vec<(usize, Vec<usize>)> = Vec::new();
    let mut chaotic: Vec<(String, Vec<usize>)> = Vec::new();
    let mut lost = Vec::new();
    for (m, case) in cases.iter().enumerate() {
        if reference.status[m] != Status::Ok {
            lost.push(m);
            continue;
        }
        match period_of(reference.points(m), MAX_PERIOD, PERIOD_DETECT_TOL) {
            Some(k) => match periodic.iter_mut().find(|(p, _)| *p == k) {
                Some((_, v)) => v.push(m),
                None => periodic.push((k, vec![m])),
            },
            None => match chaotic.iter_mut().find(|(g, _)| *g == case.group) {
                Some((_, v)) => v.push(m),
                None => chaotic.push((case.group.clone(), vec![m])),
            },
        }
    }
    periodic.sort_by_key(|(k, _)| *k);
    let mut rows: Vec<ClassRow> = periodic
        .iter()
        .map(|(k, members)| periodic_row(*k, members, reference, test))
        .collect();
    if !chaotic.is_empty() {
        rows.push(chaotic_row(&chaotic, reference, test));
    }
    if !lost.is_empty() {
        rows.push(ClassRow {
            class: "failed on the reference".into(),
            members: lost.len(),
            max_abs_dev: None,
            point_dev: None,
            box_dev: None,
            pass: false,
        });
    }
    rows
}
