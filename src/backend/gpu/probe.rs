//! The WGSL right-hand side evaluated at given states (the kernel's
//! `probe_rhs` entry point), so tests hold the shader twin against the f64
//! CPU model at arbitrary states — both contact modes, any exponents — and
//! not only along the trajectories an ensemble happens to visit.

use super::buffers::Chunk;
use super::engine::GpuBackend;
use super::host::{self, Floats};
use super::layout::{soa, Job};
use super::pipeline::Entry;
use super::planning::{self, Slots};
use crate::ensemble::{BackendError, Schedule};
use crate::model::{Params, State, Vehicle, STATE_LEN};

impl GpuBackend {
    /// Member `i`'s state derivative at `states[i]` and time `times[i]` (s),
    /// as the kernel computes it, in its precision: the twin of
    /// [`Vehicle::derivative`]. The forcing phase (sin ωt, cos ωt) is formed
    /// on the host in f64, as the CPU forms it.
    pub fn probe_rhs(
        &mut self,
        params: &[Params],
        states: &[State],
        times: &[f64],
    ) -> Result<Vec<State>, BackendError> {
        let n = params.len();
        if states.len() != n || times.len() != n {
            return Err(BackendError::Shape(format!(
                "{n} members, {} states and {} times",
                states.len(),
                times.len()
            )));
        }
        for (i, p) in params.iter().enumerate() {
            p.validate()
                .map_err(|error| BackendError::Member { index: i, error })?;
        }
        let precision = self.options.precision;
        planning::check_supported(params, precision)?;
        let slots = Slots {
            points: 1,
            maxes: 0,
            growth: 1,
        };
        let plan = planning::plan(n, slots, self.fb(), self.buffer_limit())?;
        let max_per_dim = self.ctx.limits.max_compute_workgroups_per_dimension;
        let mut out = Vec::with_capacity(n);
        for r in plan.chunks() {
            let c = r.len();
            let chunk = Chunk::allocate(&self.ctx, &self.kernel, r.start, c, &plan);
            let packed = host::pack_members(
                &params[r.clone()],
                &Schedule::default(),
                &vec![1; c],
                precision,
            )?;
            let phases: Vec<State> = r
                .clone()
                .map(|m| {
                    let (sin, cos) = (Vehicle::new(&params[m]).omega * times[m]).sin_cos();
                    let mut y = [0.0; STATE_LEN];
                    (y[0], y[1]) = (sin, cos);
                    y
                })
                .collect();
            let q = &self.ctx.queue;
            q.write_buffer(&chunk.members, 0, &packed.bytes);
            let mine = host::soa_states(&states[r.clone()], precision);
            q.write_buffer(&chunk.records.states, 0, &mine);
            let phases = host::soa_states(&phases, precision);
            q.write_buffer(&chunk.records.shadow, 0, &phases);
            let pipeline =
                self.kernel
                    .pipeline(&self.ctx, Entry::ProbeRhs, packed.default_exponents)?;
            let job = Job {
                count: c as u32,
                ..Job::default()
            };
            self.dispatch(
                pipeline,
                &chunk,
                &job,
                planning::dispatch_size(c, max_per_dim),
            )?;
            let read = chunk.read(&self.ctx)?;
            let points = Floats::new(&read.poincare, precision);
            out.extend((0..c).map(|i| points.member(soa::point(0, 0, 0, c), i, c)));
        }
        Ok(out)
    }
}
