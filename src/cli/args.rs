//! The option groups several commands share, each defined once and
//! flattened into the commands that use it (each command's own flags are
//! beside it, in `commands/`). Nothing here is validated beyond its type;
//! [`super::settings`] turns these into checked requests.

use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// The parameter table's options, on every command that reads it.
#[derive(Debug, Args, Clone, Default, PartialEq)]
#[command(next_help_heading = "Parameters")]
pub struct ParamArgs {
    /// TOML file of parameter assignments (any subset of the keys of `fullcar params`)
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Override one parameter, e.g. --set d_n=1.2 (repeatable; later wins, and wins over --config)
    #[arg(long = "set", value_name = "KEY=VALUE", allow_hyphen_values = true, value_parser = crate::cli::values::setting_parser(), hide_possible_values = true)]
    pub sets: Vec<crate::cli::values::Setting>,
}

/// The options of every command that integrates: the parameters and the
/// rest ([`RunArgs`]).
#[derive(Debug, Args, Clone)]
pub struct CommonArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    #[command(flatten)]
    pub run: RunArgs,
}

/// The step rule and how progress is shown: the options of every command
/// that integrates, with or without the parameter table.
#[derive(Debug, Args, Clone)]
pub struct RunArgs {
    /// Largest RK4 step in seconds
    #[arg(
        long,
        default_value_t = DEFAULT_DT_MAX,
        allow_hyphen_values = true,
        help_heading = "Integration"
    )]
    pub dt_max: f64,
    /// Fewest RK4 steps per forcing period
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value_t = DEFAULT_MIN_STEPS,
        help_heading = "Integration"
    )]
    pub min_steps: u32,
    #[command(flatten)]
    pub log: LogArgs,
}

/// How a long run reports its progress on stderr.
#[derive(Debug, Args, Clone)]
#[command(next_help_heading = "Progress")]
pub struct LogArgs {
    /// No progress bar or progress lines (warnings and results still print)
    #[arg(long, short, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Also say each ensemble stage as it ends: members, periods, member-steps, engine, seconds and rate
    #[arg(long, short)]
    pub verbose: bool,
    /// When stderr is not a terminal (a batch log, a pipe): seconds between progress lines
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 60.0,
        allow_hyphen_values = true
    )]
    pub progress_every: f64,
}

/// The road kinds, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RoadKindArg {
    /// The paper's sinusoid in time
    Sine,
    /// That sinusoid in space, driven at --speed
    SineSpeed,
    /// An ISO 8608 random profile
    Iso8608,
    /// A half-sine bump
    Bump,
    /// A measured profile (--profile)
    Profile,
}

impl RoadKindArg {
    /// The library's kind.
    pub fn kind(self) -> fullcar::model::RoadKind {
        use fullcar::model::RoadKind;
        match self {
            RoadKindArg::Sine => RoadKind::Sine,
            RoadKindArg::SineSpeed => RoadKind::SineSpeed,
            RoadKindArg::Iso8608 => RoadKind::Iso8608,
            RoadKindArg::Bump => RoadKind::Bump,
            RoadKindArg::Profile => RoadKind::Profile,
        }
    }
}

/// Which tracks a bump lies across.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BumpSideArg {
    Both,
    Left,
    Right,
}

/// The road a car drives (`simulate`, `ride`): flags over the config
/// file's `[road]` table.
#[derive(Debug, Args, Clone, Default)]
#[command(next_help_heading = "Road")]
pub struct RoadArgs {
    /// The road: sine (the paper's, in time), sine-speed (that sinusoid in space, driven at --speed), iso8608 (a random profile), bump (a half-sine bump) or profile (a measured one from --profile)
    #[arg(long, value_name = "KIND", value_enum, ignore_case = true)]
    pub road: Option<RoadKindArg>,
    /// iso8608: the class, A (very good) to H (very poor); sets --gd to the class's geometric mean [default: C]
    #[arg(long, value_name = "A-H", conflicts_with = "gd")]
    #[arg(value_parser = crate::cli::values::class)]
    pub class: Option<char>,
    /// iso8608: G_d(n0), the displacement density at n0 = 0.1 cycles/m [m³]
    #[arg(long, value_name = "M3", allow_hyphen_values = true)]
    pub gd: Option<f64>,
    /// iso8608: waviness w of G_d(n) = G_d(n0)·(n/n0)^-w [–] [default: 2]
    #[arg(long, allow_hyphen_values = true)]
    pub waviness: Option<f64>,
    /// iso8608: coherence of the left and right tracks, 0 (independent) to 1 (identical) [default: 0]
    #[arg(long, allow_hyphen_values = true)]
    pub coherence: Option<f64>,
    /// iso8608: the seed of the (first) realization [default: 0]
    #[arg(long)]
    pub seed: Option<u32>,
    /// sine-speed: the wavelength [m] (amplitude and left/right phase are the parameters' amplitude and beta) [default: 10]
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub wavelength: Option<f64>,
    /// bump: height [m] [default: 0.1]
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub bump_height: Option<f64>,
    /// bump: length along the road [m] [default: 0.5]
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub bump_length: Option<f64>,
    /// bump: distance from the front wheels to the bump at the start [m] [default: 5]
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub bump_at: Option<f64>,
    /// bump: the tracks it lies across [default: both]
    #[arg(long, value_enum)]
    pub bump_side: Option<BumpSideArg>,
    /// profile: CSV of distance [m], left and right height [m] (a header row is skipped)
    #[arg(long, value_name = "FILE.csv")]
    pub profile: Option<PathBuf>,
}

