//! Verdicts held against longer and independent runs: every class settling
//! reports at the paper's settings survives ten times the periods on a plain
//! integration; settled orbits lie within their integration error of the
//! grid's own fixed point; the paper's cases are decided; the downward
//! sweep's jump into period 2 is found, and not moved by a longer transient
//! or by the predictor; no jump lies inside a band.

use super::analyses::{bifurcation_at, sweep_rows};
use fullcar::analysis::chaos::{exponent_of, policy as exponent_policy, MAX_PERIODS};
use fullcar::analysis::rotation::LOCK_MAX_PERIOD;
use fullcar::analysis::settle::{Exponents, Policy, Track, Verdict};
use fullcar::analysis::sweep::{detect_bands, detect_jumps, Direction, SweepRequest};
use fullcar::analysis::verdict::{returns, Class, Sign};
use fullcar::analysis::Steps;
use fullcar::backend::CpuBackend;
use fullcar::ensemble::{Backend, Initial, NoProgress, PerPeriod, Schedule, Stage};
use fullcar::integrate::lyapunov::Estimate;
use fullcar::integrate::{rk4_period, StepGrid};
use fullcar::model::{Params, State, Vehicle};

/// After ten times the periods, a periodic verdict's orbit still repeats
/// within this fraction of its size (it has only converged further) …
const LONG_REPEAT_REL: f64 = 1e-6;
/// … and its points lie within this distance (m or rad) of the verdict's:
/// twice the settling tolerance, which is about 1e-6 m at dt = 1e-3 s.
const LONG_POINT_TOL: f64 = 1e-5;
/// A torus's exponent over ten times the periods stays this close to zero (1/s).
const TORUS_LONG_EXPONENT: f64 = 0.01;

/// Runs `periods` more periods from a verdict's final state on the plain
/// CPU engine, with the exponent; returns the last `keep` points and the
/// exponent (after `align` periods that are not counted).
fn run_on(p: &Params, from: State, periods: u32, keep: u32) -> (Vec<State>, Estimate) {
    let align = 50;
    let stage = Stage::new(
        vec![*p],
        Initial::Given(vec![from]),
        Schedule::new(align, periods, 1e-3, 100),
        PerPeriod {
            poincare: true,
            lyapunov: true,
            ..Default::default()
        },
    );
    let r = CpuBackend::new(0)
        .unwrap()
        .run(&stage, &NoProgress)
        .unwrap();
    let points = r.points(0);
    let e = r.growth_series(0).estimate(p.period());
    (points[points.len() - keep as usize..].to_vec(), e)
}

fn size(points: &[State]) -> f64 {
    points
        .iter()
        .flat_map(|p| p[..7].iter())
        .fold(0.0, |a, q| a.max(q.abs()))
}

fn check_longer(p: &Params, v: &Verdict) {
    let periods = (10 * v.periods).max(2000);
    let (points, e) = run_on(p, v.final_state, periods, 800);
    match v.class {
        Class::Periodic(k) => {
            let r = returns(&points, k).unwrap()[0];
            assert!(
                r <= LONG_REPEAT_REL * size(&points),
                "{:?}: period-{k} returns {r:e} after {periods} more periods",
                p.d_n
            );
            let orbit = &v.points[v.points.len() - k..];
            for q in &points[points.len() - k..] {
                let near = orbit
                    .iter()
                    .map(|o| (0..7).fold(0.0f64, |m, i| m.max((o[i] - q[i]).abs())))
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    near <= LONG_POINT_TOL,
                    "d_n {}: period-{k} point moved {near:e}",
                    p.d_n
                );
            }
        }
        Class::Chaotic => {
            assert!(
                e.value > 0.0 && e.value - 3.0 * e.se > 0.0,
                "d_n {}: chaotic, but {e:?} over {periods}",
                p.d_n
            );
        }
        Class::QuasiPeriodic => {
            assert!(
                e.value.abs() < TORUS_LONG_EXPONENT,
                "d_n {}: quasi-periodic, but {e:?}",
                p.d_n
            );
            // No period up to the longest the torus test excludes.
            let r = (1..=LOCK_MAX_PERIOD)
                .map(|k| returns(&points, k).unwrap()[0])
                .fold(f64::INFINITY, f64::min);
            assert!(
                r > 1e-4 * size(&points),
                "d_n {}: quasi-periodic, but repeats within {r:e}",
                p.d_n
            );
        }
        other => panic!("d_n {}: {other} is not a class this test expects", p.d_n),
    }
}

