//! Atomic outputs: everything is written under a temporary name beside the target
//! and renamed into place only once complete, so an interrupted or failed run
//! never leaves a half-written file and never clobbers a good one.

use anyhow::{Context, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file being written under a temporary name; [`Staged::commit`] renames it
/// into place, dropping it uncommitted removes it.
#[derive(Debug)]
pub struct Staged {
    pub temp: PathBuf,
    pub target: PathBuf,
    committed: bool,
}

impl Staged {
    /// Reserves a temporary path beside `target` with the same extension (so
    /// encoders that pick a format from the name still work).
    pub fn new(target: &Path) -> Result<Staged> {
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !dir.is_dir() {
            anyhow::bail!(
                "cannot write {}: directory {} does not exist",
                target.display(),
                dir.display()
            );
        }
        let name = target
            .file_name()
            .with_context(|| format!("output path {} has no file name", target.display()))?
            .to_string_lossy();
        let ext = target
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        let temp = dir.join(format!(".{name}.partial-{}{ext}", std::process::id()));
        Ok(Staged {
            temp,
            target: target.to_path_buf(),
            committed: false,
        })
    }

    /// Writes the whole file through `fill` into the temporary path.
    pub fn write_with(&self, fill: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
        let file = File::create(&self.temp)
            .with_context(|| format!("cannot create {}", self.temp.display()))?;
        let mut w = BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        Ok(())
    }

    /// Moves the finished file into place.
    pub fn commit(mut self) -> Result<()> {
        std::fs::rename(&self.temp, &self.target).with_context(|| {
            format!(
                "cannot move {} to {}",
                self.temp.display(),
                self.target.display()
            )
        })?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// A command's outputs: its CSV, its figure if one was asked for, and any
/// files that go with them (jumps, shard manifests), committed together once
/// all are written.
#[derive(Debug)]
pub struct Outputs {
    pub csv: Staged,
    pub plot: Option<Staged>,
    pub extra: Vec<Staged>,
}

impl Outputs {
    pub fn commit(self) -> Result<()> {
        self.csv.commit()?;
        if let Some(p) = self.plot {
            p.commit()?;
        }
        for f in self.extra {
            f.commit()?;
        }
        Ok(())
    }
}
