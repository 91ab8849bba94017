//! Raw command-line arguments as clap parses them. Nothing here is validated
//! beyond its type; [`super::settings`] turns these into checked requests.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(
    name = "fullcar",
    version,
    about = "Nonlinear 7-DOF full-vehicle model: trajectories, ensembles and the paper's analyses",
    propagate_version = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The parameter table's options, on every command that reads it.
#[derive(Debug, Args, Clone, Default)]
#[command(next_help_heading = "Parameters")]
pub struct ParamArgs {
    /// TOML file of parameter assignments (any subset of the keys of `fullcar params`)
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Override one parameter, e.g. --set d_n=1.2 (repeatable; later wins, and wins over --config)
    #[arg(long = "set", value_name = "KEY=VALUE", allow_hyphen_values = true)]
    pub sets: Vec<String>,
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
    #[arg(long, value_name = "KIND")]
    pub road: Option<String>,
    /// iso8608: the class, A (very good) to H (very poor); sets --gd to the class's geometric mean [default: C]
    #[arg(long, value_name = "A-H", conflicts_with = "gd")]
    pub class: Option<String>,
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
    pub size: Option<String>,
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

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Integrate one vehicle and write its trajectory as CSV (and optionally a PNG)
    #[command(after_long_help = crate::cli::examples::text("simulate"))]
    Simulate(SimulateArgs),
    /// Print the effective parameter table: key, value, unit, meaning
    #[command(after_long_help = crate::cli::examples::text("params"))]
    Params(ParamsArgs),
    /// List the GPU adapters found and which one `--backend auto` would use
    #[command(after_long_help = crate::cli::examples::text("info"))]
    Info,
    /// Run a built-in ensemble of periodic and chaotic members on the CPU and the GPU and compare
    #[command(after_long_help = crate::cli::examples::text("validate"))]
    Validate(ValidateArgs),
    /// Frequency-response sweep up and/or down as a continuation (the paper's Fig. 2)
    #[command(after_long_help = crate::cli::examples::text("sweep"))]
    Sweep(SweepArgs),
    /// Poincaré map: the state once per period after transients (the paper's Fig. 3)
    #[command(after_long_help = crate::cli::examples::text("poincare"))]
    Poincare(PoincareArgs),
    /// Bifurcation diagram: Poincaré points against a parameter (the paper's Fig. 4)
    #[command(after_long_help = crate::cli::examples::text("bifurcation"))]
    Bifurcation(BifurcationArgs),
    /// Regenerate the paper's Figs. 2-4 at its settings, with CSVs and a summary
    #[command(after_long_help = crate::cli::examples::text("reproduce"))]
    Reproduce(ReproduceArgs),
    /// Largest Lyapunov exponent of one member and the verdict
    #[command(after_long_help = crate::cli::examples::text("lyapunov"))]
    Lyapunov(LyapunovArgs),
    /// A period-k orbit by Newton shooting, its 14 Floquet multipliers and its stability
    #[command(after_long_help = crate::cli::examples::text("orbit"))]
    Orbit(OrbitArgs),
    /// Pseudo-arclength continuation of a period-k orbit over a parameter, through folds, with its bifurcation points
    #[command(after_long_help = crate::cli::examples::text("continue"))]
    Continue(ContinueArgs),
    /// Print a shell completion script (e.g. `fullcar completions bash > ~/.local/share/bash-completion/completions/fullcar`)
    #[command(after_long_help = crate::cli::examples::text("completions"))]
    Completions(CompletionsArgs),
    /// Print the manual page (roff), generated from the same definitions as --help
    #[command(after_long_help = crate::cli::examples::text("man"))]
    Man,
    /// The exponent over a grid of two parameters: a chaos map
    #[command(name = "chaos-map")]
    #[command(after_long_help = crate::cli::examples::text("chaos-map"))]
    ChaosMap(ChaosMapArgs),
    /// Basins of attraction over a grid of two initial-state entries
    #[command(after_long_help = crate::cli::examples::text("basin"))]
    Basin(BasinArgs),
    /// Time the same ensemble on one CPU thread, all CPU threads and the GPU
    #[command(after_long_help = crate::cli::examples::text("bench"))]
    Bench(BenchArgs),
    /// Join the CSVs of --shard runs into the file one run would have written
    #[command(after_long_help = crate::cli::examples::text("merge"))]
    Merge(MergeArgs),
    /// Which parameter removes the chaos: every parameter scaled, each member classified
    #[command(after_long_help = crate::cli::examples::text("sensitivity"))]
    Sensitivity(SensitivityArgs),
    /// Ride comfort over speeds × road realizations × a parameter: ISO 2631-1 weighted accelerations, suspension travel, tire loads
    #[command(after_long_help = crate::cli::examples::text("ride"))]
    Ride(RideArgs),
    /// Check the files a run record (NAME.run.json) names against their hashes
    #[command(after_long_help = crate::cli::examples::text("verify"))]
    Verify(VerifyArgs),
}

