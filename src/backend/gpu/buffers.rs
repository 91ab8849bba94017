//! A chunk's device buffers, named as the kernel's bindings are: allocated
//! from a [`Plan`], bound by name, and read back in one copy.

use super::bindings::BINDINGS;
use super::device::GpuContext;
use super::layout::Job;
use super::pipeline::{Entry, Kernel};
use super::planning::{readback_layout, Plan, Records};
use crate::ensemble::{BackendError, GpuError};

/// Device buffers of one chunk of members.
pub struct Chunk {
    /// Its first member in the stage.
    pub begin: usize,
    /// Its members.
    pub count: usize,
    /// The job uniform.
    pub job: wgpu::Buffer,
    /// Member records.
    pub members: wgpu::Buffer,
    /// The records the kernel writes.
    pub records: Records<wgpu::Buffer>,
    readback: wgpu::Buffer,
    offsets: Records<u64>,
    sizes: Records<u64>,
    /// The bind group of all the above.
    pub bind_group: wgpu::BindGroup,
}

impl Chunk {
    /// Allocates the buffers of members `begin..begin + count` under `plan`.
    pub fn allocate(
        ctx: &GpuContext,
        kernel: &Kernel<Entry>,
        begin: usize,
        count: usize,
        plan: &Plan,
    ) -> Chunk {
        let device = &ctx.device;
        let buffer = |label: &str, size: u64, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(8),
                usage,
                mapped_at_creation: false,
            })
        };
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let sizes = plan.record_bytes(count);
        let (offsets, readback_bytes) = readback_layout(&sizes);
        let names = Records {
            states: "states",
            max_abs: "max_abs",
            poincare: "poincare",
            status: "status",
            growth: "growth",
            shadow: "shadow",
        };
        let records = names
            .zip(sizes)
            .map(|(name, size)| buffer(name, size, storage));
        let job = buffer(
            "job",
            std::mem::size_of::<Job>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let members = buffer("members", plan.member_bytes(count), storage);
        let readback = buffer(
            "readback",
            readback_bytes,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let bind_group = kernel.bind(ctx, &BINDINGS, |name| match name {
            "job" => &job,
            "members" => &members,
            "states" => &records.states,
            "max_abs" => &records.max_abs,
            "poincare" => &records.poincare,
            "status" => &records.status,
            "growth" => &records.growth,
            "shadow" => &records.shadow,
            other => unreachable!("the kernel binds `{other}`, which no chunk has"),
        });
        Chunk {
            begin,
            count,
            job,
            members,
            records,
            readback,
            offsets,
            sizes,
            bind_group,
        }
    }

    /// The members of the stage this chunk holds.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.begin..self.begin + self.count
    }

    /// Copies the records to the readback buffer and reads them.
    pub fn read(&self, ctx: &GpuContext) -> Result<Records<Vec<u8>>, BackendError> {
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        let copies = self
            .records
            .each()
            .into_iter()
            .zip(self.offsets.each())
            .zip(self.sizes.each());
        for ((src, &at), &size) in copies {
            if size > 0 {
                encoder.copy_buffer_to_buffer(src, 0, &self.readback, at, size);
            }
        }
        ctx.queue.submit([encoder.finish()]);
        let bytes = read_mapped(ctx, &self.readback, self.readback.size())?;
        Ok(self
            .offsets
            .zip(self.sizes)
            .map(|(at, size)| bytes[at as usize..(at + size) as usize].to_vec()))
    }
}

/// The first `len` bytes of `readback` (a MAP_READ buffer whose copies have
/// been submitted), once the device is done with them.
pub(super) fn read_mapped(
    ctx: &GpuContext,
    readback: &wgpu::Buffer,
    len: u64,
) -> Result<Vec<u8>, BackendError> {
    let (tx, rx) = std::sync::mpsc::channel();
    readback.map_async(wgpu::MapMode::Read, 0..len, move |r| {
        let _ = tx.send(r);
    });
    ctx.wait()?;
    rx.recv()
        .map_err(|_| GpuError::Readback("the mapping callback was dropped".into()))?
        .map_err(|e| GpuError::Readback(e.to_string()))?;
    let view = readback
        .get_mapped_range(0..len)
        .map_err(|e| GpuError::Readback(format!("cannot map results: {e}")))?;
    let out = view.to_vec();
    drop(view);
    readback.unmap();
    Ok(out)
}
