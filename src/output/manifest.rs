//! Shard manifests: beside each output of a `--shard K/N` run, a small JSON
//! file saying which slice of which run it holds and what the file held
//! when written (size and SHA-256), so `fullcar merge` joins only complete,
//! untouched shards of one run, in order.

use super::record::{sha256_file, Identity, FORMAT};
use crate::analysis::shard::Shard;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// What a shard's output holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// The manifest format ([`FORMAT`]).
    pub format: u32,
    /// The whole run's identity (the same for every shard).
    pub identity: Identity,
    /// Which shard this is.
    pub shard: Shard,
    /// Members of the whole run.
    pub members: usize,
    /// The first member of this shard.
    pub first_member: usize,
    /// One past its last member.
    pub end_member: usize,
    /// Size and SHA-256 of the shard's output.
    pub bytes: u64,
    /// SHA-256 of the shard's output (hex).
    pub sha256: String,
    /// SHA-256 of a basin shard's raw file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub raw_sha256: Option<String>,
    /// The table's columns and their types, as the run declared them
    /// (absent in the manifests of older versions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<super::table::Schema>,
    /// Set for basin shards: their labels need every member's Poincaré points,
    /// which they keep in a raw file beside the CSV.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub basin: Option<BasinShard>,
}

/// What merging basin shards needs: the axes, and the raw member results.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BasinShard {
    /// The state entries on the x and y axes.
    pub names: (String, String),
    /// Grid values as f64 bits (exact).
    pub x: Vec<u64>,
    /// The y grid's values as f64 bits.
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

/// The manifest beside shard output `out`, refused if it is not one.
pub fn read_manifest(out: &Path) -> Result<Manifest> {
    let path = manifest_path(out);
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{} has no shard manifest {}", out.display(), path.display()))?;
    let m: Manifest = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a shard manifest", path.display()))?;
    if m.format != FORMAT {
        bail!(
            "{} is a manifest of format {}; this fullcar reads format {FORMAT}",
            path.display(),
            m.format
        );
    }
    Ok(m)
}

/// Refuses a shard whose manifest does not describe it: slice arithmetic
/// that does not tile the members, or a file (or raw file) whose size or
/// hash differs from what was written — truncated, edited, swapped.
fn check_shard(m: &Manifest, path: &Path, bytes: &[u8]) -> Result<()> {
    let tiles = m.shard.k >= 1
        && m.shard.k <= m.shard.n
        && m.shard
            .range(m.members)
            .is_ok_and(|r| r.start == m.first_member && r.end == m.end_member);
    if !tiles {
        bail!(
            "{}: its manifest's slice (shard {}/{}, members {}..{} of {}) is not a slice of the run",
            path.display(),
            m.shard.k,
            m.shard.n,
            m.first_member,
            m.end_member,
            m.members
        );
    }
    if bytes.len() as u64 != m.bytes || super::record::sha256_hex(bytes) != m.sha256 {
        bail!(
            "{} is not the file its shard manifest describes ({} bytes now, {} written, or its content changed): it was truncated, edited or swapped",
            path.display(),
            bytes.len(),
            m.bytes
        );
    }
    if let Some(h) = &m.raw_sha256 {
        let raw = raw_path(path);
        let now = sha256_file(&raw).with_context(|| format!("cannot read {}", raw.display()))?;
        if &now.1 != h {
            bail!(
                "{} is not the raw file its shard manifest describes: it was edited or swapped",
                raw.display()
            );
        }
    }
    Ok(())
}

/// Joins shard CSVs into one file's bytes: the common header once, then each
/// shard's rows in shard order; basin shards are classified again from their
/// raw results over all members. Refuses shards of different runs, a missing
/// or repeated shard, differing headers, and any shard that is not the file
/// its manifest describes. Returns the bytes and the run's identity.
pub fn merge(shards: &[PathBuf]) -> Result<(Vec<u8>, Identity)> {
    merge_all(shards).map(|m| (m.table, m.identity))
}

/// What merging shards gives: the table one run would have written, a basin
/// run's attractor table (the merged ids: the shards' own are local), and
/// the run's identity.
#[derive(Debug)]
pub struct Merged {
    /// The table, byte for byte the unsharded run's.
    pub table: Vec<u8>,
    /// For basin shards: the attractor table of the merged run.
    pub attractors: Option<Vec<u8>>,
    /// The run's identity.
    pub identity: Identity,
    /// The table's columns and types (for a Parquet file of it).
    pub schema: Option<super::table::Schema>,
}

