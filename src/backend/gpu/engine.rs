//! The GPU ensemble engine: planning chunks within the device's buffer limits,
//! uploading members, dispatching period slices short enough for driver
//! watchdogs, and reading back only the records.

use super::bindings::BINDINGS;
use super::device::GpuContext;
use super::host::{self, Floats};
use super::layout::{float_bytes, soa, Job, Member, WORKGROUP_SIZE};
use super::pipeline::Kernel;
use crate::ensemble::lyapunov_separation;
use crate::ensemble::{
    Backend, BackendError, EnsembleResult, GpuError, Initial, Precision, Progress, Stage, Status,
};
use crate::integrate::lyapunov::{direction, log_growth, shadow_along};
use crate::model::{State, DOF, STATE_LEN};
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// How the GPU backend runs.
#[derive(Debug, Clone, Copy)]
pub struct GpuOptions {
    /// The shader's float type; f64 needs an adapter with SHADER_F64.
    pub precision: Precision,
    /// Cap on any one buffer (bytes), below the device's own limits; for tests.
    pub max_binding_bytes: Option<u64>,
    /// Target wall time of one dispatch (driver watchdogs fire at about 2 s;
    /// short dispatches also let progress be shown).
    pub dispatch_target: Duration,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions {
            precision: Precision::F32,
            max_binding_bytes: None,
            dispatch_target: Duration::from_millis(50),
        }
    }
}

/// Where the wall time of the last run went, for `fullcar bench` to report
/// beside its rates (so one run on a GPU machine says whether the kernel or
/// the host bounds it).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunPhases {
    /// Building member records and states, converting results (host CPU).
    pub host: Duration,
    /// Uploads reaching the device, waited for before the first dispatch.
    pub upload: Duration,
    /// Dispatches of the kernel, submitted and waited for.
    pub kernel: Duration,
    /// Copying records to the readback buffer and mapping it.
    pub readback: Duration,
}

/// Runs `f`, adding its wall time to `slot`.
fn timed<T>(slot: &mut Duration, f: impl FnOnce() -> T) -> T {
    let started = Instant::now();
    let out = f();
    *slot += started.elapsed();
    out
}

/// How a stage's members are split into chunks that fit the buffer limits,
/// and the per-period record slots per member (0 where not recorded).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Plan {
    members: usize,
    chunk: usize,
    points: usize,
    maxes: usize,
    growth: usize,
}

/// One chunk's records as read back: states, max_abs, poincare, status,
/// growth, shadow (the order of `Chunk::offsets`).
type ReadBack = [Vec<u8>; 6];

/// Device buffers of one chunk of members.
struct Chunk {
    begin: usize,
    count: usize,
    job: wgpu::Buffer,
    members: wgpu::Buffer,
    states: wgpu::Buffer,
    max_abs: wgpu::Buffer,
    poincare: wgpu::Buffer,
    status: wgpu::Buffer,
    shadow: wgpu::Buffer,
    growth: wgpu::Buffer,
    readback: wgpu::Buffer,
    /// Byte offsets and sizes in `readback` of the buffers of [`READ`].
    offsets: [u64; 6],
    sizes: [u64; 6],
    bind_group: wgpu::BindGroup,
}

/// The wgpu engine. Build once; run many stages.
pub struct GpuBackend {
    ctx: GpuContext,
    kernel: Kernel,
    options: GpuOptions,
    plan: Option<Plan>,
    chunks: Vec<Chunk>,
    previous: Option<Vec<State>>,
    phases: RunPhases,
}

const READBACK_ALIGN: u64 = 256;

/// Mesa's llvmpipe stops any shader loop after 65535 iterations without an
/// error; no dispatch asks for more steps than this.
pub const MAX_STEPS_PER_DISPATCH: u32 = 60_000;

fn align_up(v: u64, a: u64) -> u64 {
    v.div_ceil(a) * a
}

impl GpuBackend {
    /// Opens the best adapter and compiles the kernel.
    pub fn new(options: GpuOptions) -> Result<GpuBackend, BackendError> {
        let ctx = GpuContext::open(options.precision)?;
        let kernel = Kernel::new(&ctx, options.precision)?;
        Ok(GpuBackend {
            ctx,
            kernel,
            options,
            plan: None,
            chunks: Vec::new(),
            previous: None,
            phases: RunPhases::default(),
        })
    }

