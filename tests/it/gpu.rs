//! The GPU backend against the f64 CPU reference, on Mesa's lavapipe in CI:
//! periodic and aperiodic members within the validation tolerances, failed
//! members, chunking under a forced small buffer limit, continuation.

use super::common::Rng;
use super::ensemble::{
    check_continuation, check_failures, check_lengths_and_separation, mixed_stage,
    with_failing_members,
};
use super::gpu_common::{gpu, gpu_with};
use fullcar::analysis::validate::{
    builtin_cases, compare, policy, settle_cases, DEFAULT_MAX_PERIODS, DEFAULT_PER_GROUP,
    DEFAULT_TRANSIENT,
};
use fullcar::analysis::Steps;
use fullcar::backend::gpu::GpuOptions;
use fullcar::backend::CpuBackend;
use fullcar::ensemble::{
    Backend, BackendError, Initial, NoProgress, PerPeriod, Precision, Schedule, Stage,
};
use fullcar::model::{Params, State, TireContact, Vehicle, STATE_LEN};

/// The built-in cases as one plain stage (no settling).
fn cases_stage(per_group: usize, transient: u32, recorded: u32) -> Stage {
    let cases = builtin_cases(per_group);
    Stage::new(
        cases.iter().map(|c| c.params).collect(),
        Initial::Given(cases.iter().map(|c| c.initial).collect()),
        Schedule {
            transient,
            recorded,
            ..Schedule::default()
        },
        PerPeriod {
            max_abs: true,
            poincare: true,
            ..Default::default()
        },
    )
}

fn check_against_cpu(precision: Precision) {
    let Some(mut g) = gpu(precision) else { return };
    let cases = builtin_cases(DEFAULT_PER_GROUP);
    let p = policy(
        Steps::new(1e-3, 100, DEFAULT_TRANSIENT),
        DEFAULT_MAX_PERIODS,
    );
    let mut cpu = CpuBackend::new(0).unwrap();
    let reference = settle_cases(&mut cpu, &cases, &p, &NoProgress).unwrap();
    let tested = settle_cases(&mut g, &cases, &p, &NoProgress).unwrap();
    let rows = compare(&cases, &reference, &tested, precision);
    assert!(rows.iter().any(|r| r.class == "period-1"), "{rows:?}");
    assert!(rows.iter().any(|r| r.class == "chaotic"), "{rows:?}");
    for row in rows {
        assert!(row.pass, "{} GPU vs CPU: {row:?}", precision.name());
    }
}

#[test]
fn gpu_member_lengths_and_carried_separations() {
    // f64 on the GPU: its sine and cosine are the CPU's polynomials, so the
    // split run and the whole run agree to rounding.
    let Some(mut g) = gpu(Precision::F64) else {
        return;
    };
    check_lengths_and_separation(&mut g, 1e-9);
}

#[test]
fn gpu_per_period_records_match_the_cpus() {
    for precision in [Precision::F32, Precision::F64] {
        let Some(mut g) = gpu(precision) else { return };
        let mut stage = mixed_stage(6, 2, 5);
        stage.record.lyapunov = true;
        stage.lengths = Some(vec![5, 2, 5, 0, 4, 5]);
        let a = CpuBackend::new(0)
            .unwrap()
            .run(&stage, &NoProgress)
            .unwrap();
        let b = g.run(&stage, &NoProgress).unwrap();
        let tol = if precision == Precision::F64 {
            1e-9
        } else {
            1e-4
        };
        assert_eq!(a.recorded, b.recorded, "{}", precision.name());
        for m in 0..6 {
            for (x, y) in a
                .period_max(m)
                .iter()
                .flatten()
                .zip(b.period_max(m).iter().flatten())
            {
                assert!(
                    (x - y).abs() <= tol,
                    "{} member {m}: max {x} vs {y}",
                    precision.name()
                );
            }
            for (x, y) in a
                .points(m)
                .iter()
                .flatten()
                .zip(b.points(m).iter().flatten())
            {
                assert!(
                    (x - y).abs() <= tol * 10.0,
                    "{} member {m}: point {x} vs {y}",
                    precision.name()
                );
            }
            assert_eq!(a.growth_of(m).len(), b.growth_of(m).len());
        }
    }
}

#[test]
fn gpu_f32_matches_cpu_on_periodic_and_aperiodic_members() {
    check_against_cpu(Precision::F32);
}

#[test]
fn gpu_f64_matches_cpu_on_periodic_and_aperiodic_members() {
    check_against_cpu(Precision::F64);
}

