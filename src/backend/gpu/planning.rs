//! Planning a GPU run, with no GPU: how a stage's members split into chunks
//! within the device's buffer limits, the size of each record and where it
//! sits in the readback buffer, the dispatch grid, the steps of the next
//! dispatch, the status words a chunk starts from, and what the f64 kernel
//! supports. Pure functions, tested on their own.

use super::layout::{soa, Member, WORKGROUP_SIZE};
use crate::ensemble::{BackendError, Precision, Status};
use crate::model::{Params, DOF, STATE_LEN};
use std::ops::Range;

/// One value per record buffer of a chunk, by name (the kernel's bindings
/// of the same names): sizes, offsets, buffers, or bytes read back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Records<T> {
    /// Final states.
    pub states: T,
    /// max |q| per recorded period.
    pub max_abs: T,
    /// Poincaré points.
    pub poincare: T,
    /// Status words.
    pub status: T,
    /// Lyapunov growth factors.
    pub growth: T,
    /// Lyapunov shadow states.
    pub shadow: T,
}

impl<T> Records<T> {
    /// Each value through `f`.
    pub fn map<U>(self, mut f: impl FnMut(T) -> U) -> Records<U> {
        Records {
            states: f(self.states),
            max_abs: f(self.max_abs),
            poincare: f(self.poincare),
            status: f(self.status),
            growth: f(self.growth),
            shadow: f(self.shadow),
        }
    }

    /// The values in readback order.
    pub fn each(&self) -> [&T; 6] {
        [
            &self.states,
            &self.max_abs,
            &self.poincare,
            &self.status,
            &self.growth,
            &self.shadow,
        ]
    }

    /// Pairs each value with `other`'s of the same name.
    pub fn zip<U>(self, other: Records<U>) -> Records<(T, U)> {
        Records {
            states: (self.states, other.states),
            max_abs: (self.max_abs, other.max_abs),
            poincare: (self.poincare, other.poincare),
            status: (self.status, other.status),
            growth: (self.growth, other.growth),
            shadow: (self.shadow, other.shadow),
        }
    }
}

/// Per-period record slots per member (0 where a record is not kept).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Slots {
    /// Poincaré points.
    pub points: usize,
    /// max |q| periods.
    pub maxes: usize,
    /// Growth factors.
    pub growth: usize,
}

/// How a stage's members split into chunks that fit the buffer limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Plan {
    /// Members of the stage.
    pub members: usize,
    /// Members per chunk (the last may have fewer).
    pub chunk: usize,
    /// Record slots per member.
    pub slots: Slots,
    /// Bytes per float.
    pub float_bytes: u64,
}

/// Offsets in the readback buffer are multiples of this (bytes).
pub const READBACK_ALIGN: u64 = 256;

/// Mesa's llvmpipe stops any shader loop after 65535 iterations without an
/// error; no dispatch asks for more steps than this.
pub const MAX_STEPS_PER_DISPATCH: u32 = 60_000;

/// Steps of a chunk's first dispatch, before its speed is known.
pub const FIRST_DISPATCH_STEPS: u32 = 64;

fn align_up(v: u64, a: u64) -> u64 {
    v.div_ceil(a) * a
}

/// Plans `members` members with `slots` record slots each in buffers of at
/// most `buffer_limit` bytes; refused if one member alone exceeds it.
pub fn plan(
    members: usize,
    slots: Slots,
    float_bytes: u64,
    buffer_limit: u64,
) -> Result<Plan, BackendError> {
    let fb = float_bytes;
    let per_member = [
        Member::LEN as u64 * fb,
        STATE_LEN as u64 * fb,
        (slots.points * STATE_LEN) as u64 * fb,
        (slots.maxes * DOF) as u64 * fb,
        slots.growth as u64 * fb,
    ]
    .into_iter()
    .max()
    .expect("five sizes");
    let chunk = (buffer_limit / per_member) as usize;
    if chunk == 0 {
        return Err(BackendError::Unsupported(format!(
            "one member needs a {per_member}-byte buffer ({} Poincaré points), more than the device's limit of {buffer_limit} bytes; record fewer points",
            slots.points
        )));
    }
    Ok(Plan {
        members,
        chunk: chunk.min(members.max(1)),
        slots,
        float_bytes,
    })
}

