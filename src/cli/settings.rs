//! Second layer of the CLI: raw arguments validated into real objects — the
//! effective parameter set, the step grid, initial states — with messages that
//! name the offending value.

use super::args::{CommonArgs, ParamArgs, PrecisionArg};
use anyhow::{bail, Result};
use fullcar::ensemble::Precision;
use fullcar::integrate::StepGrid;
use fullcar::model::{Params, State};
use std::path::Path;

/// The step rule of `--dt-max` and `--min-steps`, after `transient` periods.
pub fn steps(common: &CommonArgs, transient: u32) -> fullcar::analysis::Steps {
    fullcar::analysis::Steps::new(common.run.dt_max, common.run.min_steps, transient)
}

/// The parameter options as a run resolves them, once: the config file
/// read and parsed a single time (its `[road]`, its keys, its values), then
/// each `--set` in order, the result validated. Every later question — the
/// effective parameters, where a key got its value, the config's road — is
/// answered from this one value, so a file edited mid-run cannot give one
/// answer here and another there.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The effective parameters.
    pub params: Params,
    /// The config file's `[road]`, if it has one.
    pub road: Option<fullcar::model::RoadSpec>,
    /// The keys the config file assigns.
    config_keys: Vec<&'static str>,
}

/// A refusal of the config file's `[road]` (the file and the road), said
/// before its values are read.
type RoadCheck = dyn Fn(&Path, &fullcar::model::RoadSpec) -> Result<()>;

impl Resolved {
    fn build(options: &ParamArgs, check: &RoadCheck) -> Result<Resolved> {
        use fullcar::model::config::{apply_toml, keys_of_toml, read_config, road_of_toml};
        let mut params = Params::default();
        let (mut road, mut config_keys) = (None, Vec::new());
        if let Some(path) = &options.config {
            let text = read_config(path)?;
            road = road_of_toml(&text, path)?;
            if let Some(r) = &road {
                check(path, r)?;
            }
            apply_toml(&text, path, &mut params)?;
            config_keys = keys_of_toml(&text, path)?;
        }
        for s in &options.sets {
            params
                .set(
                    &s.key,
                    &fullcar::model::params::Value::Text(s.value.clone()),
                )
                .map_err(|e| match e {
                    fullcar::model::params::ParamError::StateEntry { .. } => {
                        anyhow::anyhow!("override `{s}`: {e}; give it as --initial {s}")
                    }
                    e => anyhow::anyhow!("override `{s}`: {e}"),
                })?;
        }
        params.validate()?;
        Ok(Resolved {
            params,
            road,
            config_keys,
        })
    }
}

/// The run's [`Resolved`] parameter options (built on first use; the same
/// options are resolved once per process).
pub fn resolved(options: &ParamArgs) -> Result<std::sync::Arc<Resolved>> {
    resolved_checking(options, &|_, _| Ok(()))
}

/// [`resolved`], the config's `[road]` put to `check` first (on every call,
/// the cached one too).
fn resolved_checking(options: &ParamArgs, check: &RoadCheck) -> Result<std::sync::Arc<Resolved>> {
    type Cache = Option<(ParamArgs, std::sync::Arc<Resolved>)>;
    static CACHE: std::sync::Mutex<Cache> = std::sync::Mutex::new(None);
    let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((o, r)) = cache.as_ref().filter(|(o, _)| o == options) {
        if let (Some(path), Some(road)) = (&o.config, &r.road) {
            check(path, road)?;
        }
        return Ok(r.clone());
    }
    let r = std::sync::Arc::new(Resolved::build(options, check)?);
    *cache = Some((options.clone(), r.clone()));
    Ok(r)
}

/// Defaults, then the config file, then each `--set` in order; a config
/// file whose `[road]` is not the paper's sinusoid is refused, since every
/// command but `simulate` and `ride` integrates that sinusoid.
pub fn effective_params(options: &impl AsRef<ParamArgs>) -> Result<Params> {
    let sine_only = |path: &Path, road: &fullcar::model::RoadSpec| -> Result<()> {
        if road.kind != fullcar::model::RoadKind::Sine {
            bail!(
                "config file {}: [road] kind = \"{}\" applies to `simulate` and `ride`; this command integrates the paper's sinusoid (kind = \"sine\")",
                path.display(),
                road.kind.name()
            );
        }
        Ok(())
    };
    Ok(resolved_checking(options.as_ref(), &sine_only)?.params)
}

/// [`effective_params`] for a command that drives any road.
pub fn effective_params_on_road(options: &ParamArgs) -> Result<Params> {
    Ok(resolved(options)?.params)
}

