//! The paper's analyses against known behaviour: hysteresis in sweeps (and
//! none without nonlinearity), settled bifurcation values, basins, streaming.

use fullcar::analysis::bifurcation::{self, Bifurcation, BifurcationRequest};
use fullcar::analysis::grid::frequency_steps;
use fullcar::analysis::sweep::{self, Direction, SweepRequest, SweepRow};
use fullcar::analysis::verdict::Class;
use fullcar::analysis::Steps;
use fullcar::backend::CpuBackend;
use fullcar::ensemble::NoProgress;
use fullcar::model::Params;

/// Up and down sweeps disagree by more than this fraction somewhere in a window
/// with coexisting responses …
const HYSTERESIS_MIN_REL: f64 = 0.5;
/// … and agree within this fraction everywhere when the model is linear.
const LINEAR_MAX_REL: f64 = 1e-4;
/// Points of a settled period-1 value agree within this (m or rad): the
/// settling stops once the member is within its integration error of the
/// orbit (about 1e-7 m at dt = 1e-3 s, measured), so its last points still
/// converge within that.
const PERIOD_ONE_TOL: f64 = 1e-6;

pub fn sweep_rows(
    base: Params,
    from: f64,
    to: f64,
    step: f64,
    directions: Vec<Direction>,
) -> Vec<SweepRow> {
    SweepRequest {
        base,
        frequencies: frequency_steps(from, to, step).unwrap(),
        directions,
        vary: None,
        policy: sweep::policy(Steps::new(1e-3, 100, 0), sweep::MAX_PERIODS),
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
            assert!(u.class.is_periodic() || u.class.is_aperiodic(), "{u:?}");
            (u.max_abs[0] - d.max_abs[0]).abs() / u.max_abs[0].max(d.max_abs[0])
        })
        .fold(0.0, f64::max)
}

#[test]
fn sweeps_show_hysteresis_where_responses_coexist() {
    // Up and down sweeps of the default model part between about 3.1 and 3.9 Hz.
    let rows = sweep_rows(
        Params::default(),
        2.8,
        4.0,
        0.05,
        vec![Direction::Up, Direction::Down],
    );
    let diff = up_down_difference(&rows);
    assert!(
        diff > HYSTERESIS_MIN_REL,
        "largest up/down difference {diff}"
    );
}

#[test]
fn linear_sweeps_show_no_hysteresis_and_settle_to_period_one() {
    let linear = super::common::linear_params();
    assert_eq!((linear.c_sdf, linear.c_sdr), (linear.c_suf, linear.c_sur));
    let rows = sweep_rows(linear, 2.8, 4.0, 0.05, vec![Direction::Up, Direction::Down]);
    assert!(
        rows.iter().all(|r| r.class == Class::Periodic(1)),
        "{rows:?}"
    );
    let diff = up_down_difference(&rows);
    assert!(diff < LINEAR_MAX_REL, "largest up/down difference {diff}");
}

pub fn bifurcation_at(values: Vec<f64>, points: u32) -> Bifurcation {
    BifurcationRequest {
        base: Params::default(),
        key: "d_n",
        values,
        points,
        continuation: None,
        initial: [0.0; 14],
        policy: bifurcation::policy(
            Steps::new(1e-3, 100, bifurcation::TRANSIENT),
            bifurcation::MAX_PERIODS,
            points,
        ),
    }
    .run(&mut CpuBackend::new(0).unwrap(), &NoProgress)
    .unwrap()
}

