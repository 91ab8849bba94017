//! What choosing and opening an engine takes from its caller, in one value.

use super::units::VectorUnit;
use std::path::PathBuf;

/// What choosing and opening an engine takes from the machine and its user.
/// The library reads no environment variable for these: the program fills
/// them in (the `fullcar` binary from its flags and `RAYON_NUM_THREADS`,
/// `FULLCAR_CPU_UNIT` and `FULLCAR_CACHE_DIR`).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EngineSettings {
    /// CPU threads (0: one per core).
    pub threads: usize,
    /// The CPU engine's vector unit (None: the widest this processor has).
    pub cpu_unit: Option<VectorUnit>,
    /// The folder of crossovers measured by `fullcar bench`, which `auto`
    /// consults (None: the built-in threshold).
    pub crossover_dir: Option<PathBuf>,
}
