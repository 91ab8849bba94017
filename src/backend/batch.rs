//! One batch of up to `LANES` members through a stage's schedule: steps in
//! all lanes at once, per-lane bookkeeping (period ends: Lyapunov
//! renormalisation, status, Poincaré points) only in the steps where some
//! lane reaches one. Generic over the vector unit it is compiled for.

// Lane loops index several arrays by the same lane; iterator chains would
// hide that and have, in this code, kept the compiler from vectorising.
#![allow(clippy::needless_range_loop)]

use super::lanes::{
    lane_of, phases_ahead, set_lane, set_mask, LaneState, StepSizes, Unit, VehicleLanes, PHASE_ZERO,
};
use super::vector::{sin_cos_v, unrolled, Mask, V};
use crate::ensemble::{lyapunov_separation, BackendError, PerPeriod, Precision, Schedule, Status};
use crate::integrate::lyapunov::{direction, log_growth, separation, shadow_along};
use crate::model::{Params, State, Vehicle, DOF, STATE_LEN};

/// One member's summary (its per-period records are written in place).
#[derive(Debug, Clone, Copy)]
pub(super) struct Summary {
    pub status: Status,
    pub failed_at: u32,
    pub final_state: State,
    /// Recorded periods completed.
    pub recorded: u32,
    /// Unit direction of the Lyapunov separation at the end.
    pub separation: State,
}

fn abs_q(y: &State) -> [f64; DOF] {
    std::array::from_fn(|i| y[i].abs())
}

/// Where a batch's per-period records go: `periods` slots per member.
pub(super) struct Records<'a> {
    pub periods: usize,
    pub points: &'a mut [State],
    pub max_abs: &'a mut [[f64; DOF]],
    pub growth: &'a mut [f64],
}

/// One batch of work: members, their initial states and separations, their
/// recorded periods, and where their records go.
pub(super) struct Batch<'a> {
    pub params: &'a [Params],
    pub y0: &'a [State],
    pub separation: Option<&'a [State]>,
    pub lengths: &'a [u32],
    pub schedule: &'a Schedule,
    pub record: PerPeriod,
    pub out: Records<'a>,
}

pub(super) type BatchResult = Result<Vec<Summary>, BackendError>;

/// Integrates up to `LANES` members together through the schedule. Steps
/// run in all lanes at once; the per-lane bookkeeping (a period's end) is
/// done only in the steps where some lane reaches one.
#[inline(always)]
pub(super) fn batch_loop<const L: usize, U: Unit>(mut batch: Batch) -> BatchResult {
    let m = batch.params.len();
    let vehicles: Vec<Vehicle> = batch.params.iter().map(Vehicle::new).collect();
    let grids = batch
        .params
        .iter()
        .map(|p| batch.schedule.grid(p.frequency))
        .collect::<Result<Vec<_>, _>>()?;
    let lanes = VehicleLanes::<L>::new(&vehicles);
    let pad = |l: usize| l.min(m - 1);
    let mut lane = Lanes::<L> {
        y: [V::ZERO; STATE_LEN],
        shadow: [V::ZERO; STATE_LEN],
        max_abs: [V::ZERO; DOF],
        recording: [0; L],
        k: [0; L],
        n: [u32::MAX; L],
        period: [0; L],
    };
    let d0 = lyapunov_separation(Precision::F64);
    let mut dt = [0.0; L];
    let mut half_step = V::ZERO;
    for l in 0..L {
        let g = &grids[pad(l)];
        dt[l] = g.dt;
        half_step.0[l] = std::f64::consts::PI / g.steps_per_period as f64;
        let y0 = &batch.y0[pad(l)];
        set_lane(&mut lane.y, l, y0);
        let along = batch.separation.map(|s| &s[pad(l)]);
        set_lane(&mut lane.shadow, l, &shadow_along(y0, along, d0));
    }
    let starts_recording = batch.schedule.transient == 0 && batch.record.max_abs;
    for l in 0..m {
        lane.n[l] = grids[l].steps_per_period;
        if batch.lengths[l] == 0 && batch.schedule.transient == 0 {
            lane.n[l] = u32::MAX;
        } else if starts_recording {
            set_mask(&mut lane.recording, l, true);
            set_max_abs(&mut lane.max_abs, l, &batch.y0[l]);
        }
    }
    let mut out: Vec<Summary> = (0..m)
        .map(|l| Summary {
            status: Status::Ok,
            failed_at: u32::MAX,
            final_state: batch.y0[l],
            recorded: 0,
            separation: [0.0; STATE_LEN],
        })
        .collect();
    if batch.record.lyapunov {
        for (l, s) in out.iter_mut().enumerate() {
            s.separation = direction(&lane_of(&lane.y, l), &lane_of(&lane.shadow, l));
        }
    }
    let mut active = (0..m).filter(|&l| lane.n[l] != u32::MAX).count();
    let sizes = StepSizes::new(&dt);
    let turn = sin_cos_v(half_step);
    let mut start = (V::splat(PHASE_ZERO.0), V::splat(PHASE_ZERO.1));
    // The road at a step's start is the one at the previous step's end,
    // except in lanes that began a new period (recomputed below).
    let mut start_road = lanes.road(&start);
    while active > 0 {
        let [middle, end] = phases_ahead(&lane.k, &half_step, &start, &turn);
        let roads = [start_road, lanes.road(&middle), lanes.road(&end)];
        start = end;
        lanes.step::<U>(&roads, &sizes, &mut lane.y);
        if batch.record.lyapunov {
            lanes.step::<U>(&roads, &sizes, &mut lane.shadow);
        }
        if batch.record.max_abs {
            unrolled!(i in [0, 1, 2, 3, 4, 5, 6] {
                let q = lane.y[i].abs().and(&lane.recording);
                lane.max_abs[i] = lane.max_abs[i].max_with(q);
            });
        }
        let mut period_end = false;
        for l in 0..L {
            lane.k[l] = lane.k[l].wrapping_add(1);
            period_end |= lane.k[l] == lane.n[l];
        }
        let [_, _, end_road] = roads;
        start_road = end_road;
        if period_end {
            for l in 0..m {
                if lane.k[l] == lane.n[l] && !end_period(&mut batch, &mut lane, &mut out[l], l, d0)
                {
                    active -= 1;
                }
                if lane.k[l] == 0 {
                    (start.0 .0[l], start.1 .0[l]) = PHASE_ZERO;
                }
            }
            start_road = lanes.road(&start);
        }
    }
    Ok(out)
}

