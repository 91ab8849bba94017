//! The CPU's ride path. Members are integrated `LANES` at a time by the
//! vector right-hand side of `backend::lanes` (the road under each wheel
//! evaluated per lane at each step's middle and end, its start the last
//! step's end), and each lane's metrics kept by a [`Meter`]: its ISO 2631-1
//! filters run from the start, the sums once the settling time is past,
//! the member stopped by the batch-means convergence test or its time
//! limit. [`drive`] is the same on the scalar f64 model, one member at a
//! time: the reference the lanes are held to (tested).

// Lane loops index several arrays by the same lane, as in `batch`.
#![allow(clippy::needless_range_loop)]

use super::lanes::{lane_of, LaneState, StepSizes, Unit, VehicleLanes};
use super::vector::V;
use crate::ensemble::{
    BackendError, Progress, RideMember, RideRecord, RideSchedule, RideStage, Schedule, Status,
};
use crate::model::rhs::BodyTrig;
use crate::model::road::Wheels;
use crate::model::{State, Vehicle, DOF, STATE_LEN};
use crate::signal::weighting::{WeightingFilter, W_E, W_K};

/// Member-steps between progress reports.
const REPORT_EVERY: u64 = 4096;

/// Refuses a stage no member can run.
pub fn check(stage: &RideStage) -> Result<(), BackendError> {
    let s = &stage.schedule;
    let bad = |what: &str| Err(BackendError::Shape(format!("ride schedule: {what}")));
    if !(s.dt > 0.0 && s.dt <= 0.01) {
        return bad(&format!("step {} s must be above 0 and at most 0.01", s.dt));
    }
    if !(s.batch >= s.dt && s.batch.is_finite()) {
        return bad(&format!("batch {} s must be at least one step", s.batch));
    }
    for (i, m) in stage.members.iter().enumerate() {
        if !(m.settle >= 0.0 && m.settle.is_finite()) {
            return bad(&format!(
                "member {i}: settling time {} s must be >= 0",
                m.settle
            ));
        }
        if !(m.max_time >= s.dt && m.max_time.is_finite()) {
            return bad(&format!(
                "member {i}: recorded time {} s must be at least one step",
                m.max_time
            ));
        }
    }
    if let Some(t) = s.tolerance {
        if !(t > 0.0 && t < 1.0) {
            return bad(&format!("tolerance {t} must be between 0 and 1"));
        }
    }
    Ok(())
}

/// Running sums of the recorded metrics.
#[derive(Default)]
struct Sums {
    n: u64,
    cg: f64,
    wk_cg: f64,
    wk_seat: f64,
    we_roll: f64,
    we_pitch: f64,
    fourth: f64,
    peak: f64,
    travel: [f64; 4],
    travel_max: [f64; 4],
    load: [f64; 4],
    off: [u64; 4],
}

/// The batch-means test: the seat's mean square per batch.
#[derive(Default)]
struct Batches {
    means: Vec<f64>,
    sum: f64,
    n: u64,
}

impl Batches {
    fn add(&mut self, x2: f64, per_batch: u64) {
        self.sum += x2;
        self.n += 1;
        if self.n == per_batch {
            self.means.push(self.sum / self.n as f64);
            self.sum = 0.0;
            self.n = 0;
        }
    }

    /// Relative standard error of the mean of the batch means.
    fn rel_se(&self) -> Option<f64> {
        let b = self.means.len();
        if b < 2 {
            return None;
        }
        let mean = self.means.iter().sum::<f64>() / b as f64;
        let var = self.means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (b - 1) as f64;
        Some(if mean > 0.0 {
            (var / b as f64).sqrt() / mean
        } else {
            0.0
        })
    }
}

/// One member's measurement: its filters, sums, batches and limits.
pub struct Meter {
    vehicle: Vehicle,
    static_load: [f64; 4],
    filters: [WeightingFilter; 4],
    sums: Sums,
    batches: Batches,
    seat: (f64, f64),
    settle: u64,
    last: u64,
    per_batch: u64,
    min_batches: usize,
    tolerance: Option<f64>,
    steps: u64,
    speed: f64,
    dt: f64,
    status: Status,
    converged: bool,
    done: bool,
}

