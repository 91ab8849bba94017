//! Everything the binary takes from its environment, read in one place: the
//! library reads no environment variable itself, so the program decides.
//!
//! - `RAYON_NUM_THREADS`: CPU threads when `--threads` is not given.
//! - `FULLCAR_CPU_UNIT` (`avx512`, `avx2`, `portable`): the CPU engine's vector unit.
//! - `FULLCAR_CACHE_DIR`, else `$XDG_CACHE_HOME/fullcar`, else
//!   `$HOME/.cache/fullcar`: where `fullcar bench` keeps measured crossovers.
//! - `FULLCAR_MAX_WORK`: the work ceiling in member-steps (`cli/guard.rs`).
//! - `FULLCAR_GPU_DEBUG`: keep the Vulkan loader's output while adapters are probed.
//! - wgpu's own (`WGPU_BACKEND`, `WGPU_VALIDATION`…), passed to the GPU setup.

use anyhow::{bail, Result};
use fullcar::backend::{EngineSettings, VectorUnit};
use std::path::PathBuf;

fn var(key: &str) -> Option<String> {
    std::env::var_os(key).map(|v| v.to_string_lossy().into_owned())
}

/// The command line as run, for the run record.
pub fn command_line() -> Vec<String> {
    std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect()
}

/// The engine settings of a run given `--threads threads` (0: not given).
pub fn engine_settings(threads: usize) -> Result<EngineSettings> {
    Ok(EngineSettings {
        threads: threads_from(threads)?,
        cpu_unit: cpu_unit()?,
        crossover_dir: cache_dir(),
    })
}

/// `--threads`, else `RAYON_NUM_THREADS`, else 0 (one per core); refused
/// beyond what the CPU engine accepts, naming where the number came from.
fn threads_from(flag: usize) -> Result<usize> {
    let (n, from) = if flag > 0 {
        (flag, format!("--threads {flag}"))
    } else {
        match var("RAYON_NUM_THREADS") {
            None => return Ok(0),
            Some(text) => match text.trim().parse::<usize>() {
                Ok(n) => (n, format!("RAYON_NUM_THREADS={n}")),
                Err(_) => bail!("RAYON_NUM_THREADS=`{text}` is not a thread count"),
            },
        }
    };
    if let Err(e) = fullcar::backend::cpu::thread_count(n) {
        bail!("{from}: {e}");
    }
    Ok(n)
}

/// The work ceiling `FULLCAR_MAX_WORK` sets (member-steps), if it is set.
pub fn max_work() -> Result<Option<f64>> {
    match var("FULLCAR_MAX_WORK") {
        None => Ok(None),
        Some(text) => match text.trim().parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => Ok(Some(v)),
            _ => bail!(
                "FULLCAR_MAX_WORK={text:?} is not a number of member-steps above 0, e.g. 1e12"
            ),
        },
    }
}

/// The unit `FULLCAR_CPU_UNIT` names, if it is set.
pub fn cpu_unit() -> Result<Option<VectorUnit>> {
    match var("FULLCAR_CPU_UNIT") {
        None => Ok(None),
        Some(name) => match VectorUnit::parse(&name) {
            Some(unit) => Ok(Some(unit)),
            None => bail!("FULLCAR_CPU_UNIT={name:?} is not one of avx512, avx2, portable"),
        },
    }
}

/// Where measured crossovers are kept.
pub fn cache_dir() -> Option<PathBuf> {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    var("FULLCAR_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("fullcar")))
        .or_else(|| var("HOME").map(|d| d.join(".cache").join("fullcar")))
}

/// Fixes how the process reaches its GPUs, before anything probes them:
/// wgpu's variables apply, and the loader's noise is hidden unless
/// `FULLCAR_GPU_DEBUG` is set.
pub fn configure_gpu() {
    let setup = fullcar::backend::gpu::GpuSetup {
        quiet_loader: std::env::var_os("FULLCAR_GPU_DEBUG").is_none(),
        ..Default::default()
    };
    fullcar::backend::gpu::configure(setup.with_wgpu_env());
}