    /// The adapter the backend runs on.
    pub fn adapter(&self) -> &super::AdapterReport {
        &self.ctx.report
    }

    /// Where the last run's wall time went.
    pub fn last_phases(&self) -> RunPhases {
        self.phases
    }

    /// Waits until every upload written so far has reached the device.
    fn flush(&self) -> Result<(), BackendError> {
        self.ctx.queue.submit([]);
        self.ctx.wait()
    }

    fn fb(&self) -> u64 {
        float_bytes(self.options.precision)
    }

    /// Largest per-buffer size allowed.
    fn buffer_limit(&self) -> u64 {
        let l = &self.ctx.limits;
        let device = l.max_storage_buffer_binding_size.min(l.max_buffer_size);
        self.options
            .max_binding_bytes
            .map_or(device, |m| m.min(device))
    }

    fn plan(
        &self,
        members: usize,
        [points, maxes, growth]: [usize; 3],
    ) -> Result<Plan, BackendError> {
        let fb = self.fb();
        let per_member = [
            Member::LEN as u64 * fb,
            STATE_LEN as u64 * fb,
            (points * STATE_LEN) as u64 * fb,
            (maxes * DOF) as u64 * fb,
            growth as u64 * fb,
        ]
        .into_iter()
        .max()
        .unwrap();
        let chunk = (self.buffer_limit() / per_member) as usize;
        if chunk == 0 {
            return Err(BackendError::Unsupported(format!(
                "one member needs a {per_member}-byte buffer ({points} Poincaré points), more than the device's limit of {} bytes; record fewer points",
                self.buffer_limit()
            )));
        }
        Ok(Plan {
            members,
            chunk: chunk.min(members.max(1)),
            points,
            maxes,
            growth,
        })
    }

    fn allocate(&self, plan: Plan) -> Vec<Chunk> {
        (0..plan.members)
            .step_by(plan.chunk)
            .map(|begin| self.allocate_chunk(begin, plan.chunk.min(plan.members - begin), plan))
            .collect()
    }

