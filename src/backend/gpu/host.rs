//! The host's side of every transfer, done in parallel (rayon) and written
//! straight into the device's float type: member records, structure-of-arrays
//! states, and the records read back. At a million members these conversions
//! took longer than the integration itself when done one member at a time
//! through intermediate f64 vectors.

use super::layout::{float_bytes, soa, Member};
use crate::ensemble::{member_steps_of, BackendError, Precision, Schedule};
use crate::model::{Params, State, Vehicle, STATE_LEN};
use rayon::prelude::*;

/// Members per rayon task: enough work per task to hide its cost.
const PER_TASK: usize = 4096;

/// Writes `values` into `out` as floats of `precision`, in native byte
/// order (the device's, as wgpu's buffer writes assume).
pub(super) fn put(out: &mut [u8], values: &[f64], precision: Precision) {
    match precision {
        Precision::F32 => {
            for (o, v) in out.chunks_exact_mut(4).zip(values) {
                o.copy_from_slice(&(*v as f32).to_ne_bytes());
            }
        }
        Precision::F64 => {
            for (o, v) in out.chunks_exact_mut(8).zip(values) {
                o.copy_from_slice(&v.to_ne_bytes());
            }
        }
    }
}

fn width(precision: Precision) -> usize {
    float_bytes(precision) as usize
}

/// The member records of `params` as the kernel reads them, with each
/// member's total steps through `schedule` (recording `lengths[m]` periods)
/// and whether every member has the default exponents.
pub struct Packed {
    pub bytes: Vec<u8>,
    pub totals: Vec<u64>,
    pub default_exponents: bool,
}

pub fn pack_members(
    params: &[Params],
    schedule: &Schedule,
    lengths: &[u32],
    precision: Precision,
) -> Result<Packed, BackendError> {
    let per = Member::LEN * width(precision);
    let mut bytes = vec![0u8; params.len() * per];
    let mut totals = vec![0u64; params.len()];
    let default_exponents = bytes
        .par_chunks_mut(per)
        .zip(totals.par_iter_mut())
        .zip(params.par_iter().zip(lengths.par_iter()))
        .with_min_len(PER_TASK)
        .map(|((out, total), (p, &length))| {
            let grid = schedule.grid(p.frequency)?;
            let vehicle = Vehicle::new(p);
            let member = Member::pack(&vehicle, grid.dt, grid.steps_per_period);
            put(out, &member.values(), precision);
            *total = member_steps_of(p, schedule, length);
            Ok::<bool, BackendError>(vehicle.default_exponents())
        })
        .try_reduce(|| true, |a, b| Ok(a && b))?;
    Ok(Packed {
        bytes,
        totals,
        default_exponents,
    })
}

/// `states` laid out structure-of-arrays (entry `s` of member `i` at
/// `s * count + i`) as floats of `precision`.
pub fn soa_states(states: &[State], precision: Precision) -> Vec<u8> {
    let count = states.len();
    let w = width(precision);
    let mut bytes = vec![0u8; count * STATE_LEN * w];
    if count == 0 {
        return bytes;
    }
    bytes
        .par_chunks_mut(PER_TASK * w)
        .enumerate()
        .for_each(|(task, out)| {
            let first = task * PER_TASK;
            let values: Vec<f64> = (first..first + out.len() / w)
                .map(|k| states[k % count][k / count])
                .collect();
            put(out, &values, precision);
        });
    bytes
}

/// Floats of `precision` read back from the device, read as f64.
#[derive(Clone, Copy)]
pub struct Floats<'a> {
    bytes: &'a [u8],
    precision: Precision,
}

impl<'a> Floats<'a> {
    pub fn new(bytes: &'a [u8], precision: Precision) -> Floats<'a> {
        Floats { bytes, precision }
    }

    /// Float `k`.
    pub fn get(&self, k: usize) -> f64 {
        match self.precision {
            Precision::F32 => {
                let b = &self.bytes[4 * k..4 * k + 4];
                f64::from(f32::from_ne_bytes(b.try_into().expect("4 bytes")))
            }
            Precision::F64 => {
                let b = &self.bytes[8 * k..8 * k + 8];
                f64::from_ne_bytes(b.try_into().expect("8 bytes"))
            }
        }
    }

    /// Member `i`'s `N` entries of a structure-of-arrays record of `count`
    /// members whose entry `s` starts at `base + s * count`.
    pub fn member<const N: usize>(&self, base: usize, i: usize, count: usize) -> [f64; N] {
        std::array::from_fn(|s| self.get(base + soa::state(s, i, count)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn states_go_out_and_come_back_in_either_precision() {
        let states: Vec<State> = (0..5000)
            .map(|i| std::array::from_fn(|s| i as f64 + 0.25 * s as f64))
            .collect();
        for precision in [Precision::F32, Precision::F64] {
            let bytes = soa_states(&states, precision);
            let floats = Floats::new(&bytes, precision);
            for (i, y) in states.iter().enumerate() {
                assert_eq!(floats.member::<STATE_LEN>(0, i, states.len()), *y);
            }
        }
    }

    #[test]
    fn members_are_packed_in_order_with_their_totals() {
        let params: Vec<Params> = (0..9000)
            .map(|i| Params {
                frequency: 1.0 + i as f64 * 1e-3,
                ..Params::default()
            })
            .collect();
        let schedule = Schedule::default();
        let lengths: Vec<u32> = (0..params.len() as u32).map(|i| i % 2).collect();
        let packed = pack_members(&params, &schedule, &lengths, Precision::F64).unwrap();
        assert!(packed.default_exponents);
        let floats = Floats::new(&packed.bytes, Precision::F64);
        for (i, p) in params.iter().enumerate().step_by(997) {
            let grid = schedule.grid(p.frequency).unwrap();
            let expect = Member::pack(&Vehicle::new(p), grid.dt, grid.steps_per_period).values();
            let got: Vec<f64> = (0..Member::LEN)
                .map(|k| floats.get(i * Member::LEN + k))
                .collect();
            assert_eq!(got, expect);
            assert_eq!(packed.totals[i], member_steps_of(p, &schedule, lengths[i]));
        }
        let mut other = params.clone();
        other[4321].n_usr = 1.5;
        assert!(
            !pack_members(&other, &schedule, &lengths, Precision::F32)
                .unwrap()
                .default_exponents
        );
    }
}