/// Where parameter `key` got a value before the command's own flags: the
/// config file (named) or a `--set` (as typed), the last that set it.
pub fn given(options: &ParamArgs, key: &str) -> Result<Option<String>> {
    let mut source = None;
    if let Some(path) = &options.config {
        if resolved(options)?.config_keys.contains(&key) {
            source = Some(format!("config file {}", path.display()));
        }
    }
    for s in &options.sets {
        if fullcar::model::params::resolve(&s.key) == Some(key) {
            source = Some(format!("--set {s}"));
        }
    }
    Ok(source)
}

/// A command's own value of parameter `key` (its flag `flag`), met with the
/// config file and `--set` by one rule: the flag, when given, wins, and a
/// different value given before it is said on stderr; without the flag, the
/// config's or `--set`'s value holds; without either, the command's
/// `default` (none: the parameter table's).
pub fn own_value(
    params: &mut Params,
    options: &ParamArgs,
    (key, flag): (&str, &str),
    value: Option<f64>,
    default: Option<f64>,
) -> Result<()> {
    use fullcar::model::params::Value;
    let source = given(options, key)?;
    let chosen = match (value, &source) {
        (Some(v), Some(src)) => {
            let before = params.get(key).unwrap_or(f64::NAN);
            if before != v {
                errln!("note: {flag} {v} is used for {key}, not {before} of {src}");
            }
            Some(v)
        }
        (Some(v), None) => Some(v),
        (None, Some(_)) => None,
        (None, None) => default,
    };
    if let Some(v) = chosen {
        params
            .set(key, &Value::Number(v))
            .map_err(|e| anyhow::anyhow!("{flag} {v}: {e}"))?;
    }
    Ok(())
}

/// `--frequency` (`value`) met with the config's and `--set`'s frequency by
/// [`own_value`]'s rule; `default` where neither gives one (none: the
/// parameter table's).
pub fn frequency_flag(
    params: &mut Params,
    options: &ParamArgs,
    value: Option<f64>,
    default: Option<f64>,
) -> Result<()> {
    own_value(
        params,
        options,
        ("frequency", "--frequency"),
        value,
        default,
    )
}

/// For a parameter `key` the command varies itself (`how`, e.g. "sweep
/// varies frequency from --from to --to"): a `--set` of it is refused, since
/// it could not apply; a config file's value of it is not used, and said so.
pub fn varied_key(options: &ParamArgs, key: &str, how: &str) -> Result<()> {
    match given(options, key)? {
        Some(src) if src.starts_with("--set") => {
            bail!("{src}: {how}, so a fixed {key} cannot apply; drop the --set")
        }
        Some(src) => {
            errln!("note: {key} of {src} is not used: {how}");
            Ok(())
        }
        None => Ok(()),
    }
}

/// The step grid at `frequency` from `--dt-max` and `--min-steps`.
pub fn step_grid(common: &CommonArgs, frequency: f64) -> Result<StepGrid> {
    StepGrid::new(frequency, common.run.dt_max, common.run.min_steps).map_err(schedule_error)
}

/// A sweep's bounds, by their flags.
pub const SWEEP_FLAGS: fullcar::analysis::grid::RangeNames = fullcar::analysis::grid::RangeNames {
    from: "--from",
    to: "--to",
    step: "--step",
};

/// A step grid refused, said by the flags that set it.
pub fn schedule_error(e: fullcar::integrate::grid::GridError) -> anyhow::Error {
    use fullcar::integrate::grid::GridError;
    match e {
        GridError::DtMax(v) => anyhow::anyhow!("--dt-max = {v} must be finite and > 0"),
        GridError::MinSteps(v) => anyhow::anyhow!("--min-steps = {v} must be at least 1"),
        GridError::TooMany(n) => anyhow::anyhow!(
            "{n} steps per period is too many (--dt-max too small for this frequency)"
        ),
        e => e.into(),
    }
}

/// The index of a state entry named on the command line by `flag`, or an
/// error naming it and the nearest valid name.
pub fn state_entry(flag: &str, name: &str) -> Result<usize> {
    fullcar::model::state::state_entry(name).map_err(|e| anyhow::anyhow!("{flag}: {e}"))
}

/// A state at rest with the entries named by `--initial NAME=VALUE` set
/// (later assignments win).
pub fn initial_state(entries: &[crate::cli::values::Entry]) -> Result<State> {
    let mut y = [0.0; fullcar::model::STATE_LEN];
    for e in entries {
        y[e.index] = e.value;
    }
    Ok(y)
}