    fn allocate_chunk(&self, begin: usize, count: usize, plan: Plan) -> Chunk {
        let points = plan.points;
        let device = &self.ctx.device;
        let fb = self.fb();
        let c = count as u64;
        let storage = |label: &str, size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(8),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let lyap = plan.growth > 0;
        let sizes = [
            c * STATE_LEN as u64 * fb,
            c * (plan.maxes * DOF) as u64 * fb,
            c * (points * STATE_LEN) as u64 * fb,
            c * soa::STATUS_WORDS as u64 * 4,
            c * plan.growth as u64 * fb,
            if lyap { c * STATE_LEN as u64 * fb } else { 0 },
        ];
        let mut offsets = [0u64; 6];
        let mut end = 0;
        for (o, s) in offsets.iter_mut().zip(sizes) {
            *o = end;
            end = align_up(end + s, READBACK_ALIGN);
        }
        let job = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("job"),
            size: std::mem::size_of::<Job>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let members = storage("members", c * Member::LEN as u64 * fb);
        let states = storage("states", sizes[0]);
        let max_abs = storage("max_abs", sizes[1]);
        let poincare = storage("poincare", sizes[2]);
        let status = storage("status", sizes[3]);
        let shadow = storage("shadow", sizes[5]);
        let growth = storage("growth", sizes[4]);
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: end.max(8),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let by_name = |name: &str| match name {
            "job" => &job,
            "members" => &members,
            "states" => &states,
            "max_abs" => &max_abs,
            "poincare" => &poincare,
            "status" => &status,
            "shadow" => &shadow,
            "growth" => &growth,
            other => unreachable!("binding `{other}` has no buffer"),
        };
        let entries: Vec<_> = BINDINGS
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: by_name(b.name).as_entire_binding(),
            })
            .collect();
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("ensemble"),
            layout: &self.kernel.layout,
            entries: &entries,
        });
        Chunk {
            begin,
            count,
            job,
            members,
            states,
            max_abs,
            poincare,
            status,
            shadow,
            growth,
            readback,
            offsets,
            sizes,
            bind_group,
        }
    }

    /// Uploads the stage's initial states and Lyapunov shadows, unless it
    /// continues the previous stage in the same layout from its own final
    /// separations (both are still on the device).
    fn upload_initial(
        &self,
        stage: &Stage,
        same_layout: bool,
        with_shadow: bool,
    ) -> Result<(), BackendError> {
        let n = stage.len();
        let states = match (&stage.initial, &self.previous) {
            (Initial::Given(states), _) => states,
            (Initial::Continue, Some(prev))
                if prev.len() == n && same_layout && stage.separation.is_none() =>
            {
                return Ok(())
            }
            (Initial::Continue, Some(prev)) if prev.len() == n => prev,
            (Initial::Continue, prev) => {
                return Err(BackendError::NoPrevious {
                    had: prev.as_ref().map_or(0, Vec::len),
                    want: n,
                })
            }
        };
        let separation = stage.separation.as_deref();
        for chunk in &self.chunks {
            self.upload_states(chunk, states, with_shadow.then_some(separation));
        }
        Ok(())
    }

    /// Uploads a chunk's states and, where `shadow` is given, shadows along
    /// its separations (or the default direction).
    fn upload_states(&self, chunk: &Chunk, states: &[State], shadow: Option<Option<&[State]>>) {
        let range = chunk.begin..chunk.begin + chunk.count;
        let mine = &states[range.clone()];
        let q = &self.ctx.queue;
        let precision = self.options.precision;
        q.write_buffer(&chunk.states, 0, &host::soa_states(mine, precision));
        if let Some(separation) = shadow {
            let d0 = lyapunov_separation(precision);
            let shadows: Vec<State> = mine
                .par_iter()
                .enumerate()
                .map(|(i, y)| shadow_along(y, separation.map(|s| &s[chunk.begin + i]), d0))
                .collect();
            q.write_buffer(&chunk.shadow, 0, &host::soa_states(&shadows, precision));
        }
    }

    /// Uploads members and resets statuses and cursors; returns each member's
    /// total steps through the stage, and whether all members have the
    /// default exponents.
    fn upload_members(
        &self,
        chunk: &Chunk,
        stage: &Stage,
    ) -> Result<(Vec<u64>, bool), BackendError> {
        let range = chunk.begin..chunk.begin + chunk.count;
        let lengths: Vec<u32> = range.clone().map(|m| stage.length(m)).collect();
        let packed = host::pack_members(
            &stage.params[range],
            &stage.schedule,
            &lengths,
            self.options.precision,
        )?;
        if packed.totals.iter().any(|&t| t > u32::MAX as u64) {
            return Err(BackendError::Unsupported(format!(
                "a member needs more than {} steps in one stage; split the run into stages",
                u32::MAX
            )));
        }
        let q = &self.ctx.queue;
        q.write_buffer(&chunk.members, 0, &packed.bytes);
        let c = chunk.count;
        let mut status = vec![0u32; soa::STATUS_WORDS * c];
        for (i, &total) in packed.totals.iter().enumerate() {
            let word = |w| soa::STATUS.index(0, w, i, c);
            status[word(soa::WORD_STATUS)] = Status::OK;
            status[word(soa::WORD_FAILED_AT)] = u32::MAX;
            status[word(soa::WORD_DONE)] = 0;
            status[word(soa::WORD_TOTAL)] = total as u32;
        }
        q.write_buffer(&chunk.status, 0, bytemuck::cast_slice(&status));
        Ok((packed.totals, packed.default_exponents))
    }

    fn dispatch_size(&self, count: usize) -> (u32, u32) {
        let groups = (count as u32).div_ceil(WORKGROUP_SIZE);
        let max = self.ctx.limits.max_compute_workgroups_per_dimension.max(1);
        if groups <= max {
            (groups.max(1), 1)
        } else {
            (max, groups.div_ceil(max))
        }
    }

    /// Integrates one chunk through the stage in dispatches of about the
    /// target duration, each advancing every member by up to `steps` steps.
    fn integrate_chunk(
        &self,
        chunk: &Chunk,
        stage: &Stage,
        totals: &[u64],
        default_exponents: bool,
        progress: &dyn Progress,
    ) -> Result<(), BackendError> {
        let pipeline = self.kernel.pipeline(&self.ctx, default_exponents)?;
        let longest = totals.iter().copied().max().unwrap_or(0);
        let (gx, gy) = self.dispatch_size(chunk.count);
        let mut done = 0u64;
        let mut steps = 64u32;
        while done < longest {
            let job = Job {
                count: chunk.count as u32,
                steps,
                transient: stage.schedule.transient,
                recorded: stage.schedule.recorded,
                record_max: stage.record.max_abs as u32,
                record_points: stage.record.poincare as u32,
                record_lyap: stage.record.lyapunov as u32,
                runaway: stage.schedule.runaway as f32,
                separation: lyapunov_separation(self.options.precision) as f32,
                _pad0: 0,
                _pad1: 0,
                _pad2: 0,
            };
            let started = Instant::now();
            self.ctx
                .queue
                .write_buffer(&chunk.job, 0, bytemuck::bytes_of(&job));
            let mut encoder = self.ctx.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &chunk.bind_group, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            self.ctx.queue.submit([encoder.finish()]);
            self.ctx.wait()?;
            let advanced: u64 = totals
                .iter()
                .map(|&t| t.saturating_sub(done).min(steps as u64))
                .sum();
            progress.advance(advanced);
            done += steps as u64;
            let per_step = started.elapsed().as_secs_f64() / steps as f64;
            let ideal = self.options.dispatch_target.as_secs_f64() / per_step.max(1e-12);
            steps = (ideal as u32).clamp(1, steps.saturating_mul(4).min(MAX_STEPS_PER_DISPATCH));
        }
        Ok(())
    }

    /// Copies a chunk's records to its readback buffer and reads them.
    fn read_chunk(&self, chunk: &Chunk) -> Result<ReadBack, BackendError> {
        let mut encoder = self.ctx.device.create_command_encoder(&Default::default());
        let sources = [
            &chunk.states,
            &chunk.max_abs,
            &chunk.poincare,
            &chunk.status,
            &chunk.growth,
            &chunk.shadow,
        ];
        for ((src, off), size) in sources.iter().zip(chunk.offsets).zip(chunk.sizes) {
            if size > 0 {
                encoder.copy_buffer_to_buffer(src, 0, &chunk.readback, off, size);
            }
        }
        self.ctx.queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        chunk.readback.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.ctx.wait()?;
        rx.recv()
            .map_err(|_| GpuError::Readback("the mapping callback was dropped".into()))?
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        let view = chunk
            .readback
            .get_mapped_range(..)
            .map_err(|e| GpuError::Readback(format!("cannot map results: {e}")))?;
        let part = |k: usize| {
            view[chunk.offsets[k] as usize..(chunk.offsets[k] + chunk.sizes[k]) as usize].to_vec()
        };
        let out = std::array::from_fn(part);
        drop(view);
        chunk.readback.unmap();
        Ok(out)
    }

    /// Checks what the f64 kernel can do: exponents must be multiples of 1/4.
    fn check_supported(&self, stage: &Stage) -> Result<(), BackendError> {
        if self.options.precision != Precision::F64 {
            return Ok(());
        }
        for (i, p) in stage.params.iter().enumerate() {
            for (key, n) in [
                ("n_sf", p.n_sf),
                ("n_sr", p.n_sr),
                ("n_usf", p.n_usf),
                ("n_usr", p.n_usr),
            ] {
                let k = n * 4.0;
                if k.fract() != 0.0 || !(1.0..=64.0).contains(&k) {
                    return Err(BackendError::Unsupported(format!(
                        "member {i}: {key} = {n}: the f64 GPU kernel supports exponents that are multiples of 0.25 up to 16 (no f64 pow on the GPU); use --precision f32 or --backend cpu"
                    )));
                }
            }
        }
        Ok(())
    }
}

