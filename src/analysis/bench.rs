//! `fullcar bench`: the same ensemble on each engine, timed side by side, with
//! throughput, speed-up over one CPU thread and the share of the machine's
//! f64 peak (estimated and measured, the larger taken).

use crate::ensemble::{
    member_steps, Backend, BackendError, Initial, NoProgress, PerPeriod, Schedule, Stage,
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
    /// The engine (`cpu` or `gpu`).
    pub backend: String,
    /// Its arithmetic (`f64` or `f32`).
    pub precision: String,
    /// The device or vector unit and threads.
    pub device: String,
    /// Ensemble size.
    pub members: usize,
    /// Integration steps per member.
    pub steps: u64,
    /// Wall time of the timed run (s).
    pub wall_s: f64,
    /// Throughput: members × steps / wall time.
    pub member_steps_per_s: f64,
    /// Throughput over the one-thread CPU's at the same size.
    pub speedup_vs_cpu1: f64,
    /// Fraction of the device's estimated peak throughput, where it is known.
    pub peak_fraction: Option<f64>,
}

/// The benchmark ensemble: frequencies 2–6 Hz and D_N 0.5–1.5 spread over the
/// members, from rest, max |q| of the last period recorded (per-period
/// records of every period would make the readback, not the integration,
/// the measured quantity at a million members).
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
    Stage::new(
        params,
        Initial::Given(vec![[0.0; 14]; members]),
        Schedule {
            transient: periods.saturating_sub(1),
            recorded: periods.min(1),
            ..Schedule::default()
        },
        PerPeriod {
            max_abs: true,
            ..Default::default()
        },
    )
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

/// The f64 peak that `fullcar bench` takes shares of, with how it was found:
/// the larger of the estimate from /proc/cpuinfo and the fastest of the FMA
/// `readings` taken on `threads` threads (a disturbed reading only reads
/// low, a nominal clock can be well below the one the cores hold under
/// load, and the larger peak never flatters a share).
pub fn machine_peak(readings: &[f64], threads: usize) -> Option<(f64, String)> {
    let measured = readings.iter().copied().reduce(f64::max);
    let estimate = cpu_peak_flops();
    let said = |p: f64| format!("{:.1} GFLOP/s", p / 1e9);
    let fma = |m: f64| format!("{} measured (FMA chains on {threads} threads)", said(m));
    match (measured, estimate) {
        (Some(m), Some((e, how))) => {
            let both = format!("{}; estimate {} ({how})", fma(m), said(e));
            Some((m.max(e), both))
        }
        (Some(m), None) => Some((m, fma(m))),
        (None, Some((e, how))) => Some((e, format!("estimate {} ({how})", said(e)))),
        (None, None) => None,
    }
}

/// Times one stage on `backend` `repeat` times after a warm-up on a small
/// copy; returns its member-steps and the median wall time (one slow run on
/// a shared machine then moves no figure).
pub fn time_backend(
    backend: &mut dyn Backend,
    members: usize,
    periods: u32,
    repeat: usize,
) -> Result<(u64, f64), BackendError> {
    backend.run(&bench_stage(members.min(256), 1), &NoProgress)?;
    let stage = bench_stage(members, periods);
    let mut walls = Vec::with_capacity(repeat.max(1));
    for _ in 0..repeat.max(1) {
        let started = Instant::now();
        backend.run(&stage, &NoProgress)?;
        walls.push(started.elapsed().as_secs_f64());
    }
    Ok((member_steps(&stage), median(&mut walls)))
}

/// The middle value (the mean of the two middle ones for an even count).
pub fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Where the GPU rows overtake the all-threads CPU rows, from the sizes
/// measured for both.
#[derive(Debug, Clone, PartialEq)]
pub enum Crossover {
    /// The GPU was faster from `gpu_from` members on, slower at `cpu_until`.
    Between {
        /// The largest size at which the CPU was faster.
        cpu_until: usize,
        /// The smallest size from which the GPU was faster.
        gpu_from: usize,
    },
    /// The GPU was faster at every size measured.
    GpuEverywhere {
        /// The smallest size measured.
        smallest: usize,
    },
    /// The CPU was faster at every size measured.
    CpuEverywhere {
        /// The largest size measured.
        largest: usize,
    },
    /// The GPU was faster at some size and slower at a larger one.
    Mixed,
}