/// Whether the shard at `path` is a basin's (its merge writes an attractor
/// table too); false where its manifest cannot be read (merge says why).
pub fn is_basin_shard(path: &Path) -> bool {
    read_manifest(path).is_ok_and(|m| m.basin.is_some())
}

/// [`merge`], with a basin run's attractor table.
pub fn merge_all(shards: &[PathBuf]) -> Result<Merged> {
    let mut parts: Vec<(Manifest, Vec<u8>, &Path)> = Vec::new();
    for path in shards {
        let m = read_manifest(path)?;
        let bytes =
            std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
        check_shard(&m, path, &bytes)?;
        parts.push((m, bytes, path));
    }
    let Some(first) = parts.first().map(|p| p.0.clone()) else {
        bail!("merge needs at least one shard");
    };
    for (m, _, path) in &parts {
        first
            .identity
            .require_same(&m.identity, path)
            .map_err(|e| anyhow::anyhow!("{e} (compared with {})", parts[0].2.display()))?;
        if m.shard.n != first.shard.n || m.members != first.members {
            bail!(
                "{} is shard {}/{} of {} members; {} is shard {}/{} of {}",
                path.display(),
                m.shard.k,
                m.shard.n,
                m.members,
                parts[0].2.display(),
                first.shard.k,
                first.shard.n,
                first.members
            );
        }
    }
    if let Some((_, _, path)) = parts.iter().find(|p| p.0.columns != first.columns) {
        bail!(
            "{} declares other column types from {}: they are not shards of one run",
            path.display(),
            parts[0].2.display()
        );
    }
    parts.sort_by_key(|p| p.0.shard.k);
    let ks: Vec<usize> = parts.iter().map(|p| p.0.shard.k).collect();
    if ks != (1..=first.shard.n).collect::<Vec<_>>() {
        let n = first.shard.n;
        let missing: Vec<String> = (1..=n)
            .filter(|k| !ks.contains(k))
            .map(|k| format!("{k}/{n}"))
            .collect();
        let twice: Vec<String> = ks
            .windows(2)
            .filter(|w| w[0] == w[1])
            .map(|w| format!("{}/{n}", w[0]))
            .collect();
        let mut what = Vec::new();
        if !missing.is_empty() {
            what.push(format!("shard {} missing", missing.join(", ")));
        }
        if !twice.is_empty() {
            what.push(format!("shard {} given twice", twice.join(", ")));
        }
        bail!(
            "{} (shards {ks:?} given; a complete set is 1..={n} exactly once each)",
            what.join("; ")
        );
    }
    if let Some(meta) = &first.basin {
        let ordered: Vec<&Path> = parts.iter().map(|p| p.2).collect();
        let (table, attractors) = merge_basin(&ordered, meta, first.members)?;
        return Ok(Merged {
            table,
            attractors: Some(attractors),
            identity: first.identity,
            schema: first.columns,
        });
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
    Ok(Merged {
        table: out,
        attractors: None,
        identity: first.identity,
        schema: first.columns,
    })
}

/// Basin shards: the members' verdicts concatenated in shard order, then
/// deduplicated exactly as a single run does; the table and the attractor
/// table.
fn merge_basin(ordered: &[&Path], meta: &BasinShard, members: usize) -> Result<(Vec<u8>, Vec<u8>)> {
    use crate::analysis::basin::Basin;
    let mut shards = Vec::new();
    for path in ordered {
        let raw = raw_path(path);
        let text = std::fs::read_to_string(&raw)
            .with_context(|| format!("cannot read {}", raw.display()))?;
        shards.push(
            Basin::shard_verdicts(&text).map_err(|e| anyhow::anyhow!("{}: {e}", raw.display()))?,
        );
    }
    let floats = |v: &[u64]| v.iter().map(|b| f64::from_bits(*b)).collect::<Vec<_>>();
    let basin = Basin::merge_shards(floats(&meta.x), floats(&meta.y), shards, members)?;
    let mut out = Vec::new();
    crate::output::csv::write_basin(
        &mut out,
        super::table::TableFormat::Csv,
        (&meta.names.0, &meta.names.1),
        &basin,
    )?;
    let mut attractors = Vec::new();
    crate::output::csv::write_attractors(&mut attractors, &basin)?;
    Ok((out, attractors))
}