#[derive(Debug, Args)]
pub struct ParamsArgs {
    #[command(flatten)]
    pub params: ParamArgs,
}

/// A ride metric a figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MetricArg {
    /// W_k-weighted RMS vertical acceleration at the seat [m/s²]
    WkSeat,
    /// W_k-weighted RMS vertical acceleration at the centre of gravity [m/s²]
    WkCg,
    /// Unweighted RMS vertical acceleration at the centre of gravity [m/s²]
    RmsCg,
    /// W_e-weighted RMS roll acceleration [rad/s²]
    WeRoll,
    /// W_e-weighted RMS pitch acceleration [rad/s²]
    WePitch,
    /// Vibration dose value at the seat [m/s^1.75]
    VdvSeat,
    /// Largest W_k-weighted acceleration at the seat [m/s²]
    PeakSeat,
    /// Largest suspension travel over the corners [m]
    TravelMax,
    /// RMS dynamic tire load over static load, the largest corner [–]
    LoadRms,
    /// Fraction of the time off the ground, the largest corner [–]
    OffGround,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct RideArgs {
    /// Speeds [m/s]: one value, or FROM:TO:COUNT (default: the road's speed, 20)
    #[arg(long, value_name = "V|FROM:TO:COUNT", allow_hyphen_values = true)]
    pub speed: Option<String>,
    /// Road realizations per speed and value: seeds --seed, --seed + 1, … (iso8608 only) [default: 8]
    #[arg(long)]
    pub realizations: Option<u32>,
    /// Vary one parameter over COUNT values: KEY=FROM:TO:COUNT
    #[arg(long, value_name = "KEY=FROM:TO:COUNT")]
    pub vary: Option<String>,
    /// The seat: metres ahead of and to the left of the centre of gravity, X,Y
    #[arg(
        long,
        value_name = "X,Y",
        default_value = "0.3,0.35",
        allow_hyphen_values = true
    )]
    pub seat: String,
    /// Seconds driven before recording, discarding the start from rest [default: 5; a bump: 0, its whole pass recorded]
    #[arg(
        long,
        value_name = "SECONDS",
        conflicts_with = "settle_distance",
        allow_hyphen_values = true
    )]
    pub settle: Option<f64>,
    /// Metres driven before recording, instead of --settle
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub settle_distance: Option<f64>,
    /// Most seconds recorded per member
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 300.0,
        allow_hyphen_values = true
    )]
    pub max_time: f64,
    /// Seconds per batch of the convergence test
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 5.0,
        allow_hyphen_values = true
    )]
    pub batch: f64,
    /// Stop a member once the batch-means relative standard error of its seat's mean-square W_k acceleration is below this (about half of it on the RMS); 0 records --max-time whole
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    pub tolerance: f64,
    /// RK4 step [s]
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_DT_MAX, allow_hyphen_values = true)]
    pub dt: f64,
    #[serde(skip)]
    /// Table to write: one row per member (speed, realization, value, metrics); the spread per speed and value beside it (NAME.summary.csv)
    #[arg(long, value_name = "FILE.csv|parquet")]
    pub out: PathBuf,
    #[serde(skip)]
    /// Format of the --out table (its name ends in .csv or .parquet to match)
    #[arg(long, value_enum, default_value_t = FormatArg::Csv)]
    pub format: FormatArg,
    #[serde(skip)]
    /// Comfort against speed (mean and spread over realizations, ISO 2631-1's comfort bands), with --vary a heat map over speed × value beside it (NAME.map.EXT)
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    #[serde(skip)]
    /// The metric --plot shows [default: wk-seat; a bump: vdv-seat]
    #[arg(long, value_enum, requires = "plot")]
    pub metric: Option<MetricArg>,
    #[serde(skip)]
    #[command(flatten)]
    pub road: RoadArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub engine: EngineArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub params: ParamArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub log: LogArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub figures: FigureArgs,
}

