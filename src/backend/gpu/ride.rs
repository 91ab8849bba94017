//! The GPU's ride path (`shaders/ride.wgsl`, f64): members in chunks whose
//! sampled surfaces fit one profile buffer, each chunk uploaded once and
//! dispatched until every member has stopped (its words read back after
//! each dispatch: progress, and the end), then its meters turned into
//! [`RideRecord`]s as the CPU's `Meter::record` does. `probe_road` is the
//! kernel's road at given times, for the test against the CPU's.

use super::engine::GpuBackend;
use super::host::Floats;
use super::layout::Member;
use super::planning::{self, FIRST_DISPATCH_STEPS};
use super::ride_kernel::{ride_kernel, RideBuffers, RideEntry, RideKernel};
use super::ride_layout::{self as rl, meter, words, Ride};
use crate::ensemble::{
    BackendError, Precision, Progress, RideMember, RideRecord, RideSchedule, RideStage, Status,
};
use crate::model::road::{Profile, Surface, Wheels};
use crate::model::{Vehicle, STATE_LEN};
use std::collections::HashMap;
use std::ops::Range;
use std::sync::Arc;
use std::time::Instant;

/// One chunk of a ride stage: its members and the sampled surfaces they
/// drive (indexes into the stage's distinct surfaces), in buffer order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RideChunkPlan {
    /// The chunk's members.
    pub members: Range<usize>,
    /// The distinct surfaces it uploads.
    pub tables: Vec<usize>,
}

/// The stage's distinct sampled surfaces (shared ones once) and, per
/// member, which of them it drives.
fn distinct_tables(members: &[RideMember]) -> (Vec<Arc<Profile>>, Vec<Option<usize>>) {
    let mut seen: HashMap<*const Profile, usize> = HashMap::new();
    let mut tables = Vec::new();
    let of = members
        .iter()
        .map(|m| match m.road.surface() {
            Surface::Table(p) => Some(*seen.entry(Arc::as_ptr(p)).or_insert_with(|| {
                tables.push(p.clone());
                tables.len() - 1
            })),
            _ => None,
        })
        .collect();
    (tables, of)
}

/// Bytes of the largest per-member buffer (f64).
const PER_MEMBER_BYTES: u64 = 8 * max_usize(
    max_usize(Member::LEN, Ride::LEN),
    max_usize(meter::LEN, STATE_LEN),
) as u64;

const fn max_usize(a: usize, b: usize) -> usize {
    if a > b {
        a
    } else {
        b
    }
}

/// Splits the members into chunks whose per-member buffers and sampled
/// surfaces (`table_bytes[t]` each) fit `limit` bytes per buffer.
pub fn plan_chunks(
    of: &[Option<usize>],
    table_bytes: &[u64],
    limit: u64,
) -> Result<Vec<RideChunkPlan>, BackendError> {
    let per_chunk = (limit / PER_MEMBER_BYTES).max(1) as usize;
    let mut chunks = Vec::new();
    let mut current = RideChunkPlan {
        members: 0..0,
        tables: Vec::new(),
    };
    let mut bytes = 0u64;
    for (i, t) in of.iter().enumerate() {
        let extra = match t {
            Some(t) if !current.tables.contains(t) => {
                if table_bytes[*t] > limit {
                    return Err(BackendError::Refused {
                        why: format!(
                            "member {i}'s road surface takes {} bytes, more than the GPU's largest buffer ({limit} bytes)",
                            table_bytes[*t]
                        ),
                        remedy: crate::ensemble::Remedy::CpuEngine,
                    });
                }
                table_bytes[*t]
            }
            _ => 0,
        };
        if current.members.len() == per_chunk || bytes + extra > limit {
            let next = RideChunkPlan {
                members: i..i,
                tables: Vec::new(),
            };
            chunks.push(std::mem::replace(&mut current, next));
            bytes = 0;
        }
        if let Some(t) = t {
            if !current.tables.contains(t) {
                current.tables.push(*t);
                bytes += table_bytes[*t];
            }
        }
        current.members.end = i + 1;
    }
    if !current.members.is_empty() {
        chunks.push(current);
    }
    Ok(chunks)
}

