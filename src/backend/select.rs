//! `--backend auto|cpu|gpu`: which engine runs an ensemble, and why.

use super::cpu::CpuBackend;
use super::gpu::{discover, GpuBackend, GpuOptions};
use crate::ensemble::{Backend, BackendError, Precision};

/// What the user asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendChoice {
    Auto,
    Cpu,
    Gpu,
}

/// Ensembles smaller than this run on the CPU under `auto`: below it, a
/// dispatch's fixed cost outweighs the parallel gain.
pub const AUTO_GPU_MIN_MEMBERS: usize = 2048;

/// A chosen engine and the reason, for stderr.
pub struct Chosen {
    pub backend: Box<dyn Backend>,
    pub reason: String,
}

/// Opens the engine for an ensemble of `members` members.
pub fn choose(
    choice: BackendChoice,
    precision: Option<Precision>,
    members: usize,
    threads: usize,
) -> Result<Chosen, BackendError> {
    let gpu_options = GpuOptions {
        precision: precision.unwrap_or(Precision::F32),
        ..Default::default()
    };
    let cpu = |reason: String| -> Result<Chosen, BackendError> {
        if precision == Some(Precision::F32) {
            return Err(BackendError::Unsupported(
                "the cpu backend computes in f64; --precision f32 applies to the gpu backend"
                    .into(),
            ));
        }
        Ok(Chosen {
            backend: Box::new(CpuBackend::new(threads)?),
            reason,
        })
    };
    match choice {
        BackendChoice::Cpu => cpu("--backend cpu".into()),
        BackendChoice::Gpu => {
            let gpu = GpuBackend::new(gpu_options)?;
            Ok(Chosen {
                reason: "--backend gpu".into(),
                backend: Box::new(gpu),
            })
        }
        BackendChoice::Auto => {
            let adapters = discover();
            let Some(best) = adapters.first() else {
                return cpu("auto: no GPU adapter found".into());
            };
            if best.is_software {
                return cpu(format!(
                    "auto: the only adapter, {}, is a software renderer",
                    best.name
                ));
            }
            if members < AUTO_GPU_MIN_MEMBERS {
                return cpu(format!(
                    "auto: {members} members is below the {AUTO_GPU_MIN_MEMBERS} where {} gains",
                    best.name
                ));
            }
            let gpu = GpuBackend::new(gpu_options)?;
            Ok(Chosen {
                reason: format!("auto: {members} members on {}", best.name),
                backend: Box::new(gpu),
            })
        }
    }
}
