//! `fullcar bench`: a table (and JSON) of the same ensemble timed on each engine.

use crate::analysis::bench::{
    cpu_peak_flops, crossover, time_backend, BenchRow, Crossover, FLOPS_PER_RK4_STEP,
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

pub fn run(args: &BenchArgs) -> Result<()> {
    require_positive("--periods", args.periods)?;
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
    let peak = cpu_peak_flops();
    if let Some((p, how)) = &peak {
        eprintln!("cpu peak estimate: {:.1} GFLOP/s f64 ({how}); one RK4 step = {FLOPS_PER_RK4_STEP} flops", p / 1e9);
    }
    let mut cpu1 = CpuBackend::new(1)?;
    let baseline = BASELINE_MEMBERS.min(*args.members.iter().max().unwrap());
    let (steps, wall) = time_backend(&mut cpu1, baseline, args.periods)?;
    let base_rate = steps as f64 / wall;
    let row = |backend: &str,
               prec: &str,
               device: String,
               members: usize,
               steps: u64,
               wall: f64,
               cpu: bool| {
        let rate = steps as f64 / wall;
        BenchRow {
            backend: backend.into(),
            precision: prec.into(),
            device,
            members,
            steps,
            wall_s: wall,
            member_steps_per_s: rate,
            speedup_vs_cpu1: rate / base_rate,
            peak_fraction: peak
                .as_ref()
                .filter(|_| cpu)
                .map(|(p, _)| rate * FLOPS_PER_RK4_STEP / p),
        }
    };
    let mut rows = vec![row(
        "cpu1",
        "f64",
        format!("1 thread, {}", cpu1.unit().name()),
        baseline,
        steps,
        wall,
        true,
    )];
    if args.backend != BenchBackendArg::Gpu {
        let mut cpu = CpuBackend::new(args.threads)?;
        for &m in &args.members {
            let (steps, wall) = time_backend(&mut cpu, m, args.periods)?;
            rows.push(row(
                "cpu",
                "f64",
                format!("{} threads, {}", cpu.threads(), cpu.unit().name()),
                m,
                steps,
                wall,
                true,
            ));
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
                for &m in &args.members {
                    let (steps, wall) = time_backend(&mut gpu, m, args.periods)?;
                    rows.push(row(
                        "gpu",
                        gpu.precision().name(),
                        device.clone(),
                        m,
                        steps,
                        wall,
                        false,
                    ));
                }
            }
            Err(e) if args.backend == BenchBackendArg::All => eprintln!("notice: no GPU run: {e}"),
            Err(e) => return Err(e.into()),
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