impl Backend for GpuBackend {
    fn describe(&self) -> String {
        format!(
            "gpu {} ({}, {})",
            self.options.precision.name(),
            self.ctx.report.name,
            self.ctx.report.backend
        )
    }

    fn precision(&self) -> Precision {
        self.options.precision
    }

    fn run(
        &mut self,
        stage: &Stage,
        progress: &dyn Progress,
    ) -> Result<EnsembleResult, BackendError> {
        stage.check()?;
        self.check_supported(stage)?;
        let n = stage.len();
        let periods = stage.schedule.recorded as usize;
        let r = stage.record;
        let slots = [r.poincare, r.max_abs, r.lyapunov].map(|on| if on { periods } else { 0 });
        let plan = self.plan(n, slots)?;
        let same_layout = self.plan == Some(plan);
        if !same_layout {
            self.chunks = self.allocate(plan);
            self.plan = Some(plan);
        }
        let mut phases = RunPhases::default();
        timed(&mut phases.host, || {
            self.upload_initial(stage, same_layout, r.lyapunov)
        })?;
        let mut result = EnsembleResult {
            periods,
            ..EnsembleResult::default()
        };
        for chunk in &self.chunks {
            let p = &mut phases;
            let (totals, default_exponents) =
                timed(&mut p.host, || self.upload_members(chunk, stage))?;
            timed(&mut p.upload, || self.flush())?;
            timed(&mut p.kernel, || {
                self.integrate_chunk(chunk, stage, &totals, default_exponents, progress)
            })?;
            let read = timed(&mut p.readback, || self.read_chunk(chunk))?;
            timed(&mut p.host, || {
                self.collect(chunk, stage, &mut result, &read)
            });
        }
        timed(&mut phases.host, || {
            self.previous = Some(result.final_state.clone())
        });
        self.phases = phases;
        Ok(result)
    }
}