#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// The run record written beside a run's main output
    #[arg(value_name = "NAME.run.json")]
    pub record: PathBuf,
    /// Also read files the record names outside its folder (an absolute
    /// path, `..`, a link out of it); without it they are listed, not read
    #[arg(long)]
    pub anywhere: bool,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct SensitivityArgs {
    /// Road frequency in Hz whose response is studied (default: the config's
    /// or --set's frequency, else the paper's chaotic 3.4 Hz)
    #[arg(long, allow_hyphen_values = true)]
    pub frequency: Option<f64>,
    /// Smallest scale factor of each parameter
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    pub scale_from: f64,
    /// Largest scale factor of each parameter
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    pub scale_to: f64,
    /// Scale factors per parameter, evenly spaced in ln (an odd count around 1 includes 1)
    #[arg(long, allow_hyphen_values = true, default_value_t = 101)]
    pub count: usize,
    /// Parameters to scale, comma separated (default: every numeric key but frequency)
    #[arg(long, value_delimiter = ',', value_name = "KEY,KEY,...")]
    pub params: Vec<String>,
    /// Periods each member runs before the first test
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar::analysis::bifurcation::TRANSIENT)]
    pub transient: u32,
    /// Most periods a member may take before it is "unsettled"
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar::analysis::bifurcation::MAX_PERIODS)]
    pub max_periods: u32,
    #[serde(skip)]
    /// CSV of every member's verdict; the ranking goes beside it (.ranking.csv)
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    #[serde(skip)]
    /// Class map: one row per parameter, the scale across (PNG, SVG or PDF by the extension)
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    #[serde(skip)]
    #[command(flatten)]
    pub engine: EngineArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub common: CommonArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub figures: FigureArgs,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct MergeArgs {
    #[serde(skip)]
    /// Shard outputs (each with its .shard.json manifest beside it), any order
    #[arg(required = true, value_name = "SHARD.csv")]
    pub shards: Vec<PathBuf>,
    /// Table to write: the merged output, byte for byte the unsharded run's CSV (or that CSV as Parquet)
    #[serde(skip)]
    #[arg(long, value_name = "FILE.csv|parquet")]
    pub out: PathBuf,
    /// Format of the merged --out table (its name ends in .csv or .parquet to match)
    #[serde(skip)]
    #[arg(long, value_enum, default_value_t = FormatArg::Csv)]
    pub format: FormatArg,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BenchBackendArg {
    /// One CPU thread, all CPU threads, and the GPU when there is one
    All,
    Cpu,
    Gpu,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct BenchArgs {
    /// Ensemble sizes, comma separated
    #[arg(
        long,
        allow_hyphen_values = true,
        value_delimiter = ',',
        default_value = "1000,16000"
    )]
    pub members: Vec<usize>,
    /// Forcing periods per member (2-6 Hz, so 167-500 steps each)
    #[arg(long, allow_hyphen_values = true, default_value_t = 2)]
    pub periods: u32,
    /// Which engines to time
    #[arg(long, value_enum, default_value_t = BenchBackendArg::All)]
    pub backend: BenchBackendArg,
    /// GPU arithmetic
    #[arg(long, value_enum, default_value_t = PrecisionArg::F32)]
    pub precision: PrecisionArg,
    #[serde(skip)]
    /// CPU threads for the multi-threaded run (0: one per core)
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub threads: usize,
    /// Timed runs per row; each row reports the median run
    #[arg(long, allow_hyphen_values = true, default_value_t = 3)]
    pub repeat: u32,
    #[serde(skip)]
    /// Do not save the measured GPU/CPU crossover for `--backend auto`
    #[arg(long)]
    pub no_save: bool,
    #[serde(skip)]
    /// Also write the rows as JSON
    #[arg(long, value_name = "FILE.json")]
    pub json: Option<PathBuf>,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct LyapunovArgs {
    /// Road frequency in Hz (default: the `frequency` parameter, 3.4)
    #[arg(long, allow_hyphen_values = true)]
    pub frequency: Option<f64>,
    /// Periods run before the first test
    #[arg(long, allow_hyphen_values = true, default_value_t = 100)]
    pub transient: u32,
    /// Most periods the run may take: it stops once the class and the
    /// exponent's sign are decided, and says "undecided" if they are not by then
    #[arg(long = "max-periods", allow_hyphen_values = true, visible_alias = "periods", default_value_t = fullcar::analysis::chaos::MAX_PERIODS)]
    pub max_periods: u32,
    #[serde(skip)]
    /// Initial state entry by column name (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub initial: Vec<String>,
    #[serde(skip)]
    /// Also write the result as JSON: exponent, standard error, convergence, class, verdict
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
    /// All 14 exponents by repeated QR of the tangent vectors, on the f64 reference
    #[arg(long)]
    pub spectrum: bool,
    /// With --spectrum: forcing periods recorded after --transient
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value_t = 2000,
        requires = "spectrum"
    )]
    pub spectrum_periods: u32,
    #[serde(skip)]
    /// With --spectrum: CSV of the running exponents after each recorded period
    #[arg(long, value_name = "FILE.csv", requires = "spectrum")]
    pub trace: Option<PathBuf>,
    #[serde(skip)]
    #[command(flatten)]
    pub engine: EngineArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub common: CommonArgs,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct ChaosMapArgs {
    /// Horizontal axis: a parameter key and its grid
    #[arg(
        long,
        value_name = "KEY:FROM:TO:N",
        default_value = "frequency:0.5:15:64"
    )]
    pub x: String,
    /// Vertical axis: a parameter key and its grid
    #[arg(long, value_name = "KEY:FROM:TO:N", default_value = "d_n:0.3:2:32")]
    pub y: String,
    /// Periods each cell runs before the first test
    #[arg(long, allow_hyphen_values = true, default_value_t = 50)]
    pub transient: u32,
    /// Most periods a cell may take before its verdict is "undecided"
    #[arg(long = "max-periods", allow_hyphen_values = true, visible_alias = "periods", default_value_t = fullcar::analysis::chaos::MAP_MAX_PERIODS)]
    pub max_periods: u32,
    /// Table to write: each cell's class, exponent and its sign
    #[serde(skip)]
    #[arg(long, value_name = "FILE.csv|parquet")]
    pub out: PathBuf,
    /// Heat map of the exponent (PNG, SVG or PDF by the extension), diverging about zero (grey: cells without one)
    #[serde(skip)]
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    #[serde(skip)]
    /// Format of the --out table (its name ends in .csv or .parquet to match); the files beside it stay CSV
    #[arg(long, value_enum, default_value_t = FormatArg::Csv)]
    pub format: FormatArg,
    #[serde(skip)]
    #[command(flatten)]
    pub shard: ShardArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub checkpoint: CheckpointArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub engine: EngineArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub common: CommonArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub figures: FigureArgs,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct BasinArgs {
    /// Horizontal axis: a state entry and its grid
    #[arg(
        long,
        value_name = "STATE:FROM:TO:N",
        default_value = "z_s:-0.5:0.5:40",
        allow_hyphen_values = true
    )]
    pub x: String,
    /// Vertical axis: a state entry and its grid
    #[arg(
        long,
        value_name = "STATE:FROM:TO:N",
        default_value = "z_s_dot:-5:5:40",
        allow_hyphen_values = true
    )]
    pub y: String,
    /// Road frequency in Hz (default: the config's or --set's frequency,
    /// else 3.2 Hz, where up and down sweeps disagree)
    #[arg(long, allow_hyphen_values = true)]
    pub frequency: Option<f64>,
    #[serde(skip)]
    /// The other initial-state entries (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub initial: Vec<String>,
    /// Periods each cell runs before the first test
    #[arg(long, allow_hyphen_values = true, default_value_t = 100)]
    pub transient: u32,
    /// Poincaré points per cell kept to tell attractors apart
    #[arg(long, allow_hyphen_values = true, default_value_t = 256)]
    pub points: u32,
    /// Most periods a cell may take before it is "unsettled"
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar::analysis::bifurcation::MAX_PERIODS)]
    pub max_periods: u32,
    #[serde(skip)]
    /// Table of each cell's attractor label and class (the attractor table beside it, as CSV)
    #[arg(long, value_name = "FILE.csv|parquet")]
    pub out: PathBuf,
    /// Basin map (PNG, SVG or PDF by the extension), one colour per attractor, with its legend
    #[serde(skip)]
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    #[serde(skip)]
    #[command(flatten)]
    pub checkpoint: CheckpointArgs,
    #[serde(skip)]
    /// Format of the --out table (its name ends in .csv or .parquet to match); the files beside it stay CSV
    #[arg(long, value_enum, default_value_t = FormatArg::Csv)]
    pub format: FormatArg,
    #[serde(skip)]
    #[command(flatten)]
    pub shard: ShardArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub engine: EngineArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub common: CommonArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub figures: FigureArgs,
}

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
pub enum DirectionArg {
    Up,
    Down,
    Both,
}

