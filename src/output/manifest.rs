//! Shard manifests: beside each output of a `--shard K/N` run, a small JSON
//! file saying which slice it holds, so `fullcar merge` can check that the
//! shards belong together and are all there, and put them in order.

use crate::analysis::shard::Shard;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// What a shard's output holds.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// The command line of the run, less the --shard and output flags.
    pub run: String,
    pub shard: Shard,
    pub members: usize,
    pub first_member: usize,
    pub end_member: usize,
}

/// `out.csv` → `out.csv.shard.json`.
pub fn manifest_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_os_string();
    name.push(".shard.json");
    PathBuf::from(name)
}

pub fn read_manifest(out: &Path) -> Result<Manifest> {
    let path = manifest_path(out);
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{} has no shard manifest {}", out.display(), path.display()))?;
    serde_json::from_str(&text)
        .with_context(|| format!("{} is not a shard manifest", path.display()))
}

/// Concatenates shard CSVs into one file's bytes: the common header once, then
/// each shard's rows in shard order. Refuses shards of different runs, a
/// missing or repeated shard, and differing headers.
pub fn merge(shards: &[PathBuf]) -> Result<Vec<u8>> {
    let mut parts: Vec<(Manifest, Vec<u8>, &Path)> = Vec::new();
    for path in shards {
        let m = read_manifest(path)?;
        let bytes =
            std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
        parts.push((m, bytes, path));
    }
    let Some(first) = parts.first().map(|p| p.0.clone()) else {
        bail!("merge needs at least one shard");
    };
    for (m, _, path) in &parts {
        if m.run != first.run || m.shard.n != first.shard.n || m.members != first.members {
            bail!(
                "{} is a shard of another run ({}) than {}",
                path.display(),
                m.run,
                first.run
            );
        }
    }
    parts.sort_by_key(|p| p.0.shard.k);
    let ks: Vec<usize> = parts.iter().map(|p| p.0.shard.k).collect();
    if ks != (1..=first.shard.n).collect::<Vec<_>>() {
        bail!(
            "shards {ks:?} given; a complete set is 1..={} exactly once each",
            first.shard.n
        );
    }
    let mut out = Vec::new();
    let mut header: Option<&[u8]> = None;
    for (_, bytes, path) in &parts {
        let cut = bytes
            .iter()
            .position(|b| *b == b'\n')
            .map_or(bytes.len(), |i| i + 1);
        let (head, body) = bytes.split_at(cut);
        match header {
            None => {
                out.extend_from_slice(head);
                header = Some(head);
            }
            Some(h) if h != head => bail!(
                "{} has a different header from the first shard",
                path.display()
            ),
            Some(_) => {}
        }
        out.extend_from_slice(body);
    }
    Ok(out)
}
