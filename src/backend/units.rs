//! The vector units the CPU engine is compiled for, chosen at run time, and
//! for each the batch loop and the right-hand side compiled with its
//! instructions. The right-hand side stays out of line: inlined four times
//! per step (eight with a Lyapunov shadow) into the batch loop, it made a
//! function too large for the compiler to vectorise well.

use super::batch::{batch_loop, Batch, BatchResult};
use super::lanes::{Accelerations, LaneState, Road, Unit, VehicleLanes};
use super::ride::ride_loop;
use crate::ensemble::{Progress, RideMember, RideRecord, RideSchedule};

/// The vector instructions the batch loop is compiled for. Every unit
/// rounds alike (one FMA per `mul_add`; the portable build calls the C
/// library's correctly rounded `fma`, which is slow), so the choice changes
/// speed only, never a result.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VectorUnit {
    /// AVX-512F with FMA (x86-64).
    Avx512,
    /// AVX2 with FMA (x86-64).
    Avx2,
    /// Plain Rust, vectorised as the compiler can.
    Portable,
}

impl VectorUnit {
    /// The widest unit this processor has.
    pub fn detect() -> VectorUnit {
        [VectorUnit::Avx512, VectorUnit::Avx2]
            .into_iter()
            .find(|u| u.available())
            .unwrap_or(VectorUnit::Portable)
    }

    /// The unit named `avx512`, `avx2` or `portable`.
    pub fn parse(name: &str) -> Option<VectorUnit> {
        match name {
            "avx512" => Some(VectorUnit::Avx512),
            "avx2" => Some(VectorUnit::Avx2),
            "portable" => Some(VectorUnit::Portable),
            _ => None,
        }
    }

    /// Whether this processor has the unit.
    pub fn available(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            let fma = std::is_x86_feature_detected!("fma");
            match self {
                VectorUnit::Avx512 => fma && std::is_x86_feature_detected!("avx512f"),
                VectorUnit::Avx2 => fma && std::is_x86_feature_detected!("avx2"),
                VectorUnit::Portable => true,
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self == VectorUnit::Portable
        }
    }

    /// Its name, as [`parse`](Self::parse) reads it.
    pub fn name(self) -> &'static str {
        match self {
            VectorUnit::Avx512 => "AVX-512",
            VectorUnit::Avx2 => "AVX2",
            VectorUnit::Portable => "portable",
        }
    }
}

/// A unit needing processor features: a private marker type (so its
/// `derivative` is reached only through its batch function), the
/// right-hand side and the batch loop compiled with `$features`.
macro_rules! x86_unit {
    ($unit:ident, $features:literal, $batch:ident, $ride:ident, $kernel:ident) => {
        #[cfg(target_arch = "x86_64")]
        struct $unit;

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        #[inline(never)]
        fn $kernel<const L: usize, const D: bool>(
            v: &VehicleLanes<L>,
            road: &Road<L>,
            y: &LaneState<L>,
        ) -> Accelerations<L> {
            v.derivative::<D>(road, y)
        }

        #[cfg(target_arch = "x86_64")]
        impl Unit for $unit {
            #[inline(always)]
            fn derivative<const L: usize, const D: bool>(
                v: &VehicleLanes<L>,
                road: &Road<L>,
                y: &LaneState<L>,
            ) -> Accelerations<L> {
                // SAFETY: reached only from the batch function below, which
                // runs only where the processor has these features.
                unsafe { $kernel::<L, D>(v, road, y) }
            }
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        fn $batch<const L: usize>(batch: Batch) -> BatchResult {
            batch_loop::<L, $unit>(batch)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        fn $ride<const L: usize>(
            members: &[RideMember],
            schedule: &RideSchedule,
            progress: &dyn Progress,
        ) -> Vec<RideRecord> {
            ride_loop::<L, $unit>(members, schedule, progress)
        }
    };
}

x86_unit!(
    Avx512,
    "avx512f,fma",
    batch_avx512,
    ride_avx512,
    derivative_avx512
);
x86_unit!(Avx2, "avx2,fma", batch_avx2, ride_avx2, derivative_avx2);

/// Whatever the compiler's baseline target has.
struct Portable;

impl Unit for Portable {
    #[inline(never)]
    fn derivative<const L: usize, const D: bool>(
        v: &VehicleLanes<L>,
        road: &Road<L>,
        y: &LaneState<L>,
    ) -> Accelerations<L> {
        v.derivative::<D>(road, y)
    }
}

/// Integrates up to `LANES` members together, compiled for `unit`.
pub(super) fn integrate_batch<const L: usize>(batch: Batch, unit: VectorUnit) -> BatchResult {
    #[cfg(target_arch = "x86_64")]
    match unit {
        // SAFETY: a `CpuBackend` holds only a unit this processor has
        // (`VectorUnit::available`, checked in `with_unit`).
        VectorUnit::Avx512 => return unsafe { batch_avx512::<L>(batch) },
        // SAFETY: as above.
        VectorUnit::Avx2 => return unsafe { batch_avx2::<L>(batch) },
        VectorUnit::Portable => {}
    }
    batch_loop::<L, Portable>(batch)
}

/// Drives up to `L` ride members together, compiled for `unit`.
pub(super) fn ride_batch<const L: usize>(
    members: &[RideMember],
    schedule: &RideSchedule,
    progress: &dyn Progress,
    unit: VectorUnit,
) -> Vec<RideRecord> {
    #[cfg(target_arch = "x86_64")]
    match unit {
        // SAFETY: a `CpuBackend` holds only a unit this processor has.
        VectorUnit::Avx512 => return unsafe { ride_avx512::<L>(members, schedule, progress) },
        // SAFETY: as above.
        VectorUnit::Avx2 => return unsafe { ride_avx2::<L>(members, schedule, progress) },
        VectorUnit::Portable => {}
    }
    ride_loop::<L, Portable>(members, schedule, progress)
}
