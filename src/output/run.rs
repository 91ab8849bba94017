//! One command's outputs as a unit: every target claimed and reserved before
//! any work (no two the same path, each folder writable, each name short
//! enough), written under temporary names, then committed together with the
//! run record (`NAME.run.json`) that hashes them — or, if anything fails,
//! not at all, every earlier file left exactly as it was.
//!
//! **Invariant.** Nothing is written until the run succeeded: every output of
//! a command goes through one `Run`, reserved before any work and committed
//! together, named with its size and SHA-256 in the run record.

use super::atomic::{Claims, Staged, Transaction};
use super::record::{build, engines, sha256_file, FileRecord, Identity, RunRecord, FORMAT};
use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime};

/// `out.csv` → `out.run.json`.
pub fn record_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or("fullcar".into(), |s| s.to_string_lossy().to_string());
    out.with_file_name(format!("{stem}.run.json"))
}

/// A command's files in the making.
pub struct Run {
    record: Staged,
    claims: Claims,
    files: Vec<Staged>,
    inputs: Vec<PathBuf>,
    identity: Option<Identity>,
    command_line: Vec<String>,
    counts: BTreeMap<String, u64>,
    schemas: Vec<(PathBuf, super::table::Schema)>,
    threads: usize,
    started: SystemTime,
    clock: Instant,
}

impl Run {
    /// Starts a run whose record goes to `record` (claimed and reserved
    /// now); `command_line` is what the record says was run.
    pub fn start(record: &Path, command_line: Vec<String>) -> Result<Run> {
        let mut claims = Claims::default();
        claims.claim(record, "the run record")?;
        Ok(Run {
            record: Staged::new(record)?,
            claims,
            files: Vec::new(),
            inputs: Vec::new(),
            identity: None,
            command_line,
            counts: BTreeMap::new(),
            schemas: Vec::new(),
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            started: SystemTime::now(),
            clock: Instant::now(),
        })
    }

    /// Claims and reserves output `target`, given by `what` (a flag, or "the
    /// jumps file").
    pub fn stage(&mut self, target: &Path, what: &str) -> Result<()> {
        self.claims.claim(target, what)?;
        self.files.push(Staged::new(target)?);
        Ok(())
    }

    /// Claims a path the run writes outside its outputs (a checkpoint).
    pub fn claim(&mut self, path: &Path, what: &str) -> Result<()> {
        self.claims.claim(path, what)
    }

    /// Claims a file the run reads; its hash goes in the record.
    pub fn input(&mut self, path: &Path, what: &str) -> Result<()> {
        self.claims.claim(path, what)?;
        self.inputs.push(path.to_path_buf());
        Ok(())
    }

    fn staged(&mut self, target: &Path) -> Result<&mut Staged> {
        self.files
            .iter_mut()
            .find(|f| f.target == target)
            .with_context(|| format!("internal error: {} was not reserved", target.display()))
    }

    /// Writes reserved output `target` as `table`'s `rows` in `format`, and
    /// remembers its columns (a shard's manifest states them, so `merge`
    /// types a Parquet file as the run declared it).
    pub fn write_table<'r, R: 'r>(
        &mut self,
        target: &Path,
        format: super::table::TableFormat,
        table: &super::table::Table<'_, R>,
        rows: impl IntoIterator<Item = &'r R>,
    ) -> Result<()> {
        self.write(target, |w| table.write(format, w, rows))?;
        self.declare(target, table.schema());
        Ok(())
    }

    /// Remembers the columns of the table written to `target`.
    pub fn declare(&mut self, target: &Path, schema: super::table::Schema) {
        self.schemas.retain(|(p, _)| p != target);
        self.schemas.push((target.to_path_buf(), schema));
    }

    /// The columns declared for `target`, if its table declared them.
    pub fn schema_of(&self, target: &Path) -> Option<&super::table::Schema> {
        self.schemas.iter().find(|(p, _)| p == target).map(|s| &s.1)
    }

    /// Writes reserved output `target` whole through `fill`.
    pub fn write(
        &mut self,
        target: &Path,
        fill: impl FnOnce(&mut dyn Write) -> Result<()>,
    ) -> Result<()> {
        self.staged(target)?.write_with(fill)
    }

    /// The temporary path of reserved output `target`, for an encoder that
    /// writes to a path (the file counts as written).
    pub fn temp(&mut self, target: &Path) -> Result<PathBuf> {
        let s = self.staged(target)?;
        s.mark_written();
        Ok(s.temp.clone())
    }

