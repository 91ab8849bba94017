//! Atomic outputs: every file is written under a temporary name beside its
//! target and renamed into place only once complete, so an interrupted or
//! failed run never leaves a half-written file and never clobbers a good one.
//! A run's files are a [`Transaction`]: reserved together before any work
//! (each target checked and its temporary file created), committed together,
//! and rolled back together if one of them cannot be put in place.
//!
//! Temporary files are named `.NAME.partial-PID.EXT` (backups of replaced
//! targets `.NAME.backup-PID.EXT`). Those of this process are removed on
//! drop and on SIGINT/SIGTERM (the binary installs the handler); those left by a
//! killed process are removed by the next run that writes the same target.

use anyhow::{bail, Context, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::lock::{lock_path, TargetLock};

/// Temporary files of this process not yet committed or removed: what a
/// signal handler removes before the process exits.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Whether this process has temporary files not yet committed or removed
/// (outputs reserved and pending).
pub fn has_live_files() -> bool {
    !live().is_empty()
}

/// Folders this process made for outputs not yet committed, deepest first:
/// removed with the temporary files if the run is interrupted (only if
/// empty).
static MADE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn made() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    MADE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Creates folder `dir` and any missing folders above it, each noted so that
/// an interrupted run leaves none of them behind empty; returns those made,
/// deepest first ([`forget_folders`] once the run's files are in place).
pub fn make_folders(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut missing = Vec::new();
    let mut at = Some(dir);
    while let Some(d) = at.filter(|d| !d.as_os_str().is_empty() && !d.exists()) {
        missing.push(d.to_path_buf());
        at = d.parent();
    }
    std::fs::create_dir_all(dir)?;
    made().extend(missing.iter().cloned());
    Ok(missing)
}

/// Folders made by [`make_folders`] that now hold the run's outputs: no
/// longer removed on an interruption.
pub fn forget_folders(dirs: &[PathBuf]) {
    made().retain(|d| !dirs.contains(d));
}

/// Removes folders made by [`make_folders`], deepest first, where empty.
pub fn remove_made_folders(dirs: &[PathBuf]) {
    for d in dirs {
        let _ = std::fs::remove_dir(d);
    }
    forget_folders(dirs);
}

/// Removes every temporary file of this process, and the empty folders it
/// made for them (for the signal handler).
pub fn remove_live_files() {
    for p in live().drain(..) {
        let _ = std::fs::remove_file(p);
    }
    for d in made().drain(..) {
        let _ = std::fs::remove_dir(d);
    }
}

fn forget(path: &Path) {
    live().retain(|p| p != path);
}

/// The directory a target lives in (`.` for a bare file name).
fn parent_dir(target: &Path) -> PathBuf {
    match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// `.NAME.KIND-PID.EXT` beside `target`: same extension, so encoders that
/// pick a format from the name still work.
fn sibling(target: &Path, kind: &str, pid: u32) -> Result<PathBuf> {
    let name = target
        .file_name()
        .with_context(|| format!("output path {} has no file name", target.display()))?
        .to_string_lossy();
    let ext = extension_of(target);
    Ok(parent_dir(target).join(format!(".{name}.{kind}-{pid}{ext}")))
}

/// `.EXT` of `target`, or nothing.
fn extension_of(target: &Path) -> String {
    target
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default()
}

/// Whether process `pid` may be alive (a leftover of a live run is not
/// touched; where the platform cannot tell, every process counts as alive).
#[cfg(not(unix))]
fn alive(_pid: u32) -> bool {
    true
}

/// Whether process `pid` is alive (a leftover of a live run is not touched).
#[cfg(unix)]
fn alive(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    // SAFETY: signal 0 only checks that the process exists.
    let rc = unsafe { libc::kill(pid, 0) };
    rc == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// Removes the temporary files and backups of `target` left by processes
/// that no longer run (a SIGKILL leaves them); returns how many. A backup
/// whose target is missing is put back instead: the killed run had moved
/// the old file aside and not yet put the new one in place.
pub fn remove_leftovers(target: &Path) -> usize {
    let Some(name) = target.file_name().map(|n| n.to_string_lossy().to_string()) else {
        return 0;
    };
    let Ok(entries) = std::fs::read_dir(parent_dir(target)) else {
        return 0;
    };
    let ext = extension_of(target);
    let mut removed = 0;
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().to_string();
        for kind in ["partial", "backup"] {
            let Some(rest) = file.strip_prefix(&format!(".{name}.{kind}-")) else {
                continue;
            };
            let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
            // Exactly `.NAME.KIND-PID.EXT`: a user's `.NAME.partial-1-notes.txt` is not ours.
            if rest[digits.len()..] != *ext {
                continue;
            }
            let Ok(pid) = digits.parse::<u32>() else {
                continue;
            };
            if pid == std::process::id() || alive(pid) {
                continue;
            }
            let restored =
                kind == "backup" && !target.exists() && std::fs::rename(e.path(), target).is_ok();
            if restored || std::fs::remove_file(e.path()).is_ok() {
                removed += 1;
            }
        }
    }
    removed
}

/// A file being written under a temporary name; [`Staged::commit`] renames it
/// into place, dropping it uncommitted removes it.
#[derive(Debug)]
pub struct Staged {
    /// Where it is written.
    pub temp: PathBuf,
    /// Where it goes on commit.
    pub target: PathBuf,
    written: bool,
    committed: bool,
    lock: Option<TargetLock>,
}

impl Staged {
    /// Reserves `target`: refuses a directory, removes leftovers of killed
    /// runs, and creates the temporary file at once — so a missing or
    /// read-only folder, or a name too long for the file system, is refused
    /// here, before any work.
    pub fn new(target: &Path) -> Result<Staged> {
        let dir = parent_dir(target);
        if !dir.is_dir() {
            bail!(
                "cannot write {}: directory {} does not exist",
                target.display(),
                dir.display()
            );
        }
        if target.is_dir() {
            bail!("cannot write {}: it is a directory", target.display());
        }
        let lock = TargetLock::take(target)?;
        remove_leftovers(target);
        let temp = sibling(target, "partial", std::process::id())?;
        File::create_new(&temp).map_err(|e| {
            let why = if e.kind() == std::io::ErrorKind::InvalidFilename {
                "the name is too long for the file system (with the temporary suffix)".to_string()
            } else {
                e.to_string()
            };
            anyhow::anyhow!("cannot write {}: {why}", target.display())
        })?;
        live().push(temp.clone());
        if lock.is_some() {
            live().push(lock_path(target));
        }
        Ok(Staged {
            temp,
            target: target.to_path_buf(),
            written: false,
            committed: false,
            lock,
        })
    }

    /// Writes the whole file through `fill` into the temporary path.
    pub fn write_with(&mut self, fill: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
        let file = File::create(&self.temp)
            .with_context(|| format!("cannot create {}", self.temp.display()))?;
        let mut w = BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        self.written = true;
        Ok(())
    }

    /// Marks the temporary file as written by someone else (an encoder given
    /// its path).
    pub fn mark_written(&mut self) {
        self.written = true;
    }

    /// Moves the finished file into place (one file alone; a run's files go
    /// through [`Transaction::commit`]).
    pub fn commit(self) -> Result<()> {
        Transaction { files: vec![self] }.commit()
    }

    fn done(&mut self) {
        self.committed = true;
        forget(&self.temp);
        self.release();
    }

    /// Lets go of the target's lock (its file removed with it).
    fn release(&mut self) {
        if self.lock.take().is_some() {
            forget(&lock_path(&self.target));
        }
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.temp);
            forget(&self.temp);
        }
        self.release();
    }
}