impl Meter {
    /// The meter of member `m` under schedule `s`.
    pub fn new(m: &RideMember, s: &RideSchedule) -> Meter {
        let vehicle = Vehicle::new(&m.params);
        let dt = s.dt;
        let (settle, last) = m.step_limits(dt);
        Meter {
            static_load: vehicle.static_loads(),
            vehicle,
            filters: [
                WeightingFilter::new(&W_K, dt),
                WeightingFilter::new(&W_K, dt),
                WeightingFilter::new(&W_E, dt),
                WeightingFilter::new(&W_E, dt),
            ],
            sums: Sums::default(),
            batches: Batches::default(),
            seat: m.seat,
            settle,
            last,
            per_batch: ((s.batch / dt).round() as u64).max(1),
            min_batches: s.min_batches.max(2) as usize,
            tolerance: s.tolerance,
            steps: 0,
            speed: m.road.speed,
            dt,
            status: Status::Ok,
            converged: false,
            done: last == 0,
        }
    }

    /// Whether the member has stopped.
    pub fn done(&self) -> bool {
        self.done
    }

    /// Takes the state `y` at the end of a step, the body's accelerations
    /// (z̈_s, φ̈, θ̈) there and the road `(r, ṙ)` under the wheels; stops
    /// the member where it failed, converged or ran out of time.
    pub fn observe(&mut self, y: &State, accel: [f64; 3], road: &([f64; 4], [f64; 4])) {
        let trig = BodyTrig::of(y);
        let seat = self.seat_accel(
            y,
            accel,
            (trig.sin_phi, trig.cos_phi),
            (trig.sin_theta, trig.cos_theta),
        );
        let (travel, _) = self.vehicle.deflections(&trig, y);
        let tire = self.vehicle.tire_forces_on(&road.0, &road.1, y);
        let [cg_filter, seat_filter, roll_filter, pitch_filter] = &mut self.filters;
        let weighted = [
            cg_filter.step(accel[0]),
            seat_filter.step(seat),
            roll_filter.step(accel[1]),
            pitch_filter.step(accel[2]),
        ];
        self.take(y, accel, weighted, &travel, &tire);
    }

    /// The seat's vertical acceleration, from the body's at state `y` and
    /// the sines and cosines of its roll and pitch.
    #[inline]
    fn seat_accel(&self, y: &State, accel: [f64; 3], phi: (f64, f64), theta: (f64, f64)) -> f64 {
        let (lon, lat) = (-self.seat.0, self.seat.1);
        accel[0]
            + lat * (phi.1 * accel[1] - phi.0 * y[8] * y[8])
            + lon * (theta.1 * accel[2] - theta.0 * y[9] * y[9])
    }

    /// Takes one step's quantities: the state, the body's accelerations,
    /// the weighted ones (W_k at the centre of gravity and the seat, W_e of
    /// roll and pitch), each corner's suspension deflection and tire force.
    fn take(
        &mut self,
        y: &State,
        accel: [f64; 3],
        [w_cg, w_seat, w_roll, w_pitch]: [f64; 4],
        travel: &[f64; 4],
        tire: &[f64; 4],
    ) {
        self.steps += 1;
        if y.iter().any(|v| !v.is_finite()) {
            (self.status, self.done) = (Status::NonFinite, true);
            return;
        }
        if y[..DOF].iter().any(|q| q.abs() > Schedule::DEFAULT_RUNAWAY) {
            (self.status, self.done) = (Status::Runaway, true);
            return;
        }
        if self.steps >= self.last {
            self.done = true;
        }
        if self.steps <= self.settle {
            return;
        }
        let sq = &mut self.sums;
        sq.n += 1;
        sq.cg += accel[0] * accel[0];
        sq.wk_cg += w_cg * w_cg;
        sq.wk_seat += w_seat * w_seat;
        sq.we_roll += w_roll * w_roll;
        sq.we_pitch += w_pitch * w_pitch;
        sq.fourth += w_seat.powi(4);
        sq.peak = sq.peak.max(w_seat.abs());
        for c in 0..4 {
            sq.travel[c] += travel[c] * travel[c];
            sq.travel_max[c] = sq.travel_max[c].max(travel[c].abs());
            // The tire's load is −T; its dynamic part over the static load.
            let load = -tire[c];
            let ratio = (load - self.static_load[c]) / self.static_load[c];
            sq.load[c] += ratio * ratio;
            sq.off[c] += u64::from(load <= 0.0);
        }
        self.batches.add(w_seat * w_seat, self.per_batch);
        if let (Some(tol), true) = (self.tolerance, sq.n.is_multiple_of(self.per_batch)) {
            let enough = self.batches.means.len() >= self.min_batches;
            if enough && self.batches.rel_se().is_some_and(|e| e < tol) {
                (self.converged, self.done) = (true, true);
            }
        }
    }

