//! The CPU's ride path: each member driven on the f64 scalar right-hand
//! side with fixed-step RK4 (the first stage of each step is the
//! derivative the metrics read at the step's start, so nothing is
//! evaluated twice), its ISO 2631-1 filters run from the start, the metrics
//! summed once the settling time is past, and the member stopped by the
//! batch-means convergence test or the time limit. Members are independent,
//! so rayon spreads them over the engine's threads.

use crate::ensemble::{
    BackendError, Progress, RideMember, RideRecord, RideSchedule, Schedule, Status,
};
use crate::model::rhs::BodyTrig;
use crate::model::{State, Vehicle, DOF};
use crate::signal::weighting::{WeightingFilter, W_E, W_K};

/// Member-steps between progress reports.
const REPORT_EVERY: u64 = 4096;

/// Refuses a stage no member can run.
pub fn check(stage: &crate::ensemble::RideStage) -> Result<(), BackendError> {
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

/// The member's filters, one per weighted signal.
struct Filters {
    wk_cg: WeightingFilter,
    wk_seat: WeightingFilter,
    we_roll: WeightingFilter,
    we_pitch: WeightingFilter,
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

/// Each wheel's road height and rate at one time.
type Wheels = ([f64; 4], [f64; 4]);

/// One RK4 step from (t, y) with k1 = f(t, y) given; returns y(t + dt) and
/// the road at t + dt (for the next step's k1). The road is evaluated twice
/// a step: at the middle (k2 and k3) and at the end (k4, and k1 next).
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

/// The member's state is no longer finite, or ran away.
fn failed(y: &State) -> Option<Status> {
    if y.iter().any(|v| !v.is_finite()) {
        Some(Status::NonFinite)
    } else if y[..DOF].iter().any(|q| q.abs() > Schedule::DEFAULT_RUNAWAY) {
        Some(Status::Runaway)
    } else {
        None
    }
}

/// Drives one member through the schedule.
pub fn drive(m: &RideMember, s: &RideSchedule, progress: &dyn Progress) -> RideRecord {
    let v = Vehicle::new(&m.params);
    let static_load = v.static_loads();
    let dt = s.dt;
    let mut filters = Filters {
        wk_cg: WeightingFilter::new(&W_K, dt),
        wk_seat: WeightingFilter::new(&W_K, dt),
        we_roll: WeightingFilter::new(&W_E, dt),
        we_pitch: WeightingFilter::new(&W_E, dt),
    };
    let settle = (m.settle / dt).round() as u64;
    let mut last = settle + (m.max_time / dt).round().max(1.0) as u64;
    if let Some(longest) = m.road.longest_time() {
        last = last.min((longest / dt).floor() as u64);
    }
    let per_batch = ((s.batch / dt).round() as u64).max(1);
    let (lon, lat) = (-m.seat.0, m.seat.1);
    let mut y: State = [0.0; 14];
    let mut k1: State = [0.0; 14];
    let (r, rd) = m.road.wheels(0.0);
    v.derivative_on(&r, &rd, &y, &mut k1);
    let mut sums = Sums::default();
    let mut batches = Batches::default();
    let mut status = Status::Ok;
    let mut converged = false;
    let mut unreported = 0u64;
    let mut n = 0u64;
    while n < last {
        let t = n as f64 * dt;
        let (next, end) = step(&v, m, t, &y, &k1, dt);
        y = next;
        n += 1;
        unreported += 1;
        if unreported == REPORT_EVERY {
            progress.advance(unreported);
            unreported = 0;
        }
        if let Some(f) = failed(&y) {
            status = f;
            break;
        }
        let forces = v.derivative_on(&end.0, &end.1, &y, &mut k1);
        let trig = BodyTrig::of(&y);
        let seat = k1[7]
            + lat * (trig.cos_phi * k1[8] - trig.sin_phi * y[8] * y[8])
            + lon * (trig.cos_theta * k1[9] - trig.sin_theta * y[9] * y[9]);
        let w_cg = filters.wk_cg.step(k1[7]);
        let w_seat = filters.wk_seat.step(seat);
        let w_roll = filters.we_roll.step(k1[8]);
        let w_pitch = filters.we_pitch.step(k1[9]);
        if n <= settle {
            continue;
        }
        let (travel, _) = v.deflections(&trig, &y);
        let sq = &mut sums;
        sq.n += 1;
        sq.cg += k1[7] * k1[7];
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
            let load = -forces.1[c];
            let ratio = (load - static_load[c]) / static_load[c];
            sq.load[c] += ratio * ratio;
            sq.off[c] += u64::from(load <= 0.0);
        }
        batches.add(w_seat * w_seat, per_batch);
        if let (Some(tol), true) = (s.tolerance, sq.n % per_batch == 0) {
            let enough = batches.means.len() >= s.min_batches.max(2) as usize;
            if enough && batches.rel_se().is_some_and(|e| e < tol) {
                converged = true;
                break;
            }
        }
    }
    progress.advance(unreported);
    record(&sums, &batches, status, converged, n, dt, m.road.speed)
}

/// The record of a member's sums.
fn record(
    s: &Sums,
    b: &Batches,
    status: Status,
    converged: bool,
    steps: u64,
    dt: f64,
    speed: f64,
) -> RideRecord {
    let k = s.n.max(1) as f64;
    let rms = |x: f64| (x / k).sqrt();
    let recorded = s.n as f64 * dt;
    RideRecord {
        status,
        recorded,
        distance: recorded * speed,
        rms_cg: rms(s.cg),
        wk_cg: rms(s.wk_cg),
        wk_seat: rms(s.wk_seat),
        we_roll: rms(s.we_roll),
        we_pitch: rms(s.we_pitch),
        vdv_seat: (s.fourth * dt).powf(0.25),
        peak_seat: s.peak,
        travel_rms: s.travel.map(rms),
        travel_max: s.travel_max,
        load_rms: s.load.map(rms),
        off_ground: s.off.map(|o| o as f64 / k),
        rel_se: b.rel_se(),
        converged,
        steps,
    }
}
