//! The command line: clap definitions ([`args`]), validation of raw arguments
//! into analysis requests ([`settings`]), and the commands themselves.

#[macro_use]
pub mod say;
pub mod args;
#[macro_use]
pub mod determinants;
pub mod commands;
pub mod engines;
pub mod env;
pub mod examples;
pub mod given;
pub mod guard;
pub mod pipeline;
pub mod progress;
pub mod settings;
pub mod signals;
pub mod values;

use clap::{CommandFactory, FromArgMatches};
use std::process::ExitCode;

/// Parses the command line, runs the command and maps errors to exit codes:
/// 0 success, 1 a failed run or refused input (a flag's value of the wrong
/// shape included), 2 a malformed command line.
pub fn main() -> ExitCode {
    signals::install();
    env::configure_gpu();
    let parsed = commands::Cli::command()
        .try_get_matches()
        .and_then(|m| commands::Cli::from_arg_matches(&m).map(|cli| (cli, m)));
    let cli = match parsed {
        Ok((cli, matches)) => {
            let flags = matches
                .subcommand_name()
                .and_then(|name| commands::Cli::command().find_subcommand(name).cloned())
                .map(|c| c.get_arguments().map(|a| a.get_id().to_string()).collect())
                .unwrap_or_default();
            given::remember(matches, flags);
            cli
        }
        Err(e) if e.use_stderr() => {
            // A malformed command line (exit 2), or a flag's value refused
            // for its shape (exit 1, refused input): clap's message, which
            // names the flag and the value, user text escaped.
            let code = if values::is_refused(&e) { 1 } else { 2 };
            let mut text = e.to_string();
            if let Some(hint) = other_commands_hint(&e).or_else(|| unit_hint(&e)) {
                text = format!("{}\n{hint}\n", text.trim_end());
            }
            let lines: Vec<String> = text.lines().map(escape_controls).collect();
            errln!("{}", lines.join("\n"));
            return ExitCode::from(code);
        }
        Err(e) => e.exit(),
    };
    let result = commands::run(cli);
    let stream = say::finish();
    if let Err(err) = &result {
        for line in error_lines(err) {
            errln!("{line}");
        }
    }
    match (result, stream) {
        (_, Some(code)) => ExitCode::from(code),
        (Ok(()), None) => ExitCode::SUCCESS,
        (Err(_), None) => ExitCode::FAILURE,
    }
}

/// For a number given with a unit (`3.4Hz`, `20m/s`): numbers are given
/// bare, in the units the help states.
fn unit_hint(e: &clap::Error) -> Option<String> {
    use clap::error::{ContextKind, ContextValue};
    if e.kind() != clap::error::ErrorKind::ValueValidation {
        return None;
    }
    let Some(ContextValue::String(value)) = e.get(ContextKind::InvalidValue) else {
        return None;
    };
    let split = value.find(|c: char| c.is_ascii_alphabetic() && c != 'e' && c != 'E')?;
    let (number, unit) = value.split_at(split);
    let number = number.trim();
    if number.parse::<f64>().is_err() || unit.trim().is_empty() {
        return None;
    }
    let base = ["hz", "s", "m", "m/s", "deg", "rad"];
    let write = if base.contains(&unit.trim().to_ascii_lowercase().as_str()) {
        format!("write {number}, not {value}")
    } else {
        format!("give {value} as a bare number in those units")
    };
    Some(format!(
        "  hint: numbers are given without units, in those the help states (Hz, s, m, m/s): {write}"
    ))
}

/// For a flag the command does not have: which commands do have it.
fn other_commands_hint(e: &clap::Error) -> Option<String> {
    use clap::error::{ContextKind, ContextValue};
    if e.kind() != clap::error::ErrorKind::UnknownArgument {
        return None;
    }
    let Some(ContextValue::String(arg)) = e.get(ContextKind::InvalidArg) else {
        return None;
    };
    let long = arg.strip_prefix("--")?.split('=').next()?;
    let cli = commands::Cli::command();
    let names: Vec<&str> = cli.get_subcommands().map(|c| c.get_name()).collect();
    let used = std::env::args().find(|a| names.contains(&a.as_str()))?;
    let owners: Vec<String> = cli
        .get_subcommands()
        .filter(|c| c.get_name() != used)
        .filter(|c| c.get_arguments().any(|a| a.get_long() == Some(long)))
        .map(|c| format!("`{}`", c.get_name()))
        .collect();
    if owners.is_empty() {
        return None;
    }
    Some(format!(
        "note: `--{long}` is an option of {}, not of `{used}` (see `fullcar {used} --help`)",
        owners.join(", ")
    ))
}