/// Which state entries a bifurcation CSV writes per point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StatesArg {
    /// The seven displacements
    Displacements,
    /// All 14 entries: the displacements and their rates
    All,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContinuationArg {
    Up,
    Down,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct SweepArgs {
    /// Lowest frequency in Hz
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    pub from: f64,
    /// Highest frequency in Hz
    #[arg(long, default_value_t = 15.0, allow_hyphen_values = true)]
    pub to: f64,
    /// Frequency step in Hz
    #[arg(long, default_value_t = 0.001, allow_hyphen_values = true)]
    pub step: f64,
    /// Sweep direction: up (increasing frequency), down, or both as separate tracks
    #[arg(long, value_enum, default_value_t = DirectionArg::Both)]
    pub direction: DirectionArg,
    #[serde(skip)]
    /// Panels of the response figure, comma separated: any of z_s, phi, theta, z_ufl, z_ufr, z_url, z_urr, or `all` (default: the paper's z_s,phi,theta,z_ufl)
    #[arg(long, value_delimiter = ',', value_name = "NAME,NAME,...")]
    pub vars: Vec<String>,
    /// Periods run at each frequency before the first test (each frequency
    /// then runs until its verdict is decided)
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub transient: u32,
    /// Most periods one frequency may take before it is "unsettled"
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar::analysis::sweep::MAX_PERIODS)]
    pub max_periods: u32,
    /// Start every frequency where the previous one ended (the paper's
    /// procedure), never from the secant through the two previous settled
    /// period-1 states
    #[arg(long)]
    pub no_predictor: bool,
    /// Settle each sweep one frequency after another, as one track, instead
    /// of as windows side by side whose junctions are checked (the serial
    /// procedure; the windowed one gives its verdicts, docs/VERDICTS.md)
    #[arg(long)]
    pub serial: bool,
    /// Run COUNT sweeps at once, one per value of KEY: KEY=FROM:TO:COUNT
    #[arg(long, value_name = "KEY=FROM:TO:COUNT")]
    pub vary: Option<String>,
    /// Table to write: one row per track and frequency (jumps and bands beside it, as CSV)
    #[serde(skip)]
    #[arg(long, value_name = "FILE.csv|parquet")]
    pub out: PathBuf,
    #[serde(skip)]
    /// Response curves (or, with --vary, heat maps per direction); PNG, SVG or PDF by the extension
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    #[serde(skip)]
    /// Format of the --out table (its name ends in .csv or .parquet to match); the files beside it stay CSV
    #[arg(long, value_enum, default_value_t = FormatArg::Csv)]
    pub format: FormatArg,
    #[serde(skip)]
    #[command(flatten)]
    pub shard: ShardArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub checkpoint: CheckpointArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub engine: EngineArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub common: CommonArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub figures: FigureArgs,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct PoincareArgs {
    /// Road frequency in Hz (default: the `frequency` parameter, 3.4)
    #[arg(long, allow_hyphen_values = true)]
    pub frequency: Option<f64>,
    /// Forcing periods integrated before the first point
    #[arg(long, allow_hyphen_values = true, default_value_t = 300)]
    pub transient: u32,
    /// Poincaré points (periods recorded)
    #[arg(long, allow_hyphen_values = true, default_value_t = 500)]
    pub points: u32,
    #[serde(skip)]
    /// Initial state entry by column name (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub initial: Vec<String>,
    /// CSV file to write: one row per point
    #[serde(skip)]
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Figure of each degree of freedom's (q, q̇) points (PNG, SVG or PDF by the extension)
    #[serde(skip)]
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    #[serde(skip)]
    #[command(flatten)]
    pub engine: EngineArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub common: CommonArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub figures: FigureArgs,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct BifurcationArgs {
    /// Parameter key on the horizontal axis
    #[arg(long, default_value = "d_n")]
    pub param: String,
    /// Lowest value of --param
    #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
    pub from: f64,
    /// Highest value of --param
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    pub to: f64,
    /// Number of parameter values
    #[arg(long, allow_hyphen_values = true, default_value_t = 341)]
    pub count: usize,
    /// Periods each value runs before the first test
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar::analysis::bifurcation::TRANSIENT)]
    pub transient: u32,
    /// Poincaré points written per value (the last of its settled window)
    #[arg(long, allow_hyphen_values = true, default_value_t = 100)]
    pub points: u32,
    /// Most periods a value may take before it is "unsettled"
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar::analysis::bifurcation::MAX_PERIODS)]
    pub max_periods: u32,
    /// Start each value from where the previous one ended, in this order
    #[arg(long, value_enum)]
    pub continuation: Option<ContinuationArg>,
    /// State entries written per point: the seven displacements, or all 14 with their rates
    #[arg(long, value_enum, default_value_t = StatesArg::Displacements)]
    pub states: StatesArg,
    #[serde(skip)]
    /// Initial state entry by column name (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub initial: Vec<String>,
    /// Table to write: the settled points and class of each value
    #[serde(skip)]
    #[arg(long, value_name = "FILE.csv|parquet")]
    pub out: PathBuf,
    /// Figure of the points against the parameter, one panel per displacement (PNG, SVG or PDF by the extension)
    #[serde(skip)]
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    #[serde(skip)]
    /// Format of the --out table (its name ends in .csv or .parquet to match); the files beside it stay CSV
    #[arg(long, value_enum, default_value_t = FormatArg::Csv)]
    pub format: FormatArg,
    #[serde(skip)]
    #[command(flatten)]
    pub shard: ShardArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub checkpoint: CheckpointArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub engine: EngineArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub common: CommonArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub figures: FigureArgs,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct ReproduceArgs {
    #[serde(skip)]
    /// Output directory (created if missing)
    #[arg(long, default_value = "fullcar-out")]
    pub out: PathBuf,
    /// Sweep frequency step in Hz (the paper's 0.001; larger for a quick look)
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.001)]
    pub step: f64,
    /// Number of D_N values in the bifurcation diagram
    #[arg(long, allow_hyphen_values = true, default_value_t = 341)]
    pub count: usize,
    /// Poincaré points (Fig. 3) and per D_N value (Fig. 4 uses 100 unless fewer)
    #[arg(long, allow_hyphen_values = true, default_value_t = 500)]
    pub points: u32,
    /// Scale factors per parameter in Fig. 5 (the sensitivity study)
    #[arg(long, allow_hyphen_values = true, default_value_t = crate::cli::commands::SENSITIVITY_COUNT)]
    pub sensitivity_count: usize,
    /// Settle the sweeps one frequency after another (`sweep --serial`)
    #[arg(long)]
    pub serial: bool,
    #[serde(skip)]
    #[command(flatten)]
    pub engine: EngineArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub common: CommonArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub figures: FigureArgs,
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
#[derive(Debug, Args, Clone, serde::Serialize)]
pub struct CheckpointArgs {
    /// Write each verdict here as it is decided; the same command started
    /// again after a kill takes them up and ends with the same output
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
}

