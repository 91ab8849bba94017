//! Provenance and identity of runs. A run's *identity* is a SHA-256 over
//! everything that determines its results — the command, the effective
//! parameters, grids, schedule, engine and precision, record choices and a
//! format version — and nothing that does not (output paths, threads: the
//! CPU is bit-identical across threads). Checkpoints and shard manifests
//! carry it, so a resume or merge of different runs is refused with what
//! differs. A *run record* (`NAME.run.json`) says how an output was made:
//! build, command line, identity with its determinants, engines, times,
//! counts, and the size and SHA-256 of every file written and read.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::analysis::identity::hex;
pub use crate::analysis::identity::{params_json, sha256_hex, Identity, FORMAT};

/// Size and SHA-256 of a file, read in pieces.
pub fn sha256_file(path: &Path) -> std::io::Result<(u64, String)> {
    let mut f = std::fs::File::open(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut n = 0u64;
    loop {
        let k = f.read(&mut buf)?;
        if k == 0 {
            break;
        }
        h.update(&buf[..k]);
        n += k as u64;
    }
    Ok((n, hex(&h.finalize())))
}

/// The build: version, git commit (empty when not built from a checkout)
/// and whether the checkout had uncommitted changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Build {
    /// fullcar's version (Cargo.toml).
    pub version: String,
    /// The git commit it was built from (`unknown` outside a checkout).
    pub commit: String,
    /// Whether the working tree had uncommitted changes.
    pub dirty: bool,
}

/// The build this binary is.
pub fn build() -> Build {
    Build {
        version: env!("CARGO_PKG_VERSION").into(),
        commit: env!("FULLCAR_GIT_COMMIT").into(),
        dirty: env!("FULLCAR_GIT_DIRTY") == "1",
    }
}

/// One file a run wrote or read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileRecord {
    /// Relative to the record's folder when inside it.
    pub path: String,
    /// Size (bytes).
    pub bytes: u64,
    /// SHA-256 (hex).
    pub sha256: String,
}

/// `NAME.run.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The record format ([`FORMAT`]).
    pub format: u32,
    /// The build that wrote it.
    pub fullcar: Build,
    /// The command line, as run.
    pub command_line: Vec<String>,
    /// The run's identity.
    pub identity: Identity,
    /// UTC, RFC 3339.
    pub started: String,
    /// Wall time (s).
    pub wall_s: f64,
    /// Each engine the run opened, as it describes itself (device or vector unit).
    pub engines: Vec<String>,
    /// CPU threads available (each CPU engine's own count is in its description).
    pub threads: usize,
    /// Members (or points) per class or status.
    pub counts: BTreeMap<String, u64>,
    /// Files the run read (config, shards).
    pub inputs: Vec<FileRecord>,
    /// Files the run wrote.
    pub files: Vec<FileRecord>,
}

static ENGINES: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// Notes an engine this process opened, for its run record.
pub fn note_engine(describe: String) {
    let mut e = ENGINES.lock().unwrap_or_else(|e| e.into_inner());
    if !e.contains(&describe) {
        e.push(describe);
    }
}

/// The engines noted in this process so far.
pub fn engines() -> Vec<String> {
    ENGINES.lock().unwrap_or_else(|e| e.into_inner()).clone()
}

/// What `fullcar verify` found of one file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Check {
    /// The file is as recorded.
    Same,
    /// The file's size or hash differs.
    Changed,
    /// The file is gone.
    Missing,
    /// The path names something other than a regular file (a folder, a
    /// device, a FIFO): not read.
    NotAFile,
    /// The path leads outside the record's folder (absolute, `..`, or a link
    /// out of it): not read unless asked.
    Outside,
}

/// The largest run record read (a record names a few dozen files; a bigger
/// "record" is something else).
pub const MAX_RECORD_BYTES: u64 = 16 << 20;

/// Where verification may read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reach {
    /// Only regular files inside the record's folder.
    Folder,
    /// Any regular file the record names.
    Anywhere,
}

/// Reads a run record, refusing what is not one: only a regular file of at
/// most [`MAX_RECORD_BYTES`] is read.
pub fn read(path: &Path) -> anyhow::Result<RunRecord> {
    use std::io::Read;
    let meta = std::fs::metadata(path)
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    if !meta.is_file() {
        anyhow::bail!(
            "{} is not a regular file; give the NAME.run.json a run wrote",
            path.display()
        );
    }
    if meta.len() > MAX_RECORD_BYTES {
        anyhow::bail!(
            "{} is {} bytes, larger than any run record (at most {MAX_RECORD_BYTES})",
            path.display(),
            meta.len()
        );
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_RECORD_BYTES).read_to_string(&mut text))
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    let r: RunRecord = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{} is not a fullcar run record: {e}", path.display()))?;
    if r.format != FORMAT {
        anyhow::bail!(
            "{} is a run record of format {}; this fullcar reads format {FORMAT}",
            path.display(),
            r.format
        );
    }
    Ok(r)
}

/// The files of record `path` checked against their sizes and hashes: each
/// path resolved against the record's folder; within `reach` and a regular
/// file, read (at most one byte past its recorded size), else said why not.
pub fn verify(path: &Path, reach: Reach) -> anyhow::Result<Vec<(PathBuf, Check)>> {
    let r = read(path)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let here = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let root = here.canonicalize().unwrap_or_else(|_| here.to_path_buf());
    Ok(r.files
        .iter()
        .chain(&r.inputs)
        .map(|f| {
            let p = dir.join(&f.path);
            (p.clone(), check_one(&p, f, &root, reach))
        })
        .collect())
}

/// One recorded file checked (see [`verify`]).
fn check_one(p: &Path, f: &FileRecord, root: &Path, reach: Reach) -> Check {
    let Ok(meta) = std::fs::metadata(p) else {
        return Check::Missing;
    };
    if reach == Reach::Folder {
        let inside = p.canonicalize().is_ok_and(|c| c.starts_with(root));
        if !inside {
            return Check::Outside;
        }
    }
    if !meta.is_file() {
        return Check::NotAFile;
    }
    if meta.len() != f.bytes {
        return Check::Changed;
    }
    match sha256_file(p) {
        Ok((n, h)) if n == f.bytes && h == f.sha256 => Check::Same,
        Ok(_) => Check::Changed,
        Err(_) => Check::Missing,
    }
}
