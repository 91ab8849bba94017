//! `fullcar merge`: the shards of one run joined into the file a single run
//! would have written, byte for byte, each shard verified against its
//! manifest first (then, with `--format parquet`, converted); the run
//! record names every shard read.

use crate::cli::args::MergeArgs;
use crate::cli::pipeline::start_run;
use crate::cli::settings::main_targets;
use anyhow::Result;
use fullcar::output::manifest::{manifest_path, merge, raw_path};
use fullcar::output::parquet::write_table;
use fullcar::output::run::record_path;

pub fn run(args: &MergeArgs) -> Result<()> {
    let mut run = start_run(
        &record_path(&args.out),
        &main_targets(&args.out, args.format.table().extension(), None)?,
    )?;
    for shard in &args.shards {
        run.input(shard, "a shard")?;
        // A shard's own run record is the user's: merge never writes over it.
        run.claim(&record_path(shard), "a shard's run record")?;
        run.input(&manifest_path(shard), "a shard manifest")?;
        if raw_path(shard).exists() {
            run.input(&raw_path(shard), "a shard's raw file")?;
        }
    }
    let (bytes, identity) = merge(&args.shards)?;
    run.identify(identity);
    run.write(&args.out, |w| {
        write_table(args.format.table(), w, |w| Ok(w.write_all(&bytes)?))
    })?;
    run.count("shards", args.shards.len() as u64);
    run.commit()?;
    errln!(
        "merged {} shards into {}",
        args.shards.len(),
        args.out.display()
    );
    Ok(())
}