/// Refuses an output path whose extension is not `ext`.
pub fn require_extension(path: &Path, flag: &str, ext: &str) -> Result<()> {
    let Some(name) = path.file_name().map(|n| n.to_string_lossy()) else {
        bail!(
            "{flag} {} names no file (give a name ending in .{ext})",
            path.display()
        );
    };
    if path.as_os_str().to_string_lossy().ends_with('/') {
        bail!(
            "{flag} {} names a folder (give a file name ending in .{ext})",
            path.display()
        );
    }
    if name.eq_ignore_ascii_case(&format!(".{ext}")) {
        bail!("{flag} {} has no name before .{ext}", path.display());
    }
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case(ext) => Ok(()),
        _ => bail!("{flag} {} must end in .{ext}", path.display()),
    }
}

/// `--plot`'s name, ending in .png, .svg or .pdf (the figure's format).
pub fn require_figure(path: &Path) -> Result<()> {
    let exts = fullcar::output::plot::EXTENSIONS;
    if fullcar::output::plot::Format::of(path).is_none() {
        bail!(
            "--plot {} must end in .{} (the figure's format)",
            path.display(),
            exts.join(", .")
        );
    }
    let ext = path
        .extension()
        .map_or(String::new(), |e| e.to_string_lossy().to_string());
    require_extension(path, "--plot", &ext)
}

/// Refuses a settling budget (`--max-periods`) that leaves no room for the
/// first test after the transient.
pub fn check_budget(policy: &fullcar::analysis::settle::Policy) -> Result<()> {
    if policy.max_periods < policy.steps.transient.saturating_add(policy.first) {
        bail!(
            "--max-periods {} leaves no room for the first test after --transient {} and {} periods",
            policy.max_periods,
            policy.steps.transient,
            policy.first
        );
    }
    Ok(())
}

/// Most cells a two-axis grid may have (sharded or not): the cell index
/// arithmetic stays well inside `usize`.
pub const MAX_CELLS: usize = 1 << 40;

/// The cells of an `nx` × `ny` grid (`--x`, `--y`), refused beyond [`MAX_CELLS`].
pub fn grid_cells(nx: usize, ny: usize) -> Result<usize> {
    match nx.checked_mul(ny).filter(|&n| n <= MAX_CELLS) {
        Some(n) => Ok(n),
        None => bail!("--x {nx} and --y {ny} make more than {MAX_CELLS} cells; use a coarser grid"),
    }
}

/// Refuses a count that must be at least 1.
pub fn require_positive(flag: &str, value: u32) -> Result<()> {
    if value == 0 {
        bail!("{flag} = 0 must be at least 1");
    }
    Ok(())
}

pub fn precision(arg: PrecisionArg) -> Precision {
    match arg {
        PrecisionArg::F32 => Precision::F32,
        PrecisionArg::F64 => Precision::F64,
    }
}

/// The member range of `--shard K/N` for `total` members (all of them without
/// the flag); a sharded run draws no figure, since the figure needs all shards.
pub fn shard_range(
    args: &super::args::ShardArgs,
    total: usize,
    plot: Option<&Path>,
) -> Result<Option<(fullcar::analysis::shard::Shard, std::ops::Range<usize>)>> {
    let Some(shard) = args.shard else {
        return Ok(None);
    };
    if plot.is_some() {
        bail!("--plot cannot be used with --shard: merge the shards, then plot from the merged CSV's run");
    }
    let range = shard.range(total).map_err(|e| anyhow::anyhow!("--{e}"))?;
    Ok(Some((shard, range)))
}

/// The member range of `--shard K/N`, if given.
pub type ShardRange = (fullcar::analysis::shard::Shard, std::ops::Range<usize>);

/// What a command writes: each target with what names it (a flag, or "the
/// jumps file"), all reserved before any work.
pub type Targets = Vec<(std::path::PathBuf, String)>;

/// The format of `--format` for the table `--out`, refused with shards in
/// Parquet (shards are CSV, joined byte for byte by `fullcar merge`, which
/// writes Parquet itself).
pub fn table_format(
    format: Option<super::args::FormatArg>,
    out: &Path,
    sharded: bool,
) -> Result<fullcar::output::parquet::TableFormat> {
    let table = out_format(format, out);
    if sharded && table == fullcar::output::parquet::TableFormat::Parquet {
        bail!("--format parquet cannot be used with --shard: write the shards as CSV and give `fullcar merge --format parquet`");
    }
    Ok(table)
}