/// An error and its causes, each said once: a cause whose text the message
/// above already includes is not repeated. Control characters (from user
/// input echoed in a message) are escaped, so they cannot move the cursor,
/// colour the terminal or forge lines.
pub fn error_lines(err: &anyhow::Error) -> Vec<String> {
    let mut said: Vec<String> = Vec::new();
    let mut lines = Vec::new();
    for (i, cause) in err.chain().enumerate() {
        let text = escape_controls(&bounded(&cause.to_string()));
        if said.iter().any(|s| s.contains(&text)) {
            continue;
        }
        lines.push(if i == 0 {
            format!("error: {text}")
        } else {
            format!("  caused by: {text}")
        });
        said.push(text);
    }
    if let Some(hint) = flag_hint(err) {
        lines.push(format!("  hint: {hint}"));
    }
    lines
}

/// The flags that would run what an engine refused, where the library's
/// error says another engine can (it names no flag itself).
pub(crate) fn flag_hint(err: &anyhow::Error) -> Option<&'static str> {
    use fullcar::ensemble::{BackendError, GpuError, Remedy};
    let e = err.chain().find_map(|c| c.downcast_ref::<BackendError>())?;
    Some(match e {
        BackendError::Refused { remedy, .. } => match remedy {
            Remedy::CpuEngine => "--backend cpu",
            Remedy::F64 => "--precision f64, or --backend cpu",
            Remedy::GpuF64 => "--precision f64",
            Remedy::F32OrCpu => "--precision f32, or --backend cpu",
            Remedy::F32OnGpu => "--backend gpu with --precision f32, or leave --precision f32 out",
        },
        BackendError::Gpu(GpuError::NoAdapter) => "--backend cpu",
        BackendError::Gpu(GpuError::NoF64 { .. }) => "--precision f32, or --backend cpu",
        _ => return None,
    })
}

/// The longest error message said whole (an echoed input can be any
/// length); the rest is counted, not printed.
pub const MAX_MESSAGE_CHARS: usize = 2000;

/// `text`, cut at [`MAX_MESSAGE_CHARS`] with how much was left out.
fn bounded(text: &str) -> String {
    let n = text.chars().count();
    if n <= MAX_MESSAGE_CHARS {
        return text.to_string();
    }
    let head: String = text.chars().take(MAX_MESSAGE_CHARS).collect();
    format!("{head}… ({} more characters)", n - MAX_MESSAGE_CHARS)
}

/// `text` with every control character written as an escape (`\u{1b}`),
/// except line breaks, which are indented so that no line of a message can
/// pass for a message of its own.
pub fn escape_controls(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            '\n' => "\n    ".to_string(),
            c if c.is_control() => c.escape_unicode().to_string(),
            c => c.to_string(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_of_any_length_is_said_in_bounded_lines() {
        let err = anyhow::anyhow!("--set {}=1", "k".repeat(1_000_000));
        let lines = error_lines(&err);
        assert_eq!(lines.len(), 1);
        assert!(
            lines[0].len() < MAX_MESSAGE_CHARS + 100,
            "{}",
            lines[0].len()
        );
        assert!(
            lines[0].ends_with("(998008 more characters)"),
            "{}",
            &lines[0][2000..]
        );
    }

    #[test]
    fn errors_are_said_once_and_controls_escaped() {
        let inner = std::io::Error::other("no such file");
        let err = anyhow::Error::new(inner).context("cannot read a.toml: no such file");
        assert_eq!(
            error_lines(&err),
            ["error: cannot read a.toml: no such file"]
        );
        let err = anyhow::anyhow!("key `d\x1b[31m\nerror: forged`").context("override");
        assert_eq!(
            error_lines(&err),
            [
                "error: override",
                "  caused by: key `d\\u{1b}[31m\n    error: forged`"
            ]
        );
    }
}
