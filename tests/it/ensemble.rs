//! The CPU backend: determinism across thread counts, failed members as data,
//! continuation stages.

use fullcar::backend::CpuBackend;
use fullcar::ensemble::{
    Backend, BackendError, EnsembleResult, Initial, NoProgress, PerPeriod, Schedule, Stage, Status,
};
use fullcar::model::{Params, State};

/// A mixed stage: several frequencies and initial states.
pub fn mixed_stage(members: usize, transient: u32, recorded: u32) -> Stage {
    let params = (0..members)
        .map(|m| Params {
            frequency: 1.0 + 0.7 * m as f64,
            d_n: 0.6 + 0.1 * (m % 5) as f64,
            ..Params::default()
        })
        .collect();
    let initial = (0..members)
        .map(|m| {
            let mut y = [0.0; 14];
            y[0] = 0.002 * m as f64;
            y[8] = -0.01 * (m % 3) as f64;
            y
        })
        .collect();
    Stage::new(
        params,
        Initial::Given(initial),
        Schedule {
            transient,
            recorded,
            ..Schedule::default()
        },
        PerPeriod {
            max_abs: true,
            poincare: true,
            lyapunov: false,
        },
    )
}

/// Adds a member that becomes non-finite (NaN start) and one that runs away
/// (a 50 m road, beyond the 10 m runaway bound); returns their indices.
pub fn with_failing_members(mut stage: Stage) -> (Stage, usize, usize) {
    let Initial::Given(states) = &mut stage.initial else {
        unreachable!()
    };
    let mut nan = [0.0; 14];
    nan[3] = f64::NAN;
    states.push(nan);
    stage.params.push(Params::default());
    states.push([0.0; 14]);
    stage.params.push(Params {
        amplitude: 50.0,
        ..Params::default()
    });
    let n = stage.params.len();
    (stage, n - 2, n - 1)
}

/// Checks that the failing members are reported and the others equal `clean`.
pub fn check_failures(result: &EnsembleResult, clean: &EnsembleResult, nan: usize, runaway: usize) {
    assert_eq!(result.status[nan], Status::NonFinite);
    assert_eq!(result.failed_at[nan], 0);
    assert_eq!(result.status[runaway], Status::Runaway);
    for m in 0..clean.len() {
        assert_eq!(result.status[m], Status::Ok, "member {m}");
        assert_eq!(result.final_state[m], clean.final_state[m], "member {m}");
        assert_eq!(result.points(m), clean.points(m), "member {m}");
        assert_eq!(result.period_max(m), clean.period_max(m), "member {m}");
    }
}

#[test]
fn cpu_results_do_not_depend_on_thread_count() {
    let stage = mixed_stage(9, 5, 6);
    let one = CpuBackend::new(1)
        .unwrap()
        .run(&stage, &NoProgress)
        .unwrap();
    let two = CpuBackend::new(2)
        .unwrap()
        .run(&stage, &NoProgress)
        .unwrap();
    assert_eq!(one, two);
    assert_eq!(one.periods, 6);
    assert!(one.recorded.iter().all(|&r| r == 6));
    assert!(one.status.iter().all(|s| *s == Status::Ok));
}

/// Every vector unit the processor has computes the same bits (one FMA per
/// `mul_add` everywhere; the portable build's software FMA is slow, so the
/// ensemble is small).
#[test]
fn cpu_results_do_not_depend_on_the_vector_unit() {
    use fullcar::backend::VectorUnit;
    let mut stage = mixed_stage(9, 1, 2);
    stage.record.lyapunov = true;
    let run = |unit| {
        CpuBackend::with_unit(1, unit)
            .unwrap()
            .run(&stage, &NoProgress)
            .unwrap()
    };
    let portable = run(VectorUnit::Portable);
    let mut compared = 0;
    for unit in [VectorUnit::Avx512, VectorUnit::Avx2] {
        if unit.available() {
            assert_eq!(run(unit), portable, "{}", unit.name());
            compared += 1;
        }
    }
    if cfg!(target_arch = "x86_64") {
        // Every x86-64 processor of the last decade has AVX2 and FMA.
        assert!(compared > 0, "no vector unit was compared");
    }
    assert!(CpuBackend::with_unit(1, VectorUnit::Portable).is_ok());
}

