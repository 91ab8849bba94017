//! Everything the host and the ride kernel (`shaders/ride.wgsl`) must agree
//! on, defined once here and emitted into its prelude: the per-member
//! [`Ride`] record (the road, the seat, the limits), the job uniform, the
//! layouts of the meter's floats and words, the road kinds, and the
//! ISO 2631-1 biquads' coefficients in the order the kernel reads them.

use super::bindings::{wgsl_declarations_of, RIDE_BINDINGS};
use super::layout::soa::{self, Soa};
use super::layout::{common_prelude, vec4_record};
use crate::ensemble::{BackendError, Precision, RideMember, RideSchedule, Schedule};
use crate::model::road::Surface;
use crate::model::Vehicle;
use crate::signal::weighting::{Weighting, WeightingFilter, W_E, W_K};

/// Road kind codes of `Ride::road[0]`.
pub const ROAD_SINE_SPEED: u32 = 1;
/// A half-sine bump.
pub const ROAD_BUMP: u32 = 2;
/// A sampled surface (ISO 8608 or a measured profile) in the profile buffer.
pub const ROAD_TABLE: u32 = 3;

/// Biquad sections per weighting in the kernel (W_e's three padded with
/// an identity section, which leaves every value as it is).
pub const SECTIONS: usize = 4;
/// The weightings run per member, in the kernel's order: W_k at the centre
/// of gravity and at the seat, W_e of roll and of pitch.
pub const FILTERS: [Weighting; 4] = [W_K, W_K, W_E, W_E];

vec4_record! {
    /// One ride member's road, seat and limits, as the ride kernel reads
    /// them (its vehicle is a [`super::layout::Member`] beside it).
    Ride {
        /// (road kind code, speed (m/s), front wheels' distance at t = 0 (m), wheelbase (m))
        road,
        /// sine-speed: (amplitude, wavenumber 2π/λ, left track's phase β (rad), 0);
        /// bump: (height, length, distance of its start, track mask: 1 left, 2 right);
        /// table: (first sample's distance x0, spacing dx, samples, 1 if periodic)
        surface,
        /// table: (left track's first sample in the profile buffer, right track's, 1/dx, 0)
        tracks,
        /// The seat's lever arms: (to the left, behind the centre of gravity, 0, 0) (m)
        seat,
        /// Each corner's static tire load (N)
        static_load,
        /// Steps: (settling, last, per batch, fewest batches before the test stops)
        limits,
        /// (relative standard error that stops the member, 0 for none; dt (s); 0; 0)
        test,
    }
}

/// The uniform of each ride dispatch.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct RideJob {
    /// Members in this chunk.
    pub count: u32,
    /// Steps each running member advances in this dispatch.
    pub steps: u32,
    /// Padding to 16 bytes.
    pub _pad0: u32,
    /// Padding.
    pub _pad1: u32,
}

/// The job struct as WGSL (field order and types of [`RideJob`]).
pub const RIDE_JOB_WGSL: &str = "struct RideJob {
    count: u32,
    steps: u32,
    _pad0: u32,
    _pad1: u32,
}
";

/// The meter's floats per member: filter states (4 × 4 sections × 2),
/// sums of squares (unweighted and weighted accelerations, the seat's
/// fourth powers) and the seat's peak, each corner's travel sum, largest
/// travel and tire-load sum, and the batch test's (current batch's sum,
/// mean of the batch means, their sum of squared deviations).
pub mod meter {
    /// First filter state.
    pub const FILTERS: usize = 0;
    /// cg², W_k cg², W_k seat², W_e roll², W_e pitch², seat⁴, seat peak.
    pub const SQUARES: usize = 32;
    /// Travel² per corner.
    pub const TRAVEL: usize = 39;
    /// Largest |travel| per corner.
    pub const TRAVEL_MAX: usize = 43;
    /// (dynamic load / static)² per corner.
    pub const LOAD: usize = 47;
    /// The batch test's three floats.
    pub const BATCH: usize = 51;
    /// Floats per member.
    pub const LEN: usize = 54;
}

/// The meter's words per member.
pub mod words {
    /// Status code.
    pub const STATUS: usize = 0;
    /// Steps taken, the settling included.
    pub const STEPS: usize = 1;
    /// Steps recorded.
    pub const RECORDED: usize = 2;
    /// Steps in the current batch.
    pub const BATCH_N: usize = 3;
    /// Batches completed.
    pub const BATCHES: usize = 4;
    /// 1 where the convergence test stopped the member.
    pub const CONVERGED: usize = 5;
    /// 1 once the member has stopped.
    pub const DONE: usize = 6;
    /// Steps each tire was off the ground (four words).
    pub const OFF: usize = 7;
    /// Words per member.
    pub const LEN: usize = 11;
}

/// The meter's floats, structure-of-arrays as every record (the kernel's
/// `meter_at`); the states are the ensemble's layout ([`soa::STATES`]).
pub const METER: Soa = Soa {
    name: "meter",
    entries: meter::LEN,
};
/// The meter's words (the kernel's `word_at`).
pub const WORDS: Soa = Soa {
    name: "word",
    entries: words::LEN,
};

