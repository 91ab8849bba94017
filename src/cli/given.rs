//! Which flags the user typed, as opposed to defaults clap filled in: a flag
//! that cannot apply to what the command does is refused by name, never
//! silently dropped (the README's promise "refused, not dropped").

use anyhow::{bail, Result};
use clap::parser::ValueSource;
use clap::ArgMatches;
use std::sync::OnceLock;

static MATCHES: OnceLock<ArgMatches> = OnceLock::new();
static FLAGS: OnceLock<Vec<String>> = OnceLock::new();

/// Keeps the parsed command line and the ids of the flags its subcommand
/// has (once, by `main`).
pub fn remember(matches: ArgMatches, flags: Vec<String>) {
    let _ = MATCHES.set(matches);
    let _ = FLAGS.set(flags);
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
    FLAGS.get().is_some_and(|f| f.iter().any(|f| f == id))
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