#[test]
fn cpu_failed_members_are_data_not_panics() {
    let clean_stage = mixed_stage(4, 2, 3);
    let clean = CpuBackend::new(0)
        .unwrap()
        .run(&clean_stage, &NoProgress)
        .unwrap();
    let (stage, nan, runaway) = with_failing_members(clean_stage);
    let result = CpuBackend::new(0)
        .unwrap()
        .run(&stage, &NoProgress)
        .unwrap();
    check_failures(&result, &clean, nan, runaway);
}

/// Two continuation stages equal one long run; the second stage's changed
/// parameters take effect from the first stage's final states.
pub fn check_continuation(backend: &mut dyn Backend, fresh: &mut dyn Backend) {
    let whole = mixed_stage(5, 0, 7);
    let reference = fresh.run(&whole, &NoProgress).unwrap();
    let mut first = mixed_stage(5, 0, 3);
    let a = backend.run(&first, &NoProgress).unwrap();
    first.initial = Initial::Continue;
    first.schedule.recorded = 4;
    let b = backend.run(&first, &NoProgress).unwrap();
    assert_eq!(b.final_state, reference.final_state);
    for m in 0..5 {
        assert_eq!(b.points(m), &reference.points(m)[3..]);
        assert_eq!(a.points(m), &reference.points(m)[..3]);
    }
    // Changed parameters: continue at a new frequency.
    let mut changed = first.clone();
    for p in &mut changed.params {
        p.frequency += 0.5;
    }
    let c = backend.run(&changed, &NoProgress).unwrap();
    let mut restart = changed.clone();
    restart.initial = Initial::Given(b.final_state.clone());
    let d = fresh.run(&restart, &NoProgress).unwrap();
    assert_eq!(c.final_state, d.final_state);
}

/// Per-member lengths run each member exactly its own periods, and a run
/// split in two with the first part's final separations carried into the
/// second gives the same states, records and exponent logs as one run.
pub fn check_lengths_and_separation(backend: &mut dyn Backend, tol: f64) {
    let mut whole = mixed_stage(5, 0, 8);
    whole.record.lyapunov = true;
    let one = backend.run(&whole, &NoProgress).unwrap();
    let mut first = mixed_stage(5, 0, 5);
    first.record.lyapunov = true;
    first.lengths = Some(vec![5, 3, 5, 1, 5]);
    let a = backend.run(&first, &NoProgress).unwrap();
    assert_eq!(a.recorded, vec![5, 3, 5, 1, 5]);
    let mut second = first.clone();
    second.schedule.recorded = 7;
    second.lengths = Some(vec![3, 5, 3, 7, 3]);
    second.initial = Initial::Given(a.final_state.clone());
    second.separation = Some(a.final_separation.clone());
    let b = backend.run(&second, &NoProgress).unwrap();
    let close = |x: &[f64], y: &[f64], what: &str, m: usize| {
        for (u, v) in x.iter().zip(y) {
            assert!(
                (u - v).abs() <= tol * (1.0 + v.abs()),
                "member {m} {what}: {u} vs {v}"
            );
        }
    };
    for m in 0..5 {
        let points: Vec<State> = a.points(m).iter().chain(b.points(m)).copied().collect();
        assert_eq!(points.len(), 8, "member {m}");
        close(
            points.concat().as_slice(),
            one.points(m).concat().as_slice(),
            "points",
            m,
        );
        let maxes: Vec<f64> = a
            .period_max(m)
            .iter()
            .chain(b.period_max(m))
            .flatten()
            .copied()
            .collect();
        close(&maxes, &one.period_max(m).concat(), "max |q|", m);
        let logs: Vec<f64> = a
            .growth_of(m)
            .iter()
            .chain(b.growth_of(m))
            .copied()
            .collect();
        // The second part's shadow is placed at d0 along the carried
        // direction, the whole run's renormalised there: the same up to the
        // rounding of a 1e-8 separation on 0.1 m states (about 1e-9 of it),
        // which the dynamics amplifies a little.
        for (j, (u, v)) in logs.iter().zip(one.growth_of(m)).enumerate() {
            assert!(
                (u - v).abs() <= 1e-5,
                "member {m} growth log {j}: {u} vs {v}"
            );
        }
        close(&b.final_state[m], &one.final_state[m], "final state", m);
    }
}

