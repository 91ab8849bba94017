//! Which flags the user typed, as opposed to defaults clap filled in: a flag
//! that cannot apply to what the command does is refused by name, never
//! silently dropped (the README's promise "refused, not dropped").

use anyhow::{bail, Result};
use clap::parser::ValueSource;
use clap::ArgMatches;
use std::sync::OnceLock;

static MATCHES: OnceLock<ArgMatches> = OnceLock::new();

/// Keeps the parsed command line (once, by `main`).
pub fn remember(matches: ArgMatches) {
    let _ = MATCHES.set(matches);
}

/// Whether the flag whose field is `id` (`max_periods`) was typed on the
/// command line of the subcommand run.
pub fn typed(id: &str) -> bool {
    let Some((_, sub)) = MATCHES.get().and_then(ArgMatches::subcommand) else {
        return false;
    };
    sub.ids().any(|i| i.as_str() == id) && sub.value_source(id) == Some(ValueSource::CommandLine)
}

/// Whether the subcommand run has the flag whose field is `id` at all.
pub fn has_flag(id: &str) -> bool {
    use clap::CommandFactory;
    let Some((name, _)) = MATCHES.get().and_then(ArgMatches::subcommand) else {
        return false;
    };
    let cli = super::args::Cli::command();
    cli.find_subcommand(name)
        .is_some_and(|c| c.get_arguments().any(|a| a.get_id() == id))
}

/// `max_periods` → `--max-periods`.
fn flag(id: &str) -> String {
    format!("--{}", id.replace('_', "-"))
}

/// Refuses the first of `ids` that was typed: it cannot apply because of
/// `why` (e.g. "`lyapunov --spectrum` runs --spectrum-periods on one thread").
pub fn refuse_typed(ids: &[&str], why: &str) -> Result<()> {
    if let Some(id) = ids.iter().find(|id| typed(id)) {
        bail!("{} does not apply here: {why}", flag(id));
    }
    Ok(())
}