/// Running one slice of an ensemble (merge the slices with `fullcar merge`).
#[derive(Debug, Args, Clone, serde::Serialize)]
pub struct ShardArgs {
    /// Run only the K-th of N contiguous slices of the members, e.g. --shard 3/8
    #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
    pub shard: Option<String>,
}

/// How an ensemble command picks its engine.
#[derive(Debug, Args, Clone, serde::Serialize)]
pub struct EngineArgs {
    /// Which engine integrates the ensemble
    #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// GPU arithmetic (the CPU always computes in f64); f64 needs an adapter with SHADER_F64
    #[arg(long, value_enum)]
    pub precision: Option<PrecisionArg>,
    #[serde(skip)]
    /// CPU threads (0: one per core)
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub threads: usize,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct ValidateArgs {
    /// GPU arithmetic to validate
    #[arg(long, value_enum, default_value_t = PrecisionArg::F32)]
    pub precision: PrecisionArg,
    /// Initial states per parameter set
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar_defaults::PER_GROUP)]
    pub per_set: usize,
    /// Periods each member runs before the first test
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar_defaults::TRANSIENT)]
    pub transient: u32,
    /// Most periods a member may take before it is "unsettled"
    #[arg(long, allow_hyphen_values = true, default_value_t = fullcar_defaults::MAX_PERIODS)]
    pub max_periods: u32,
    #[serde(skip)]
    #[command(flatten)]
    pub run: RunArgs,
}

