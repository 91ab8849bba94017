//! One trajectory of the vehicle: transient periods skipped, then a row every K
//! steps and at every period end, by RK4 on the period grid or the adaptive
//! reference on the same output times; or, on any other road
//! ([`RoadSimulation`]), a row every K steps of a fixed step over a time.

use crate::ensemble::{Schedule, Status};
use crate::integrate::dopri5::AdaptiveError;
use crate::integrate::{rk4_period, Dopri5, StepGrid, Tolerances};
use crate::model::{RoadInput, State, Vehicle};

/// Which integrator produces the trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Classical RK4 on the period grid (what the ensembles integrate).
    Rk4,
    /// The adaptive Dormand–Prince reference, at the same output times.
    Adaptive,
}

/// Everything `simulate` needs, already validated.
#[derive(Debug, Clone)]
pub struct SimulateRequest {
    /// The vehicle and its forcing.
    pub vehicle: Vehicle,
    /// The step grid (steps per period, and the step).
    pub grid: StepGrid,
    /// Periods run before the first row.
    pub transient: u32,
    /// Periods written.
    pub periods: u32,
    /// A row every this many steps (and at every period end).
    pub every: u32,
    /// The state at t = 0.
    pub initial: State,
    /// The integrator.
    pub method: Method,
}

/// Output rows: times and states; if the member failed (a non-finite
/// state, or a displacement beyond [`Schedule::DEFAULT_RUNAWAY`]), the last
/// row is the first failed state and `status` says how it failed.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// Times of the rows (s).
    pub t: Vec<f64>,
    /// The state of each row.
    pub states: Vec<State>,
    /// How the member ended.
    pub status: Status,
}

impl Default for Trajectory {
    fn default() -> Self {
        Trajectory {
            t: Vec::new(),
            states: Vec::new(),
            status: Status::Ok,
        }
    }
}

/// Why a simulation could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulateError {
    /// The adaptive integrator gave up.
    #[error("adaptive integrator: {0}")]
    Adaptive(#[from] AdaptiveError),
}

impl SimulateRequest {
    /// Whether step `k` (1..=n) of a recorded period is written.
    fn records(&self, period_in_record: u32, k: u32) -> bool {
        let n = self.grid.steps_per_period as u64;
        let g = period_in_record as u64 * n + k as u64;
        g.is_multiple_of(self.every as u64) || k == self.grid.steps_per_period
    }

    /// Absolute time of step `k` of period `p` (counted from t = 0).
    fn time(&self, p: u32, k: u32) -> f64 {
        p as f64 * self.grid.period + k as f64 * self.grid.dt
    }

    /// Runs the simulation.
    pub fn run(&self) -> Result<Trajectory, SimulateError> {
        match self.method {
            Method::Rk4 => self.run_rk4(),
            Method::Adaptive => self.run_adaptive(),
        }
    }

    fn run_rk4(&self) -> Result<Trajectory, SimulateError> {
        let mut y = self.initial;
        let mut out = Trajectory::default();
        for p in 0..self.transient {
            rk4_period(&self.vehicle, &self.grid, &mut y, |_, _| {});
            if out.check(self.time(p + 1, 0), &y) {
                return Ok(out);
            }
        }
        out.push(self.time(self.transient, 0), &y);
        for r in 0..self.periods {
            let p = self.transient + r;
            rk4_period(&self.vehicle, &self.grid, &mut y, |k, y| {
                if out.status == Status::Ok && self.records(r, k) {
                    out.push(self.time(p, k), y);
                    out.check(self.time(p, k), y);
                }
            });
            if out.status != Status::Ok || out.check(self.time(p + 1, 0), &y) {
                break;
            }
        }
        Ok(out)
    }

    fn run_adaptive(&self) -> Result<Trajectory, SimulateError> {
        let mut solver = Dopri5::new(Tolerances::REFERENCE);
        let mut y = self.initial;
        let mut t = 0.0;
        if self.transient > 0 {
            t = self.time(self.transient, 0);
            solver.integrate(&self.vehicle, 0.0, t, &mut y)?;
        }
        let mut out = Trajectory::default();
        out.push(t, &y);
        if out.check(t, &y) {
            return Ok(out);
        }
        for r in 0..self.periods {
            let p = self.transient + r;
            for k in 1..=self.grid.steps_per_period {
                if self.records(r, k) {
                    let next = self.time(p, k);
                    solver.integrate(&self.vehicle, t, next, &mut y)?;
                    t = next;
                    out.push(t, &y);
                    if out.check(t, &y) {
                        return Ok(out);
                    }
                }
            }
        }
        Ok(out)
    }
}

