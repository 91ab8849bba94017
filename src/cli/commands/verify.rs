//! `fullcar verify RUN.run.json`: every file a run record names, read again
//! and checked against its size and SHA-256; says which changed or are missing.

use crate::cli::args::VerifyArgs;
use anyhow::{bail, Result};
use fullcar::output::record::{read, verify, Check};

pub fn run(args: &VerifyArgs) -> Result<()> {
    let record = read(&args.record)?;
    let checks = verify(&args.record)?;
    let mut bad = 0;
    for (path, check) in &checks {
        let word = match check {
            Check::Same => "ok",
            Check::Changed => "CHANGED",
            Check::Missing => "MISSING",
        };
        if *check != Check::Same {
            bad += 1;
        }
        println!("{word:<8} {}", path.display());
    }
    let b = &record.fullcar;
    println!(
        "run of fullcar {}{}{} started {}, identity {}",
        b.version,
        if b.commit.is_empty() {
            String::new()
        } else {
            format!(" ({})", &b.commit[..b.commit.len().min(12)])
        },
        if b.dirty { " with local changes" } else { "" },
        record.started,
        &record.identity.hash[..16]
    );
    if bad > 0 {
        bail!(
            "{bad} of {} files differ from {}",
            checks.len(),
            args.record.display()
        );
    }
    println!("all {} files as written", checks.len());
    Ok(())
}
