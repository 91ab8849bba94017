//! The settling driver: tracks in batches that fit memory, every active
//! member of a batch integrated as one ensemble per call (at its own
//! length, cut at the median's), tests between calls, half-step calls for
//! the integration errors, verdicts taken up from and written to a journal.

use super::member::{Member, Next, Track, Verdict};
use super::policy::{floor, Policy, CALL_BYTES, SLOT_BYTES, TRACK_BYTES};
use crate::analysis::journal::Resume;
use crate::analysis::outlook::Outlook;
use crate::analysis::verdict::Groups;
use crate::ensemble::{
    Backend, BackendError, EnsembleResult, Initial, PerPeriod, Progress, Stage, Status, WorkLeft,
};
use crate::model::{State, DOF, STATE_LEN};

/// Settles every track on `backend`; returns each track's verdicts, one per
/// point. Tracks are settled in batches that fit [`TRACK_BYTES`].
pub fn settle(
    backend: &mut dyn Backend,
    tracks: &[Track],
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<Vec<Vec<Verdict>>, BackendError> {
    settle_with(backend, tracks, policy, progress, None)
}

/// [`settle`], taking up from and writing down to a journal: a track's
/// decided points are not integrated again, and each new verdict is
/// recorded as it comes.
pub fn settle_with(
    backend: &mut dyn Backend,
    tracks: &[Track],
    policy: &Policy,
    progress: &dyn Progress,
    resume: Option<Resume>,
) -> Result<Vec<Vec<Verdict>>, BackendError> {
    let ids: Vec<usize> = (0..tracks.len()).collect();
    settle_ids(backend, tracks, &ids, &[], policy, progress, resume)
}

/// Settles `tracks`, each taken up after the verdicts `done[i]` of its
/// first points, as a journal's are taken up: the track goes on from the
/// last of them (its state, its exponent's direction, the secant through
/// the last two) exactly as it would have. Returns each track's verdicts,
/// `done[i]` first.
pub fn settle_after(
    backend: &mut dyn Backend,
    tracks: &[Track],
    done: &[Vec<Verdict>],
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<Vec<Vec<Verdict>>, BackendError> {
    if done.len() != tracks.len() {
        return Err(BackendError::Shape(format!(
            "{} tracks, {} lists of their decided points",
            tracks.len(),
            done.len()
        )));
    }
    let ids: Vec<usize> = (0..tracks.len()).collect();
    settle_ids(backend, tracks, &ids, done, policy, progress, None)
}

/// `tracks[i]` is run track `ids[i]` (its place in the journal), taken up
/// after `done[i]` where `done` is not empty.
fn settle_ids(
    backend: &mut dyn Backend,
    tracks: &[Track],
    ids: &[usize],
    done: &[Vec<Verdict>],
    policy: &Policy,
    progress: &dyn Progress,
    resume: Option<Resume>,
) -> Result<Vec<Vec<Verdict>>, BackendError> {
    policy.check()?;
    if let Some((t, _)) = tracks.iter().enumerate().find(|(_, t)| t.points.is_empty()) {
        return Err(BackendError::Shape(format!("track {t} has no points")));
    }
    let per_track = policy.window as usize * (STATE_LEN + DOF) * 8;
    let batch = (TRACK_BYTES / per_track.max(1)).max(1);
    let mut out = Vec::with_capacity(tracks.len());
    for (i, (part, part_ids)) in tracks.chunks(batch).zip(ids.chunks(batch)).enumerate() {
        let part_done = done.get(i * batch..(i * batch + part.len()).min(done.len()));
        out.extend(settle_batch(
            backend,
            part,
            part_ids,
            part_done.unwrap_or(&[]),
            policy,
            progress,
            resume,
        )?);
    }
    Ok(out)
}

/// Settles the tracks on several engines at once, one thread each: engine
/// `i` takes tracks `i`, `i + n`, …. The verdicts are those [`settle`] gives
/// (each track's are independent of the others'), in track order.
pub fn settle_parallel(
    backends: Vec<Box<dyn Backend + Send>>,
    tracks: &[Track],
    policy: &Policy,
    progress: &dyn Progress,
    resume: Option<Resume>,
) -> Result<Vec<Vec<Verdict>>, BackendError> {
    let n = backends.len();
    if n == 0 {
        return Err(BackendError::Shape("no engine to settle on".into()));
    }
    let groups: Vec<(Vec<Track>, Vec<usize>)> = (0..n)
        .map(|g| {
            let ids: Vec<usize> = (g..tracks.len()).step_by(n).collect();
            (ids.iter().map(|&t| tracks[t].clone()).collect(), ids)
        })
        .collect();
    let results: Vec<Result<Vec<Vec<Verdict>>, BackendError>> = std::thread::scope(|s| {
        let handles: Vec<_> = backends
            .into_iter()
            .zip(&groups)
            .map(|(mut b, (g, ids))| {
                s.spawn(move || settle_ids(b.as_mut(), g, ids, &[], policy, progress, resume))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a settling thread panicked"))
            .collect()
    });
    let mut per_group = Vec::with_capacity(n);
    for r in results {
        per_group.push(r?.into_iter());
    }
    Ok((0..tracks.len())
        .map(|t| per_group[t % n].next().expect("one verdict list per track"))
        .collect())
}

fn settle_batch(
    backend: &mut dyn Backend,
    tracks: &[Track],
    ids: &[usize],
    done: &[Vec<Verdict>],
    policy: &Policy,
    progress: &dyn Progress,
    resume: Option<Resume>,
) -> Result<Vec<Vec<Verdict>>, BackendError> {
    let mut members: Vec<Member> = tracks.iter().map(|t| Member::new(t, policy)).collect();
    for (m, done) in members.iter_mut().zip(done) {
        m.restore(done.clone(), policy);
    }
    if let Some(r) = resume {
        for (m, &id) in members.iter_mut().zip(ids) {
            let done = r.decided(id);
            progress.decided(done.len() as u64);
            m.restore(done, policy);
        }
    }
    let floor = floor(backend.precision());
    let outlook = std::cell::RefCell::new(Outlook::default());
    // Acts on a test; returns the period whose error is still to be measured.
    let act = |member: &mut Member, id: usize, next: Next| -> Result<Option<usize>, BackendError> {
        match next {
            Next::Check(k) => return Ok(Some(k)),
            Next::RunTo(t) => member.next_check = t,
            Next::Decide(c) => {
                member.decide(c, policy);
                let taken = member.verdicts.last().expect("just decided").periods;
                outlook.borrow_mut().decided(taken);
                progress.decided(1);
                if let Some(r) = resume {
                    let last = member.verdicts.last().expect("just decided");
                    r.record(id, member.verdicts.len() - 1, last)?;
                }
            }
        }
        Ok(None)
    };
    loop {
        let active: Vec<usize> = (0..members.len()).filter(|&m| !members[m].done()).collect();
        let left = work_left(&members, &active, &outlook.borrow(), policy);
        outlook.borrow_mut().report(left, progress);
        if active.is_empty() {
            break;
        }
        let mut checks = Vec::new();
        for (r, group) in integrate(backend, &members, &active, policy, progress)? {
            for (i, &at) in group.iter().enumerate() {
                let m = active[at];
                let member = &mut members[m];
                member.absorb(&r, i, policy);
                if r.status[i] != Status::Ok || member.periods >= member.next_check {
                    let next = member.test(r.status[i], policy, floor);
                    if let Some(k) = act(member, ids[m], next)? {
                        checks.push((m, k));
                    }
                }
            }
        }
        checks.sort_unstable();
        if checks.is_empty() {
            continue;
        }
        measure_errors(backend, &mut members, &checks, policy, progress)?;
        for &(m, _) in &checks {
            let member = &mut members[m];
            let next = member.test(Status::Ok, policy, floor);
            let again = act(member, ids[m], next)?;
            assert!(
                again.is_none(),
                "the error of this period was just measured"
            );
        }
    }
    Ok(members.into_iter().map(|m| m.verdicts).collect())
}

/// Member-steps the `active` members have left, as `outlook` expects them
/// (the rest of each one's current point and its track's points after it),
/// the most they can take, and how many estimates are lower bounds.
fn work_left(members: &[Member], active: &[usize], outlook: &Outlook, policy: &Policy) -> WorkLeft {
    let budget = policy.max_periods;
    let first = policy.steps.transient + policy.first;
    let mut running: Vec<u32> = active.iter().map(|&m| members[m].periods).collect();
    running.sort_unstable();
    let past = |t: u32| running.len() - running.partition_point(|&p| p <= t);
    let (mut estimate, mut most, mut unsure) = (0.0, 0.0, 0);
    for &m in active {
        let member = &members[m];
        let per_period = policy
            .steps
            .grid(member.params().frequency)
            .map_or(0.0, |g| g.steps_per_period as f64);
        let after = (member.track.points.len() - member.at - 1) as f64;
        let (now, a) = outlook.extra(
            member.periods,
            member.next_check,
            budget,
            past(member.periods),
        );
        let (next, b) = outlook.fresh(first, budget, running.len());
        unsure += i64::from(a || (after > 0.0 && b));
        estimate += per_period * (now + after * next);
        most += per_period
            * (f64::from(budget.saturating_sub(member.periods)) + after * f64::from(budget));
    }
    let steps = |v: f64| {
        if v.is_finite() {
            v.max(0.0) as i64
        } else {
            i64::MAX / 4
        }
    };
    WorkLeft {
        estimate: steps(estimate),
        most: steps(most),
        unsure,
    }
}

/// Periods one call runs, at most, when its members want `wanted` periods
/// to their next checks: a call lasts as long as its longest member, and
/// the others wait in their lanes once at their checks, so members that
/// want more than the median (and [`MIN_CALL`]) go on in the next calls,
/// where the members decided meanwhile have made room for the rest. The
/// periods a member runs, its checks and its records are those of one long
/// call (a trajectory cut between calls is carried on exactly).
fn call_length(wanted: &[u32]) -> u32 {
    let mut sorted = wanted.to_vec();
    sorted.sort_unstable();
    sorted[sorted.len() / 2].max(MIN_CALL)
}

/// The fewest periods a call runs for its members that want more.
pub const MIN_CALL: u32 = 16;

/// One call: every active member runs towards its next check (or as far as
/// the call's memory and [`call_length`] allow). Members that compute their
/// exponent (and so integrate a shadow beside themselves) run as a stage of
/// their own, so the others do not integrate shadows for nothing; returns
/// each stage's result with the members of `active` (by position) it holds.
fn integrate(
    backend: &mut dyn Backend,
    members: &[Member],
    active: &[usize],
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<Vec<(EnsembleResult, Vec<usize>)>, BackendError> {
    let (with, without): (Vec<usize>, Vec<usize>) =
        (0..active.len()).partition(|&i| members[active[i]].lyap.is_some());
    let mut out = Vec::with_capacity(2);
    for group in [without, with] {
        if group.is_empty() {
            continue;
        }
        let chosen: Vec<usize> = group.iter().map(|&i| active[i]).collect();
        out.push((
            stage_of(backend, members, &chosen, policy, progress)?,
            group,
        ));
    }
    Ok(out)
}

/// One stage of `chosen` members, each towards its next check.
fn stage_of(
    backend: &mut dyn Backend,
    members: &[Member],
    chosen: &[usize],
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<EnsembleResult, BackendError> {
    let memory = (CALL_BYTES / (SLOT_BYTES * chosen.len())).max(1) as u32;
    let wanted: Vec<u32> = chosen
        .iter()
        .map(|&m| (members[m].next_check - members[m].periods).max(1))
        .collect();
    let cap = memory.min(call_length(&wanted));
    let lengths: Vec<u32> = wanted.iter().map(|&w| w.min(cap)).collect();
    let longest = *lengths.iter().max().expect("members to run");
    let lyapunov = chosen.iter().any(|&m| members[m].lyap.is_some());
    let stage = Stage {
        params: chosen.iter().map(|&m| *members[m].params()).collect(),
        initial: Initial::Given(chosen.iter().map(|&m| members[m].y).collect()),
        schedule: policy.steps.with_transient(0).schedule(longest),
        record: PerPeriod {
            max_abs: true,
            poincare: true,
            lyapunov,
        },
        lengths: Some(lengths),
        separation: lyapunov.then(|| chosen.iter().map(|&m| members[m].separation).collect()),
    };
    backend.run(&stage, progress)
}

/// Re-integrates period k of each `(member, k)` at half the step from the
/// window's point k periods before its last, and keeps the difference from
/// that last point as the member's integration error for k.
fn measure_errors(
    backend: &mut dyn Backend,
    members: &mut [Member],
    checks: &[(usize, usize)],
    policy: &Policy,
    progress: &dyn Progress,
) -> Result<(), BackendError> {
    let longest = checks.iter().map(|c| c.1).max().unwrap_or(1) as u32;
    let start = |m: &Member, k: usize| m.window[m.window.len() - 1 - k];
    let stage = Stage {
        params: checks.iter().map(|&(m, _)| *members[m].params()).collect(),
        initial: Initial::Given(checks.iter().map(|&(m, k)| start(&members[m], k)).collect()),
        schedule: policy.steps.halved().with_transient(0).schedule(longest),
        record: PerPeriod {
            poincare: true,
            ..PerPeriod::default()
        },
        lengths: Some(checks.iter().map(|c| c.1 as u32).collect()),
        separation: None,
    };
    let r = backend.run(&stage, progress)?;
    for (i, &(m, k)) in checks.iter().enumerate() {
        let member = &mut members[m];
        let last = member.window[member.window.len() - 1];
        let error = match r.points(i).get(k - 1) {
            Some(fine) if r.status[i] == Status::Ok => group_error(fine, &last),
            _ => [f64::INFINITY; 2],
        };
        member.error = Some((k, error));
    }
    Ok(())
}

fn group_error(a: &State, b: &State) -> Groups {
    let mut g = [0.0f64; 2];
    for i in 0..2 * DOF {
        g[i / DOF] = g[i / DOF].max((a[i] - b[i]).abs());
    }
    g
}