/// The crossover of the `cpu` and `gpu` rows, or `None` without sizes
/// measured on both.
pub fn crossover(rows: &[BenchRow]) -> Option<Crossover> {
    let rate = |backend: &str, m: usize| {
        rows.iter()
            .find(|r| r.backend == backend && r.members == m)
            .map(|r| r.member_steps_per_s)
    };
    let mut sizes: Vec<usize> = rows.iter().map(|r| r.members).collect();
    sizes.sort_unstable();
    sizes.dedup();
    let gpu_wins: Vec<(usize, bool)> = sizes
        .into_iter()
        .filter_map(|m| Some((m, rate("gpu", m)? > rate("cpu", m)?)))
        .collect();
    let (first, last) = (gpu_wins.first()?, gpu_wins.last()?);
    let flips = gpu_wins.windows(2).filter(|w| w[0].1 != w[1].1).count();
    Some(match (flips, first.1) {
        (0, true) => Crossover::GpuEverywhere { smallest: first.0 },
        (0, false) => Crossover::CpuEverywhere { largest: last.0 },
        (1, false) => {
            let at = gpu_wins.iter().position(|w| w.1).expect("one flip");
            Crossover::Between {
                cpu_until: gpu_wins[at - 1].0,
                gpu_from: gpu_wins[at].0,
            }
        }
        _ => Crossover::Mixed,
    })
}

/// The size from which `--backend auto` should run the GPU, by a measured
/// crossover, and what was measured, in words; `None` when the GPU and the
/// CPU traded places more than once (no one size separates them).
pub fn gpu_from(c: &Crossover) -> Option<(usize, String)> {
    match *c {
        Crossover::Between {
            cpu_until,
            gpu_from,
        } => Some((
            gpu_from,
            format!("the cpu was faster at {cpu_until} members, the gpu at {gpu_from}"),
        )),
        Crossover::GpuEverywhere { smallest } => Some((
            smallest,
            format!("the gpu was faster at every size measured, from {smallest} members"),
        )),
        // Nothing measured says the GPU wins; it is left only the sizes
        // beyond the largest one measured.
        Crossover::CpuEverywhere { largest } => Some((
            largest + 1,
            format!("the cpu was faster at every size measured, up to {largest} members"),
        )),
        Crossover::Mixed => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(backend: &str, members: usize, rate: f64) -> BenchRow {
        BenchRow {
            backend: backend.into(),
            precision: "f64".into(),
            device: String::new(),
            members,
            steps: 1,
            wall_s: 1.0,
            member_steps_per_s: rate,
            speedup_vs_cpu1: 1.0,
            peak_fraction: None,
        }
    }

    #[test]
    fn auto_gets_the_smallest_size_the_gpu_won_at() {
        let between = Crossover::Between {
            cpu_until: 16000,
            gpu_from: 65536,
        };
        assert_eq!(gpu_from(&between).unwrap().0, 65536);
        let gpu = Crossover::GpuEverywhere { smallest: 1000 };
        assert_eq!(gpu_from(&gpu).unwrap().0, 1000);
        let cpu = Crossover::CpuEverywhere { largest: 16000 };
        let (from, said) = gpu_from(&cpu).unwrap();
        assert_eq!(from, 16001);
        assert!(said.contains("up to 16000"), "{said}");
        assert_eq!(gpu_from(&Crossover::Mixed), None);
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&mut [7.0]), 7.0);
    }

    #[test]
    fn crossover_is_read_from_the_sizes_measured_on_both() {
        let mut rows = vec![row("cpu1", 1000, 5.0)];
        for (m, cpu, gpu) in [(1000, 4.0, 1.0), (16000, 4.0, 3.0), (65536, 4.0, 9.0)] {
            rows.push(row("cpu", m, cpu));
            rows.push(row("gpu", m, gpu));
        }
        let between = Crossover::Between {
            cpu_until: 16000,
            gpu_from: 65536,
        };
        assert_eq!(crossover(&rows), Some(between));
        rows.retain(|r| r.members != 65536);
        assert_eq!(
            crossover(&rows),
            Some(Crossover::CpuEverywhere { largest: 16000 })
        );
        rows.push(row("gpu", 500, 9.0));
        assert_eq!(crossover(&rows[..2]), None);
        // rows: cpu1, cpu 1000, gpu 1000, cpu 16000, gpu 16000, gpu 500
        for (i, rate) in [(1, 0.5), (2, 8.0), (3, 0.5), (4, 8.0)] {
            rows[i].member_steps_per_s = rate;
        }
        assert_eq!(
            crossover(&rows),
            Some(Crossover::GpuEverywhere { smallest: 1000 })
        );
    }
}