/// How every figure of a command with `--plot` is drawn.
#[derive(Debug, Args, Clone, Default)]
#[command(next_help_heading = "Figures")]
pub struct FigureArgs {
    /// Size of every figure, in pixels at 100 dpi (PNG) or points (SVG, PDF), e.g. 2400x1600 (default: each figure's own)
    #[arg(long, value_name = "WxH")]
    #[arg(value_parser = crate::cli::values::size)]
    pub size: Option<crate::cli::values::Size>,
    /// Resolution of PNG figures: the same figure (text, lines, layout) drawn with DPI/100 times the pixels, and the resolution recorded in the file (SVG and PDF are vector graphics and ignore it)
    #[arg(
        long,
        value_name = "DPI",
        default_value_t = 100,
        allow_hyphen_values = true
    )]
    pub dpi: u32,
}

impl AsRef<ParamArgs> for ParamArgs {
    fn as_ref(&self) -> &ParamArgs {
        self
    }
}

impl AsRef<ParamArgs> for CommonArgs {
    fn as_ref(&self) -> &ParamArgs {
        &self.params
    }
}

/// Default largest RK4 step (s) and fewest steps per period.
pub use fullcar::integrate::grid::{DEFAULT_DT_MAX, DEFAULT_MIN_STEPS};

/// The format of a command's main table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// Comma-separated text
    Csv,
    /// Apache Parquet: typed columns (text, integers, 64-bit floats; empty fields null), snappy, loads directly in pandas, polars, pyarrow
    Parquet,
}

impl FormatArg {
    /// The library's format.
    pub fn table(self) -> fullcar::output::parquet::TableFormat {
        match self {
            FormatArg::Csv => fullcar::output::parquet::TableFormat::Csv,
            FormatArg::Parquet => fullcar::output::parquet::TableFormat::Parquet,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BackendArg {
    /// The GPU when an adapter exists and the ensemble is large enough to gain, else the CPU
    Auto,
    /// f64 on all cores (the reference)
    Cpu,
    /// wgpu compute shaders
    Gpu,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PrecisionArg {
    F32,
    F64,
}

/// Resumable runs.
#[derive(Debug, Args, Clone)]
pub struct CheckpointArgs {
    /// Write each verdict here as it is decided; the same command started
    /// again after a kill takes them up and ends with the same output
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
}

/// Running one slice of an ensemble (merge the slices with `fullcar merge`).
#[derive(Debug, Args, Clone)]
pub struct ShardArgs {
    /// Run only the K-th of N contiguous slices of the members, e.g. --shard 3/8
    #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
    #[arg(value_parser = crate::cli::values::shard)]
    pub shard: Option<fullcar::analysis::shard::Shard>,
}

/// How an ensemble command picks its engine.
#[derive(Debug, Args, Clone)]
pub struct EngineArgs {
    /// Which engine integrates the ensemble
    #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// GPU arithmetic (the CPU always computes in f64); f64 needs an adapter with SHADER_F64
    #[arg(long, value_enum)]
    pub precision: Option<PrecisionArg>,
    /// CPU threads (0: one per core)
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub threads: usize,
}

/// The options every ensemble command (sweep, bifurcation, chaos-map,
/// basin) shares after its own: the table's format, the shard and the
/// checkpoint, the engine, the parameters and integration, the figures.
#[derive(Debug, Args, Clone)]
pub struct EnsembleArgs {
    /// Format of the --out table (default: the one its name's extension says, .parquet or else CSV; the name must end to match); the files beside it stay CSV
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    #[command(flatten)]
    pub shard: ShardArgs,
    #[command(flatten)]
    pub checkpoint: CheckpointArgs,
    #[command(flatten)]
    pub engine: EngineArgs,
    #[command(flatten)]
    pub common: CommonArgs,
    #[command(flatten)]
    pub figures: FigureArgs,
}