/// A stage's distinct sampled surfaces, which one each member drives, and
/// its chunks.
struct StageTables {
    tables: Vec<Arc<Profile>>,
    of: Vec<Option<usize>>,
    chunks: Vec<RideChunkPlan>,
}

/// What a chunk's members are on the device: vehicles, rides, the profile
/// buffer's samples (each table's left track, then its right).
struct Packed {
    vehicles: Vec<Member>,
    rides: Vec<Ride>,
    profile: Vec<f64>,
    default_exponents: bool,
}

/// The records and profile samples of chunk `plan` of `members`.
fn pack_chunk(
    members: &[RideMember],
    stage: &StageTables,
    plan: &RideChunkPlan,
    s: &RideSchedule,
) -> Result<Packed, BackendError> {
    let mut at = HashMap::new();
    let mut profile = Vec::new();
    for &t in &plan.tables {
        at.insert(t, profile.len());
        profile.extend_from_slice(&stage.tables[t].left);
        profile.extend_from_slice(&stage.tables[t].right);
    }
    let mut out = Packed {
        vehicles: Vec::with_capacity(plan.members.len()),
        rides: Vec::with_capacity(plan.members.len()),
        profile,
        default_exponents: true,
    };
    for i in plan.members.clone() {
        let m = &members[i];
        let v = Vehicle::new(&m.params);
        out.default_exponents &= v.default_exponents();
        out.vehicles.push(Member::pack(&v, s.dt, 1));
        out.rides
            .push(rl::pack(m, &v, s, stage.of[i].map(|t| at[&t]))?);
    }
    Ok(out)
}

/// One member's record from its words and meter (as `Meter::record`).
fn record_of(w: &[u32; words::LEN], f: &[f64; meter::LEN], dt: f64, speed: f64) -> RideRecord {
    let n = w[words::RECORDED];
    let k = f64::from(n.max(1));
    let rms = |x: f64| (x / k).sqrt();
    let corner = |base: usize| -> [f64; 4] { std::array::from_fn(|c| f[base + c]) };
    let sq = |j: usize| f[meter::SQUARES + j];
    let recorded = f64::from(n) * dt;
    let b = w[words::BATCHES];
    let (mean, m2) = (f[meter::BATCH + 1], f[meter::BATCH + 2]);
    let rel_se = (b >= 2).then(|| {
        let var = m2 / f64::from(b - 1);
        if mean > 0.0 {
            (var / f64::from(b)).sqrt() / mean
        } else {
            0.0
        }
    });
    RideRecord {
        status: Status::from_code(w[words::STATUS]),
        recorded,
        distance: recorded * speed,
        rms_cg: rms(sq(0)),
        wk_cg: rms(sq(1)),
        wk_seat: rms(sq(2)),
        we_roll: rms(sq(3)),
        we_pitch: rms(sq(4)),
        vdv_seat: (sq(5) * dt).powf(0.25),
        peak_seat: sq(6),
        travel_rms: corner(meter::TRAVEL).map(rms),
        travel_max: corner(meter::TRAVEL_MAX),
        load_rms: corner(meter::LOAD).map(rms),
        off_ground: std::array::from_fn(|c| f64::from(w[words::OFF + c]) / k),
        rel_se,
        converged: w[words::CONVERGED] == 1,
        steps: u64::from(w[words::STEPS]),
    }
}

/// Member `i`'s words and meter floats out of structure-of-arrays bytes.
fn member_rows(
    w: &[u32],
    m: &[u8],
    i: usize,
    count: usize,
) -> ([u32; words::LEN], [f64; meter::LEN]) {
    let floats = Floats::new(m, Precision::F64);
    (
        std::array::from_fn(|s| w[rl::WORDS.index(0, s, i, count)]),
        std::array::from_fn(|s| floats.get(rl::METER.index(0, s, i, count))),
    )
}