impl GpuBackend {
    /// Converts one chunk's structure-of-arrays records into the result, in
    /// parallel over members.
    fn collect(&self, chunk: &Chunk, stage: &Stage, out: &mut EnsembleResult, read: &ReadBack) {
        let c = chunk.count;
        let precision = self.options.precision;
        let [states, max_abs, poincare, status, growth, shadow] = read;
        let [states, max_abs, poincare, growth, shadow] =
            [states, max_abs, poincare, growth, shadow].map(|b| Floats::new(b, precision));
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(status);
        let word = |w, i| words[soa::STATUS.index(0, w, i, c)];
        let transient = stage.schedule.transient;
        out.status
            .extend((0..c).map(|i| Status::from_code(word(soa::WORD_STATUS, i))));
        out.failed_at
            .extend((0..c).map(|i| word(soa::WORD_FAILED_AT, i)));
        out.recorded.extend((0..c).map(|i| {
            let length = stage.length(chunk.begin + i);
            match word(soa::WORD_FAILED_AT, i) {
                u32::MAX => length,
                failed => failed.saturating_sub(transient).min(length),
            }
        }));
        let members = (0..c).into_par_iter().with_min_len(4096);
        let first = out.final_state.len();
        out.final_state
            .par_extend(members.clone().map(|i| states.member(0, i, c)));
        if stage.record.lyapunov {
            let finals = &out.final_state[first..];
            out.final_separation.par_extend(
                members
                    .clone()
                    .map(|i| direction(&finals[i], &shadow.member(0, i, c))),
            );
        }
        let periods = out.periods;
        let r = stage.record;
        let (base, end) = (chunk.begin * periods, (chunk.begin + c) * periods);
        if r.max_abs {
            out.max_abs.resize(end, [0.0; DOF]);
            fill(&mut out.max_abs[base..], periods, |i, j| {
                max_abs.member(soa::period_max(j, 0, 0, c), i, c)
            });
        }
        if r.poincare {
            out.poincare.resize(end, [0.0; STATE_LEN]);
            fill(&mut out.poincare[base..], periods, |i, j| {
                poincare.member(soa::point(j, 0, 0, c), i, c)
            });
        }
        if r.lyapunov {
            out.growth.resize(end, 0.0);
            fill(&mut out.growth[base..], periods, |i, j| {
                log_growth(growth.get(soa::growth(j, i, c)))
            });
        }
    }
}

/// Writes `value(member, period)` into member-major records of `periods`
/// slots per member, in parallel over members.
fn fill<T: Send>(out: &mut [T], periods: usize, value: impl Fn(usize, usize) -> T + Sync) {
    if periods == 0 {
        return;
    }
    out.par_chunks_mut(periods)
        .enumerate()
        .with_min_len(1024)
        .for_each(|(i, member)| {
            for (j, slot) in member.iter_mut().enumerate() {
                *slot = value(i, j);
            }
        });
}