#[test]
fn bifurcation_verdicts_hold_over_ten_times_the_periods() {
    // period-1 (slow), period-1 after a long chaotic transient, chaotic,
    // chaotic, quasi-periodic, period-1 (fast)
    holds_at_3_4(
        &[0.35, 0.375, 0.6, 1.0, 1.35, 1.8],
        64,
        &[
            Class::Periodic(1),
            Class::Periodic(1),
            Class::Chaotic,
            Class::Chaotic,
            Class::QuasiPeriodic,
            Class::Periodic(1),
        ],
    );
}

/// The bifurcation's verdicts at 3.4 Hz over D_N `values` are `expected`,
/// and each holds over ten times its periods ([`check_longer`]).
fn holds_at_3_4(values: &[f64], points: u32, expected: &[Class]) {
    let b = bifurcation_at(values.to_vec(), points);
    let classes: Vec<Class> = b.verdicts.iter().map(|v| v.class).collect();
    assert_eq!(classes, expected);
    for (d_n, v) in values.iter().zip(&b.verdicts) {
        let p = Params {
            frequency: 3.4,
            d_n: *d_n,
            ..Params::default()
        };
        check_longer(&p, v);
    }
}

/// Issue 25 item 2: phase locking on the torus is its period, however long.
/// At 3.4 Hz, D_N 0.66 and 1.2 were "quasi-periodic" after 858 and 1340
/// periods; 20,000-period runs repeat after 76 and 24 periods to 1e-12 of
/// their span. D_N 1.37 stays a torus: its rotation number, measured to
/// 1e-8 over 768 periods, has no fraction of denominator up to 256 near it.
#[test]
fn a_locked_orbit_is_its_period_and_a_torus_excludes_locking() {
    holds_at_3_4(
        &[0.66, 1.2, 1.37],
        128,
        &[
            Class::Periodic(76),
            Class::Periodic(24),
            Class::QuasiPeriodic,
        ],
    );
}

#[test]
fn a_settled_orbit_is_within_its_integration_error_of_the_grids_fixed_point() {
    for f in [2.0, 6.0, 9.0] {
        let p = Params {
            frequency: f,
            ..Params::default()
        };
        let track = Track {
            points: vec![p],
            initial: [0.0; 14],
        };
        let mut policy = Policy::new(Steps::new(1e-3, 100, 0), 4096, Exponents::WhenAperiodic);
        policy.first = 9;
        let v = &fullcar::analysis::settle::settle(
            &mut CpuBackend::new(0).unwrap(),
            &[track],
            &policy,
            &NoProgress,
        )
        .unwrap()[0][0];
        assert_eq!(v.class, Class::Periodic(1), "{f} Hz");
        // The grid's own fixed point: 3000 more periods at the same step.
        let (vehicle, grid) = (Vehicle::new(&p), StepGrid::new(f, 1e-3, 100).unwrap());
        let mut fixed = v.final_state;
        for _ in 0..3000 {
            rk4_period(&vehicle, &grid, &mut fixed, |_, _| {});
        }
        // One period's integration error there: dt against dt/2.
        let (mut coarse, mut fine) = (fixed, fixed);
        rk4_period(&vehicle, &grid, &mut coarse, |_, _| {});
        rk4_period(
            &vehicle,
            &StepGrid::new(f, 5e-4, 200).unwrap(),
            &mut fine,
            |_, _| {},
        );
        let error = (0..7).fold(0.0f64, |m, i| m.max((coarse[i] - fine[i]).abs()));
        let distance = (0..7).fold(0.0f64, |m, i| m.max((v.final_state[i] - fixed[i]).abs()));
        assert!(
            distance <= 2.0 * error,
            "{f} Hz: {distance:e} from the fixed point, error {error:e}"
        );
    }
}

