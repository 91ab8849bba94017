//! `fullcar merge`: the shards of one run joined into the file a single run
//! would have written, byte for byte, each shard verified against its
//! manifest first (then, with `--format parquet`, converted); the run
//! record names every shard read.

use super::basin::attractors_path;
use crate::cli::args::FormatArg;
use clap::Args;
use std::path::PathBuf;

use crate::cli::pipeline::Pipeline;
use crate::cli::settings::main_targets;
use anyhow::Result;
use fullcar::output::manifest::{is_basin_shard, manifest_path, merge_all, raw_path};
use fullcar::output::parquet::write_text;
use fullcar::output::run::record_path;

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard outputs (each with its .shard.json manifest beside it), any order
    #[arg(required = true, value_name = "SHARD.csv")]
    pub shards: Vec<PathBuf>,
    /// Table to write: the merged output, byte for byte the unsharded run's CSV (or that CSV as Parquet)
    #[arg(long, value_name = "FILE.csv|parquet")]
    pub out: PathBuf,
    /// Format of the --out table (default: the one its name's extension says, .parquet or else CSV; the name must end to match)
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
}

pub fn run(args: &MergeArgs) -> Result<()> {
    let format = crate::cli::settings::out_format(args.format, &args.out);
    let mut targets = main_targets(&args.out, format.extension(), None)?;
    // Basin shards' ids are local: the merged run's attractor table is written.
    let basin = args.shards.first().is_some_and(|s| is_basin_shard(s));
    if basin {
        targets.push((attractors_path(&args.out), "the attractor table".into()));
    }
    let mut pipe = Pipeline::single(&args.out, &targets)?;
    let run = &mut pipe.run;
    for shard in &args.shards {
        run.input(shard, "a shard")?;
        // A shard's own run record is the user's: merge never writes over it.
        run.claim(&record_path(shard), "a shard's run record")?;
        run.input(&manifest_path(shard), "a shard manifest")?;
        if raw_path(shard).exists() {
            run.input(&raw_path(shard), "a shard's raw file")?;
        }
    }
    let merged = merge_all(&args.shards)?;
    run.identify(merged.identity);
    run.write(&args.out, |w| {
        write_text(format, w, &merged.table, merged.schema.as_ref())
    })?;
    match (basin, &merged.attractors) {
        (true, Some(table)) => {
            run.write(&attractors_path(&args.out), |w| Ok(w.write_all(table)?))?
        }
        (false, None) => {}
        _ => anyhow::bail!(
            "the shards are not all of one kind (basin or not); merge the shards of one run"
        ),
    }
    run.count("shards", args.shards.len() as u64);
    pipe.finish([], || {
        errln!(
            "merged {} shards into {}",
            args.shards.len(),
            args.out.display()
        )
    })
}
