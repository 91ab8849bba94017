//! The GPU ensemble engine: the dispatch loop. Planning (chunks within the
//! buffer limits, readback layout, dispatch sizes) is in `planning`, the
//! named device buffers in `buffers`; here members are uploaded, dispatched
//! in slices short enough for driver watchdogs, and their records read back
//! and converted.

use super::buffers::Chunk;
use super::device::GpuContext;
use super::host::{self, Floats};
use super::layout::{float_bytes, soa, Job};
use super::pipeline::{Entry, Kernel};
use super::planning::{self, Plan, Records, Slots, FIRST_DISPATCH_STEPS};
use crate::ensemble::lyapunov_separation;
use crate::ensemble::{
    Backend, BackendError, EnsembleResult, Initial, Precision, Progress, RideRecord, RideStage,
    Stage, Status,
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

/// The wgpu engine. Build once; run many stages.
pub struct GpuBackend {
    pub(super) ctx: GpuContext,
    pub(super) kernel: Kernel<Entry>,
    pub(super) options: GpuOptions,
    plan: Option<Plan>,
    chunks: Vec<Chunk>,
    previous: Option<Vec<State>>,
    phases: RunPhases,
    /// The ride kernel, compiled when a ride stage first needs it.
    pub(super) ride: Option<super::ride_kernel::RideKernel>,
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
            ride: None,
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

    pub(super) fn fb(&self) -> u64 {
        float_bytes(self.options.precision)
    }

    /// Largest per-buffer size allowed.
    pub(super) fn buffer_limit(&self) -> u64 {
        let l = &self.ctx.limits;
        let device = l.max_storage_buffer_binding_size.min(l.max_buffer_size);
        self.options
            .max_binding_bytes
            .map_or(device, |m| m.min(device))
    }

    fn plan(&self, members: usize, slots: Slots) -> Result<Plan, BackendError> {
        planning::plan(members, slots, self.fb(), self.buffer_limit())
    }

    fn allocate(&self, plan: &Plan) -> Vec<Chunk> {
        plan.chunks()
            .map(|r| Chunk::allocate(&self.ctx, &self.kernel, r.start, r.len(), plan))
            .collect()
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
        let mine = &states[chunk.range()];
        let q = &self.ctx.queue;
        let precision = self.options.precision;
        q.write_buffer(&chunk.records.states, 0, &host::soa_states(mine, precision));
        if let Some(separation) = shadow {
            let d0 = lyapunov_separation(precision);
            let shadows: Vec<State> = mine
                .par_iter()
                .enumerate()
                .map(|(i, y)| shadow_along(y, separation.map(|s| &s[chunk.begin + i]), d0))
                .collect();
            q.write_buffer(
                &chunk.records.shadow,
                0,
                &host::soa_states(&shadows, precision),
            );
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
        let lengths: Vec<u32> = chunk.range().map(|m| stage.length(m)).collect();
        let packed = host::pack_members(
            &stage.params[chunk.range()],
            &stage.schedule,
            &lengths,
            self.options.precision,
        )?;
        let status = planning::status_words(&packed.totals)?;
        let q = &self.ctx.queue;
        q.write_buffer(&chunk.members, 0, &packed.bytes);
        q.write_buffer(&chunk.records.status, 0, bytemuck::cast_slice(&status));
        Ok((packed.totals, packed.default_exponents))
    }

    /// Writes `job` and runs one dispatch of `pipeline` over `chunk` on
    /// `groups` workgroups, waiting for it.
    pub(super) fn dispatch(
        &self,
        pipeline: &wgpu::ComputePipeline,
        chunk: &Chunk,
        job: &Job,
        (gx, gy): (u32, u32),
    ) -> Result<(), BackendError> {
        let q = &self.ctx.queue;
        q.write_buffer(&chunk.job, 0, bytemuck::bytes_of(job));
        let mut encoder = self.ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &chunk.bind_group, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        q.submit([encoder.finish()]);
        self.ctx.wait()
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
        let pipeline = self
            .kernel
            .pipeline(&self.ctx, Entry::Integrate, default_exponents)?;
        let longest = totals.iter().copied().max().unwrap_or(0);
        let max_per_dim = self.ctx.limits.max_compute_workgroups_per_dimension;
        let (gx, gy) = planning::dispatch_size(chunk.count, max_per_dim);
        let mut done = 0u64;
        let mut steps = FIRST_DISPATCH_STEPS;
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
            self.dispatch(pipeline, chunk, &job, (gx, gy))?;
            let advanced: u64 = totals
                .iter()
                .map(|&t| t.saturating_sub(done).min(steps as u64))
                .sum();
            progress.advance(advanced);
            done += steps as u64;
            let per_step = started.elapsed().as_secs_f64() / steps as f64;
            steps =
                planning::next_steps(steps, per_step, self.options.dispatch_target.as_secs_f64());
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

    /// Ride stages run on the ride kernel, in f64 (refused at f32).
    fn ride(
        &mut self,
        stage: &RideStage,
        progress: &dyn Progress,
    ) -> Result<Vec<RideRecord>, BackendError> {
        self.run_ride(stage, progress)
    }

    fn run(
        &mut self,
        stage: &Stage,
        progress: &dyn Progress,
    ) -> Result<EnsembleResult, BackendError> {
        stage.check()?;
        planning::check_supported(&stage.params, self.options.precision)?;
        let n = stage.len();
        let periods = stage.schedule.recorded as usize;
        let r = stage.record;
        let kept = |on: bool| if on { periods } else { 0 };
        let slots = Slots {
            points: kept(r.poincare),
            maxes: kept(r.max_abs),
            growth: kept(r.lyapunov),
        };
        let plan = self.plan(n, slots)?;
        let same_layout = self.plan == Some(plan);
        if !same_layout {
            self.chunks = self.allocate(&plan);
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
            let read = timed(&mut p.readback, || chunk.read(&self.ctx))?;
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
    fn collect(
        &self,
        chunk: &Chunk,
        stage: &Stage,
        out: &mut EnsembleResult,
        read: &Records<Vec<u8>>,
    ) {
        let c = chunk.count;
        let precision = self.options.precision;
        let states = Floats::new(&read.states, precision);
        let max_abs = Floats::new(&read.max_abs, precision);
        let poincare = Floats::new(&read.poincare, precision);
        let growth = Floats::new(&read.growth, precision);
        let shadow = Floats::new(&read.shadow, precision);
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&read.status);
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