#[test]
fn the_papers_cases_are_decided_by_the_default_exponent_runs() {
    let policy = exponent_policy(Steps::new(1e-3, 100, 100), MAX_PERIODS);
    let run = |d_n: f64| {
        let p = Params {
            frequency: 3.4,
            d_n,
            ..Params::default()
        };
        exponent_of(
            &mut CpuBackend::new(0).unwrap(),
            p,
            [0.0; 14],
            &policy,
            &NoProgress,
        )
        .unwrap()
    };
    let chaotic = run(1.0);
    assert_eq!(
        (chaotic.class, chaotic.sign()),
        (Class::Chaotic, Sign::Positive),
        "{chaotic:?}"
    );
    let torus = run(1.3);
    // The torus runs on past its class until its exponent's sign is decided.
    assert_eq!(
        (torus.class, torus.sign()),
        (Class::QuasiPeriodic, Sign::Zero),
        "{torus:?}"
    );
    let periodic = run(1.8);
    assert_eq!(
        (periodic.class, periodic.sign()),
        (Class::Periodic(1), Sign::Negative),
        "{periodic:?}"
    );
}

fn down_sweep(
    from: f64,
    to: f64,
    transient: u32,
    predictor: bool,
) -> Vec<fullcar::analysis::sweep::SweepRow> {
    let mut policy = fullcar::analysis::sweep::policy(
        Steps::new(1e-3, 100, transient),
        fullcar::analysis::sweep::MAX_PERIODS,
    );
    policy.predictor = predictor;
    SweepRequest {
        base: Params::default(),
        frequencies: fullcar::analysis::grid::frequency_steps(from, to, 0.001).unwrap(),
        directions: vec![Direction::Down],
        vary: None,
        policy,
        slice: None,
    }
    .run(&mut CpuBackend::new(0).unwrap(), &NoProgress)
    .unwrap()
}

#[test]
fn the_downward_sweep_jumps_into_period_two_near_4_94_hz_whatever_the_transient() {
    // From rest at 5.1 Hz the downward sweep rides the period-1 branch until
    // it jumps onto the period-2 branch (the paper's 5.00 Hz jump), 4.936 Hz
    // in the full sweep from 15 Hz.
    let mut at = Vec::new();
    for (transient, predictor) in [(0, true), (40, true), (0, false)] {
        let rows = down_sweep(4.90, 5.10, transient, predictor);
        let jumps = detect_jumps(&rows);
        assert_eq!(
            jumps.len(),
            1,
            "transient {transient}, predictor {predictor}: {jumps:?}"
        );
        let j = jumps[0];
        assert_eq!(
            (j.class_before, j.class_after),
            (Class::Periodic(1), Class::Periodic(2))
        );
        assert!(j.after > 1.5 * j.before, "{j:?}");
        assert!((4.93..=4.945).contains(&j.f_before), "{j:?}");
        at.push(j.f_before);
    }
    let spread = at.iter().fold(f64::NEG_INFINITY, |a, b| a.max(*b))
        - at.iter().fold(f64::INFINITY, |a, b| a.min(*b));
    assert!(
        spread <= 0.0025,
        "the jump moved with the transient or the predictor: {at:?}"
    );
}

#[test]
fn no_jump_lies_inside_a_band_and_the_chaotic_band_is_found() {
    let rows = sweep_rows(Params::default(), 3.0, 3.7, 0.01, vec![Direction::Down]);
    let bands = detect_bands(&rows);
    let chaotic = bands
        .iter()
        .find(|b| b.label() == "chaotic")
        .unwrap_or_else(|| panic!("no chaotic band: {bands:?}"));
    assert!(chaotic.from > 3.4 && chaotic.to < 3.3, "{chaotic:?}");
    for j in detect_jumps(&rows) {
        for b in &bands {
            let (lo, hi) = (b.from.min(b.to), b.from.max(b.to));
            let inside = |f: f64| f > lo && f < hi;
            assert!(
                !(inside(j.f_before) && inside(j.f_after)),
                "{j:?} inside {b:?}"
            );
        }
    }
}

