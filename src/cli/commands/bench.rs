//! `fullcar bench`: a table (and JSON) of the same ensemble timed on each engine.

use crate::analysis::bench::{
    crossover, machine_peak, time_backend, BenchRow, Crossover, FLOPS_PER_RK4_STEP,
};
use crate::backend::gpu::{GpuBackend, GpuOptions};
use crate::backend::select::AUTO_GPU_MIN_MEMBERS;
use crate::backend::CpuBackend;
use crate::cli::args::{BenchArgs, BenchBackendArg};
use crate::cli::settings::{precision, require_extension, require_positive};
use crate::ensemble::Backend;
use crate::output::atomic::Staged;
use anyhow::{bail, Result};

/// Members in the one-thread baseline run (throughput does not depend on size).
const BASELINE_MEMBERS: usize = 2000;

fn print_rows(rows: &[BenchRow]) {
    println!(
        "{:<7} {:<5} {:<34} {:>9} {:>12} {:>9} {:>15} {:>8} {:>6}",
        "backend",
        "prec",
        "device",
        "members",
        "steps",
        "wall [s]",
        "member-steps/s",
        "vs cpu1",
        "peak"
    );
    for r in rows {
        println!(
            "{:<7} {:<5} {:<34} {:>9} {:>12} {:>9.3} {:>15.3e} {:>7.1}x {:>6}",
            r.backend,
            r.precision,
            r.device.chars().take(34).collect::<String>(),
            r.members,
            r.steps,
            r.wall_s,
            r.member_steps_per_s,
            r.speedup_vs_cpu1,
            r.peak_fraction
                .map_or("-".into(), |p| format!("{:.1}%", 100.0 * p))
        );
    }
}

/// Says where the GPU overtook the CPU, next to the size `auto` uses.
fn print_crossover(rows: &[BenchRow]) {
    let said = match crossover(rows) {
        None => return,
        Some(Crossover::Between {
            cpu_until,
            gpu_from,
        }) => format!("the gpu overtakes the cpu between {cpu_until} and {gpu_from} members"),
        Some(Crossover::GpuEverywhere { smallest }) => {
            format!("the gpu is faster from the smallest size measured ({smallest} members)")
        }
        Some(Crossover::CpuEverywhere { largest }) => {
            format!("the cpu is faster up to the largest size measured ({largest} members)")
        }
        Some(Crossover::Mixed) => "the gpu and cpu trade places more than once".into(),
    };
    println!("{said}; --backend auto uses a hardware gpu from {AUTO_GPU_MIN_MEMBERS} members");
}

/// One row, its share of the peak filled in later (the peak is measured
/// again after the timed runs).
fn row(backend: &str, prec: &str, device: String, members: usize, timing: (u64, f64)) -> BenchRow {
    let (steps, wall) = timing;
    BenchRow {
        backend: backend.into(),
        precision: prec.into(),
        device,
        members,
        steps,
        wall_s: wall,
        member_steps_per_s: steps as f64 / wall,
        speedup_vs_cpu1: f64::NAN,
        peak_fraction: None,
    }
}

/// The larger of two peak readings (a disturbed measurement only reads low,
/// and a low peak would flatter every share).
fn larger(a: Option<(f64, String)>, b: Option<(f64, String)>) -> Option<(f64, String)> {
    match (a, b) {
        (Some(a), Some(b)) => Some(if b.0 > a.0 { b } else { a }),
        (a, b) => a.or(b),
    }
}

pub fn run(args: &BenchArgs) -> Result<()> {
    require_positive("--periods", args.periods)?;
    require_positive("--repeat", args.repeat)?;
    if args.members.is_empty() || args.members.contains(&0) {
        bail!("--members must list ensemble sizes of at least 1, e.g. --members 1000,16000");
    }
    let json = match &args.json {
        Some(p) => {
            require_extension(p, "--json", "json")?;
            Some(Staged::new(p)?)
        }
        None => None,
    };
    let repeat = args.repeat as usize;
    let mut cpu1 = CpuBackend::new(1)?;
    let peak_before = machine_peak(cpu1.unit());
    let baseline = BASELINE_MEMBERS.min(*args.members.iter().max().unwrap());
    let timing = time_backend(&mut cpu1, baseline, args.periods, repeat)?;
    let device = format!("1 thread, {}", cpu1.unit().name());
    let mut rows = vec![row("cpu1", "f64", device, baseline, timing)];
    if args.backend != BenchBackendArg::Gpu {
        let mut cpu = CpuBackend::new(args.threads)?;
        let device = format!("{} threads, {}", cpu.threads(), cpu.unit().name());
        for &m in &args.members {
            let timing = time_backend(&mut cpu, m, args.periods, repeat)?;
            rows.push(row("cpu", "f64", device.clone(), m, timing));
        }
    }
    if args.backend != BenchBackendArg::Cpu {
        let options = GpuOptions {
            precision: precision(args.precision),
            ..Default::default()
        };
        match GpuBackend::new(options) {
            Ok(mut gpu) => {
                let device = gpu.adapter().name.clone();
                let prec = gpu.precision().name();
                for &m in &args.members {
                    let timing = time_backend(&mut gpu, m, args.periods, repeat)?;
                    rows.push(row("gpu", prec, device.clone(), m, timing));
                }
            }
            Err(e) if args.backend == BenchBackendArg::All => eprintln!("notice: no GPU run: {e}"),
            Err(e) => return Err(e.into()),
        }
    }
    let peak = larger(peak_before, machine_peak(cpu1.unit()));
    if let Some((p, how)) = &peak {
        eprintln!(
            "cpu f64 peak {:.1} GFLOP/s, the larger of: {how}; one RK4 step = {FLOPS_PER_RK4_STEP} flops",
            p / 1e9
        );
    }
    let base_rate = rows[0].member_steps_per_s;
    for r in &mut rows {
        r.speedup_vs_cpu1 = r.member_steps_per_s / base_rate;
        if r.backend.starts_with("cpu") {
            r.peak_fraction = peak
                .as_ref()
                .map(|(p, _)| r.member_steps_per_s * FLOPS_PER_RK4_STEP / p);
        }
    }
    print_rows(&rows);
    print_crossover(&rows);
    if let Some(staged) = json {
        staged.write_with(|w| Ok(serde_json::to_writer_pretty(w, &rows)?))?;
        staged.commit()?;
    }
    Ok(())
}
