//! `fullcar bench`: a table (and JSON) of the same ensemble timed on each engine.

use crate::cli::args::PrecisionArg;
use crate::cli::env::{cache_dir, command_line, engine_settings};
use crate::cli::settings::{precision, require_extension, require_positive};
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use fullcar::analysis::bench::{
    crossover, gpu_from, machine_peak, time_backend, BenchRow, Crossover, FLOPS_PER_RK4_STEP,
};
use fullcar::backend::crossover::{self, Measured};
use fullcar::backend::gpu::{GpuBackend, GpuOptions, RunPhases};
use fullcar::backend::peak::measured_peak_flops;
use fullcar::backend::CpuBackend;
use fullcar::ensemble::{Backend, Precision};
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BenchBackendArg {
    /// One CPU thread, all CPU threads, and the GPU when there is one
    All,
    Cpu,
    Gpu,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Ensemble sizes, comma separated
    #[arg(
        long,
        allow_hyphen_values = true,
        value_delimiter = ',',
        default_value = "1000,16000"
    )]
    pub members: Vec<usize>,
    /// Forcing periods per member (2-6 Hz, so 167-500 steps each)
    #[arg(long, allow_hyphen_values = true, default_value_t = 2)]
    pub periods: u32,
    /// Which engines to time
    #[arg(long, value_enum, default_value_t = BenchBackendArg::All)]
    pub backend: BenchBackendArg,
    /// GPU arithmetic
    #[arg(long, value_enum, default_value_t = PrecisionArg::F32)]
    pub precision: PrecisionArg,
    /// CPU threads for the multi-threaded run (0: one per core)
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub threads: usize,
    /// Timed runs per row; each row reports the median run
    #[arg(long, allow_hyphen_values = true, default_value_t = 3)]
    pub repeat: u32,
    /// Do not save the measured GPU/CPU crossover for `--backend auto`
    #[arg(long)]
    pub no_save: bool,
    /// Also write the rows as JSON
    #[arg(long, value_name = "FILE.json")]
    pub json: Option<PathBuf>,
}

determined!(
    BenchArgs { backend, members, periods, precision, repeat }
    elsewhere [
        vec![ ("threads", why::THREADS), ( "no_save", "whether the measured crossover is kept for later runs", ), ("json", why::OUTPUT), ],
    ]
);

/// Members in the one-thread baseline run (throughput does not depend on size).
const BASELINE_MEMBERS: usize = 2000;

