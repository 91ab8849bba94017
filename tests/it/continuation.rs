//! Continuation of period-1 orbits over the frequency, against the sweep's
//! own evidence: where the up sweep jumps, the branch it followed ends in a
//! fold and comes back unstable; where the sweep enters its period-2 band,
//! the branch crosses a period doubling; the weakly forced car's branch has
//! no bifurcation, and its orbits are those shooting finds.

use fullcar::analysis::continuation::{Branch, ContinuationRequest, End, Heading, Kind};
use fullcar::analysis::grid::frequency_steps;
use fullcar::analysis::orbit::{OrbitRequest, Stability, NEWTON_TOL};
use fullcar::analysis::sweep::{detect_jumps, policy, Direction, SweepRequest, MAX_PERIODS};
use fullcar::analysis::verdict::Class;
use fullcar::analysis::Steps;
use fullcar::backend::CpuBackend;
use fullcar::ensemble::NoProgress;
use fullcar::model::{Params, STATE_LEN};

fn orbit(p: Params, transient: u32) -> [f64; STATE_LEN] {
    OrbitRequest {
        params: p,
        initial: [0.0; STATE_LEN],
        steps: Steps::new(1e-3, 100, transient),
        period: 1,
        max_iterations: 40,
    }
    .run()
    .unwrap()
    .fixed_point
}

fn continue_frequency(p: Params, transient: u32, range: (f64, f64), points: usize) -> Branch {
    ContinuationRequest {
        // Up from inside the range, down from its top.
        heading: if p.frequency < range.1 {
            Heading::Up
        } else {
            Heading::Down
        },
        ..up_from(p, transient, range, points)
    }
    .run()
    .unwrap()
}

/// The period-1 branch over frequency from the orbit at `p` (after
/// `transient` periods from rest), up over `range`, at the default grid.
fn up_from(p: Params, transient: u32, range: (f64, f64), points: usize) -> ContinuationRequest {
    ContinuationRequest {
        base: p,
        key: "frequency",
        range,
        heading: Heading::Up,
        start: orbit(p, transient),
        period: 1,
        dt_max: 1e-3,
        min_steps: 100,
        ds: (0.005, 1e-6, 0.05),
        max_points: points,
    }
}

fn at(frequency: f64) -> Params {
    Params {
        frequency,
        ..Params::default()
    }
}

/// An up sweep over `from..=to` in steps of `step` (the paper's procedure).
fn up_sweep(from: f64, to: f64, step: f64) -> Vec<fullcar::analysis::sweep::SweepRow> {
    SweepRequest::new(
        Params::default(),
        frequency_steps(from, to, step).unwrap(),
        policy(Steps::default(), MAX_PERIODS),
    )
    .directions(vec![Direction::Up])
    .run(&mut CpuBackend::new(0).unwrap(), &NoProgress)
    .unwrap()
}

#[test]
fn the_up_sweeps_jump_is_a_fold_of_the_branch_it_followed() {
    let b = continue_frequency(at(3.0), 200, (2.5, 4.2), 300);
    let folds: Vec<_> = b
        .bifurcations
        .iter()
        .filter(|x| x.kind == Kind::Fold)
        .collect();
    assert!(!folds.is_empty(), "no fold: {:?}", b.end);
    let fold = folds[0];
    assert!(
        fold.width <= 1e-6 * fold.value,
        "located to {:e}",
        fold.width
    );
    // The sweep, independently: where does the up sweep jump?
    let rows = up_sweep(3.0, 3.95, 0.01);
    let jump = detect_jumps(&rows)
        .into_iter()
        .find(|j| j.before > j.after)
        .expect("the up sweep jumps down in amplitude");
    assert!(
        jump.f_before <= fold.value && fold.value <= jump.f_after,
        "fold at {} Hz, the sweep jumps between {} and {} Hz",
        fold.value,
        jump.f_before,
        jump.f_after
    );
    // Stable up to the fold, unstable after it: the branch turns back.
    let i = b
        .points
        .iter()
        .position(|p| p.value > fold.value - 1e-3)
        .unwrap();
    assert_eq!(b.points[0].stability, Stability::Stable);
    let after = b
        .points
        .iter()
        .skip(i)
        .find(|p| p.stability == Stability::Unstable)
        .unwrap();
    let lead = after.multipliers[0];
    assert!(
        lead.re > 1.0 && lead.im.abs() < 1e-9,
        "a real multiplier beyond +1: {lead}"
    );
    let last = b.points.last().unwrap();
    assert!(
        last.value < fold.value,
        "the branch comes back below the fold"
    );
}