/// The ride kernel's generated prelude, after the common one.
fn ride_prelude() -> String {
    let mut s = String::new();
    s += RIDE_JOB_WGSL;
    s += "struct Ride {\n";
    for f in Ride::FIELDS {
        s += &format!("    {f}: vec4<fp>,\n");
    }
    s += "}\n";
    s += &wgsl_declarations_of(&RIDE_BINDINGS);
    for layout in [soa::STATES, METER, WORDS] {
        s += &layout.wgsl();
    }
    let consts: [(&str, usize); 18] = [
        ("ROAD_SINE_SPEED", ROAD_SINE_SPEED as usize),
        ("ROAD_BUMP", ROAD_BUMP as usize),
        ("ROAD_TABLE", ROAD_TABLE as usize),
        ("SECTIONS", SECTIONS),
        ("METER_FILTERS", meter::FILTERS),
        ("METER_SQUARES", meter::SQUARES),
        ("METER_TRAVEL", meter::TRAVEL),
        ("METER_TRAVEL_MAX", meter::TRAVEL_MAX),
        ("METER_LOAD", meter::LOAD),
        ("METER_BATCH", meter::BATCH),
        ("WORD_STATUS", words::STATUS),
        ("WORD_STEPS", words::STEPS),
        ("WORD_RECORDED", words::RECORDED),
        ("WORD_BATCH_N", words::BATCH_N),
        ("WORD_BATCHES", words::BATCHES),
        ("WORD_CONVERGED", words::CONVERGED),
        ("WORD_DONE", words::DONE),
        ("WORD_OFF", words::OFF),
    ];
    for (name, v) in consts {
        s += &format!("const {name}: u32 = {v}u;\n");
    }
    s += &format!(
        "const RUNAWAY: fp = {:e};\nconst PI: fp = {:e};\n",
        Schedule::DEFAULT_RUNAWAY,
        std::f64::consts::PI
    );
    s
}

/// The complete ride kernel source, in f64 only (a GPU opened in f32 refuses ride stages).
pub fn ride_kernel_source() -> String {
    common_prelude(Precision::F64)
        + &ride_prelude()
        + include_str!("../../../shaders/model.wgsl")
        + include_str!("../../../shaders/common.wgsl")
        + include_str!("../../../shaders/ride.wgsl")
}

/// The biquads' coefficients at step `dt`: filter f's section k as [b0, b1,
/// b2, a1, a2] from `(f * SECTIONS + k) * 5`.
pub fn coefficients(dt: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(FILTERS.len() * SECTIONS * 5);
    for w in &FILTERS {
        let sections = WeightingFilter::new(w, dt).coefficients();
        for k in 0..SECTIONS {
            let (b, a) = sections
                .get(k)
                .copied()
                .unwrap_or(([1.0, 0.0, 0.0], [0.0, 0.0]));
            out.extend_from_slice(&[b[0], b[1], b[2], a[0], a[1]]);
        }
    }
    out
}

/// Where a member's sampled surface lies in the profile buffer: the left
/// track's first sample (the right track's follows it).
pub type TableAt = Option<usize>;

/// Member `m`'s ride record under schedule `s` (its car precomputed as
/// `vehicle`), its table at `table`.
pub fn pack(
    m: &RideMember,
    vehicle: &Vehicle,
    s: &RideSchedule,
    table: TableAt,
) -> Result<Ride, BackendError> {
    let dt = s.dt;
    let road = &m.road;
    let (settle, last) = m.step_limits(dt);
    if last > u64::from(u32::MAX) {
        return Err(BackendError::Shape(format!(
            "a ride of {last} steps is more than the GPU's ride kernel counts ({})",
            u32::MAX
        )));
    }
    let per_batch = ((s.batch / dt).round() as u64).clamp(1, u64::from(u32::MAX));
    let (kind, surface, tracks) = match road.surface() {
        Surface::Sine { amp, k, beta } => (ROAD_SINE_SPEED, [*amp, *k, *beta, 0.0], [0.0; 4]),
        Surface::Bump {
            height,
            length,
            at,
            tracks,
        } => {
            let mask = u8::from(tracks[0]) + 2 * u8::from(tracks[1]);
            (
                ROAD_BUMP,
                [*height, *length, *at, f64::from(mask)],
                [0.0; 4],
            )
        }
        Surface::Table(p) => {
            let left = table.ok_or_else(|| {
                BackendError::Shape("a sampled road has no place in the profile buffer".into())
            })?;
            let n = p.left.len();
            (
                ROAD_TABLE,
                [p.x0, p.dx, n as f64, if p.periodic { 1.0 } else { 0.0 }],
                [left as f64, (left + n) as f64, 1.0 / p.dx, 0.0],
            )
        }
    };
    Ok(Ride {
        road: [f64::from(kind), road.speed, road.start, road.wheelbase],
        surface,
        tracks,
        seat: [m.seat.1, -m.seat.0, 0.0, 0.0],
        static_load: vehicle.static_loads(),
        limits: [
            settle as f64,
            last as f64,
            per_batch as f64,
            f64::from(s.min_batches.max(2)),
        ],
        test: [s.tolerance.unwrap_or(0.0), dt, 0.0, 0.0],
    })
}