impl Plan {
    /// The member range of each chunk.
    pub fn chunks(&self) -> impl Iterator<Item = Range<usize>> + '_ {
        (0..self.members)
            .step_by(self.chunk)
            .map(|begin| begin..(begin + self.chunk).min(self.members))
    }

    /// Bytes of each record buffer of a chunk of `count` members.
    pub fn record_bytes(&self, count: usize) -> Records<u64> {
        let (c, fb, s) = (count as u64, self.float_bytes, self.slots);
        Records {
            states: c * STATE_LEN as u64 * fb,
            max_abs: c * (s.maxes * DOF) as u64 * fb,
            poincare: c * (s.points * STATE_LEN) as u64 * fb,
            status: c * soa::STATUS_WORDS as u64 * 4,
            growth: c * s.growth as u64 * fb,
            shadow: if s.growth > 0 {
                c * STATE_LEN as u64 * fb
            } else {
                0
            },
        }
    }

    /// Bytes of a chunk's member records.
    pub fn member_bytes(&self, count: usize) -> u64 {
        count as u64 * Member::LEN as u64 * self.float_bytes
    }
}

/// Where each record of `sizes` goes in the readback buffer (aligned
/// offsets, in readback order), and the buffer's size.
pub fn readback_layout(sizes: &Records<u64>) -> (Records<u64>, u64) {
    let mut end = 0;
    let mut next = |size: u64| {
        let at = end;
        end = align_up(end + size, READBACK_ALIGN);
        at
    };
    let offsets = Records {
        states: next(sizes.states),
        max_abs: next(sizes.max_abs),
        poincare: next(sizes.poincare),
        status: next(sizes.status),
        growth: next(sizes.growth),
        shadow: next(sizes.shadow),
    };
    (offsets, end)
}

/// Workgroups (x, y) covering `count` members, at most `max_per_dim` along a
/// dimension.
pub fn dispatch_size(count: usize, max_per_dim: u32) -> (u32, u32) {
    let groups = (count as u32).div_ceil(WORKGROUP_SIZE);
    let max = max_per_dim.max(1);
    if groups <= max {
        (groups.max(1), 1)
    } else {
        (max, groups.div_ceil(max))
    }
}

/// Steps of the next dispatch after one of `steps` steps took `per_step_s`
/// seconds a step: as many as fill `target_s`, at most four times more, at
/// most [`MAX_STEPS_PER_DISPATCH`], at least 1.
pub fn next_steps(steps: u32, per_step_s: f64, target_s: f64) -> u32 {
    let ideal = target_s / per_step_s.max(1e-12);
    (ideal as u32).clamp(1, steps.saturating_mul(4).min(MAX_STEPS_PER_DISPATCH))
}

/// A chunk's status words before its first dispatch: every member ok, not
/// failed, no steps done, `totals[i]` steps to go. Refused beyond u32 steps.
pub fn status_words(totals: &[u64]) -> Result<Vec<u32>, BackendError> {
    let c = totals.len();
    let mut words = vec![0u32; soa::STATUS_WORDS * c];
    for (i, &total) in totals.iter().enumerate() {
        let total = u32::try_from(total).map_err(|_| {
            BackendError::Unsupported(format!(
                "a member needs more than {} steps in one stage; split the run into stages",
                u32::MAX
            ))
        })?;
        let word = |w| soa::STATUS.index(0, w, i, c);
        words[word(soa::WORD_STATUS)] = Status::OK;
        words[word(soa::WORD_FAILED_AT)] = u32::MAX;
        words[word(soa::WORD_DONE)] = 0;
        words[word(soa::WORD_TOTAL)] = total;
    }
    Ok(words)
}

/// The first exponent the f64 kernels cannot raise to: exponents must be
/// multiples of 1/4 up to 16 (powers are taken by square roots and
/// products, as there is no f64 pow on the GPU). Its member, key and value.
pub fn unsupported_exponent(params: &[Params]) -> Option<(usize, &'static str, f64)> {
    params.iter().enumerate().find_map(|(i, p)| {
        [
            ("n_sf", p.n_sf),
            ("n_sr", p.n_sr),
            ("n_usf", p.n_usf),
            ("n_usr", p.n_usr),
        ]
        .into_iter()
        .find(|(_, n)| {
            let k = n * 4.0;
            k.fract() != 0.0 || !(1.0..=64.0).contains(&k)
        })
        .map(|(key, n)| (i, key, n))
    })
}

