//! What determines a command's output, said explicitly. A run's identity
//! (`fullcar::output::record::Identity`) is computed from a command's
//! [`Determinants`] (its own flags that decide the output, by name, with
//! their values), beside what the frame adds (the effective parameters, the
//! step schedule, the engine) — never from the clap structs as a whole. Every
//! other flag is listed with the reason it is not among them
//! ([`Determined::elsewhere`]), so a new flag is a determinant or not by a
//! decision written down, and a test (`commands::determinant_tests`) fails for a flag that is
//! neither, or both.

use serde::Serialize;
use serde_json::{Map, Value};

/// A command's own determinants: flag names (clap's ids) and their values.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Determinants(Map<String, Value>);

impl Determinants {
    /// None yet.
    pub fn new() -> Determinants {
        Determinants::default()
    }

    /// Adds flag `flag` with its value.
    pub fn with(mut self, flag: &str, value: impl Serialize) -> Determinants {
        let value = serde_json::to_value(value).expect("a flag's value serialises");
        self.0.insert(flag.to_string(), value);
        self
    }

    /// The flags named.
    #[cfg(test)]
    pub fn flags(&self) -> impl Iterator<Item = &str> {
        self.0.keys().map(String::as_str)
    }

    /// As the identity's JSON object.
    pub fn into_json(self) -> Value {
        Value::Object(self.0)
    }
}

/// Implements [`Determined`] for a command's flags: `determined!(SweepArgs
/// { from, to, … } elsewhere [list, …])` names the determining fields (by
/// their flag ids) and the lists of the others with their reasons (built
/// from [`why`] and the group lists here).
macro_rules! determined {
    ($t:ty { $($flag:ident),* $(,)? } elsewhere [$($other:expr),* $(,)?]) => {
        impl $crate::cli::determinants::Determined for $t {
            fn determinants(&self) -> $crate::cli::determinants::Determinants {
                $crate::cli::determinants::Determinants::new()
                    $(.with(stringify!($flag), &self.$flag))*
            }

            #[cfg(test)]
            fn elsewhere() -> Vec<(&'static str, &'static str)> {
                #[allow(unused_imports)]
                use $crate::cli::determinants::{self as d, why};
                d::join(&[$($other),*])
            }
        }
    };
}

/// A command's flags, each a determinant or listed with why it is not.
pub trait Determined {
    /// The command's own flags that decide its output, with their values.
    fn determinants(&self) -> Determinants;

    /// Every other flag of the command (clap's id) and why it is not a
    /// determinant: an output or a figure, progress, threads (the CPU is
    /// bit-identical across them), or a flag the identity holds in another
    /// form (the effective parameters, the schedule, the engine, the parsed
    /// initial state, the built road). Checked by that test; nothing
    /// else reads it.
    #[cfg(test)]
    fn elsewhere() -> Vec<(&'static str, &'static str)>;
}

/// The parameter options (`--config`, `--set`).
#[cfg(test)]
pub fn params() -> Vec<(&'static str, &'static str)> {
    vec![("config", why::PARAMS), ("sets", why::PARAMS)]
}

/// The progress options.
#[cfg(test)]
pub fn progress() -> Vec<(&'static str, &'static str)> {
    vec![
        ("quiet", why::PROGRESS),
        ("verbose", why::PROGRESS),
        ("progress_every", why::PROGRESS),
    ]
}

/// The options of every integrating command: parameters, schedule, progress.
#[cfg(test)]
pub fn common() -> Vec<(&'static str, &'static str)> {
    let mut v = params();
    v.extend([("dt_max", why::SCHEDULE), ("min_steps", why::SCHEDULE)]);
    v.extend(progress());
    v
}

/// The engine options.
#[cfg(test)]
pub fn engine() -> Vec<(&'static str, &'static str)> {
    vec![
        ("backend", why::ENGINE),
        ("precision", why::ENGINE),
        ("threads", why::THREADS),
    ]
}

/// The figure options.
#[cfg(test)]
pub fn figures() -> Vec<(&'static str, &'static str)> {
    vec![("size", why::FIGURE), ("dpi", why::FIGURE)]
}

/// The tail of the ensemble commands: table and figure paths, the table's
/// format, shard and checkpoint.
#[cfg(test)]
pub fn ensemble_outputs() -> Vec<(&'static str, &'static str)> {
    vec![
        ("out", why::OUTPUT),
        ("plot", why::OUTPUT),
        ("format", why::OUTPUT),
        ("shard", why::SHARD),
        ("checkpoint", why::CHECKPOINT),
    ]
}

/// Every shared option of an ensemble command (`args::EnsembleArgs` with
/// `--out` and `--plot`).
#[cfg(test)]
pub fn ensemble() -> Vec<(&'static str, &'static str)> {
    join(&[ensemble_outputs(), engine(), common(), figures()])
}

/// The road options (`simulate`, `ride`), which the identity holds as the
/// road they build.
#[cfg(test)]
pub fn road() -> Vec<(&'static str, &'static str)> {
    [
        "road",
        "class",
        "gd",
        "waviness",
        "coherence",
        "seed",
        "wavelength",
        "bump_height",
        "bump_length",
        "bump_at",
        "bump_side",
        "profile",
    ]
    .into_iter()
    .map(|f| (f, why::ROAD))
    .collect()
}

/// Joins lists of flags.
#[cfg(test)]
pub fn join(parts: &[Vec<(&'static str, &'static str)>]) -> Vec<(&'static str, &'static str)> {
    parts.concat()
}

/// Why a flag is not among a command's determinants: the reasons, named once.
#[cfg(test)]
pub mod why {
    /// The effective parameters are (`--config`, `--set`, a command's own values).
    pub const PARAMS: &str = "in the identity as the effective parameters";
    /// The step schedule is (`--dt-max`, `--min-steps`).
    pub const SCHEDULE: &str = "in the identity as the step schedule";
    /// The resolved engine and precision are.
    pub const ENGINE: &str = "in the identity as the resolved engine and precision";
    /// The parsed initial state is.
    pub const INITIAL: &str = "in the identity as the parsed initial state";
    /// The built road is.
    pub const ROAD: &str = "in the identity as the road it builds";
    /// A path or a format of what is written.
    pub const OUTPUT: &str = "where or how the output is written, not what it holds";
    /// How figures are drawn.
    pub const FIGURE: &str = "a figure's look, not the data";
    /// How progress is shown.
    pub const PROGRESS: &str = "how progress is shown";
    /// Threads: the CPU engine is bit-identical across them.
    pub const THREADS: &str = "the CPU engine is bit-identical across thread counts";
    /// A shard is a slice of one run: its shards share the run's identity.
    pub const SHARD: &str = "a slice of the run, whose shards share its identity";
    /// A checkpoint journal is where verdicts are kept, not what they are.
    pub const CHECKPOINT: &str = "where verdicts are kept while the run goes on";
}