/// The vehicle driving a road other than the paper's sinusoid.
#[derive(Debug, Clone, Copy)]
pub struct OnRoad<'a> {
    /// The vehicle.
    pub vehicle: &'a Vehicle,
    /// Its road.
    pub road: &'a RoadInput,
}

impl crate::integrate::Ode<14> for OnRoad<'_> {
    fn rhs(&self, t: f64, y: &State, dy: &mut State) {
        let (r, rd) = self.road.wheels(t);
        self.vehicle.derivative_on(&r, &rd, y, dy);
    }
}

/// One trajectory on a road (`sine-speed`, `iso8608`, `bump`, `profile`):
/// steps of `dt` from t = 0, a row every `every` steps up to `duration`
/// (cut where a sampled road ends).
#[derive(Debug, Clone)]
pub struct RoadSimulation {
    /// The vehicle.
    pub vehicle: Vehicle,
    /// Its road.
    pub road: RoadInput,
    /// The step (s), and the adaptive method's output spacing.
    pub dt: f64,
    /// Seconds simulated.
    pub duration: f64,
    /// A row every this many steps.
    pub every: u32,
    /// The state at t = 0.
    pub initial: State,
    /// The integrator.
    pub method: Method,
}

impl RoadSimulation {
    /// The time the simulation ends at: `duration`, or where the road ends.
    pub fn end(&self) -> f64 {
        self.road
            .longest_time()
            .map_or(self.duration, |t| t.min(self.duration))
    }

    /// Steps simulated to [`RoadSimulation::end`]: whole steps of `dt`, the
    /// last one shortened to end there exactly.
    pub fn steps(&self) -> u64 {
        ((self.end() / self.dt) * (1.0 - 1e-12)).ceil().max(0.0) as u64
    }

    /// Runs the simulation.
    pub fn run(&self) -> Result<Trajectory, SimulateError> {
        let sys = OnRoad {
            vehicle: &self.vehicle,
            road: &self.road,
        };
        let mut solver = Dopri5::new(Tolerances::REFERENCE);
        let mut y = self.initial;
        let mut out = Trajectory::default();
        out.push(0.0, &y);
        if out.check(0.0, &y) {
            return Ok(out);
        }
        let (steps, end) = (self.steps(), self.end());
        let mut written = 0.0;
        for n in 1..=steps {
            let t0 = (n - 1) as f64 * self.dt;
            let t = if n == steps { end } else { n as f64 * self.dt };
            // A row every `every` steps, and one at the end.
            let row = n % self.every as u64 == 0 || n == steps;
            match self.method {
                Method::Rk4 => crate::integrate::rk4::rk4_step(&sys, t0, t - t0, &mut y),
                Method::Adaptive => {
                    if !row {
                        continue;
                    }
                    solver.integrate(&sys, written, t, &mut y)?;
                }
            }
            if row {
                out.push(t, &y);
                written = t;
            }
            if out.check(t, &y) {
                break;
            }
        }
        Ok(out)
    }
}

impl Trajectory {
    fn push(&mut self, t: f64, y: &State) {
        self.t.push(t);
        self.states.push(*y);
    }

    /// Marks the trajectory failed if `y` (at `t`) is; returns whether it
    /// failed. A state that fails unrecorded (in the transient, or between
    /// recorded steps) is pushed, so the output ends with it.
    fn check(&mut self, t: f64, y: &State) -> bool {
        if self.status != Status::Ok {
            return true;
        }
        let s = Status::of_state(y, Schedule::DEFAULT_RUNAWAY);
        if s != Status::Ok {
            if self.t.last() != Some(&t) {
                self.push(t, y);
            }
            self.status = s;
        }
        s != Status::Ok
    }

    /// Time of the last row (where a failed member failed).
    pub fn end(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0)
    }
}