    /// Size and SHA-256 of reserved output `target` as written so far.
    pub fn hash_of(&mut self, target: &Path) -> Result<(u64, String)> {
        let temp = self.staged(target)?.temp.clone();
        Ok(sha256_file(&temp)?)
    }

    /// Whether `target` is one of the run's outputs.
    pub fn has(&self, target: &Path) -> bool {
        self.files.iter().any(|f| f.target == target)
    }

    /// Gives the run its identity (see [`Identity`]).
    pub fn identify(&mut self, identity: Identity) {
        self.identity = Some(identity);
    }

    /// The run's identity, once given.
    pub fn identity(&self) -> Option<&Identity> {
        self.identity.as_ref()
    }

    /// Adds `n` to the count of `what` (a class or status).
    pub fn count(&mut self, what: impl Into<String>, n: u64) {
        *self.counts.entry(what.into()).or_default() += n;
    }

    fn file_record(&self, shown: &Path, actual: &Path) -> Result<FileRecord> {
        let (bytes, sha256) =
            sha256_file(actual).with_context(|| format!("cannot read {}", actual.display()))?;
        Ok(FileRecord {
            path: relative_to(&self.record.target, shown),
            bytes,
            sha256,
        })
    }

    /// Writes the record and puts every file in place, all or none.
    pub fn commit(mut self) -> Result<()> {
        let Some(identity) = self.identity.take() else {
            bail!("internal error: a run without an identity");
        };
        let files = self
            .files
            .iter()
            .map(|f| self.file_record(&f.target, &f.temp))
            .collect::<Result<Vec<_>>>()?;
        let inputs = self
            .inputs
            .iter()
            .map(|p| self.file_record(p, p))
            .collect::<Result<Vec<_>>>()?;
        let record = RunRecord {
            format: FORMAT,
            fullcar: build(),
            command_line: std::mem::take(&mut self.command_line),
            identity,
            started: humantime::format_rfc3339_seconds(self.started).to_string(),
            wall_s: self.clock.elapsed().as_secs_f64(),
            engines: engines(),
            threads: self.threads,
            counts: std::mem::take(&mut self.counts),
            inputs,
            files,
        };
        self.record
            .write_with(|w| Ok(serde_json::to_writer_pretty(w, &record)?))?;
        let mut files = std::mem::take(&mut self.files);
        files.push(self.record);
        Transaction { files }.commit()
    }
}

/// `path` as the record at `record` names it: relative to the record's
/// folder when inside it, else absolute.
fn relative_to(record: &Path, path: &Path) -> String {
    let canon = |p: &Path| {
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let dir = dir.canonicalize().unwrap_or(dir);
        dir.join(p.file_name().unwrap_or_default())
    };
    let (r, p) = (canon(record), canon(path));
    let base = r.parent().unwrap_or(Path::new("/"));
    p.strip_prefix(base)
        .map(Path::to_path_buf)
        .unwrap_or(p)
        .to_string_lossy()
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::record::{verify, Check, Reach};

    #[test]
    fn a_run_commits_its_files_with_a_record_that_verifies() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a.csv");
        let sub = dir.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        let png = sub.join("a.png");
        let mut run = Run::start(&record_path(&out), vec!["fullcar".into()]).unwrap();
        run.stage(&out, "--out").unwrap();
        run.stage(&png, "--plot").unwrap();
        assert!(run.stage(&out, "the jumps file").is_err(), "a second claim");
        run.write(&out, |w| Ok(w.write_all(b"x,y\n1,2\n")?))
            .unwrap();
        std::fs::write(run.temp(&png).unwrap(), b"png").unwrap();
        run.identify(Identity::new("test", serde_json::json!({"n": 1})));
        run.count("period-1", 2);
        run.commit().unwrap();
        let record = record_path(&out);
        let r = crate::output::record::read(&record).unwrap();
        let names: Vec<&str> = r.files.iter().map(|f| f.path.as_str()).collect();
        assert_eq!(names, ["a.csv", "sub/a.png"]);
        assert_eq!(r.counts["period-1"], 2);
        let checks = verify(&record, Reach::Folder).unwrap();
        assert!(checks.iter().all(|(_, c)| *c == Check::Same), "{checks:?}");
        std::fs::write(&out, "x,y\n1,3\n").unwrap();
        std::fs::remove_file(&png).unwrap();
        let checks: Vec<Check> = verify(&record, Reach::Folder)
            .unwrap()
            .into_iter()
            .map(|c| c.1)
            .collect();
        assert_eq!(checks, [Check::Changed, Check::Missing]);
    }
}
