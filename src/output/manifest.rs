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
    /// Set for basin shards: their labels need every member's Poincaré points,
    /// which they keep in a raw file beside the CSV.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub basin: Option<BasinShard>,
}

/// What merging basin shards needs: the axes, and the raw member results.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BasinShard {
    pub names: (String, String),
    /// Grid values as f64 bits (exact).
    pub x: Vec<u64>,
    pub y: Vec<u64>,
}

/// `out.csv` → `out.csv.raw.json`: a basin shard's raw member results.
pub fn raw_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_os_string();
    name.push(".raw.json");
    PathBuf::from(name)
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

/// Joins shard CSVs into one file's bytes: the common header once, then each
/// shard's rows in shard order; basin shards are classified again from their
/// raw results over all members. Refuses shards of different runs, a missing
/// or repeated shard, and differing headers.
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
    if let Some(meta) = &first.basin {
        return merge_basin(&parts.iter().map(|p| p.2).collect::<Vec<_>>(), meta);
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

/// Basin shards: the members' verdicts concatenated in shard order, then
/// deduplicated exactly as a single run does.
fn merge_basin(ordered: &[&Path], meta: &BasinShard) -> Result<Vec<u8>> {
    use crate::analysis::journal::VerdictRecord;
    let mut all = Vec::new();
    for path in ordered {
        let raw = raw_path(path);
        let text = std::fs::read_to_string(&raw)
            .with_context(|| format!("cannot read {}", raw.display()))?;
        let packed: Vec<VerdictRecord> = serde_json::from_str(&text)
            .with_context(|| format!("{} is not a basin shard's raw file", raw.display()))?;
        for (i, p) in packed.iter().enumerate() {
            all.push(
                p.unpack()
                    .map_err(|e| anyhow::anyhow!("{}: member {i}: {e}", raw.display()))?,
            );
        }
    }
    if all.is_empty() {
        anyhow::bail!("merge needs at least one shard with members");
    }
    let floats = |v: &[u64]| v.iter().map(|b| f64::from_bits(*b)).collect::<Vec<_>>();
    let basin = crate::analysis::basin::Basin::classify(floats(&meta.x), floats(&meta.y), &all);
    let mut out = Vec::new();
    crate::output::csv::write_basin(&mut out, (&meta.names.0, &meta.names.1), &basin)?;
    Ok(out)
}
