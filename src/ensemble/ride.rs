//! Ride stages: members driving a road (any [`RoadInput`]) from rest, the
//! transient discarded, then the ride metrics of ISO 2631-1 and of the
//! suspension and tires recorded until they converge or the time is up.
//! An engine that has a ride path implements [`super::Backend::ride`].

use crate::ensemble::Status;
use crate::model::{Params, RoadInput};

/// One member: a car, the road it drives and where its seat is.
#[derive(Debug, Clone)]
pub struct RideMember {
    /// The vehicle.
    pub params: Params,
    /// The road, at its speed.
    pub road: RoadInput,
    /// The seat: metres ahead of and to the left of the centre of gravity.
    pub seat: (f64, f64),
    /// Seconds driven before recording (the start from rest discarded).
    pub settle: f64,
    /// Most seconds recorded.
    pub max_time: f64,
}

impl RideMember {
    /// At step `dt`: the steps of its settling, and the step at which it
    /// stops at the latest (its settling and most recorded time, or
    /// where the front wheels leave a sampled surface that ends).
    pub fn step_limits(&self, dt: f64) -> (u64, u64) {
        let settle = (self.settle / dt).round() as u64;
        let mut last = settle + (self.max_time / dt).round().max(1.0) as u64;
        if let Some(longest) = self.road.longest_time() {
            last = last.min((longest / dt).floor() as u64);
        }
        (settle, last)
    }
}

/// How long members run and when they stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RideSchedule {
    /// RK4 step (s).
    pub dt: f64,
    /// Seconds per batch of the convergence test.
    pub batch: f64,
    /// Fewest batches before the test may stop a member.
    pub min_batches: u32,
    /// Stop once the batch-means relative standard error of the seat's
    /// mean-square W_k acceleration is below this (None: record
    /// `max_time` whole, as for a bump).
    pub tolerance: Option<f64>,
}

/// A ride stage: members and their schedule.
#[derive(Debug, Clone)]
pub struct RideStage {
    /// The members.
    pub members: Vec<RideMember>,
    /// Their schedule.
    pub schedule: RideSchedule,
}

/// What one member's ride measured over its recorded time (every
/// acceleration in m/s² or rad/s², every RMS over the recorded time).
#[derive(Debug, Clone, PartialEq)]
pub struct RideRecord {
    /// `Ok`, or how the member failed (then the metrics are those up to the failure).
    pub status: Status,
    /// Seconds recorded.
    pub recorded: f64,
    /// Metres driven while recording.
    pub distance: f64,
    /// RMS of the body's vertical acceleration at the centre of gravity, unweighted.
    pub rms_cg: f64,
    /// W_k-weighted RMS vertical acceleration at the centre of gravity.
    pub wk_cg: f64,
    /// W_k-weighted RMS vertical acceleration at the seat.
    pub wk_seat: f64,
    /// W_e-weighted RMS roll acceleration (rad/s²).
    pub we_roll: f64,
    /// W_e-weighted RMS pitch acceleration (rad/s²).
    pub we_pitch: f64,
    /// Vibration dose value at the seat, (∫ a_w⁴ dt)^¼ (m/s^1.75).
    pub vdv_seat: f64,
    /// Largest |W_k-weighted acceleration| at the seat.
    pub peak_seat: f64,
    /// RMS suspension travel (deflection from static) per corner (m).
    pub travel_rms: [f64; 4],
    /// Largest |suspension travel| per corner (m).
    pub travel_max: [f64; 4],
    /// RMS dynamic tire load over static load per corner (–).
    pub load_rms: [f64; 4],
    /// Fraction of the recorded time each tire carried no load.
    pub off_ground: [f64; 4],
    /// The batch-means relative standard error of the seat's mean-square
    /// W_k acceleration (None with fewer than two batches).
    pub rel_se: Option<f64>,
    /// Whether the convergence test stopped the member (false: the time
    /// ran out first, or the schedule has no test).
    pub converged: bool,
    /// RK4 steps taken, the settling included.
    pub steps: u64,
}
