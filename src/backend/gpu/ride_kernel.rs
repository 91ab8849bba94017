//! The ride kernel's device side: its entry points, its compilation, and
//! one chunk's buffers, named as its bindings, uploaded, dispatched and
//! read back.

use super::bindings::RIDE_BINDINGS;
use super::buffers::read_mapped;
use super::device::GpuContext;
use super::host::{put, soa_states};
use super::layout::Member;
use super::pipeline::{EntryPoint, Kernel};
use super::planning;
use super::ride_layout::{self as rl, meter, words, Ride, RideJob};
use crate::ensemble::{BackendError, Precision};
use crate::model::STATE_LEN;

/// The ride kernel's entry points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum RideEntry {
    /// `ride`: members driven by up to `job.steps` steps.
    Ride = 0,
    /// `probe_road`: the road at given times, for the test against the CPU's.
    ProbeRoad = 1,
}

impl EntryPoint for RideEntry {
    const COUNT: usize = 2;

    fn index(self) -> usize {
        self as usize
    }

    fn name(self) -> &'static str {
        match self {
            RideEntry::Ride => "ride",
            RideEntry::ProbeRoad => "probe_road",
        }
    }
}

/// The ride kernel (f64).
pub(super) type RideKernel = Kernel<RideEntry>;

/// Compiles the ride kernel.
pub(super) fn ride_kernel(ctx: &GpuContext) -> Result<RideKernel, BackendError> {
    Kernel::build(
        ctx,
        "ride",
        rl::ride_kernel_source(),
        &RIDE_BINDINGS,
        Precision::F64,
    )
}

/// A chunk's device buffers, named as the ride kernel's bindings.
pub(super) struct RideBuffers {
    pub(super) count: usize,
    job: wgpu::Buffer,
    /// The buffers only the kernel reads or writes, held while it may run.
    _held: [wgpu::Buffer; 5],
    meter: wgpu::Buffer,
    words: wgpu::Buffer,
    readback: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

fn f64_bytes(values: &[f64]) -> Vec<u8> {
    let mut out = vec![0u8; values.len() * 8];
    put(&mut out, values, Precision::F64);
    out
}

impl RideBuffers {
    /// Uploads `rides` and `vehicles` (the chunk's members), the profile
    /// samples and coefficients, and states, meters and words at rest.
    pub(super) fn upload(
        ctx: &GpuContext,
        kernel: &RideKernel,
        records: (&[Member], &[Ride]),
        profile: &[f64],
        coeffs: &[f64],
        initial: &[[f64; STATE_LEN]],
    ) -> RideBuffers {
        let (vehicles, rides) = records;
        let count = rides.len();
        let device = &ctx.device;
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let filled = |label: &str, bytes: &[u8], usage| {
            let b = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: (bytes.len() as u64).max(16),
                usage,
                mapped_at_creation: false,
            });
            ctx.queue.write_buffer(&b, 0, bytes);
            b
        };
        let members: Vec<f64> = vehicles.iter().flat_map(|m| m.values()).collect();
        let ride_values: Vec<f64> = rides.iter().flat_map(|r| r.values()).collect();
        // Every word starts at 0 but `done`, set for a ride of no steps.
        let mut word_soa = vec![0u32; words::LEN * count];
        for (i, r) in rides.iter().enumerate() {
            word_soa[rl::WORDS.index(0, words::DONE, i, count)] = u32::from(r.limits[1] == 0.0);
        }
        let job = filled(
            "ride job",
            bytemuck::bytes_of(&RideJob::default()),
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let members = filled("ride members", &f64_bytes(&members), storage);
        let rides_b = filled("rides", &f64_bytes(&ride_values), storage);
        let profile = filled("profile", &f64_bytes(profile), storage);
        let coeffs = filled("coefficients", &f64_bytes(coeffs), storage);
        let states = filled("ride states", &soa_states(initial, Precision::F64), storage);
        let meter = filled("meter", &f64_bytes(&vec![0.0; meter::LEN * count]), storage);
        let words_b = filled("words", bytemuck::cast_slice(&word_soa), storage);
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ride readback"),
            size: ((meter::LEN * 8 + words::LEN * 4) * count) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let named = |name: &str| match name {
            "job" => &job,
            "members" => &members,
            "rides" => &rides_b,
            "profile" => &profile,
            "coeffs" => &coeffs,
            "states" => &states,
            "meter" => &meter,
            "words" => &words_b,
            other => unreachable!("the ride kernel binds `{other}`, which no ride chunk has"),
        };
        let bind_group = kernel.bind(ctx, &RIDE_BINDINGS, named);
        RideBuffers {
            count,
            job,
            _held: [members, rides_b, profile, coeffs, states],
            meter,
            words: words_b,
            readback,
            bind_group,
        }
    }

    /// Reads back the words, and the meter where `with_meter`.
    pub(super) fn read(
        &self,
        ctx: &GpuContext,
        with_meter: bool,
    ) -> Result<(Vec<u32>, Vec<u8>), BackendError> {
        let word_bytes = (words::LEN * 4 * self.count) as u64;
        let meter_bytes = if with_meter {
            (meter::LEN * 8 * self.count) as u64
        } else {
            0
        };
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&self.words, 0, &self.readback, 0, word_bytes);
        if with_meter {
            encoder.copy_buffer_to_buffer(&self.meter, 0, &self.readback, word_bytes, meter_bytes);
        }
        ctx.queue.submit([encoder.finish()]);
        let bytes = read_mapped(ctx, &self.readback, word_bytes + meter_bytes)?;
        let w: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes[..word_bytes as usize]);
        let m = bytes[word_bytes as usize..].to_vec();
        Ok((w, m))
    }

    pub(super) fn dispatch(
        &self,
        ctx: &GpuContext,
        pipeline: &wgpu::ComputePipeline,
        steps: u32,
    ) -> Result<(), BackendError> {
        let job = RideJob {
            count: self.count as u32,
            steps,
            ..RideJob::default()
        };
        ctx.queue
            .write_buffer(&self.job, 0, bytemuck::bytes_of(&job));
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            let (gx, gy) = planning::dispatch_size(
                self.count,
                ctx.limits.max_compute_workgroups_per_dimension,
            );
            pass.dispatch_workgroups(gx, gy, 1);
        }
        ctx.queue.submit([encoder.finish()]);
        ctx.wait()
    }
}