/// A batch's moving state: the lanes' states and Lyapunov shadows, their
/// running max |q| and which lanes record it, and each lane's step `k` of `n`
/// in period `period` (`n` is `u32::MAX` for lanes that are done).
struct Lanes<const L: usize> {
    y: LaneState<L>,
    shadow: LaneState<L>,
    max_abs: [V<L>; DOF],
    recording: Mask<L>,
    k: [u32; L],
    n: [u32; L],
    period: [u32; L],
}

fn set_max_abs<const L: usize>(max_abs: &mut [V<L>; DOF], l: usize, y: &State) {
    for (i, q) in abs_q(y).into_iter().enumerate() {
        max_abs[i].0[l] = q;
    }
}

/// Lane `l` has completed a period: renormalise its shadow (and keep the
/// separation's direction as the member's), check its status,
/// write its records. Returns whether the lane goes on.
fn end_period<const L: usize>(
    batch: &mut Batch,
    lane: &mut Lanes<L>,
    s: &mut Summary,
    l: usize,
    d0: f64,
) -> bool {
    let transient = batch.schedule.transient;
    let total = transient + batch.lengths[l];
    let p = lane.period[l];
    let yl = lane_of(&lane.y, l);
    let slot = l * batch.out.periods + p.saturating_sub(transient) as usize;
    let recording = p >= transient;
    if batch.record.lyapunov {
        // The next period's shadow lies d0 along the separation's direction,
        // made as a later stage makes it from that direction: a run cut
        // between stages goes on with the same bits.
        let shadow = lane_of(&lane.shadow, l);
        let g = separation(&yl, &shadow) / d0;
        s.separation = direction(&yl, &shadow);
        set_lane(
            &mut lane.shadow,
            l,
            &shadow_along(&yl, Some(&s.separation), d0),
        );
        if recording {
            batch.out.growth[slot] = log_growth(g);
        }
    }
    let status = Status::of_state(&yl, batch.schedule.runaway);
    if status != Status::Ok {
        (s.status, s.failed_at, s.final_state) = (status, p, yl);
        lane.n[l] = u32::MAX;
        set_mask(&mut lane.recording, l, false);
        return false;
    }
    if recording {
        if batch.record.poincare {
            batch.out.points[slot] = yl;
        }
        if batch.record.max_abs {
            batch.out.max_abs[slot] = std::array::from_fn(|i| lane.max_abs[i].0[l]);
        }
        s.recorded += 1;
    }
    lane.k[l] = 0;
    lane.period[l] = p + 1;
    let done = p + 1 == total;
    if done {
        s.final_state = yl;
        lane.n[l] = u32::MAX;
        set_mask(&mut lane.recording, l, false);
    } else if p + 1 >= transient && batch.record.max_abs {
        set_max_abs(&mut lane.max_abs, l, &yl);
        set_mask(&mut lane.recording, l, true);
    }
    !done
}