/// Members with the default exponents get the same bits from the kernel
/// specialised for them as from the general one, which a dispatch uses once
/// one member has another exponent.
#[test]
fn gpu_default_exponent_kernel_computes_what_the_general_one_does() {
    for precision in [Precision::F32, Precision::F64] {
        let Some(mut g) = gpu(precision) else { return };
        let default = cases_stage(2, 2, 3);
        let mut general = default.clone();
        general.params.push(Params {
            n_sf: 2.0,
            ..Params::default()
        });
        if let Initial::Given(states) = &mut general.initial {
            states.push([0.0; 14]);
        }
        let a = g.run(&default, &NoProgress).unwrap();
        let b = g.run(&general, &NoProgress).unwrap();
        let n = default.len();
        assert_eq!(
            a.final_state[..],
            b.final_state[..n],
            "{}",
            precision.name()
        );
        assert_eq!(a.max_abs[..], b.max_abs[..n * 3], "{}", precision.name());
        assert_eq!(a.poincare[..], b.poincare[..n * 3], "{}", precision.name());
        assert_ne!(b.final_state[n], b.final_state[n - 1]);
    }
}

/// The phases a run reports lie within its wall time, and the kernel's is
/// among them.
#[test]
fn gpu_run_phases_add_up_within_the_run() {
    let Some(mut g) = gpu(Precision::F32) else {
        return;
    };
    let st = cases_stage(2, 1, 2);
    let started = std::time::Instant::now();
    g.run(&st, &NoProgress).unwrap();
    let wall = started.elapsed();
    let p = g.last_phases();
    assert!(p.kernel > std::time::Duration::ZERO, "{p:?}");
    assert!(p.host > std::time::Duration::ZERO, "{p:?}");
    assert!(
        p.host + p.upload + p.kernel + p.readback <= wall,
        "{p:?} in {wall:?}"
    );
}

#[test]
fn gpu_failed_members_are_data() {
    let Some(mut g) = gpu(Precision::F32) else {
        return;
    };
    let clean_stage = mixed_stage(4, 2, 3);
    let clean = g.run(&clean_stage, &NoProgress).unwrap();
    let (stage, nan, runaway) = with_failing_members(clean_stage);
    let result = g.run(&stage, &NoProgress).unwrap();
    check_failures(&result, &clean, nan, runaway);
}

#[test]
fn gpu_splits_an_ensemble_larger_than_the_buffer_limit() {
    let Some(mut whole) = gpu(Precision::F32) else {
        return;
    };
    let small = GpuOptions {
        max_binding_bytes: Some(2048),
        ..Default::default()
    };
    let Some(mut split) = gpu_with(small) else {
        return;
    };
    // 150 members × 240-byte records = 36 kB: 18 chunks of 8 members.
    let stage = mixed_stage(150, 1, 2);
    let a = whole.run(&stage, &NoProgress).unwrap();
    let b = split.run(&stage, &NoProgress).unwrap();
    assert_eq!(a.status, b.status);
    assert_eq!(a.recorded, b.recorded);
    assert_eq!(a.final_state, b.final_state);
    assert_eq!(a.poincare, b.poincare);
    assert_eq!(a.max_abs, b.max_abs);
    assert_eq!(a, b);
    let too_many_points = mixed_stage(2, 0, 10);
    let tiny = GpuOptions {
        max_binding_bytes: Some(256),
        ..Default::default()
    };
    if let Some(mut t) = gpu_with(tiny) {
        let err = t.run(&too_many_points, &NoProgress).unwrap_err();
        assert!(err.to_string().contains("record fewer points"), "{err}");
    }
}

#[test]
fn gpu_continuation_keeps_states_on_the_device() {
    let (Some(mut a), Some(mut b)) = (gpu(Precision::F32), gpu(Precision::F32)) else {
        return;
    };
    check_continuation(&mut a, &mut b);
}

