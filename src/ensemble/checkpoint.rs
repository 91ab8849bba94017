//! Why a checkpoint journal, or a shard manifest, cannot be used: typed, so
//! an engine's error carries it without naming the journal's types.

use std::path::PathBuf;

/// Why a checkpoint journal cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// A file that is not a journal, or one altered or cut.
    #[error("{} is not a usable checkpoint: {why}; remove it to start afresh", .path.display())]
    Corrupt {
        /// The journal.
        path: PathBuf,
        /// What is wrong, with its line where there is one.
        why: String,
    },
    /// The journal of another run.
    #[error("{0}; remove it or use another file")]
    OtherRun(#[from] OtherRun),
    /// The file system refused a read, write or removal.
    #[error("cannot {what} {}: {source}", .path.display())]
    Io {
        /// `read`, `write` or `remove`.
        what: &'static str,
        /// The journal.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// A file (a journal, a manifest) that belongs to another run: what
/// differs, the first six said.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{} belongs to another run: {}", .file.display(), shown(.differences))]
pub struct OtherRun {
    /// The file.
    pub file: std::path::PathBuf,
    /// Each determinant that differs, `key: here, there`.
    pub differences: Vec<String>,
}

fn shown(d: &[String]) -> String {
    let first: Vec<&str> = d.iter().take(6).map(String::as_str).collect();
    let more = d.len().saturating_sub(first.len());
    if more > 0 {
        format!("{}; and {more} more", first.join("; "))
    } else {
        first.join("; ")
    }
}