#[test]
fn cpu_member_lengths_and_carried_separations() {
    check_lengths_and_separation(&mut CpuBackend::new(0).unwrap(), 1e-9);
}

#[test]
fn cpu_per_period_maxima_match_the_scalar_integrator() {
    use fullcar::integrate::{rk4_period, StepGrid};
    use fullcar::model::Vehicle;
    let stage = mixed_stage(3, 2, 4);
    let r = CpuBackend::new(0)
        .unwrap()
        .run(&stage, &NoProgress)
        .unwrap();
    let Initial::Given(initial) = &stage.initial else {
        unreachable!()
    };
    for (m, p) in stage.params.iter().enumerate() {
        let grid = StepGrid::new(p.frequency, 1e-3, 100).unwrap();
        let v = Vehicle::new(p);
        let mut y = initial[m];
        for _ in 0..2 {
            rk4_period(&v, &grid, &mut y, |_, _| {});
        }
        let records = r.period_max(m);
        assert_eq!(
            records.len(),
            stage.schedule.recorded as usize,
            "member {m}: one maximum per recorded period"
        );
        for (j, recorded) in records.iter().enumerate() {
            let mut max = [0.0f64; 7];
            for (i, q) in max.iter_mut().enumerate() {
                *q = y[i].abs();
            }
            rk4_period(&v, &grid, &mut y, |_, s| {
                for (i, q) in max.iter_mut().enumerate() {
                    *q = q.max(s[i].abs());
                }
            });
            for i in 0..7 {
                assert!(
                    (recorded[i] - max[i]).abs() < 1e-9,
                    "member {m} period {j} dof {i}"
                );
            }
        }
    }
}

#[test]
fn cpu_continuation_stages() {
    check_continuation(
        &mut CpuBackend::new(0).unwrap(),
        &mut CpuBackend::new(0).unwrap(),
    );
}

#[test]
fn malformed_stages_are_refused() {
    let mut backend = CpuBackend::new(0).unwrap();
    let mut stage = mixed_stage(3, 0, 1);
    stage.initial = Initial::Continue;
    assert!(matches!(
        backend.run(&stage, &NoProgress),
        Err(BackendError::NoPrevious { had: 0, want: 3 })
    ));
    stage.initial = Initial::Given(vec![[0.0; 14]; 2] as Vec<State>);
    assert!(matches!(
        backend.run(&stage, &NoProgress),
        Err(BackendError::Count {
            what: "initial states",
            got: 2,
            members: 3
        })
    ));
    let mut stage = mixed_stage(3, 0, 1);
    stage.params[1].m_s = -1.0;
    let err = backend.run(&stage, &NoProgress).unwrap_err();
    assert!(
        matches!(&err, BackendError::Member { index: 1, error } if error.to_string().contains("m_s")),
        "{err:?}"
    );
    assert!(err.to_string().contains("member 1"), "{err}");
}

/// The batched, vectorised CPU engine against the scalar reference RK4, member
/// by member (11 members: one full batch of 8 and a partial one).
const BATCH_VS_SCALAR_TOL: f64 = 1e-9;

/// Runs `stage` on the CPU backend and compares every member's period ends
/// with the scalar reference RK4.
fn check_batches_against_scalar(stage: &Stage) {
    use super::common::rk4_period_ends;
    use fullcar::integrate::StepGrid;
    let r = CpuBackend::new(0).unwrap().run(stage, &NoProgress).unwrap();
    let Initial::Given(initial) = &stage.initial else {
        unreachable!()
    };
    let recorded = stage.schedule.recorded as usize;
    for (m, p) in stage.params.iter().enumerate() {
        let grid = StepGrid::new(p.frequency, 1e-3, 100).unwrap();
        let ends = rk4_period_ends(p, &grid, initial[m], recorded as u32);
        for (j, point) in r.points(m).iter().enumerate() {
            let diff = super::common::max_displacement_diff(point, &ends[j + 1]);
            assert!(
                diff < BATCH_VS_SCALAR_TOL,
                "member {m}, period {j}: {diff:e}"
            );
        }
        assert_eq!(r.final_state[m], r.points(m)[recorded - 1]);
    }
}

#[test]
fn cpu_batches_match_the_scalar_integrator() {
    check_batches_against_scalar(&mixed_stage(11, 0, 10));
}

