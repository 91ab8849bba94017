//! `fullcar verify RUN.run.json`: every file a run record names, read again
//! and checked against its size and SHA-256; says which changed or are
//! missing. A record is data from anywhere: it is read with a size bound,
//! every text of it printed with control characters escaped, and only the
//! regular files inside its folder are read unless `--anywhere` is given.

use anyhow::{bail, Result};
use clap::Args;
use fullcar::output::record::{read, verify, Check, Reach};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// The run record written beside a run's main output
    #[arg(value_name = "NAME.run.json")]
    pub record: PathBuf,
    /// Also read files the record names outside its folder (an absolute
    /// path, `..`, a link out of it); without it they are listed, not read
    #[arg(long)]
    pub anywhere: bool,
}

pub fn run(args: &VerifyArgs) -> Result<()> {
    let record = read(&args.record)?;
    let reach = if args.anywhere {
        Reach::Anywhere
    } else {
        Reach::Folder
    };
    let checks = verify(&args.record, reach)?;
    let (mut bad, mut unread) = (0, 0);
    for (path, check) in &checks {
        let word = match check {
            Check::Same => "ok",
            Check::Changed => "CHANGED",
            Check::Missing => "MISSING",
            Check::NotAFile => "NOT-FILE",
            Check::Outside => "OUTSIDE",
        };
        match check {
            Check::Same => {}
            Check::Outside => unread += 1,
            _ => bad += 1,
        }
        outln!("{word:<8} {}", field(&path.display().to_string()));
    }
    let b = &record.fullcar;
    let commit = field(&b.commit.chars().take(12).collect::<String>());
    outln!(
        "run of fullcar {}{}{} started {}, identity {}",
        field(&b.version),
        if commit.is_empty() {
            String::new()
        } else {
            format!(" ({commit})")
        },
        if b.dirty { " with local changes" } else { "" },
        field(&record.started),
        field(&record.identity.hash.chars().take(16).collect::<String>())
    );
    if unread > 0 {
        outln!(
            "{unread} file{} outside the record's folder not read (give --anywhere to check {})",
            if unread == 1 { "" } else { "s" },
            if unread == 1 { "it" } else { "them" }
        );
    }
    if bad > 0 {
        bail!(
            "{bad} of {} files differ from {}",
            checks.len(),
            field(&args.record.display().to_string())
        );
    }
    outln!("all {} files as written", checks.len() - unread);
    Ok(())
}

/// A record's text as printed: every control character (a line break too)
/// escaped, so an edited record cannot forge lines or move the cursor.
fn field(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_unicode().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}