fn print_rows(rows: &[BenchRow]) {
    outln!(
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
        outln!(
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

/// Says where the GPU overtook the CPU; `None` without sizes measured on both.
fn print_crossover(rows: &[BenchRow]) -> Option<Crossover> {
    let c = crossover(rows)?;
    let said = match &c {
        Crossover::Between {
            cpu_until,
            gpu_from,
        } => format!("the gpu overtakes the cpu between {cpu_until} and {gpu_from} members"),
        Crossover::GpuEverywhere { smallest } => {
            format!("the gpu is faster from the smallest size measured ({smallest} members)")
        }
        Crossover::CpuEverywhere { largest } => {
            format!("the cpu is faster up to the largest size measured ({largest} members)")
        }
        Crossover::Mixed => "the gpu and cpu trade places more than once".into(),
    };
    outln!("{said}");
    Some(c)
}

/// The GPU a bench ran on.
struct GpuRun {
    adapter: String,
    software: bool,
    precision: Precision,
}

/// What to save for `--backend auto` from a measured crossover, or why
/// nothing is: only a hardware adapter measured against the CPU on all
/// threads, with one size separating the engines, and not under `--no-save`.
fn to_save(args: &BenchArgs, gpu: &GpuRun, c: &Crossover, cpu: &str) -> Result<Measured, String> {
    if gpu.software {
        return Err(format!(
            "{} is a software adapter, which auto never uses",
            gpu.adapter
        ));
    }
    if args.no_save {
        return Err("--no-save".into());
    }
    if args.threads != 0 {
        return Err(format!("--threads {} limits the cpu run", args.threads));
    }
    let (from, evidence) = gpu_from(c).ok_or("no one size separates the engines")?;
    Ok(Measured {
        adapter: gpu.adapter.clone(),
        precision: gpu.precision.name().into(),
        cpu: cpu.into(),
        gpu_from: from,
        evidence,
    })
}

/// Saves `m` in `dir`'s crossover file (the folder created if need be), the
/// file replaced whole, never left half-written; returns its path.
fn save(dir: &std::path::Path, m: Measured) -> Result<std::path::PathBuf> {
    let path = dir.join(crossover::FILE_NAME);
    let context = || format!("cannot save the crossover in {}", path.display());
    std::fs::create_dir_all(dir).with_context(context)?;
    let text = crossover::updated(dir, m)?;
    let mut staged = fullcar::output::atomic::Staged::new(&path).with_context(context)?;
    staged.write_with(|w| Ok(w.write_all(text.as_bytes())?))?;
    staged.commit().with_context(context)?;
    Ok(path)
}

/// Saves the measured crossover where [`to_save`] says so, and says what
/// `--backend auto` will do.
fn save_crossover(args: &BenchArgs, gpu: &GpuRun, c: &Crossover, cpu: &str) -> Result<()> {
    let saved = match (to_save(args, gpu, c, cpu), cache_dir()) {
        (Ok(m), Some(dir)) => Ok((m.gpu_from, save(&dir, m)?)),
        (Ok(_), None) => Err("no cache directory; set FULLCAR_CACHE_DIR".to_string()),
        (Err(why), _) => Err(why),
    };
    let (adapter, prec) = (&gpu.adapter, gpu.precision.name());
    match saved {
        Ok((from, path)) => outln!(
            "--backend auto now runs {adapter} ({prec}) from {from} members (saved in {})",
            path.display()
        ),
        Err(why) if gpu.software => outln!("crossover not saved: {why}"),
        Err(why) => {
            let (from, how) =
                crossover::auto_threshold(cache_dir().as_deref(), adapter, gpu.precision);
            outln!("crossover not saved ({why}); --backend auto runs {adapter} from {from} members ({how})");
        }
    }
    Ok(())
}

/// Times `members` on `backend` as the row `backend` of `precision` on
/// `device`, saying on stderr what runs and what it measured (large
/// ensembles take a while per row).
fn timed(
    (backend, precision, device): (&'static str, &'static str, &str),
    engine: &mut dyn Backend,
    members: usize,
    args: &BenchArgs,
) -> Result<Timing> {
    let runs = args.repeat;
    let plural = if runs == 1 { "" } else { "s" };
    err!("{backend}, {members} members, {runs} timed run{plural} ... ");
    let (steps, wall) = time_backend(engine, members, args.periods, runs as usize)?;
    errln!("{:.3e} member-steps/s (median)", steps as f64 / wall);
    Ok(Timing {
        backend,
        precision,
        device: device.into(),
        members,
        steps,
        wall,
    })
}

/// Where the last GPU run's time went, on stderr beside its rate.
fn print_phases(p: &RunPhases) {
    let total = (p.host + p.upload + p.kernel + p.readback).as_secs_f64();
    let share = |d: std::time::Duration| 100.0 * d.as_secs_f64() / total.max(1e-12);
    errln!(
        "  last run {total:.3} s: kernel {:.0}%, host {:.0}%, upload {:.0}%, readback {:.0}%",
        share(p.kernel),
        share(p.host),
        share(p.upload),
        share(p.readback)
    );
}

/// One timed engine and size, before the shares are known.
struct Timing {
    backend: &'static str,
    precision: &'static str,
    device: String,
    members: usize,
    steps: u64,
    wall: f64,
}

impl Timing {
    fn rate(&self) -> f64 {
        self.steps as f64 / self.wall
    }

    /// The row, with its speed-up over `base_rate` and, for CPU rows, its
    /// share of `peak`.
    fn row(self, base_rate: f64, peak: Option<f64>) -> BenchRow {
        let rate = self.rate();
        BenchRow {
            backend: self.backend.into(),
            precision: self.precision.into(),
            peak_fraction: peak
                .filter(|_| self.backend.starts_with("cpu"))
                .map(|p| rate * FLOPS_PER_RK4_STEP / p),
            device: self.device,
            members: self.members,
            steps: self.steps,
            wall_s: self.wall,
            member_steps_per_s: rate,
            speedup_vs_cpu1: rate / base_rate,
        }
    }
}

pub fn run(args: &BenchArgs) -> Result<()> {
    require_positive("--periods", args.periods)?;
    require_positive("--repeat", args.repeat)?;
    if args.members.is_empty() || args.members.contains(&0) {
        bail!("--members must list ensemble sizes of at least 1, e.g. --members 1000,16000");
    }
    let largest = *args.members.iter().max().expect("checked non-empty");
    crate::cli::guard::check_memory(
        crate::cli::guard::ensemble_bytes(largest, args.periods as usize, 0),
        "this benchmark",
        "bench fewer --members or --periods",
    )?;
    let mut json = match &args.json {
        Some(p) => {
            require_extension(p, "--json", "json")?;
            let mut run = fullcar::output::run::Run::start(
                &fullcar::output::run::record_path(p),
                command_line(),
            )?;
            run.stage(p, "--json")?;
            let determinants = serde_json::json!({ "fullcar": env!("CARGO_PKG_VERSION"), "args": crate::cli::determinants::Determined::determinants(args).into_json() });
            run.identify(fullcar::output::record::Identity::new(
                "bench",
                determinants,
            ));
            Some(run)
        }
        None => None,
    };
    let mut cpu1 = CpuBackend::from_settings(&engine_settings(1)?)?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut readings: Vec<f64> = measured_peak_flops(cpu1.unit(), threads)
        .into_iter()
        .collect();
    let baseline = BASELINE_MEMBERS.min(*args.members.iter().max().unwrap());
    let device = format!("1 thread, {}", cpu1.unit().name());
    let mut timings = vec![timed(("cpu1", "f64", &device), &mut cpu1, baseline, args)?];
    if args.backend != BenchBackendArg::Gpu {
        let mut cpu = CpuBackend::from_settings(&engine_settings(args.threads)?)?;
        let device = format!("{} threads, {}", cpu.threads(), cpu.unit().name());
        for &m in &args.members {
            timings.push(timed(("cpu", "f64", &device), &mut cpu, m, args)?);
        }
    }
    let mut gpu_run = None;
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
                    timings.push(timed(("gpu", prec, &device), &mut gpu, m, args)?);
                    print_phases(&gpu.last_phases());
                }
                gpu_run = Some(GpuRun {
                    adapter: device,
                    software: gpu.adapter().is_software,
                    precision: gpu.precision(),
                });
            }
            Err(e) if args.backend == BenchBackendArg::All => errln!("notice: no GPU run: {e}"),
            Err(e) => return Err(e.into()),
        }
    }
    readings.extend(measured_peak_flops(cpu1.unit(), threads));
    let peak = machine_peak(&readings, threads);
    if let Some((p, how)) = &peak {
        errln!(
            "cpu f64 peak {:.1} GFLOP/s, the larger of: {how}; one RK4 step = {FLOPS_PER_RK4_STEP} flops",
            p / 1e9
        );
    }
    let base_rate = timings[0].rate();
    let peak = peak.map(|(p, _)| p);
    let rows: Vec<BenchRow> = timings
        .into_iter()
        .map(|t| t.row(base_rate, peak))
        .collect();
    print_rows(&rows);
    let cpu_device = rows
        .iter()
        .find(|r| r.backend == "cpu")
        .map(|r| r.device.clone());
    if let (Some(c), Some(gpu), Some(cpu)) = (print_crossover(&rows), &gpu_run, cpu_device) {
        save_crossover(args, gpu, &c, &cpu)?;
    }
    if let (Some(mut run), Some(p)) = (json.take(), &args.json) {
        run.write(p, |w| Ok(serde_json::to_writer_pretty(w, &rows)?))?;
        run.count("rows", rows.len() as u64);
        run.commit()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn args(extra: &[&str]) -> BenchArgs {
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            bench: BenchArgs,
        }
        let argv = std::iter::once("bench").chain(extra.iter().copied());
        Cli::parse_from(argv).bench
    }

    fn gpu(software: bool) -> GpuRun {
        GpuRun {
            adapter: "NVIDIA H100".into(),
            software,
            precision: Precision::F32,
        }
    }

    #[test]
    fn only_a_hardware_crossover_on_all_threads_is_saved() {
        let c = Crossover::Between {
            cpu_until: 1000,
            gpu_from: 16000,
        };
        let m = to_save(&args(&[]), &gpu(false), &c, "16 threads, AVX-512").unwrap();
        assert_eq!((m.gpu_from, m.precision.as_str()), (16000, "f32"));
        assert_eq!(m.adapter, "NVIDIA H100");
        let refused = |a: &[&str], software: bool, c: &Crossover| {
            to_save(&args(a), &gpu(software), c, "cpu").unwrap_err()
        };
        assert!(refused(&[], true, &c).contains("software"));
        assert_eq!(refused(&["--no-save"], false, &c), "--no-save");
        assert!(refused(&["--threads", "4"], false, &c).contains("--threads 4"));
        assert!(refused(&[], false, &Crossover::Mixed).contains("no one size"));
    }
}
