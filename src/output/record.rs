//! Provenance and identity of runs. A run's *identity* is a SHA-256 over
//! everything that determines its results — the command, the effective
//! parameters, grids, schedule, engine and precision, record choices and a
//! format version — and nothing that does not (output paths, threads: the
//! CPU is bit-identical across threads). Checkpoints and shard manifests
//! carry it, so a resume or merge of different runs is refused with what
//! differs. A *run record* (`NAME.run.json`) says how an output was made:
//! build, command line, identity with its determinants, engines, times,
//! counts, and the size and SHA-256 of every file written and read.

use crate::model::params::{TireContact, TABLE};
use crate::model::Params;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Version of what the identity covers and of the record's layout.
pub const FORMAT: u32 = 1;

/// The SHA-256 of `bytes`, in lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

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

/// The effective parameter table: every key with its value.
pub fn params_json(p: &Params) -> Value {
    let mut m = Map::new();
    for s in TABLE {
        m.insert(s.key.into(), json!(p.get(s.key)));
    }
    m.insert(TireContact::KEY.into(), json!(p.tire_contact.name()));
    Value::Object(m)
}

/// What determines a run's results, and its hash.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Identity {
    /// SHA-256 over the format, the command and the determinants (hex).
    pub hash: String,
    /// The determinants: parameters, schedule, grids, engine.
    pub determinants: Value,
}

impl Identity {
    /// The identity of `command` run on `determinants` (a JSON object:
    /// serde_json's maps are sorted, so equal determinants hash equally).
    pub fn new(command: &str, determinants: Value) -> Identity {
        let d = json!({ "format": FORMAT, "command": command, "run": determinants });
        Identity {
            hash: sha256_hex(d.to_string().as_bytes()),
            determinants: d,
        }
    }

    /// What differs between `self` (this run) and `other` (a file's), one
    /// "key: value here, value there" each; empty when they are the same run.
    pub fn differences(&self, other: &Identity) -> Vec<String> {
        let mut out = Vec::new();
        diff("", &self.determinants, &other.determinants, &mut out);
        if out.is_empty() && self.hash != other.hash {
            out.push(format!("hash {} here, {} there", self.hash, other.hash));
        }
        out
    }

    /// Refuses `other` (the identity `file` carries) unless it is this run's.
    pub fn require_same(&self, other: &Identity, file: &Path) -> Result<(), String> {
        let d = self.differences(other);
        if d.is_empty() {
            return Ok(());
        }
        let shown: Vec<&str> = d.iter().take(6).map(String::as_str).collect();
        let more = d.len().saturating_sub(shown.len());
        Err(format!(
            "{} belongs to another run: {}{}",
            file.display(),
            shown.join("; "),
            if more > 0 {
                format!("; and {more} more")
            } else {
                String::new()
            }
        ))
    }
}

fn diff(at: &str, a: &Value, b: &Value, out: &mut Vec<String>) {
    let name = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            for k in keys {
                let null = Value::Null;
                diff(
                    &name(k),
                    x.get(k).unwrap_or(&null),
                    y.get(k).unwrap_or(&null),
                    out,
                );
            }
        }
        _ if a != b => out.push(format!(
            "{}: {} here, {} there",
            if at.is_empty() { "run" } else { at },
            short(a),
            short(b)
        )),
        _ => {}
    }
}

/// A value as a difference shows it: whole when short, else its kind.
fn short(v: &Value) -> String {
    let text = v.to_string();
    match v {
        _ if text.len() <= 48 => text,
        Value::Object(_) => "{...}".into(),
        Value::Array(_) => "[...]".into(),
        _ => {
            let cut = text.char_indices().nth(40).map_or(text.len(), |c| c.0);
            format!("{}...", &text[..cut])
        }
    }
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
}

/// Reads a run record, refusing what is not one.
pub fn read(path: &Path) -> anyhow::Result<RunRecord> {
    let text = std::fs::read_to_string(path)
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

/// The files of record `path` checked against their sizes and hashes.
pub fn verify(path: &Path) -> anyhow::Result<Vec<(PathBuf, Check)>> {
    let r = read(path)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    Ok(r.files
        .iter()
        .chain(&r.inputs)
        .map(|f| {
            let p = dir.join(&f.path);
            let check = match sha256_file(&p) {
                Ok((n, h)) if n == f.bytes && h == f.sha256 => Check::Same,
                Ok(_) => Check::Changed,
                Err(_) => Check::Missing,
            };
            (p, check)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identities_hash_their_determinants_and_say_what_differs() {
        let p = Params::default();
        let a = Identity::new("sweep", json!({"params": params_json(&p), "step": 0.001}));
        let same = Identity::new("sweep", json!({"step": 0.001, "params": params_json(&p)}));
        assert_eq!(a, same, "key order does not matter");
        let q = Params { d_n: 1.2, ..p };
        let b = Identity::new("sweep", json!({"params": params_json(&q), "step": 0.001}));
        assert_ne!(a.hash, b.hash);
        assert_eq!(
            a.differences(&b),
            vec!["run.params.d_n: 1.0 here, 1.2 there"]
        );
        let err = a.require_same(&b, Path::new("j.json")).unwrap_err();
        assert!(
            err.contains("j.json belongs to another run") && err.contains("d_n"),
            "{err}"
        );
        let c = Identity::new("basin", json!({"params": params_json(&p), "step": 0.001}));
        assert_eq!(
            a.differences(&c),
            vec!["command: \"sweep\" here, \"basin\" there"]
        );
        assert_eq!(sha256_hex(b"abc").len(), 64);
        assert!(sha256_hex(b"abc").starts_with("ba7816bf"));
    }
}
