//! One advisory lock per output target, held from its reservation to its
//! commit, so that two runs writing one file cannot interleave: the second
//! is refused at once, naming the first (its process and command line).
//!
//! The lock is an exclusive `flock` on `.NAME.lock` beside the target,
//! which holds the holder's description. The holder removes the file while
//! still holding the lock; a run that locked a file since removed (the
//! holder ended between its open and its lock) sees that the path no longer
//! names its file and tries again. A killed holder's lock is released by
//! the system; its file is taken over by the next run. Where the file
//! system has no locks, the target is written unlocked.

use anyhow::{bail, Result};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The held lock of one target; dropping it removes the lock file and
/// releases the lock.
#[derive(Debug)]
pub struct TargetLock {
    path: PathBuf,
    file: File,
}

/// How many times a lock whose file was removed under it is tried again.
const RETRIES: usize = 8;

/// The longest holder description read back from a lock file.
const HOLDER_BYTES: u64 = 512;

impl TargetLock {
    /// Takes the lock of `target`, or refuses naming the run that holds it.
    /// `None` where the file system does not support locks.
    pub fn take(target: &Path) -> Result<Option<TargetLock>> {
        let path = lock_path(target);
        for _ in 0..RETRIES {
            let mut file = match OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
            {
                Ok(f) => f,
                Err(_) => return Ok(None),
            };
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let holder = read_holder(&mut file);
                    bail!(
                        "cannot write {}: another fullcar run is writing it ({holder}); \
                         wait for it to end or give another path",
                        target.display()
                    );
                }
                Err(TryLockError::Error(_)) => return Ok(None),
            }
            if !names_file(&path, &file) {
                continue;
            }
            let _ = file.set_len(0);
            let _ = file.write_all(holder().as_bytes());
            return Ok(Some(TargetLock { path, file }));
        }
        bail!(
            "cannot write {}: its lock {} keeps changing hands",
            target.display(),
            path.display()
        )
    }
}

impl Drop for TargetLock {
    fn drop(&mut self) {
        // Removed while held, so no other run can lock the removed file
        // and believe it holds the target.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

/// `.NAME.lock` beside `target`.
pub fn lock_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().to_string());
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    dir.join(format!(".{name}.lock"))
}

/// This process as a holder: its id and command line (escaped, bounded).
fn holder() -> String {
    let line: Vec<String> = std::env::args().collect();
    let line: String = line
        .join(" ")
        .chars()
        .map(|c| if c.is_control() { '?' } else { c })
        .take(200)
        .collect();
    format!("pid {}: {line}", std::process::id())
}

/// What a lock file says of its holder, bounded and with controls replaced.
fn read_holder(file: &mut File) -> String {
    let mut text = String::new();
    let _ = file.rewind();
    let _ = file.take(HOLDER_BYTES).read_to_string(&mut text);
    let text: String = text
        .trim()
        .chars()
        .map(|c| if c.is_control() { '?' } else { c })
        .collect();
    if text.is_empty() {
        "a run that has not yet said who it is".to_string()
    } else {
        text
    }
}

/// Whether `path` still names the open `file` (it was not removed and
/// re-created between the open and the lock).
#[cfg(unix)]
fn names_file(path: &Path, file: &File) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(path), file.metadata()) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Whether `path` still names the open `file` (elsewhere: that it exists).
#[cfg(not(unix))]
fn names_file(path: &Path, _file: &File) -> bool {
    path.exists()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_writer_is_refused_naming_the_first_and_the_lock_goes_with_the_holder() {
        let dir = std::env::temp_dir().join(format!("fullcar-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("out.csv");
        let first = TargetLock::take(&target).unwrap().expect("locks work here");
        let err = TargetLock::take(&target).unwrap_err().to_string();
        assert!(err.contains("another fullcar run is writing it"), "{err}");
        assert!(
            err.contains(&format!("pid {}", std::process::id())),
            "{err}"
        );
        drop(first);
        assert!(
            !lock_path(&target).exists(),
            "the holder removes its lock file"
        );
        let again = TargetLock::take(&target).unwrap();
        assert!(again.is_some());
        drop(again);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