#[test]
fn gpu_f64_refuses_exponents_it_cannot_raise() {
    let Some(mut g) = gpu(Precision::F64) else {
        return;
    };
    let mut stage = mixed_stage(2, 0, 1);
    stage.params[1] = Params {
        n_usf: 1.3,
        ..Params::default()
    };
    let err = g.run(&stage, &NoProgress).unwrap_err();
    assert!(
        matches!(
            err,
            BackendError::Refused {
                remedy: fullcar::ensemble::Remedy::F32OrCpu,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("n_usf = 1.3"), "{err}");
}

/// Random members and states: both tire-contact modes, damping scales and
/// exponents off their defaults (multiples of 1/4 where the f64 kernel needs
/// them), displacements of ±0.15 m and ±0.2 rad (tires lifting off the road
/// in the unilateral mode), rates of ±2 m/s and ±3 rad/s, any time.
fn random_cases(n: usize, quarter_exponents: bool) -> (Vec<Params>, Vec<State>, Vec<f64>) {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let exponent = |rng: &mut Rng| {
        let n = 1.0 + rng.unit();
        if quarter_exponents {
            (n * 4.0).round() / 4.0
        } else {
            n
        }
    };
    let mut params = Vec::new();
    let mut states = Vec::new();
    let mut times = Vec::new();
    for i in 0..n {
        let mut p = Params {
            frequency: 0.5 + 12.0 * rng.unit(),
            d_n: 0.2 + 1.5 * rng.unit(),
            ..Params::default()
        };
        if i % 2 == 1 {
            p.tire_contact = TireContact::Unilateral;
        }
        if i % 3 != 0 {
            (p.n_sf, p.n_sr) = (exponent(&mut rng), exponent(&mut rng));
            (p.n_usf, p.n_usr) = (exponent(&mut rng), exponent(&mut rng));
        }
        let mut y = [0.0; STATE_LEN];
        for (s, v) in y.iter_mut().enumerate() {
            let scale = match s {
                1 | 2 => 0.2,
                0 | 3..=6 => 0.15,
                8 | 9 => 3.0,
                _ => 2.0,
            };
            *v = rng.within(scale);
        }
        params.push(p);
        states.push(y);
        times.push(10.0 * rng.unit());
    }
    (params, states, times)
}

/// The kernel's right-hand side against the CPU's at random states, per
/// entry, relative to the largest |dy| of that entry over all cases (forces
/// cancel, so an entry near zero is judged on its entry's scale). f32 rounds
/// its inputs and every force at 6e-8; f64 only differs where its sine,
/// cosine and powers are the CPU's polynomials and sqrt chains rather than
/// libm's. Measured on lavapipe: 4.1e-7 (f32) and 5.5e-16 (f64) of the
/// scale; the tolerances leave room for hardware f32 sines.
#[test]
fn gpu_rhs_matches_the_cpu_at_random_states() {
    const TOL_F32: f64 = 2e-5;
    const TOL_F64: f64 = 1e-13;
    for (precision, tol) in [(Precision::F32, TOL_F32), (Precision::F64, TOL_F64)] {
        let Some(mut g) = gpu(precision) else { return };
        let (params, states, times) = random_cases(600, precision == Precision::F64);
        let got = g.probe_rhs(&params, &states, &times).unwrap();
        let want: Vec<State> = params
            .iter()
            .zip(&states)
            .zip(&times)
            .map(|((p, y), &t)| {
                let mut dy = [0.0; STATE_LEN];
                Vehicle::new(p).derivative(t, y, &mut dy);
                dy
            })
            .collect();
        let mut worst = (0.0f64, 0, 0);
        for s in 0..STATE_LEN {
            let scale = want
                .iter()
                .map(|d| d[s].abs())
                .fold(0.0, f64::max)
                .max(1e-30);
            for (m, (a, b)) in got.iter().zip(&want).enumerate() {
                let rel = (a[s] - b[s]).abs() / scale;
                if rel.is_nan() || rel > worst.0 {
                    worst = (rel, m, s);
                }
            }
        }
        let (rel, m, s) = worst;
        assert!(
            rel <= tol,
            "{}: entry {s} of member {m} ({:?}) differs by {rel:e} of its scale (allowed {tol:e}): gpu {} cpu {}",
            precision.name(),
            params[m].tire_contact,
            got[m][s],
            want[m][s]
        );
        eprintln!(
            "{}: worst relative difference {rel:e} (entry {s})",
            precision.name()
        );
    }
}

/// Issue 25 item 8: on the GPU in f32 a settled orbit's points lie within
/// the tolerance its stated distance gives (validate's, on top of the f64
/// one) of the grid's own fixed point, for orbits that attract fast and
/// slowly (|μ| 0.59 to 0.996), started from rest and continued from a
/// nearby point (where the returns reach the floor before the window).
#[test]
fn an_f32_orbit_lies_within_its_stated_tolerance_of_the_grids_fixed_point() {
    use fullcar::analysis::bifurcation::policy;
    use fullcar::analysis::settle::{settle, Track};
    use fullcar::analysis::validate::point_tol;
    use fullcar::integrate::{rk4_period, StepGrid};
    let Some(mut g) = gpu(Precision::F32) else {
        return;
    };
    let at = |f: f64| Params {
        frequency: f,
        ..Params::default()
    };
    let tracks: Vec<Track> = [1.0, 3.0, 5.0, 5.45]
        .iter()
        .map(|&f| Track {
            points: vec![at(f)],
            initial: [0.0; STATE_LEN],
        })
        .chain([Track {
            points: vec![at(5.0), at(5.001)],
            initial: [0.0; STATE_LEN],
        }])
        .collect();
    let steps = Steps::new(1e-3, 100, 100);
    let verdicts = settle(&mut g, &tracks, &policy(steps, 8192, 4), &NoProgress).unwrap();
    for (track, vs) in tracks.iter().zip(&verdicts) {
        for (p, v) in track.points.iter().zip(vs) {
            let f = p.frequency;
            assert_eq!(
                v.class,
                fullcar::analysis::verdict::Class::Periodic(1),
                "{f} Hz"
            );
            // The grid's own fixed point: 6000 more periods in f64.
            let (vehicle, grid) = (Vehicle::new(p), StepGrid::new(f, 1e-3, 100).unwrap());
            let mut fixed = v.final_state;
            for _ in 0..6000 {
                rk4_period(&vehicle, &grid, &mut fixed, |_, _| {});
            }
            let last = v.points.last().unwrap();
            let dev = (0..7).fold(0.0f64, |m, i| m.max((last[i] - fixed[i]).abs()));
            let tol = point_tol(Precision::F32, v);
            assert!(
                dev <= tol,
                "{f} Hz: {dev:e} from the fixed point, tolerance {tol:e}"
            );
        }
    }
}