#[test]
fn the_sweeps_period_two_band_begins_at_a_period_doubling() {
    let b = continue_frequency(at(4.2), 300, (4.0, 4.7), 300);
    assert_eq!(b.end, End::RangeEnd);
    let pd: Vec<_> = b
        .bifurcations
        .iter()
        .filter(|x| x.kind == Kind::PeriodDoubling)
        .collect();
    assert_eq!(
        pd.len(),
        1,
        "{:?}",
        b.bifurcations
            .iter()
            .map(|x| (x.kind, x.value))
            .collect::<Vec<_>>()
    );
    let pd = pd[0];
    assert!(pd.width <= 1e-6 * pd.value, "located to {:e}", pd.width);
    // The sweep's first period-2 row lies above the doubling; the period-2
    // split grows from zero there, so the verdict may lag it by a few steps.
    let rows = up_sweep(4.30, 4.50, 0.01);
    let first = rows
        .iter()
        .find(|r| r.class == Class::Periodic(2))
        .expect("a period-2 row");
    assert!(
        pd.value <= first.frequency && first.frequency - pd.value <= 0.05,
        "doubling at {} Hz, the sweep's first period-2 row at {} Hz",
        pd.value,
        first.frequency
    );
    let m = pd.point.multipliers[0];
    assert!(
        m.re < -1.0 && (m.re + 1.0).abs() < 0.05,
        "the critical multiplier is near -1: {m}"
    );
}

#[test]
fn a_weakly_forced_branch_has_no_bifurcation_and_its_orbits_are_shootings() {
    let p = Params {
        amplitude: 0.001,
        ..at(1.0)
    };
    let b = continue_frequency(p, 100, (0.8, 8.0), 3000);
    assert_eq!(b.end, End::RangeEnd);
    assert!(b.bifurcations.is_empty(), "{:?}", b.bifurcations.len());
    assert!(b.points.iter().all(|x| x.stability == Stability::Stable));
    assert!(
        b.points.windows(2).all(|w| w[1].value > w[0].value),
        "no turning point"
    );
    every_tenth_is_shootings_orbit(&b, p);
}

/// Every tenth point of `b` (over frequency, parameters `p` otherwise) is
/// the orbit Newton shooting finds at its frequency.
fn every_tenth_is_shootings_orbit(b: &Branch, p: Params) {
    for pt in b.points.iter().step_by(10) {
        let q = Params {
            frequency: pt.value,
            ..p
        };
        let y = orbit(q, 0);
        let far = (0..STATE_LEN)
            .map(|i| (y[i] - pt.state[i]).abs())
            .fold(0.0, f64::max);
        // Each is a fixed point to a residual of NEWTON_TOL; the residual
        // bounds the distance to the exact one by about 1/(1 − |μ|).
        let allowed = 4.0 * NEWTON_TOL / (1.0 - pt.multipliers[0].norm());
        assert!(
            far <= allowed,
            "{} Hz: {far:e} from shooting's orbit (allowed {allowed:e})",
            pt.value
        );
    }
}

