//! `fullcar merge`: the shards of one run joined into the file a single run
//! would have written, byte for byte.

use crate::cli::args::MergeArgs;
use crate::cli::settings::require_extension;
use crate::output::atomic::Staged;
use crate::output::manifest::merge;
use anyhow::Result;

pub fn run(args: &MergeArgs) -> Result<()> {
    require_extension(&args.out, "--out", "csv")?;
    let staged = Staged::new(&args.out)?;
    let bytes = merge(&args.shards)?;
    staged.write_with(|w| Ok(w.write_all(&bytes)?))?;
    staged.commit()?;
    eprintln!(
        "merged {} shards into {}",
        args.shards.len(),
        args.out.display()
    );
    Ok(())
}