mod fullcar_defaults {
    use fullcar::analysis::validate as v;
    pub const PER_GROUP: usize = v::DEFAULT_PER_GROUP;
    pub const TRANSIENT: u32 = v::DEFAULT_TRANSIENT;
    pub const MAX_PERIODS: u32 = v::DEFAULT_MAX_PERIODS;
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MethodArg {
    /// Fixed-step RK4 with a whole number of steps per period
    Rk4,
    /// Adaptive Dormand-Prince 5(4) at rtol 1e-12 (the reference)
    Adaptive,
}

#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell to complete for
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct ContinueArgs {
    /// Parameter key continued
    #[arg(long, default_value = "frequency")]
    pub param: String,
    /// Start of the range: the branch starts from the orbit found here
    #[arg(long, allow_hyphen_values = true)]
    pub from: f64,
    /// End of the range (above --from)
    #[arg(long, allow_hyphen_values = true)]
    pub to: f64,
    /// The orbit's period, in forcing periods
    #[arg(long, allow_hyphen_values = true, default_value_t = 1)]
    pub period: u32,
    /// Forcing periods run from --initial at --from before the first orbit is shot for
    #[arg(long, allow_hyphen_values = true, default_value_t = 200)]
    pub transient: u32,
    #[serde(skip)]
    /// Initial state entry by column name (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub initial: Vec<String>,
    /// Largest arclength step (state in units of the orbit's size, the parameter in units of the range)
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.05)]
    pub ds_max: f64,
    /// Most points on the branch
    #[arg(long, allow_hyphen_values = true, default_value_t = 2000)]
    pub max_points: usize,
    /// At each period doubling, switch to the period-2k branch and follow it too, this many doublings deep
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub follow_doublings: u32,
    #[serde(skip)]
    /// Branch CSV to write (the bifurcation points as JSON beside it: NAME.points.json)
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    #[serde(skip)]
    /// Figure (PNG, SVG or PDF by the extension) of max |q| per degree of freedom along the branch: stable solid, unstable dashed, bifurcation points marked (with --vary: the two-parameter diagram of the bifurcation points)
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    /// Continue COUNT branches at once, one per value of another key (e.g. d_n=0.5:2:16), each Newton iteration of all of them one ensemble on --backend (monodromy by central differences, f64 only); one CSV with the key's value in its first column
    #[arg(long, value_name = "KEY=FROM:TO:COUNT")]
    pub vary: Option<String>,
    #[serde(skip)]
    #[command(flatten)]
    pub engine: EngineArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub common: CommonArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub figures: FigureArgs,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct OrbitArgs {
    /// Road frequency in Hz (default: the `frequency` parameter, 3.4)
    #[arg(long, allow_hyphen_values = true)]
    pub frequency: Option<f64>,
    /// The orbit's period, in forcing periods
    #[arg(long, allow_hyphen_values = true, default_value_t = 1)]
    pub period: u32,
    /// Forcing periods run from --initial before Newton starts
    #[arg(long, allow_hyphen_values = true, default_value_t = 200)]
    pub transient: u32,
    #[serde(skip)]
    /// Initial state entry by column name, e.g. --initial z_s=0.01 (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub initial: Vec<String>,
    /// Newton iterations allowed
    #[arg(long, allow_hyphen_values = true, default_value_t = 40)]
    pub max_iterations: u32,
    #[serde(skip)]
    /// JSON file to write (the multipliers also as CSV beside it: NAME.multipliers.csv)
    #[arg(long, value_name = "FILE.json")]
    pub out: PathBuf,
    #[serde(skip)]
    #[command(flatten)]
    pub common: CommonArgs,
}

