//! `fullcar params`: the effective parameter table after config and overrides.

use crate::cli::args::ParamArgs;
use crate::cli::settings::effective_params;
use anyhow::Result;
use clap::Args;

#[derive(Debug, Args)]
pub struct ParamsArgs {
    #[command(flatten)]
    pub params: ParamArgs,
}

pub fn run(options: &ParamArgs) -> Result<()> {
    let params = effective_params(options)?;
    let rows = params.rows();
    let width = |f: fn(&(&str, String, &str, &str)) -> usize| rows.iter().map(f).max().unwrap_or(0);
    let (wk, wv, wu) = (
        width(|r| r.0.len()).max(3),
        width(|r| r.1.len()).max(5),
        width(|r| r.2.len()).max(4),
    );
    outln!("{:wk$}  {:>wv$}  {:wu$}  meaning", "key", "value", "unit");
    for (key, value, unit, meaning) in rows {
        outln!("{key:wk$}  {value:>wv$}  {unit:wu$}  {meaning}");
    }
    Ok(())
}
