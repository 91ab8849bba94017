//! The ensemble size from which `--backend auto` runs on a GPU: the one
//! `fullcar bench` measured on this machine for that adapter and precision
//! (saved in the user's cache directory), or [`AUTO_GPU_MIN_MEMBERS`] before
//! any measurement.

use crate::ensemble::Precision;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Why the saved crossovers could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum CacheError {
    /// The file exists but cannot be read.
    #[error("cannot read {0}: {1}")]
    Read(PathBuf, std::io::Error),
    /// The file is not a crossover table.
    #[error("{0} is garbled: {1}")]
    Garbled(PathBuf, toml::de::Error),
    /// The file cannot be written.
    #[error("cannot write {0}: {1}")]
    Write(PathBuf, String),
}

type Result<T> = std::result::Result<T, CacheError>;

/// Under `auto`, ensembles smaller than this run on the CPU until `fullcar
/// bench` has measured where the GPU overtakes it: below it, a dispatch's
/// fixed cost outweighs the parallel gain.
pub const AUTO_GPU_MIN_MEMBERS: usize = 2048;

/// The file, in the crossover folder (see [`EngineSettings::crossover_dir`](super::EngineSettings::crossover_dir)), that holds the measured crossovers.
pub const FILE_NAME: &str = "crossover.toml";

/// One adapter's measured crossover at one precision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measured {
    /// The adapter's name, as `fullcar info` prints it.
    pub adapter: String,
    /// `f32` or `f64`.
    pub precision: String,
    /// The CPU run it was measured against (threads and vector unit).
    pub cpu: String,
    /// The smallest ensemble `auto` gives the GPU.
    pub gpu_from: usize,
    /// What the measurement found, in words.
    pub evidence: String,
}

#[derive(Debug, Default, Serialize, Deserialize)]
struct Saved {
    #[serde(default)]
    crossover: Vec<Measured>,
}

fn load(dir: &Path) -> Result<Saved> {
    let path = dir.join(FILE_NAME);
    match std::fs::read_to_string(&path) {
        Ok(text) => toml::from_str(&text).map_err(|e| CacheError::Garbled(path, e)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Saved::default()),
        Err(e) => Err(CacheError::Read(path, e)),
    }
}

/// The text of `dir`'s crossover file with `m` in it, replacing an earlier
/// measurement of the same adapter and precision (the program writes it to
/// `dir.join(FILE_NAME)`, whole).
pub fn updated(dir: &Path, m: Measured) -> Result<String> {
    let mut saved = load(dir)?;
    saved
        .crossover
        .retain(|o| !(o.adapter == m.adapter && o.precision == m.precision));
    saved.crossover.push(m);
    toml::to_string(&saved).map_err(|e| CacheError::Write(dir.join(FILE_NAME), e.to_string()))
}

/// The measurement saved in `dir` for `adapter` at `precision`, if any.
pub fn find(dir: &Path, adapter: &str, precision: Precision) -> Result<Option<Measured>> {
    Ok(load(dir)?
        .crossover
        .into_iter()
        .find(|m| m.adapter == adapter && m.precision == precision.name()))
}

/// The size from which `auto` runs `adapter` at `precision`, and where that
/// number comes from, by the measurements saved in `dir` (None: the
/// default). A file that cannot be read is named in the reason and the
/// default used: choosing an engine never fails on it.
pub fn auto_threshold(dir: Option<&Path>, adapter: &str, precision: Precision) -> (usize, String) {
    let default = (
        AUTO_GPU_MIN_MEMBERS,
        "the default; `fullcar bench` measures this machine's".to_string(),
    );
    let Some(dir) = dir else {
        return default;
    };
    match find(dir, adapter, precision) {
        Ok(Some(m)) => {
            let how = format!(
                "measured by fullcar bench against {}: {}",
                m.cpu, m.evidence
            );
            (m.gpu_from, how)
        }
        Ok(None) => default,
        Err(e) => (
            AUTO_GPU_MIN_MEMBERS,
            format!("the default, as the saved measurements are unusable: {e}"),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Saves `m` in `dir` as the program would (here not atomically).
    fn record(dir: &Path, m: Measured) -> Result<PathBuf> {
        std::fs::create_dir_all(dir).unwrap();
        let text = updated(dir, m)?;
        let path = dir.join(FILE_NAME);
        std::fs::write(&path, text).unwrap();
        Ok(path)
    }

    fn measured(adapter: &str, precision: &str, gpu_from: usize) -> Measured {
        Measured {
            adapter: adapter.into(),
            precision: precision.into(),
            cpu: "16 threads, AVX-512".into(),
            gpu_from,
            evidence: "test".into(),
        }
    }

    #[test]
    fn a_measurement_is_kept_per_adapter_and_precision() {
        let dir = tempfile::tempdir().unwrap();
        let sub = dir.path().join("fullcar");
        assert_eq!(find(&sub, "H100", Precision::F32).unwrap(), None);
        record(&sub, measured("H100", "f32", 16000)).unwrap();
        record(&sub, measured("H100", "f64", 65536)).unwrap();
        record(&sub, measured("A10", "f32", 4000)).unwrap();
        // A new measurement replaces the old one of the same pair.
        let path = record(&sub, measured("H100", "f32", 8000)).unwrap();
        assert_eq!(path, sub.join(FILE_NAME));
        let got = |a: &str, p| find(&sub, a, p).unwrap().map(|m| m.gpu_from);
        assert_eq!(got("H100", Precision::F32), Some(8000));
        assert_eq!(got("H100", Precision::F64), Some(65536));
        assert_eq!(got("A10", Precision::F32), Some(4000));
        assert_eq!(got("A10", Precision::F64), None);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.matches("[[crossover]]").count(), 3, "{text}");
    }

    #[test]
    fn auto_uses_the_measurement_or_the_default() {
        let dir = tempfile::tempdir().unwrap();
        let at = |d: Option<&Path>, p| auto_threshold(d, "H100", p);
        assert_eq!(at(None, Precision::F32).0, AUTO_GPU_MIN_MEMBERS);
        assert_eq!(at(Some(dir.path()), Precision::F32).0, AUTO_GPU_MIN_MEMBERS);
        record(dir.path(), measured("H100", "f32", 16000)).unwrap();
        let (from, how) = at(Some(dir.path()), Precision::F32);
        assert_eq!(from, 16000);
        assert!(how.contains("16 threads, AVX-512: test"), "{how}");
        assert_eq!(at(Some(dir.path()), Precision::F64).0, AUTO_GPU_MIN_MEMBERS);
        std::fs::write(dir.path().join(FILE_NAME), "not toml [").unwrap();
        let (from, how) = at(Some(dir.path()), Precision::F32);
        assert_eq!(from, AUTO_GPU_MIN_MEMBERS);
        assert!(how.contains("unusable") && how.contains(FILE_NAME), "{how}");
    }

    #[test]
    fn a_garbled_file_is_named() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(FILE_NAME), "crossover = 3").unwrap();
        let e = find(dir.path(), "H100", Precision::F32).unwrap_err();
        assert!(
            format!("{e:#}").contains("crossover.toml is garbled"),
            "{e:#}"
        );
        assert!(record(dir.path(), measured("H100", "f32", 1)).is_err());
    }
}