/// Next to a Neimark–Sacker point a stable focus converges so slowly that
/// its section looks like a closed curve. Up the sweep from 5.40 Hz the
/// period-1 orbit is stable up to the point at 5.4724 Hz (|μ| = 0.99963 at
/// 5.47 Hz, 1.0011 at 5.48, measured by `fullcar orbit`): 5.47 Hz must not
/// be called quasi-periodic (it was, before the enclosed orbit was judged),
/// the tori at 5.50-5.52 Hz still are (and keep a zero exponent and no
/// repetition over ten times their periods), and a plain run of 20,000 periods at
/// 5.47 Hz from 1 mm off the orbit comes back to it: a focus, not a torus.
#[test]
fn a_slow_focus_next_to_a_neimark_sacker_point_is_no_torus() {
    use fullcar::analysis::orbit::{OrbitRequest, Stability};
    // The up sweep's track, settled as the sweep settles it, so the tori's
    // final states can be run on.
    let frequencies = fullcar::analysis::grid::frequency_steps(5.40, 5.52, 0.01).unwrap();
    let track = Track {
        points: frequencies
            .iter()
            .map(|&frequency| Params {
                frequency,
                ..Params::default()
            })
            .collect(),
        initial: [0.0; 14],
    };
    let policy = fullcar::analysis::sweep::policy(
        Steps::new(1e-3, 100, 0),
        fullcar::analysis::sweep::MAX_PERIODS,
    );
    let verdicts = fullcar::analysis::settle::settle_with(
        &mut CpuBackend::new(0).unwrap(),
        std::slice::from_ref(&track),
        &policy,
        &NoProgress,
        None,
    )
    .unwrap()
    .remove(0);
    let at = |f: f64| {
        frequencies
            .iter()
            .position(|g| (g - f).abs() < 1e-9)
            .unwrap()
    };
    assert_ne!(verdicts[at(5.47)].class, Class::QuasiPeriodic);
    for f in [5.50, 5.51, 5.52] {
        let v = &verdicts[at(f)];
        assert_eq!(v.class, Class::QuasiPeriodic, "{f} Hz");
        // Each torus keeps an exponent near zero and no repetition over
        // ten times its periods.
        check_longer(&track.points[at(f)], v);
    }
    let p = Params {
        frequency: 5.47,
        ..Params::default()
    };
    let orbit = OrbitRequest {
        params: p,
        initial: [0.0; 14],
        steps: Steps::new(1e-3, 100, 200),
        period: 1,
        max_iterations: 40,
    }
    .run()
    .unwrap();
    assert_eq!(orbit.stability, Stability::Stable);
    let (v, grid) = (Vehicle::new(&p), StepGrid::new(5.47, 1e-3, 100).unwrap());
    let mut y = orbit.fixed_point;
    y[0] += 1e-3;
    let mut off = Vec::new();
    for _ in 0..2 {
        for _ in 0..10_000 {
            rk4_period(&v, &grid, &mut y, |_, _| {});
        }
        off.push((0..14).fold(0.0f64, |m, i| m.max((y[i] - orbit.fixed_point[i]).abs())));
    }
    // A torus keeps its distance; the focus keeps closing in (measured:
    // 1.3e-5 after 20,000 periods).
    assert!(
        off[1] < 1e-4 && off[1] < 0.5 * off[0],
        "off the orbit by {off:?} after 10,000 and 20,000 periods"
    );
}

/// Next to a period doubling the period-1 orbit's flip multiplier is near
/// −1, and a trajectory converging to it alternates slowly. Down the sweep
/// over 4.392-4.376 Hz the period-1 orbit is stable below the doubling at
/// 4.3826 Hz (multiplier −0.9988 at 4.382 Hz, by shooting): no row there
/// is called period 2 (the settled-distance test sees the flip's slow
/// contraction), and the period-2 rows above it stay.
#[test]
fn a_slow_flip_below_a_period_doubling_is_no_period_two_orbit() {
    use fullcar::analysis::orbit::{OrbitRequest, Stability};
    let orbit = OrbitRequest {
        params: Params {
            frequency: 4.382,
            ..Params::default()
        },
        initial: [0.0; 14],
        steps: Steps::new(1e-3, 100, 300),
        period: 1,
        max_iterations: 40,
    }
    .run()
    .unwrap();
    let lead = orbit.multipliers[0];
    assert_eq!(orbit.stability, Stability::Stable, "{lead:?}");
    assert!(
        lead.value.re < -0.998 && lead.value.im.abs() < 1e-9,
        "{lead:?}"
    );
    let rows = sweep_rows(
        Params::default(),
        4.376,
        4.392,
        0.001,
        vec![Direction::Down],
    );
    for r in &rows {
        if r.frequency <= 4.3825 {
            assert_ne!(r.class, Class::Periodic(2), "{} Hz: {rows:#?}", r.frequency);
        }
        if r.frequency >= 4.386 {
            assert_eq!(r.class, Class::Periodic(2), "{} Hz", r.frequency);
        }
    }
}