/// A path as a comparable key: its folder resolved, its name as given.
fn key(path: &Path) -> PathBuf {
    let dir = parent_dir(path);
    let dir = dir.canonicalize().unwrap_or(dir);
    match path.file_name() {
        Some(n) => dir.join(n),
        None => dir,
    }
}

/// The file an existing path resolves to (device and inode, through every
/// symlink), so that a link to a claimed file, or a second hard link, is
/// that file.
#[cfg(unix)]
fn file_id(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// The file an existing path resolves to (elsewhere: its canonical path).
#[cfg(not(unix))]
fn file_id(path: &Path) -> Option<PathBuf> {
    path.canonicalize().ok()
}

/// Paths a run reads or writes, each named by what it is, so that no two
/// coincide (`--checkpoint a.csv --out a.csv` is refused, not a lost file):
/// compared by the file they resolve to where it exists (`--profile
/// link.csv --out pd.csv` with `link.csv → pd.csv` is refused), else by
/// name in their resolved folder.
#[derive(Debug, Default)]
pub struct Claims {
    paths: Vec<Claim>,
}

/// One claimed path: its key, the file it resolves to, and what it is.
#[cfg(unix)]
type Claim = (PathBuf, Option<(u64, u64)>, String);

/// One claimed path: its key, the file it resolves to, and what it is.
#[cfg(not(unix))]
type Claim = (PathBuf, Option<PathBuf>, String);

impl Claims {
    /// Claims `path` for `what` (e.g. "--out"), refusing one already claimed.
    pub fn claim(&mut self, path: &Path, what: &str) -> Result<()> {
        let k = key(path);
        let id = file_id(path);
        let same = |(p, i, _): &&(_, _, String)| *p == k || (id.is_some() && *i == id);
        if let Some((_, _, other)) = self.paths.iter().find(same) {
            if other == what {
                bail!("{what} {} is given twice", path.display());
            }
            bail!(
                "{what} {} is the same file as {other}; give each its own path",
                path.display()
            );
        }
        self.paths.push((k, id, what.to_string()));
        Ok(())
    }
}

/// A run's files, committed together: each target that exists is moved
/// aside, the new file put in place; if any step fails, every file already
/// put in place is taken back and the old ones restored, so a failed run
/// leaves every earlier output exactly as it was.
#[derive(Debug, Default)]
pub struct Transaction {
    /// The files, committed in order.
    pub files: Vec<Staged>,
}

impl Transaction {
    /// Puts every file in place, or, if one step fails, takes the placed ones back and restores what they replaced.
    pub fn commit(mut self) -> Result<()> {
        if let Some(f) = self.files.iter().find(|f| !f.written) {
            bail!(
                "internal error: {} was reserved but never written",
                f.target.display()
            );
        }
        let mut placed: Vec<(usize, Option<PathBuf>)> = Vec::new();
        let mut failure = None;
        for i in 0..self.files.len() {
            match place(&self.files[i]) {
                Ok(backup) => placed.push((i, backup)),
                Err(e) => {
                    failure = Some(e);
                    break;
                }
            }
        }
        if let Some(e) = failure {
            for (i, backup) in placed.into_iter().rev() {
                let f = &self.files[i];
                let _ = std::fs::rename(&f.target, &f.temp);
                if let Some(b) = backup {
                    let _ = std::fs::rename(b, &f.target);
                }
            }
            return Err(e);
        }
        for (i, backup) in placed {
            if let Some(b) = backup {
                let _ = std::fs::remove_file(b);
            }
            self.files[i].done();
        }
        Ok(())
    }
}

/// Puts one staged file in place; returns where the old target was moved.
fn place(f: &Staged) -> Result<Option<PathBuf>> {
    if f.target.is_dir() {
        bail!("cannot write {}: it is a directory", f.target.display());
    }
    let backup = if f.target.symlink_metadata().is_ok() {
        let b = sibling(&f.target, "backup", std::process::id())?;
        std::fs::rename(&f.target, &b)
            .with_context(|| format!("cannot replace {}", f.target.display()))?;
        Some(b)
    } else {
        None
    };
    if let Err(e) = std::fs::rename(&f.temp, &f.target) {
        if let Some(b) = &backup {
            let _ = std::fs::rename(b, &f.target);
        }
        return Err(anyhow::anyhow!(
            "cannot move {} to {}: {e}",
            f.temp.display(),
            f.target.display()
        ));
    }
    Ok(backup)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(s: &mut Staged, text: &str) {
        s.write_with(|w| Ok(w.write_all(text.as_bytes())?)).unwrap();
    }

    #[test]
    fn a_failed_commit_restores_every_earlier_file() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.png"));
        std::fs::write(&a, "old a").unwrap();
        let mut sa = Staged::new(&a).unwrap();
        let mut sb = Staged::new(&b).unwrap();
        write(&mut sa, "new a");
        write(&mut sb, "new b");
        // b's place becomes a non-empty directory after it was reserved: its
        // rename fails, and a must be rolled back.
        std::fs::create_dir(&b).unwrap();
        std::fs::write(b.join("x"), "x").unwrap();
        let err = Transaction {
            files: vec![sa, sb],
        }
        .commit()
        .unwrap_err();
        assert!(err.to_string().contains("b.png"), "{err}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        let names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
    }

    #[test]
    fn a_good_commit_replaces_and_leaves_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.csv");
        std::fs::write(&a, "old").unwrap();
        let mut s = Staged::new(&a).unwrap();
        write(&mut s, "new");
        s.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        assert!(live().is_empty() || !live().iter().any(|p| p.starts_with(dir.path())));
    }

    #[test]
    fn an_unwritten_file_is_not_committed() {
        let dir = tempfile::tempdir().unwrap();
        let s = Staged::new(&dir.path().join("a.csv")).unwrap();
        assert!(s
            .commit()
            .unwrap_err()
            .to_string()
            .contains("never written"));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn leftovers_of_dead_processes_are_removed_and_live_ones_kept() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.csv");
        // pid 4194304 is above Linux's largest pid: never alive.
        let dead = dir.path().join(".a.csv.partial-4194304.csv");
        let mine = sibling(&a, "partial", std::process::id()).unwrap();
        std::fs::write(&dead, "x").unwrap();
        std::fs::write(&mine, "x").unwrap();
        // a backup whose target is missing is the old file: it goes back.
        let backup = dir.path().join(".a.csv.backup-4194304.csv");
        std::fs::write(&backup, "old").unwrap();
        assert_eq!(remove_leftovers(&a), 2);
        assert!(!dead.exists() && mine.exists() && !backup.exists());
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old");
    }

    #[test]
    fn targets_are_checked_before_any_work() {
        let dir = tempfile::tempdir().unwrap();
        let long = dir.path().join(format!("{}.csv", "x".repeat(250)));
        let err = Staged::new(&long).unwrap_err().to_string();
        assert!(err.contains("too long"), "{err}");
        let err = Staged::new(dir.path()).unwrap_err().to_string();
        assert!(err.contains("directory"), "{err}");
        let err = Staged::new(&dir.path().join("no/such.csv"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("does not exist"), "{err}");
        let mut claims = Claims::default();
        claims.claim(&dir.path().join("a.csv"), "--out").unwrap();
        let same = dir.path().join(".").join("a.csv");
        let err = claims.claim(&same, "--checkpoint").unwrap_err().to_string();
        assert!(err.contains("same file as --out"), "{err}");
    }
}
