//! `fullcar bench`: the same ensemble on each engine, timed side by side, with
//! throughput, speed-up over one CPU thread and the share of the machine's
//! estimated f64 peak.

use crate::ensemble::{
    member_steps, Backend, BackendError, Initial, NoProgress, Record, Schedule, Stage,
};
use crate::model::Params;
use std::time::Instant;

/// Arithmetic operations of one RK4 step of one member (add, mul, div, sqrt
/// each one), counted from `model/rhs.rs` and `integrate/rk4.rs`: per
/// right-hand side 48 (deflections) + 28 (suspension forces) + 37 (road) +
/// 40 (tire forces) + 31 (equations of motion) = 184; four evaluations plus 156
/// for the stage and final combinations. Each evaluation also takes three
/// sine–cosine pairs (roll, pitch, road phase), not counted here.
pub const FLOPS_PER_RK4_STEP: f64 = 4.0 * 184.0 + 156.0;

/// One timed run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchRow {
    pub backend: String,
    pub precision: String,
    pub device: String,
    pub members: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub member_steps_per_s: f64,
    pub speedup_vs_cpu1: f64,
    pub peak_fraction: Option<f64>,
}

/// The benchmark ensemble: frequencies 2–6 Hz and D_N 0.5–1.5 spread over the
/// members, from rest, max |q| recorded (the records of a sweep stage).
pub fn bench_stage(members: usize, periods: u32) -> Stage {
    let params = (0..members)
        .map(|m| {
            let u = m as f64 / members.max(2) as f64;
            Params {
                frequency: 2.0 + 4.0 * u,
                d_n: 0.5 + ((m * 7919) % members.max(1)) as f64 / members.max(1) as f64,
                ..Params::default()
            }
        })
        .collect();
    Stage {
        params,
        initial: Initial::Given(vec![[0.0; 14]; members]),
        schedule: Schedule {
            transient: 0,
            recorded: periods,
            ..Schedule::default()
        },
        record: Record {
            max_abs: true,
            ..Default::default()
        },
    }
}

/// Estimated f64 peak of this machine in FLOP/s: cores × clock × SIMD lanes ×
/// 2 (FMA) × 2 FMA units, from /proc/cpuinfo where available.
pub fn cpu_peak_flops() -> Option<(f64, String)> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    let mhz: f64 = info
        .lines()
        .find(|l| l.starts_with("cpu MHz"))?
        .split(':')
        .nth(1)?
        .trim()
        .parse()
        .ok()?;
    let flags = info.lines().find(|l| l.starts_with("flags"))?;
    let has = |f: &str| flags.split_whitespace().any(|x| x == f);
    let lanes = if has("avx512f") {
        8.0
    } else if has("avx2") {
        4.0
    } else {
        2.0
    };
    let fma = if has("fma") { 2.0 } else { 1.0 };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let peak = cores * mhz * 1e6 * lanes * fma * 2.0;
    let how = format!("{cores} cores x {mhz} MHz x {lanes} f64 lanes x {fma} (FMA) x 2 units");
    Some((peak, how))
}

/// Runs one stage on `backend` once after a warm-up on a small copy, timed.
pub fn time_backend(
    backend: &mut dyn Backend,
    members: usize,
    periods: u32,
) -> Result<(u64, f64), BackendError> {
    backend.run(&bench_stage(members.min(256), 1), &NoProgress)?;
    let stage = bench_stage(members, periods);
    let started = Instant::now();
    backend.run(&stage, &NoProgress)?;
    Ok((member_steps(&stage), started.elapsed().as_secs_f64()))
}