/// A branch is followed from the top of its range down as from the bottom
/// up: the weakly forced branch from 8 Hz to 0.8 Hz, each point the orbit
/// Newton shooting finds there; and `continue --from 8 --to 7` starts at
/// 8 Hz and states its range low to high.
#[test]
fn a_branch_is_continued_down_from_the_top_of_its_range() {
    let p = Params {
        amplitude: 0.001,
        ..at(8.0)
    };
    let down = continue_frequency(p, 100, (0.8, 8.0), 3000);
    assert_eq!(down.end, End::RangeEnd);
    assert_eq!(down.points[0].value, 8.0);
    assert!(down.points.windows(2).all(|w| w[1].value < w[0].value));
    assert!(down.points.last().unwrap().value <= 0.8 + 1e-9);
    assert!(down.bifurcations.is_empty());
    // Each point is the orbit shooting finds at its frequency, as on the way up.
    every_tenth_is_shootings_orbit(&down, p);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("down.csv");
    crate::cli_common::ok(&[
        "continue",
        "--from",
        "8",
        "--to",
        "7",
        "--set",
        "amplitude=0.001",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (header, rows) = crate::cli_common::read_csv(&out);
    let f = header.iter().position(|h| h == "frequency").unwrap();
    assert_eq!(rows[0][f], "8");
    // Every point inside the range but the last, the step that left it.
    let values: Vec<f64> = rows.iter().map(|r| r[f].parse().unwrap()).collect();
    let (last, inside) = values.split_last().unwrap();
    assert!(inside.iter().all(|v| (7.0..=8.0).contains(v)), "{values:?}");
    assert!(*last < 7.0 && *last > 6.9, "{values:?}");
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("down.points.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        (json["from"].as_f64(), json["to"].as_f64()),
        (Some(7.0), Some(8.0))
    );
}

/// From the period doubling at 4.3826 Hz the period-2 branch is found and
/// continued: stable, as the sweep's period-2 band (4.40-4.95 Hz) says, and
/// at 4.6 Hz its orbit is the one Newton shooting finds for period 2.
#[test]
fn the_period_two_branch_is_followed_from_the_doubling() {
    let b = continue_frequency(at(4.2), 300, (4.0, 4.7), 300);
    let pd = b
        .bifurcations
        .iter()
        .find(|x| x.kind == Kind::PeriodDoubling)
        .expect("the doubling");
    let mut req = ContinuationRequest {
        base: at(4.2),
        key: "frequency",
        range: (4.0, 4.7),
        heading: Heading::Up,
        start: orbit(at(4.2), 300),
        period: 1,
        dt_max: 1e-3,
        min_steps: 100,
        ds: (0.005, 1e-6, 0.05),
        max_points: 300,
    };
    req = req
        .doubled(pd)
        .expect("a period-2 orbit next to the doubling");
    assert_eq!(req.period, 2);
    // Over the whole range, first away from the doubling (upward: the
    // period-2 orbit exists above it).
    assert_eq!(req.range, (4.0, 4.7));
    assert_eq!(req.heading, Heading::Up);
    assert!(req.base.frequency > pd.value, "{}", req.base.frequency);
    let two = req.run().unwrap();
    assert_eq!(two.end, End::RangeEnd);
    let inside: Vec<_> = two.points.iter().filter(|p| p.value > 4.41).collect();
    assert!(!inside.is_empty());
    assert!(
        inside.iter().all(|p| p.stability == Stability::Stable),
        "the period-2 branch is stable inside the sweep's band"
    );
    let near = two
        .points
        .iter()
        .min_by(|a, b| (a.value - 4.6).abs().total_cmp(&(b.value - 4.6).abs()))
        .unwrap();
    let shot = OrbitRequest {
        params: at(near.value),
        initial: near.state,
        steps: Steps::new(1e-3, 100, 0),
        period: 2,
        max_iterations: 40,
    }
    .run()
    .unwrap();
    let far = (0..STATE_LEN)
        .map(|i| (shot.fixed_point[i] - near.state[i]).abs())
        .fold(0.0, f64::max);
    let allowed = 4.0 * NEWTON_TOL / (1.0 - near.multipliers[0].norm());
    assert!(far <= allowed, "{far:e} (allowed {allowed:e})");
    assert_eq!(shot.stability, Stability::Stable);
}

/// A sweep's jumps and band edges named by the branches' bifurcations
/// (`explain`), against the sweep at the same settings: the up sweep's jump
/// at 3.83-3.84 Hz is the fold at 3.8386 Hz; the down sweep's period-2 band
/// begins and ends at the branch's two period doublings (4.9365 and 4.3826
/// Hz, measured); the down sweep's chaotic band begins at a loss of
/// stability within one sweep step of its first row.
#[test]
fn explain_names_the_fold_and_the_doublings_that_bound_the_sweeps_bands() {
    use fullcar::analysis::branches::follow;
    use fullcar::analysis::explain::{explain, Edge};
    use fullcar::analysis::sweep::{detect_bands, detect_jumps};
    let step = 0.01;
    let p = at(3.0);
    let family = follow(up_from(p, 200, (3.0, 5.2), 2000), 0).unwrap();
    let rows = SweepRequest::new(
        Params::default(),
        frequency_steps(3.0, 5.2, step).unwrap(),
        policy(Steps::default(), MAX_PERIODS),
    )
    .run(&mut CpuBackend::new(0).unwrap(), &NoProgress)
    .unwrap();
    let (jumps, bands) = (detect_jumps(&rows), detect_bands(&rows));
    let all = explain(&rows, &jumps, &bands, &family);
    let cause = |edge: Edge, d: Direction, near: f64| {
        let e = all
            .iter()
            .find(|e| e.edge == edge && e.direction == d && (e.last - near).abs() <= 2.0 * step)
            .unwrap_or_else(|| panic!("no {edge:?} {d:?} near {near}: {all:#?}"));
        assert_eq!(e.causes.len(), 1, "{e:#?}");
        e.causes[0]
    };
    let fold = cause(Edge::Jump, Direction::Up, 3.83);
    assert_eq!(fold.kind, Kind::Fold);
    assert!((fold.value - 3.8386).abs() < 1e-3, "{fold:?}");
    // The sweep lands on a stable stretch of the continued branch: the
    // sweep's settled row and the branch agree on max |z_s|.
    let jump = all
        .iter()
        .find(|e| {
            e.edge == Edge::Jump
                && e.direction == Direction::Up
                && (e.last - 3.83).abs() <= 2.0 * step
        })
        .unwrap();
    let landing = jump.lands_on.expect("a landing");
    assert!(
        (landing.amplitude - jump.after).abs() <= 0.01 * jump.after,
        "{jump:#?}"
    );
    let start = cause(Edge::BandStart, Direction::Down, 4.94);
    let end = cause(Edge::BandEnd, Direction::Down, 4.39);
    for (c, f) in [(start, 4.9365), (end, 4.3826)] {
        assert_eq!(c.kind, Kind::PeriodDoubling, "{c:?}");
        assert!((c.value - f).abs() < 1e-3, "{c:?}");
    }
    let chaotic = bands
        .iter()
        .find(|b| b.direction == Direction::Down && b.label() == "chaotic")
        .expect("the down sweep's chaotic band");
    let c = cause(Edge::BandStart, Direction::Down, chaotic.from + step);
    assert!(
        (c.value - chaotic.from).abs() <= step,
        "{c:?} for {chaotic:?}"
    );
}

/// Branches continued together through one backend (`continue --vary`),
/// their monodromy from central differences, give the bifurcation points
/// of the exact monodromy's single continuations.
fn batched_matches_exact(
    backend: &mut dyn fullcar::ensemble::Backend,
    range: (f64, f64),
    d_n: &[f64],
) {
    use fullcar::analysis::batched::run_tasks;
    use fullcar::analysis::branches::{follow, start_and_follow};
    let request = |d_n: f64| {
        let p = Params { d_n, ..at(range.0) };
        let orbit = OrbitRequest {
            params: p,
            initial: [0.0; STATE_LEN],
            steps: Steps::new(1e-3, 100, 200),
            period: 1,
            max_iterations: 40,
        };
        let req = ContinuationRequest {
            base: p,
            key: "frequency",
            range,
            heading: Heading::Up,
            start: [0.0; STATE_LEN],
            period: 1,
            dt_max: 1e-3,
            min_steps: 100,
            ds: (0.005, 1e-6, 0.05),
            max_points: 2000,
        };
        (orbit, req)
    };
    let tasks: Vec<_> = d_n
        .iter()
        .map(|&v| {
            let (orbit, req) = request(v);
            move |maps: &dyn fullcar::analysis::maps::PeriodMaps| {
                start_and_follow(&orbit, req, 0, maps).unwrap()
            }
        })
        .collect();
    let batched = run_tasks(backend, &NoProgress, tasks).unwrap();
    for (&v, family) in d_n.iter().zip(&batched) {
        let (orbit, req) = request(v);
        let exact = follow(
            ContinuationRequest {
                start: orbit.run().unwrap().fixed_point,
                ..req
            },
            0,
        )
        .unwrap();
        let points = |f: &fullcar::analysis::branches::Family| {
            f.branches[0]
                .branch
                .bifurcations
                .iter()
                .map(|b| (b.kind, b.value))
                .collect::<Vec<_>>()
        };
        let (a, b) = (points(family), points(&exact));
        assert!(!b.is_empty(), "d_n = {v}: no bifurcation in {range:?}");
        assert_eq!(a.len(), b.len(), "d_n = {v}: {a:?} against {b:?}");
        for ((ka, va), (kb, vb)) in a.iter().zip(&b) {
            assert_eq!(ka, kb);
            assert!(
                (va - vb).abs() <= 1e-5 * vb,
                "d_n = {v}: {ka:?} at {va} batched, {vb} exact"
            );
        }
    }
}

#[test]
fn branches_continued_together_on_the_cpu_find_the_exact_bifurcations() {
    batched_matches_exact(&mut CpuBackend::new(0).unwrap(), (3.0, 4.0), &[1.0, 1.1]);
}

/// The same through the f64 GPU kernel (lavapipe in CI) over 3.0-3.9 Hz,
/// the up sweep's fold and the points beyond it: every Newton iteration of
/// the branch one GPU ensemble.
#[test]
fn a_branch_continued_on_the_gpu_finds_the_exact_fold() {
    use fullcar::ensemble::Precision;
    let Some(mut g) = super::gpu_common::gpu(Precision::F64) else {
        return;
    };
    batched_matches_exact(&mut g, (3.0, 3.9), &[1.0]);
}

/// The period-doubling bubble between 4.3826 and 4.9365 Hz: its period-2
/// branch is followed once, from the first doubling until it meets the
/// period-1 orbit again at the second (beyond it the corrector would
/// follow the same orbit shifted by one period back over the bubble, and
/// list every fold twice); the second doubling is not followed again.
/// Checked independently of the end test: at the last point the period-2
/// orbit's split P(y) − y is small beside its size inside the bubble, the
/// period-1 branch's doubling lies within the last step, and the folds on
/// the branch are distinct, none of them at the meeting.
#[test]
fn a_period_doubling_bubbles_branch_is_followed_once() {
    use fullcar::analysis::branches::{follow, SkipReason};
    let p = at(4.2);
    let family = follow(up_from(p, 300, (4.0, 5.2), 2000), 1).unwrap();
    let doublings = family.branches[0].branch.values_of(Kind::PeriodDoubling);
    assert_eq!(doublings.len(), 2, "{doublings:?}");
    let twos: Vec<_> = family.branches.iter().filter(|b| b.period == 2).collect();
    assert_eq!(twos.len(), 1, "one period-2 branch for the bubble");
    let two = &twos[0];
    let End::Collapsed { value } = two.branch.end else {
        panic!(
            "the bubble's branch ends where it meets the period-1 orbit: {:?}",
            two.branch.end
        );
    };
    let (born, other) = (two.born_at.unwrap(), doublings[1]);
    assert_eq!(born, doublings[0]);
    let last = two.branch.points.last().unwrap();
    let before = &two.branch.points[two.branch.points.len() - 2];
    let step = (last.value - before.value).abs();
    assert!(
        (value - other).abs() <= step.max(1e-4),
        "ends at {value}, the doubling at {other} (last step {step})"
    );
    assert!(family.skipped.iter().any(
        |s| s.value == other && matches!(s.reason, SkipReason::Joined { at, .. } if at == born)
    ));
    // The split, independently of the test that ended the branch.
    let split = |b: &fullcar::analysis::continuation::BranchPoint| {
        use fullcar::analysis::maps::{ExactMaps, PeriodMaps};
        let q = at(b.value);
        let (once, _) = ExactMaps
            .plain(&q, &Steps::new(1e-3, 100, 0), 1, &b.state)
            .unwrap();
        (0..STATE_LEN)
            .map(|i| (once[i] - b.state[i]).abs())
            .fold(0.0, f64::max)
    };
    let widest = two.branch.points.iter().map(split).fold(0.0, f64::max);
    assert!(split(last) <= 0.1 * widest, "{} of {widest}", split(last));
    // Each fold once: none two within 1e-4 Hz.
    let mut folds: Vec<f64> = two
        .branch
        .bifurcations
        .iter()
        .filter(|b| b.kind == Kind::Fold)
        .map(|b| b.value)
        .collect();
    folds.sort_by(f64::total_cmp);
    assert!(!folds.is_empty());
    assert!(folds.windows(2).all(|w| w[1] - w[0] > 1e-4), "{folds:?}");
    // The meeting is no fold (the 2-period map has a multiplier of +1
    // there by construction).
    assert!(
        folds.iter().all(|f| (f - value).abs() > step.max(1e-4)),
        "{folds:?} beside the meeting at {value}"
    );
}

/// A bifurcation's stated step-grid error holds against an independent
/// continuation on a grid four times finer (its own bisection, not the
/// local fit the error comes from): the fold at 3.8386 Hz where the up
/// sweep jumps, the period doubling at 4.3826 Hz and the Neimark–Sacker
/// point at 5.5877 Hz (whose value moves by about 1.6e-3 Hz when dt_max
/// halves), each within its error (and a quarter of it for the finer
/// grid's own) of the finer grid's value; and the error is quoted to its
/// first digit.
#[test]
fn a_bifurcations_grid_error_holds_against_a_finer_grid() {
    for (kind, near, start, range, heading) in [
        (Kind::Fold, 3.8386, 3.0, (3.0, 3.9), Heading::Up),
        (Kind::PeriodDoubling, 4.3826, 4.3, (4.3, 4.45), Heading::Up),
        (
            Kind::NeimarkSacker,
            5.5877,
            5.65,
            (5.5, 5.65),
            Heading::Down,
        ),
    ] {
        let p = at(start);
        let on = |dt_max: f64, min_steps: u32| {
            let b = ContinuationRequest {
                heading,
                dt_max,
                min_steps,
                ..up_from(p, 300, range, 3000)
            }
            .run()
            .unwrap();
            b.bifurcations
                .into_iter()
                .filter(|x| x.kind == kind && (x.value - near).abs() < 0.01)
                .min_by(|a, b| (a.value - near).abs().total_cmp(&(b.value - near).abs()))
                .unwrap_or_else(|| panic!("no {kind:?} near {near} on dt_max {dt_max}"))
        };
        let coarse = on(1e-3, 100);
        let fine = on(2.5e-4, 400);
        let grid = coarse.grid.expect("a measured grid error");
        let off = (coarse.value - fine.value).abs();
        assert!(
            off <= 1.25 * grid.error,
            "{kind:?}: {} against {} on dt/4, {off:.1e} off, stated {:.1e}",
            coarse.value,
            fine.value,
            grid.error
        );
        assert!(grid.error >= coarse.width);
        assert_eq!(
            grid.decimals(),
            -(format!("{:.0e}", grid.error).parse::<f64>().unwrap())
                .log10()
                .floor() as usize
        );
    }
}

/// A step hides no pair of crossings: from 3 Hz the branches up to 4.6 Hz
/// and up to 8 Hz (whose steps differ, the parameter being measured in
/// units of the range) find the same bifurcations in 3.4–4.25 Hz, the
/// folds 2.2 mHz apart at 4.2033/4.2055 Hz among them; before the steps
/// were halved where they might hide a pair, the run to 4.6 Hz stepped
/// over those two folds.
#[test]
fn close_pairs_are_found_whatever_the_range() {
    let p = at(3.0);
    let found = |to: f64| {
        let b = up_from(p, 200, (3.0, to), 3000).run().unwrap();
        let mut v: Vec<(Kind, f64)> = b
            .bifurcations
            .iter()
            .filter(|x| (3.4..4.25).contains(&x.value))
            .map(|x| (x.kind, x.value))
            .collect();
        v.sort_by(|a, b| a.1.total_cmp(&b.1));
        v
    };
    let (narrow, wide) = (found(4.6), found(8.0));
    assert_eq!(narrow.len(), wide.len(), "{narrow:?}\n{wide:?}");
    for (a, b) in narrow.iter().zip(&wide) {
        assert!(
            a.0 == b.0 && (a.1 - b.1).abs() < 1e-4,
            "{a:?} against {b:?}"
        );
    }
    let folds = |v: &[(Kind, f64)]| {
        v.iter()
            .filter(|x| x.0 == Kind::Fold && (4.20..4.21).contains(&x.1))
            .count()
    };
    assert_eq!(folds(&narrow), 2, "{narrow:?}");
}