/// What the f64 kernel can do (see [`unsupported_exponent`]).
pub fn check_supported(params: &[Params], precision: Precision) -> Result<(), BackendError> {
    if precision != Precision::F64 {
        return Ok(());
    }
    match unsupported_exponent(params) {
        Some((i, key, n)) => Err(BackendError::Refused {
            why: format!("member {i}: {key} = {n}: the f64 GPU kernel supports exponents that are multiples of 0.25 up to 16 (no f64 pow on the GPU)"),
            remedy: crate::ensemble::Remedy::F32OrCpu,
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slots(points: usize) -> Slots {
        Slots {
            points,
            maxes: 4,
            growth: 0,
        }
    }

    #[test]
    fn chunks_fit_the_limit_and_cover_every_member_once() {
        let limit = 1 << 20;
        let p = plan(10_000, slots(16), 4, limit).unwrap();
        // 16 points of 14 floats of 4 bytes: the largest record per member.
        assert_eq!(p.chunk, (limit / (16 * 14 * 4)) as usize);
        let chunks: Vec<_> = p.chunks().collect();
        assert_eq!(chunks.first().unwrap().start, 0);
        assert_eq!(chunks.last().unwrap().end, 10_000);
        assert!(chunks.windows(2).all(|w| w[0].end == w[1].start));
        for c in &chunks {
            let bytes = p.record_bytes(c.len());
            assert!(bytes.each().iter().all(|&&b| b <= limit), "{bytes:?}");
        }
        assert_eq!(plan(3, slots(0), 8, limit).unwrap().chunks().count(), 1);
        assert_eq!(plan(0, slots(0), 8, limit).unwrap().chunks().count(), 0);
    }

    #[test]
    fn a_member_larger_than_the_limit_is_refused() {
        let e = plan(1, slots(100_000), 8, 1 << 20).unwrap_err();
        assert!(e.to_string().contains("record fewer points"), "{e}");
    }

    #[test]
    fn readback_records_are_aligned_and_apart() {
        let p = plan(
            1000,
            Slots {
                points: 3,
                maxes: 5,
                growth: 5,
            },
            4,
            1 << 30,
        )
        .unwrap();
        let sizes = p.record_bytes(1000);
        let (offsets, total) = readback_layout(&sizes);
        let spans: Vec<(u64, u64)> = offsets
            .each()
            .iter()
            .zip(sizes.each())
            .map(|(&&o, &s)| (o, o + s))
            .collect();
        assert!(spans.iter().all(|(o, _)| o % READBACK_ALIGN == 0));
        assert!(spans.windows(2).all(|w| w[0].1 <= w[1].0), "{spans:?}");
        assert!(spans.last().unwrap().1 <= total);
        assert_eq!(
            sizes.shadow, sizes.states,
            "a shadow state per member with growth"
        );
        assert_eq!(p.record_bytes(1000).status, 1000 * 16);
    }

    #[test]
    fn dispatches_cover_every_member() {
        assert_eq!(dispatch_size(1, 65535), (1, 1));
        assert_eq!(dispatch_size(0, 65535), (1, 1));
        let n = 10_000_000;
        let (x, y) = dispatch_size(n, 65535);
        assert!(u64::from(x) * u64::from(y) * u64::from(WORKGROUP_SIZE) >= n as u64);
        assert!(x <= 65535 && y > 1);
    }

    #[test]
    fn dispatch_steps_grow_at_most_fourfold_within_the_cap() {
        assert_eq!(next_steps(64, 1e-6, 0.05), 256);
        assert_eq!(next_steps(50_000, 1e-9, 0.05), MAX_STEPS_PER_DISPATCH);
        assert_eq!(next_steps(64, 1.0, 0.05), 1);
        assert_eq!(next_steps(1000, 1e-4, 0.05), 500);
    }

    #[test]
    fn status_words_start_every_member_ok() {
        let w = status_words(&[7, 9]).unwrap();
        let at = |word, i| w[soa::STATUS.index(0, word, i, 2)];
        assert_eq!(
            [at(soa::WORD_STATUS, 0), at(soa::WORD_STATUS, 1)],
            [Status::OK; 2]
        );
        assert_eq!(at(soa::WORD_FAILED_AT, 1), u32::MAX);
        assert_eq!(at(soa::WORD_DONE, 0), 0);
        assert_eq!([at(soa::WORD_TOTAL, 0), at(soa::WORD_TOTAL, 1)], [7, 9]);
        assert!(status_words(&[u64::from(u32::MAX) + 1]).is_err());
    }

    #[test]
    fn f64_refuses_exponents_it_cannot_raise() {
        let mut p = Params::default();
        assert!(check_supported(&[p], Precision::F64).is_ok());
        p.n_sf = 1.3;
        let e = check_supported(&[Params::default(), p], Precision::F64).unwrap_err();
        assert!(e.to_string().contains("member 1: n_sf = 1.3"), "{e}");
        assert!(check_supported(&[p], Precision::F32).is_ok());
    }
}