/// Issue 25 item 3: `sensitivity` locates where chaos ends by bisection and
/// finds chaos that comes back. n_sf at 3.4 Hz, scanned at ×0.9–×1.11 in
/// 5 steps of 5.4 %: chaos ends near ×0.99 and ×1.02, settles over
/// ×1.02–×1.04 (period 9, 18, 72) and comes back to about ×1.06; the scan's
/// members at ×1 and ×1.054 are both chaotic, so only the search between 1
/// and the nearest change can find that window. Checked
/// against members settled on their own: ×1.03 is settled and ×1.05
/// chaotic, and the ranked change's stretch is settled at scales the
/// search did not visit.
#[test]
fn sensitivity_thresholds_are_bisected_and_returning_chaos_is_a_window() {
    use fullcar::analysis::bifurcation::policy;
    use fullcar::analysis::sensitivity::thresholds::{
        side, Side, FAR_REL, STRETCH_REL, THRESHOLD_REL,
    };
    use fullcar::analysis::sensitivity::{scales, SensitivityRequest};
    let steps = Steps::new(1e-3, 100, 100);
    let req = SensitivityRequest {
        base: Params::default(),
        keys: vec!["n_sf"],
        scales: scales(0.9, 1.0 / 0.9, 5),
        policy: policy(steps, 8192, 0),
    };
    let mut cpu = CpuBackend::new(0).unwrap();
    let s = req.run(&mut cpu, &NoProgress).unwrap();
    assert_eq!(s.baseline.class, Class::Chaotic);
    let w = s.windows(0);
    let sides: Vec<Side> = w.iter().map(|w| side(w.class)).collect();
    // Above 1: chaos, a settled stretch, chaos again, settled.
    let at_one = w
        .iter()
        .position(|w| w.from.scale() < 1.0 && w.to.scale() > 1.0)
        .unwrap();
    assert_eq!(sides[at_one], Side::Chaotic);
    let up: Vec<Side> = sides[at_one..]
        .iter()
        .copied()
        .fold(Vec::new(), |mut v, x| {
            if v.last() != Some(&x) {
                v.push(x);
            }
            v
        });
    // (The stretch between may hold members the budget left unsettled:
    // period 72 near ×1.027 needs more than 8192 periods.)
    assert!(
        up.len() >= 4
            && up[0] == Side::Chaotic
            && up[1] != Side::Chaotic
            && up[2] == Side::Chaotic
            && up[3] == Side::Settled,
        "{w:?}"
    );
    // Every edge between chaos and a settled class is bisected to the
    // tolerance: THRESHOLD_REL out to the ranked stretch's end, FAR_REL beyond.
    let reach = s.ranking()[0].nearest.unwrap().needs.1.ln().abs();
    for p in w.windows(2) {
        let (a, b) = (side(p[0].class), side(p[1].class));
        if a != b && a != Side::Neither && b != Side::Neither {
            let e = p[0].to;
            let tol = if e.scale().ln().abs() <= reach {
                THRESHOLD_REL
            } else {
                FAR_REL
            };
            assert!(2.0 * e.error().unwrap() <= tol * 1.000001, "{p:?}");
        }
    }
    let mut class_at = |scale: f64| {
        let mut p = Params::default();
        p.n_sf *= scale;
        bifurcation_policy_class(&mut cpu, p, steps)
    };
    assert_ne!(side(class_at(1.03)), Side::Chaotic);
    assert_eq!(class_at(1.05), Class::Chaotic);
    // The ranked change: settled over its stretch, away from the members visited.
    let change = &s.ranking()[0];
    let l = change.nearest.expect("a change that leaves chaos");
    let e = l.edge.scale();
    let toward = if e < 1.0 {
        1.0 / (1.0 + STRETCH_REL)
    } else {
        1.0 + STRETCH_REL
    };
    for f in [0.17, 0.43, 0.71, 0.97] {
        let scale = e * toward.powf(f);
        assert_eq!(side(class_at(scale)), Side::Settled, "x{scale}: {l:?}");
    }
}

fn bifurcation_policy_class(cpu: &mut CpuBackend, p: Params, steps: Steps) -> Class {
    let track = Track {
        points: vec![p],
        initial: [0.0; 14],
    };
    let policy = fullcar::analysis::bifurcation::policy(steps, 8192, 0);
    fullcar::analysis::settle::settle(cpu, &[track], &policy, &NoProgress).unwrap()[0][0].class
}