impl GpuBackend {
    fn ride_kernel(&mut self) -> Result<&RideKernel, BackendError> {
        if self.options.precision != Precision::F64 {
            return Err(BackendError::Refused {
                why: "the GPU's ride path runs in f64 (its ISO 2631-1 filters and kilometres of road need it)".into(),
                remedy: crate::ensemble::Remedy::GpuF64,
            });
        }
        if self.ride.is_none() {
            self.ride = Some(ride_kernel(&self.ctx)?);
        }
        Ok(self.ride.as_ref().expect("built above"))
    }

    fn ride_chunks(&self, members: &[RideMember]) -> Result<StageTables, BackendError> {
        let (tables, of) = distinct_tables(members);
        let bytes: Vec<u64> = tables.iter().map(|t| 16 * t.left.len() as u64).collect();
        let chunks = plan_chunks(&of, &bytes, self.buffer_limit())?;
        Ok(StageTables { tables, of, chunks })
    }

    /// Drives a ride stage on the ride kernel (the [`crate::ensemble::Backend::ride`]
    /// of a GPU opened in f64).
    pub(super) fn run_ride(
        &mut self,
        stage: &RideStage,
        progress: &dyn Progress,
    ) -> Result<Vec<RideRecord>, BackendError> {
        crate::backend::ride::check(stage)?;
        let params: Vec<_> = stage.members.iter().map(|m| m.params).collect();
        if let Some((i, key, n)) = planning::unsupported_exponent(&params) {
            return Err(BackendError::Refused {
                why: format!("member {i}: {key} = {n}: the GPU's f64 ride kernel supports exponents that are multiples of 0.25 up to 16 (no f64 pow on the GPU)"),
                remedy: crate::ensemble::Remedy::CpuEngine,
            });
        }
        self.ride_kernel()?;
        let s = &stage.schedule;
        let coeffs = rl::coefficients(s.dt);
        let t = self.ride_chunks(&stage.members)?;
        let mut out = Vec::with_capacity(stage.members.len());
        for chunk in &t.chunks {
            let packed = pack_chunk(&stage.members, &t, chunk, s)?;
            let kernel = self.ride.as_ref().expect("built above");
            let rest = vec![[0.0; STATE_LEN]; chunk.members.len()];
            let buffers = RideBuffers::upload(
                &self.ctx,
                kernel,
                (&packed.vehicles, &packed.rides),
                &packed.profile,
                &coeffs,
                &rest,
            );
            let pipeline = kernel.pipeline(&self.ctx, RideEntry::Ride, packed.default_exponents)?;
            let target = self.options.dispatch_target.as_secs_f64();
            let mut steps = FIRST_DISPATCH_STEPS;
            let mut reported = 0u64;
            let (w, m) = loop {
                let started = Instant::now();
                buffers.dispatch(&self.ctx, pipeline, steps)?;
                let per_step = started.elapsed().as_secs_f64() / f64::from(steps);
                let (w, _) = buffers.read(&self.ctx, false)?;
                let c = buffers.count;
                let taken: u64 = (0..c)
                    .map(|i| u64::from(w[rl::WORDS.index(0, words::STEPS, i, c)]))
                    .sum();
                progress.advance(taken - reported);
                reported = taken;
                if (0..c).all(|i| w[rl::WORDS.index(0, words::DONE, i, c)] != 0) {
                    break buffers.read(&self.ctx, true)?;
                }
                steps = planning::next_steps(steps, per_step, target);
            };
            let c = buffers.count;
            out.extend(chunk.members.clone().enumerate().map(|(i, member)| {
                let (wr, fr) = member_rows(&w, &m, i, c);
                record_of(&wr, &fr, s.dt, stage.members[member].road.speed)
            }));
        }
        Ok(out)
    }