/// The lane engine's other paths: general exponents (`powf` lane by lane)
/// and tires that cannot pull, in a full batch and a single member.
#[test]
fn cpu_batches_match_the_scalar_integrator_off_the_defaults() {
    use fullcar::model::TireContact;
    let mut stage = mixed_stage(9, 0, 6);
    for (m, p) in stage.params.iter_mut().enumerate() {
        p.n_sf = 1.2 + 0.05 * m as f64;
        p.n_usr = 1.3;
        p.tire_contact = TireContact::Unilateral;
        p.amplitude = 0.12;
    }
    check_batches_against_scalar(&stage);
    let mut lifted = mixed_stage(9, 0, 6);
    for p in lifted.params.iter_mut() {
        p.tire_contact = TireContact::Unilateral;
        p.amplitude = 0.12;
    }
    check_batches_against_scalar(&lifted);
    // The clamp was exercised: some wheel left the road.
    let mut bilateral = lifted.clone();
    for p in bilateral.params.iter_mut() {
        p.tire_contact = TireContact::Bilateral;
    }
    let run = |s: &Stage| CpuBackend::new(0).unwrap().run(s, &NoProgress).unwrap();
    assert_ne!(run(&lifted).final_state, run(&bilateral).final_state);
}

#[test]
fn a_members_result_does_not_depend_on_its_batch() {
    let stage = mixed_stage(11, 2, 3);
    let all = CpuBackend::new(0)
        .unwrap()
        .run(&stage, &NoProgress)
        .unwrap();
    let Initial::Given(initial) = &stage.initial else {
        unreachable!()
    };
    for m in [0, 5, 9, 10] {
        let alone = stage.slice(m..m + 1, Initial::Given(vec![initial[m]]));
        let r = CpuBackend::new(1)
            .unwrap()
            .run(&alone, &NoProgress)
            .unwrap();
        assert_eq!(r.final_state[0], all.final_state[m], "member {m}");
        assert_eq!(r.points(0), all.points(m), "member {m}");
        assert_eq!(r.period_max(0), all.period_max(m), "member {m}");
    }
}

/// A left–right symmetric car on a symmetric road (β = 0) stays exactly
/// symmetric on the CPU backend: the left and right corners go through the
/// same arithmetic, so no rounding seeds a roll motion the physics does not
/// have (users studying symmetry-breaking bifurcations perturb the roll
/// themselves).
#[test]
fn cpu_keeps_a_symmetric_car_exactly_symmetric() {
    let mut stage = mixed_stage(9, 0, 8);
    for p in stage.params.iter_mut() {
        p.beta = 0.0;
    }
    stage.initial = Initial::Given(
        (0..9)
            .map(|m| {
                let mut y = [0.0; 14];
                y[0] = 0.003 * m as f64;
                y[2] = 0.002;
                (y[3], y[4]) = (0.001, 0.001);
                y
            })
            .collect(),
    );
    let r = CpuBackend::new(0)
        .unwrap()
        .run(&stage, &NoProgress)
        .unwrap();
    for m in 0..9 {
        for y in r.points(m) {
            assert_eq!((y[1], y[8]), (0.0, 0.0), "member {m} rolls");
            assert_eq!((y[3], y[10]), (y[4], y[11]), "member {m}, front");
            assert_eq!((y[5], y[12]), (y[6], y[13]), "member {m}, rear");
        }
        assert!(r.points(m)[7][0] != 0.0, "the car must move");
    }
}

/// Every backend resolves a stage's initial states through `Initial::states`:
/// a continuation needs the previous stage to have had as many members.
#[test]
fn a_continuation_needs_one_previous_state_per_member() {
    let prev = vec![[0.5; 14]; 3];
    let given = Initial::Given(vec![[1.0; 14]; 2]);
    assert_eq!(given.states(Some(&prev), 2).unwrap(), &[[1.0; 14]; 2][..]);
    assert_eq!(Initial::Continue.states(Some(&prev), 3).unwrap(), &prev[..]);
    for (previous, had) in [(Some(&prev[..]), 3), (None, 0)] {
        match Initial::Continue.states(previous, 4) {
            Err(BackendError::NoPrevious { had: h, want: 4 }) => assert_eq!(h, had),
            other => panic!("{other:?}"),
        }
    }
}