#[test]
fn period_one_range_has_one_point_per_value() {
    // D_N from 1.5 to 1.6 at 3.4 Hz settles to period 1.
    let b = bifurcation_at(vec![1.5, 1.55, 1.6], 30);
    for (v, verdict) in b.values.iter().zip(&b.verdicts) {
        assert_eq!(verdict.class, Class::Periodic(1), "d_n = {v}");
        assert_eq!(verdict.points.len(), 30);
        for dof in 0..7 {
            let (lo, hi) = verdict
                .points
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
}

#[test]
fn basin_with_two_coexisting_attractors_finds_both() {
    use fullcar::analysis::basin::BasinRequest;
    use fullcar::analysis::grid::Linspace;
    use fullcar::analysis::settle::{Exponents, Policy};
    // At 3.2 Hz the up sweep rides a 1.1 m period-1 response, the down sweep a
    // 0.49 m chaotic one (measured); both are reached from rest-like states.
    let mut policy = Policy::new(Steps::new(1e-3, 100, 100), 4096, Exponents::WhenAperiodic);
    policy.keep = 256;
    let req = BasinRequest {
        params: Params {
            frequency: 3.2,
            ..Params::default()
        },
        x: (0, Linspace::new("z_s", -0.5, 0.5, 8).unwrap()),
        y: (7, Linspace::new("z_s_dot", -5.0, 5.0, 8).unwrap()),
        initial: [0.0; 14],
        policy,
        slice: None,
    };
    let (b, _) = req
        .run(&mut CpuBackend::new(0).unwrap(), &NoProgress, None)
        .unwrap();
    let classes: Vec<Class> = b.attractors.iter().map(|a| a.class).collect();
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
    assert!(big.max_z_s > 1.0, "{big:?}");
    let chaos = b
        .attractors
        .iter()
        .find(|a| a.class == Class::Chaotic)
        .unwrap();
    assert!(chaos.exponent > 0.0, "{chaos:?}");
}

#[test]
fn a_streamed_bifurcation_equals_the_whole_one() {
    for continuation in [None, Some(Direction::Up)] {
        let req = BifurcationRequest {
            base: Params::default(),
            key: "d_n",
            values: (0..7).map(|i| 1.5 + 0.05 * i as f64).collect(),
            points: 4,
            continuation,
            initial: [0.0; 14],
            policy: bifurcation::policy(Steps::new(1e-3, 100, 20), 600, 4),
        };
        let whole = req
            .run(&mut CpuBackend::new(0).unwrap(), &NoProgress)
            .unwrap();
        let mut chunks = Vec::new();
        req.run_chunked(
            &mut CpuBackend::new(0).unwrap(),
            &NoProgress,
            3,
            None,
            |b| {
                chunks.push(b.clone());
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(
            chunks.iter().map(|b| b.values.len()).collect::<Vec<_>>(),
            [3, 3, 1]
        );
        let verdicts: Vec<_> = chunks.iter().flat_map(|b| b.verdicts.clone()).collect();
        assert_eq!(verdicts.len(), whole.verdicts.len());
        for (a, b) in verdicts.iter().zip(&whole.verdicts) {
            // A chunk's first value starts its own track: only `start` differs.
            assert_eq!(
                (a.class, a.periods, &a.points, a.final_state),
                (b.class, b.periods, &b.points, b.final_state),
                "{continuation:?}"
            );
        }
    }
}

/// A `--vary` track whose member runs away at one frequency is not lost for
/// the rest of the sweep: the next frequency starts from the track's initial
/// state, flagged `restarted`, and settles where the car can (up from
/// 3.0 Hz at A = 0.1 m the member runs away at 4.2 Hz and recovers at
/// 4.3 Hz; at A = 0.5 m it runs away from 3.8 Hz on, measured).
#[test]
fn a_runaway_vary_member_restarts_at_the_next_frequency() {
    use fullcar::analysis::settle::Start;
    let rows = SweepRequest::new(
        Params::default(),
        frequency_steps(3.0, 4.5, 0.1).unwrap(),
        sweep::policy(Steps::new(1e-3, 100, 0), sweep::MAX_PERIODS),
    )
    .directions(vec![Direction::Up])
    .vary("amplitude", vec![0.1, 0.5])
    .unwrap()
    .run(&mut CpuBackend::new(0).unwrap(), &NoProgress)
    .unwrap();
    let failed = |r: &SweepRow| matches!(r.class, Class::Failed(_));
    let mut recovered = 0;
    for a in [0.1, 0.5] {
        let track: Vec<&SweepRow> = rows.iter().filter(|r| r.vary == Some(a)).collect();
        assert_eq!(track.len(), 16, "A = {a}: every frequency has its row");
        assert!(track.iter().any(|r| failed(r)), "A = {a}: a runaway");
        for w in track.windows(2) {
            if failed(w[0]) {
                assert_eq!(
                    w[1].start,
                    Start::Restarted,
                    "A = {a}, {} Hz",
                    w[1].frequency
                );
                recovered += usize::from(!failed(w[1]));
            }
        }
    }
    assert!(recovered >= 1, "no restarted member settled: {rows:#?}");
}