#[derive(Debug, Args, serde::Serialize)]
pub struct SimulateArgs {
    /// Road frequency in Hz (default: the `frequency` parameter, 3.4)
    #[arg(long, allow_hyphen_values = true)]
    pub frequency: Option<f64>,
    /// Forcing periods to record
    #[arg(long, allow_hyphen_values = true, default_value_t = 50)]
    pub periods: u32,
    /// Forcing periods to integrate before recording
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub transient: u32,
    /// Write a row every K steps (every period end is always written)
    #[arg(long, allow_hyphen_values = true, default_value_t = 1)]
    pub every: u32,
    #[serde(skip)]
    /// Initial state entry by column name, e.g. --initial z_s=0.01 (repeatable; others at rest)
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub initial: Vec<String>,
    /// Integrator
    #[arg(long, value_enum, default_value_t = MethodArg::Rk4)]
    pub method: MethodArg,
    #[serde(skip)]
    /// CSV file to write
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    #[serde(skip)]
    /// Figure of the seven displacements against time (PNG, SVG or PDF by the extension)
    #[arg(long, value_name = "FILE.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    /// Speed on a road other than sine [m/s] [default: the config's [road] speed, else 20]
    #[arg(long, value_name = "M/S", allow_hyphen_values = true)]
    pub speed: Option<f64>,
    /// Seconds simulated on a road other than sine (which counts --periods)
    #[arg(
        long,
        value_name = "SECONDS",
        allow_hyphen_values = true,
        default_value_t = 10.0
    )]
    pub duration: f64,
    /// Also write the road height under each wheel, the body's accelerations, the suspension forces and the tire loads
    #[arg(long)]
    pub derived: bool,
    #[serde(skip)]
    #[command(flatten)]
    pub road: RoadArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub common: CommonArgs,
    #[serde(skip)]
    #[command(flatten)]
    pub figures: FigureArgs,
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    /// Every flag of every command says what it is (clap appends the default).
    #[test]
    fn every_flag_has_a_help_line() {
        let cli = Cli::command();
        let mut missing = Vec::new();
        let mut check = |cmd: &clap::Command, name: &str| {
            for a in cmd.get_arguments() {
                let id = a.get_id().as_str();
                if matches!(id, "help" | "version") {
                    continue;
                }
                if a.get_help().is_none() && a.get_long_help().is_none() {
                    missing.push(format!("{name} --{}", a.get_long().unwrap_or(id)));
                }
            }
        };
        check(&cli, "fullcar");
        for sub in cli.get_subcommands() {
            check(sub, sub.get_name());
        }
        assert!(missing.is_empty(), "flags without help: {missing:?}");
    }
}