    /// The record of what was measured.
    pub fn record(&self) -> RideRecord {
        let s = &self.sums;
        let k = s.n.max(1) as f64;
        let rms = |x: f64| (x / k).sqrt();
        let recorded = s.n as f64 * self.dt;
        RideRecord {
            status: self.status,
            recorded,
            distance: recorded * self.speed,
            rms_cg: rms(s.cg),
            wk_cg: rms(s.wk_cg),
            wk_seat: rms(s.wk_seat),
            we_roll: rms(s.we_roll),
            we_pitch: rms(s.we_pitch),
            vdv_seat: (s.fourth * self.dt).powf(0.25),
            peak_seat: s.peak,
            travel_rms: s.travel.map(rms),
            travel_max: s.travel_max,
            load_rms: s.load.map(rms),
            off_ground: s.off.map(|o| o as f64 / k),
            rel_se: self.batches.rel_se(),
            converged: self.converged,
            steps: self.steps,
        }
    }
}

/// A weighting's biquad cascade on every lane at once (transposed direct
/// form II, as `signal::weighting`; the coefficients the same in every lane).
struct LaneFilter<const L: usize> {
    sections: Vec<([f64; 3], [f64; 2], [V<L>; 2])>,
}

impl<const L: usize> LaneFilter<L> {
    fn new(filter: &WeightingFilter) -> LaneFilter<L> {
        LaneFilter {
            sections: filter
                .coefficients()
                .into_iter()
                .map(|(b, a)| (b, a, [V::ZERO; 2]))
                .collect(),
        }
    }

    #[inline(always)]
    fn step(&mut self, x: V<L>) -> V<L> {
        let mut v = x;
        for (b, a, z) in &mut self.sections {
            let y = V::splat(b[0]) * v + z[0];
            z[0] = V::splat(b[1]) * v - V::splat(a[0]) * y + z[1];
            z[1] = V::splat(b[2]) * v - V::splat(a[1]) * y;
            v = y;
        }
        v
    }
}

