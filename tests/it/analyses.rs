//! The paper's analyses against known behaviour: hysteresis in sweeps (and
//! none without nonlinearity), settled and unsettled bifurcation diagrams.

use fullcar::analysis::bifurcation::BifurcationRequest;
use fullcar::analysis::grid::frequency_steps;
use fullcar::analysis::sweep::{Direction, SweepRequest, SweepRow};
use fullcar::backend::CpuBackend;
use fullcar::ensemble::{NoProgress, Status};
use fullcar::model::Params;

/// Up and down sweeps disagree by more than this fraction somewhere in a window
/// with coexisting responses …
const HYSTERESIS_MIN_REL: f64 = 0.5;
/// … and agree within this fraction everywhere when the model is linear.
const LINEAR_MAX_REL: f64 = 0.01;
/// Points of a settled period-1 value agree within this (m or rad).
const PERIOD_ONE_TOL: f64 = 1e-9;

fn sweep(base: Params, from: f64, to: f64, step: f64, transient: u32) -> Vec<SweepRow> {
    SweepRequest {
        base,
        frequencies: frequency_steps(from, to, step).unwrap(),
        directions: vec![Direction::Up, Direction::Down],
        vary: None,
        transient,
        record: 5,
        dt_max: 1e-3,
        min_steps: 100,
        slice: None,
    }
    .run(&mut CpuBackend::new(0).unwrap(), &NoProgress)
    .unwrap()
}

/// Largest relative up/down difference of max |z_s| at equal frequencies.
fn up_down_difference(rows: &[SweepRow]) -> f64 {
    let up: Vec<&SweepRow> = rows
        .iter()
        .filter(|r| r.direction == Direction::Up)
        .collect();
    let down: Vec<&SweepRow> = rows
        .iter()
        .filter(|r| r.direction == Direction::Down)
        .collect();
    assert_eq!(up.len(), down.len());
    up.iter()
        .map(|u| {
            let d = down.iter().find(|d| d.frequency == u.frequency).unwrap();
            assert!(u.status == Status::Ok && d.status == Status::Ok);
            (u.max_abs[0] - d.max_abs[0]).abs() / u.max_abs[0].max(d.max_abs[0])
        })
        .fold(0.0, f64::max)
}

#[test]
fn sweeps_show_hysteresis_where_responses_coexist() {
    // Up and down sweeps of the default model part between about 3.1 and 3.9 Hz.
    let rows = sweep(Params::default(), 2.8, 4.0, 0.05, 10);
    let diff = up_down_difference(&rows);
    assert!(
        diff > HYSTERESIS_MIN_REL,
        "largest up/down difference {diff}"
    );
}

#[test]
fn linear_sweeps_show_no_hysteresis() {
    let linear = super::common::linear_params();
    assert_eq!((linear.c_sdf, linear.c_sdr), (linear.c_suf, linear.c_sur));
    let rows = sweep(linear, 2.8, 4.0, 0.05, 30);
    let diff = up_down_difference(&rows);
    assert!(diff < LINEAR_MAX_REL, "largest up/down difference {diff}");
}

fn bifurcation(
    values: Vec<f64>,
    transient: u32,
    points: u32,
) -> fullcar::analysis::bifurcation::Bifurcation {
    BifurcationRequest {
        base: Params::default(),
        key: "d_n",
        values,
        transient,
        points,
        continuation: None,
        initial: [0.0; 14],
        dt_max: 1e-3,
        min_steps: 100,
    }
    .run(&mut CpuBackend::new(0).unwrap(), &NoProgress)
    .unwrap()
}

#[test]
fn period_one_range_has_one_point_per_value() {
    // D_N from 1.5 to 1.6 at 3.4 Hz settles to period 1 (measured spread 1e-15).
    let b = bifurcation(vec![1.5, 1.55, 1.6], 200, 30);
    for (v, points) in b.values.iter().zip(&b.points) {
        assert_eq!(points.len(), 30);
        for dof in 0..7 {
            let (lo, hi) = points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                    (l.min(p[dof]), h.max(p[dof]))
                });
            assert!(
                hi - lo < PERIOD_ONE_TOL,
                "d_n = {v}, dof {dof}: spread {}",
                hi - lo
            );
        }
    }
    assert_eq!(b.periods(), vec![Some(1); 3]);
    assert!(b.settled().unsettled_values().is_empty());
}

#[test]
fn paper_chaotic_setting_does_not_settle() {
    let b = bifurcation(vec![1.0], 200, 100);
    assert_eq!(b.status[0], Status::Ok);
    assert_eq!(b.periods(), vec![None]);
    assert_eq!(b.settled().unsettled_values(), vec![1.0]);
}

#[test]
fn basin_with_two_coexisting_attractors_finds_both() {
    use fullcar::analysis::attractor::Class;
    use fullcar::analysis::basin::BasinRequest;
    use fullcar::analysis::grid::Linspace;
    // At 3.2 Hz the up sweep rides a 1.1 m period-1 response, the down sweep a
    // 0.49 m chaotic one (measured); both are reached from rest-like states.
    let req = BasinRequest {
        params: Params {
            frequency: 3.2,
            ..Params::default()
        },
        x: (0, Linspace::new("z_s", -0.5, 0.5, 8).unwrap()),
        y: (7, Linspace::new("z_s_dot", -5.0, 5.0, 8).unwrap()),
        initial: [0.0; 14],
        transient: 300,
        points: 200,
        dt_max: 1e-3,
        min_steps: 100,
        slice: None,
    };
    let (b, _) = req
        .run(&mut CpuBackend::new(0).unwrap(), &NoProgress)
        .unwrap();
    let classes: Vec<Class> = b.attractors.iter().map(|a| a.class).collect();
    assert_eq!(b.attractors.len(), 2, "{classes:?}");
    assert!(
        classes.contains(&Class::Periodic(1)) && classes.contains(&Class::Chaotic),
        "{classes:?}"
    );
    let total: f64 = b.attractors.iter().map(|a| a.fraction(64)).sum();
    assert!((total - 1.0).abs() < 1e-12);
    assert!(b.attractors.iter().all(|a| a.members > 0));
    let big = b
        .attractors
        .iter()
        .find(|a| a.class == Class::Periodic(1))
        .unwrap();
    assert!(big.max_z_s > 1.0 && big.exponent < 0.0, "{big:?}");
}

#[test]
fn a_streamed_bifurcation_equals_the_whole_one() {
    for continuation in [None, Some(Direction::Up)] {
        let req = BifurcationRequest {
            base: Params::default(),
            key: "d_n",
            values: (0..7).map(|i| 0.8 + 0.1 * i as f64).collect(),
            transient: 5,
            points: 4,
            continuation,
            initial: [0.0; 14],
            dt_max: 1e-3,
            min_steps: 100,
        };
        let whole = req
            .run(&mut CpuBackend::new(0).unwrap(), &NoProgress)
            .unwrap();
        let mut chunks = Vec::new();
        req.run_chunked(&mut CpuBackend::new(0).unwrap(), &NoProgress, 3, |b| {
            chunks.push(b.clone());
            Ok(())
        })
        .unwrap();
        assert_eq!(
            chunks.iter().map(|b| b.values.len()).collect::<Vec<_>>(),
            [3, 3, 1]
        );
        let points: Vec<_> = chunks.iter().flat_map(|b| b.points.clone()).collect();
        assert_eq!(points, whole.points, "{continuation:?}");
    }
}