    /// Each member's road under its wheels at `times[i]`, as the ride
    /// kernel evaluates it (f64): the twin of [`crate::model::RoadInput::wheels`].
    pub fn probe_road(
        &mut self,
        members: &[RideMember],
        times: &[f64],
    ) -> Result<Vec<Wheels>, BackendError> {
        if members.len() != times.len() {
            return Err(BackendError::Shape(format!(
                "{} members and {} times",
                members.len(),
                times.len()
            )));
        }
        self.ride_kernel()?;
        let schedule = RideSchedule {
            dt: 1e-3,
            batch: 1.0,
            min_batches: 2,
            tolerance: None,
        };
        let t = self.ride_chunks(members)?;
        let mut out = Vec::with_capacity(members.len());
        for chunk in &t.chunks {
            let packed = pack_chunk(members, &t, chunk, &schedule)?;
            let kernel = self.ride.as_ref().expect("built above");
            let at: Vec<[f64; STATE_LEN]> = times[chunk.members.clone()]
                .iter()
                .map(|&t| {
                    let mut y = [0.0; STATE_LEN];
                    y[0] = t;
                    y
                })
                .collect();
            let buffers = RideBuffers::upload(
                &self.ctx,
                kernel,
                (&packed.vehicles, &packed.rides),
                &packed.profile,
                &rl::coefficients(schedule.dt),
                &at,
            );
            let pipeline = kernel.pipeline(&self.ctx, RideEntry::ProbeRoad, false)?;
            buffers.dispatch(&self.ctx, pipeline, 1)?;
            let (w, m) = buffers.read(&self.ctx, true)?;
            let c = buffers.count;
            for i in 0..c {
                let (_, f) = member_rows(&w, &m, i, c);
                out.push((
                    std::array::from_fn(|k| f[k]),
                    std::array::from_fn(|k| f[4 + k]),
                ));
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Chunks cover every member once, in order, each uploading the
    /// surfaces its members drive once, within the limit.
    #[test]
    fn chunks_hold_their_surfaces_within_the_limit() {
        let of = [Some(0), Some(1), None, Some(0), Some(2), Some(2), Some(1)];
        let bytes = [400, 500, 300];
        let chunks = plan_chunks(&of, &bytes, 1000).unwrap();
        assert_eq!(chunks[0].members.start, 0);
        assert_eq!(chunks.last().unwrap().members.end, of.len());
        assert!(chunks
            .windows(2)
            .all(|w| w[0].members.end == w[1].members.start));
        for c in &chunks {
            let total: u64 = c.tables.iter().map(|&t| bytes[t]).sum();
            assert!(total <= 1000, "{c:?}");
            for i in c.members.clone() {
                if let Some(t) = of[i] {
                    assert!(c.tables.contains(&t), "member {i} in {c:?}");
                }
            }
            let mut seen = c.tables.clone();
            seen.dedup();
            assert_eq!(seen.len(), c.tables.len());
        }
        // 0 and 1 do not fit together: a chunk boundary between them.
        assert_eq!(chunks[0].members, 0..1);
    }

    /// A surface larger than any buffer is refused with its size.
    #[test]
    fn a_surface_beyond_the_limit_is_refused() {
        let e = plan_chunks(&[None, Some(0)], &[5000], 1000).unwrap_err();
        assert!(e.to_string().contains("5000 bytes"), "{e}");
    }

    /// Members without sampled surfaces split only by the member limit.
    #[test]
    fn analytic_roads_split_by_members_only() {
        let of = vec![None; 10];
        let limit = 3 * PER_MEMBER_BYTES;
        let chunks = plan_chunks(&of, &[], limit).unwrap();
        let sizes: Vec<usize> = chunks.iter().map(|c| c.members.len()).collect();
        assert_eq!(sizes, [3, 3, 3, 1]);
    }
}