/// One scalar RK4 step from (t, y) with k1 = f(t, y) given; returns y(t +
/// dt) and the road at t + dt. The road is evaluated twice a step: at the
/// middle (k2 and k3) and at the end (k4, and k1 next).
fn step(v: &Vehicle, m: &RideMember, t: f64, y: &State, k1: &State, dt: f64) -> (State, Wheels) {
    let f = |road: &Wheels, y: &State| {
        let mut dy = [0.0; 14];
        v.derivative_on(&road.0, &road.1, y, &mut dy);
        dy
    };
    let (mid, end) = (m.road.wheels(t + 0.5 * dt), m.road.wheels(t + dt));
    let along = |k: &State, h: f64| -> State { std::array::from_fn(|i| y[i] + h * k[i]) };
    let k2 = f(&mid, &along(k1, 0.5 * dt));
    let k3 = f(&mid, &along(&k2, 0.5 * dt));
    let k4 = f(&end, &along(&k3, dt));
    let next =
        std::array::from_fn(|i| y[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    (next, end)
}

/// Drives one member on the scalar f64 model (the reference of the lanes).
pub fn drive(m: &RideMember, s: &RideSchedule, progress: &dyn Progress) -> RideRecord {
    let mut meter = Meter::new(m, s);
    let v = Vehicle::new(&m.params);
    let dt = s.dt;
    let mut y: State = [0.0; STATE_LEN];
    let mut k1: State = [0.0; STATE_LEN];
    let (r, rd) = m.road.wheels(0.0);
    v.derivative_on(&r, &rd, &y, &mut k1);
    let mut unreported = 0u64;
    let mut n = 0u64;
    while !meter.done() {
        let (next, end) = step(&v, m, n as f64 * dt, &y, &k1, dt);
        y = next;
        n += 1;
        v.derivative_on(&end.0, &end.1, &y, &mut k1);
        meter.observe(&y, [k1[7], k1[8], k1[9]], &end);
        unreported += 1;
        if unreported == REPORT_EVERY {
            progress.advance(unreported);
            unreported = 0;
        }
    }
    progress.advance(unreported);
    meter.record()
}

/// Up to `L` members driven together on the lane right-hand side compiled
/// for `U` (padding lanes repeat the last member and are not measured).
#[inline(always)]
pub(super) fn ride_loop<const L: usize, U: Unit>(
    members: &[RideMember],
    s: &RideSchedule,
    progress: &dyn Progress,
) -> Vec<RideRecord> {
    let m = members.len();
    let pad = |l: usize| &members[l.min(m - 1)];
    let vehicles: Vec<Vehicle> = (0..L).map(|l| Vehicle::new(&pad(l).params)).collect();
    let lanes = VehicleLanes::<L>::new(&vehicles);
    let mut meters: Vec<Meter> = members.iter().map(|mm| Meter::new(mm, s)).collect();
    let dt = s.dt;
    let sizes = StepSizes::new(&[dt; L]);
    let mut y: LaneState<L> = [V::ZERO; STATE_LEN];
    let wheels_at = |t: f64| {
        let (mut r, mut rd) = ([[0.0; L]; 4], [[0.0; L]; 4]);
        for l in 0..L {
            let (h, rate) = pad(l).road.wheels(t);
            for c in 0..4 {
                r[c][l] = h[c];
                rd[c][l] = rate[c];
            }
        }
        lanes.road_of(&r, &rd)
    };
    let mut accel = lanes.accelerations::<U>(&wheels_at(0.0), &y);
    let (mut seat_lat, mut seat_lon) = (V::<L>::ZERO, V::<L>::ZERO);
    for l in 0..L {
        (seat_lat.0[l], seat_lon.0[l]) = (pad(l).seat.1, -pad(l).seat.0);
    }
    let mut filters: [LaneFilter<L>; 4] = {
        let f = &meters[0].filters;
        [
            LaneFilter::new(&f[0]),
            LaneFilter::new(&f[1]),
            LaneFilter::new(&f[2]),
            LaneFilter::new(&f[3]),
        ]
    };
    let mut unreported = 0u64;
    let mut n = 0u64;
    while meters.iter().any(|mt| !mt.done()) {
        let t = n as f64 * dt;
        let middle = wheels_at(t + 0.5 * dt);
        let end = wheels_at(t + dt);
        lanes.step_from::<U>(&accel, [&middle, &end], &sizes, &mut y);
        n += 1;
        // The accelerations at the step's end: the meter's, and the next
        // step's first slope.
        accel = lanes.accelerations::<U>(&end, &y);
        let parts = lanes.meter_parts(&end, &y);
        // The seat's acceleration and the weighted signals, in every lane.
        let (sp, cp, st, ct) = (
            parts.sin_phi,
            parts.cos_phi,
            parts.sin_theta,
            parts.cos_theta,
        );
        let seat = accel[0]
            + seat_lat * (cp * accel[1] - sp * y[8] * y[8])
            + seat_lon * (ct * accel[2] - st * y[9] * y[9]);
        let weighted = [
            filters[0].step(accel[0]),
            filters[1].step(seat),
            filters[2].step(accel[1]),
            filters[3].step(accel[2]),
        ];
        for (l, meter) in meters.iter_mut().enumerate() {
            if meter.done() {
                continue;
            }
            let yl = lane_of(&y, l);
            let a = [accel[0].0[l], accel[1].0[l], accel[2].0[l]];
            let w = weighted.map(|v| v.0[l]);
            let travel = parts.travel.map(|v| v.0[l]);
            let tire = parts.tire.map(|v| v.0[l]);
            meter.take(&yl, a, w, &travel, &tire);
            unreported += 1;
        }
        if unreported >= REPORT_EVERY {
            progress.advance(unreported);
            unreported = 0;
        }
    }
    progress.advance(unreported);
    meters.iter().map(Meter::record).collect()
}