/// The table format: `--format` where typed, else the one `--out`'s
/// extension names (`.parquet`; anything else is CSV), as `--plot` goes by
/// its extension.
pub fn out_format(
    format: Option<super::args::FormatArg>,
    out: &Path,
) -> fullcar::output::parquet::TableFormat {
    use fullcar::output::parquet::TableFormat;
    let named = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"));
    match (format, named) {
        (Some(f), _) => f.table(),
        (None, true) => TableFormat::Parquet,
        (None, false) => TableFormat::Csv,
    }
}

/// The road of the config file's `[road]` table (or the default of kind
/// `kind`) with the flags of `road` over it, and `speed` where given.
pub fn road_spec(
    options: &ParamArgs,
    road: &super::args::RoadArgs,
    kind: fullcar::model::RoadKind,
    speed: Option<f64>,
) -> Result<fullcar::model::RoadSpec> {
    use fullcar::model::road::{BumpSide, RoadKind, RoadSpec};
    let from_config = match &options.config {
        Some(_) => resolved(options)?.road.clone(),
        None => None,
    };
    let mut spec = from_config.unwrap_or(RoadSpec {
        kind,
        ..RoadSpec::default()
    });
    if let Some(k) = road.road {
        spec.kind = k.kind();
    }
    if let Some(c) = road.class {
        spec.set_class(&c.to_string())?;
    }
    if let Some(g) = road.gd {
        spec.gd = g;
        spec.class = None;
    }
    let set = |slot: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *slot = v;
        }
    };
    set(&mut spec.waviness, road.waviness);
    set(&mut spec.coherence, road.coherence);
    set(&mut spec.wavelength, road.wavelength);
    set(&mut spec.bump_height, road.bump_height);
    set(&mut spec.bump_length, road.bump_length);
    set(&mut spec.bump_at, road.bump_at);
    set(&mut spec.speed, speed);
    if let Some(seed) = road.seed {
        spec.seed = seed as u64;
    }
    if let Some(side) = road.bump_side {
        spec.bump_side = match side {
            super::args::BumpSideArg::Both => BumpSide::Both,
            super::args::BumpSideArg::Left => BumpSide::Left,
            super::args::BumpSideArg::Right => BumpSide::Right,
        };
    }
    if let Some(p) = &road.profile {
        spec.profile = Some(p.clone());
    }
    // Settings of another kind are refused rather than ignored.
    let given = |name: &str, on: bool| on.then(|| name.to_string());
    let foreign: Vec<String> = match spec.kind {
        RoadKind::Iso8608 => vec![],
        _ => [
            given("--class", road.class.is_some()),
            given("--gd", road.gd.is_some()),
            given("--waviness", road.waviness.is_some()),
            given("--coherence", road.coherence.is_some()),
            given("--seed", road.seed.is_some()),
        ]
        .into_iter()
        .flatten()
        .collect(),
    }
    .into_iter()
    .chain(
        (spec.kind != RoadKind::SineSpeed)
            .then(|| given("--wavelength", road.wavelength.is_some()))
            .flatten(),
    )
    .chain(if spec.kind == RoadKind::Bump {
        vec![]
    } else {
        [
            given("--bump-height", road.bump_height.is_some()),
            given("--bump-length", road.bump_length.is_some()),
            given("--bump-at", road.bump_at.is_some()),
            given("--bump-side", road.bump_side.is_some()),
        ]
        .into_iter()
        .flatten()
        .collect()
    })
    .chain(
        (spec.kind != RoadKind::Profile)
            .then(|| given("--profile", road.profile.is_some()))
            .flatten(),
    )
    .collect();
    if !foreign.is_empty() {
        bail!(
            "{} {} not apply to road {}",
            foreign.join(", "),
            if foreign.len() == 1 { "does" } else { "do" },
            spec.kind.name()
        );
    }
    if spec.kind == RoadKind::Profile && spec.profile.is_none() {
        bail!("road profile needs its measured profile: --profile FILE.csv (distance, left, right in metres)");
    }
    spec.validate()?;
    Ok(spec)
}

/// `--out` (ending in `.ext`) and `--plot` (`.png`, `.svg` or `.pdf`), checked.
pub fn main_targets(out: &Path, ext: &str, plot: Option<&Path>) -> Result<Targets> {
    require_extension(out, "--out", ext)?;
    let mut t = vec![(out.to_path_buf(), "--out".to_string())];
    if let Some(p) = plot {
        require_figure(p)?;
        t.push((p.to_path_buf(), "--plot".to_string()));
    }
    Ok(t)
}
