//! The shapes of flag values, parsed where clap reads them (`value_parser`),
//! so a command receives a typed value — a grid, a shard, a size — or the
//! command line is refused naming the flag and the text. Only the shape is
//! checked here; whether a value suits the command (a key it may vary, a
//! shard its members can fill) is the command's to say. Each value keeps the
//! text it was typed as, which is what a run's identity records.

use fullcar::analysis::grid::{param_key, GridSpecError, Linspace, MAX_GRID_VALUES};
use fullcar::analysis::shard::Shard;
use serde::{Serialize, Serializer};

/// A flag's value refused for its shape: refused input (exit 1, as a value
/// the command refuses later is), said with the flag and the text — where
/// clap's own refusals (an unknown flag, a number that is none) are a
/// malformed command line (exit 2).
#[derive(Debug, Clone, PartialEq)]
pub struct Refused(pub String);

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Refused {}

impl From<GridSpecError> for Refused {
    fn from(e: GridSpecError) -> Refused {
        Refused(e.to_string())
    }
}

impl From<String> for Refused {
    fn from(e: String) -> Refused {
        Refused(e)
    }
}

/// Whether clap refused the command line for one of these shapes.
pub fn is_refused(e: &clap::Error) -> bool {
    std::error::Error::source(e).is_some_and(|s| s.downcast_ref::<Refused>().is_some())
}

/// A finite number, or why `text` is not one (`what` names it).
fn number(what: &str, text: &str) -> Result<f64, GridSpecError> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| GridSpecError::Number {
            what: what.to_string(),
            text: text.trim().to_string(),
        })
}

/// A count: a whole number (`1e3` reads as 1000); one too large for any
/// grid is refused as too many values, not as a malformed number.
fn count(what: &str, text: &str) -> Result<usize, GridSpecError> {
    let text = text.trim();
    if let Ok(n) = text.parse::<usize>() {
        return Ok(n);
    }
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v.fract() == 0.0 && v > MAX_GRID_VALUES as f64 => {
            Err(GridSpecError::TooLarge {
                what: what.into(),
                count: v,
                max: MAX_GRID_VALUES,
            })
        }
        Ok(v) if v.is_finite() && v.fract() == 0.0 && v >= 0.0 => Ok(v as usize),
        _ => Err(GridSpecError::Whole {
            what: what.into(),
            text: text.into(),
        }),
    }
}

/// Parses `FROM:TO:COUNT` (`what` names it in errors).
pub fn parse_range(what: &str, text: &str) -> Result<Linspace, GridSpecError> {
    let parts: Vec<&str> = text.split(':').collect();
    let [from, to, n] = parts[..] else {
        return Err(GridSpecError::Form {
            what: what.into(),
            text: text.into(),
            form: "FROM:TO:COUNT",
        });
    };
    let (from, to) = (number(what, from)?, number(what, to)?);
    Linspace::new(what, from, to, count(what, n)?)
}

/// Parses `KEY:FROM:TO:N` for an axis (`what` names the flag in errors,
/// `form` the spec's form: `KEY:FROM:TO:N` or `STATE:FROM:TO:N`); returns
/// the key text and the range.
pub fn parse_axis<'a>(
    what: &str,
    form: &'static str,
    text: &'a str,
) -> Result<(&'a str, Linspace), GridSpecError> {
    let malformed = || GridSpecError::Form {
        what: what.into(),
        text: text.into(),
        form,
    };
    let (key, range) = text.split_once(':').ok_or_else(malformed)?;
    match parse_range(&format!("{what} {}", key.trim()), range) {
        Err(GridSpecError::Form { .. }) => Err(malformed()),
        r => Ok((key.trim(), r?)),
    }
}

/// Serialises and shows a typed value as the text it was typed as.
macro_rules! as_typed {
    ($t:ty) => {
        impl Serialize for $t {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(&self.text)
            }
        }

        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(&self.text)
            }
        }
    };
}

/// `--vary KEY=FROM:TO:COUNT`: a name and its grid. Which names a command
/// may vary is the command's to say ([`Vary::key`] for a parameter key).
#[derive(Debug, Clone)]
pub struct Vary {
    text: String,
    /// The name as typed.
    pub name: String,
    /// Its values.
    pub grid: Linspace,
}
as_typed!(Vary);

impl Vary {
    /// The numeric parameter key it names (a spelling resolved), or the
    /// refusal with the nearest key.
    pub fn key(&self) -> Result<&'static str, Refused> {
        param_key(&self.name).map_err(|e| Refused(format!("--vary {}: {e}", self.text)))
    }
}

/// Parses `--vary`.
pub fn vary(text: &str) -> Result<Vary, Refused> {
    let (name, range) = text.split_once('=').ok_or_else(|| GridSpecError::Form {
        what: "--vary".into(),
        text: text.into(),
        form: "KEY=FROM:TO:COUNT",
    })?;
    let name = name.trim();
    Ok(Vary {
        text: text.to_string(),
        name: name.to_string(),
        grid: parse_range(&format!("--vary {name}"), range)?,
    })
}

/// An axis `NAME:FROM:TO:N` (a parameter key for `chaos-map`, a state entry
/// for `basin`: the command checks the name).
#[derive(Debug, Clone)]
pub struct Axis {
    text: String,
    /// The name as typed.
    pub name: String,
    /// Its values.
    pub grid: Linspace,
}
as_typed!(Axis);

/// Parses a parameter axis `KEY:FROM:TO:N`.
pub fn param_axis(text: &str) -> Result<Axis, Refused> {
    axis("KEY:FROM:TO:N", text)
}

/// Parses a state axis `STATE:FROM:TO:N`.
pub fn state_axis(text: &str) -> Result<Axis, Refused> {
    axis("STATE:FROM:TO:N", text)
}

fn axis(form: &'static str, text: &str) -> Result<Axis, Refused> {
    let (name, grid) = parse_axis("the axis", form, text)?;
    Ok(Axis {
        text: text.to_string(),
        name: name.to_string(),
        grid,
    })
}

/// `--speed V|FROM:TO:COUNT`: the speeds driven (m/s), each above 0.
#[derive(Debug, Clone)]
pub struct Speeds {
    text: String,
    /// The speeds, in order.
    pub values: Vec<f64>,
}
as_typed!(Speeds);

/// Parses `--speed`.
pub fn speeds(text: &str) -> Result<Speeds, Refused> {
    speeds_shape(text).map_err(Refused)
}

fn speeds_shape(text: &str) -> Result<Speeds, String> {
    let values = if text.contains(':') {
        parse_range("--speed", text)
            .map_err(|e| e.to_string())?
            .values()
    } else {
        vec![text
            .trim()
            .parse::<f64>()
            .map_err(|_| format!("--speed {text} is neither a number nor FROM:TO:COUNT"))?]
    };
    if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        return Err(format!("--speed {v} must be above 0 m/s"));
    }
    Ok(Speeds {
        text: text.to_string(),
        values,
    })
}

/// A parser of flag values that tells shell completions what to offer:
/// `parse` checks the text as clap's function parsers do (its refusal is
/// a [`Refused`]), `offer` lists the candidates (parameter keys, state
/// names, `KEY=` and `NAME=` prefixes).
#[derive(Clone)]
pub struct Completing<T> {
    parse: fn(&str) -> Result<T, Refused>,
    offer: fn() -> &'static [&'static str],
}

impl<T: Clone + Send + Sync + 'static> clap::builder::TypedValueParser for Completing<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<T, clap::Error> {
        self.parse.parse_ref(cmd, arg, value)
    }

    fn possible_values(
        &self,
    ) -> Option<Box<dyn Iterator<Item = clap::builder::PossibleValue> + '_>> {
        Some(Box::new(
            (self.offer)()
                .iter()
                .map(|v| clap::builder::PossibleValue::new(*v)),
        ))
    }
}

/// `list`, each with `suffix`, made once and kept for the process (clap
/// takes candidates for the program's life).
fn suffixed(
    cell: &'static std::sync::OnceLock<Vec<&'static str>>,
    list: impl Iterator<Item = &'static str>,
    suffix: &str,
) -> &'static [&'static str] {
    cell.get_or_init(|| {
        list.map(|k| &*Box::leak(format!("{k}{suffix}").into_boxed_str()))
            .collect()
    })
}

fn keys() -> &'static [&'static str] {
    static KEYS: std::sync::OnceLock<Vec<&'static str>> = std::sync::OnceLock::new();
    KEYS.get_or_init(|| {
        fullcar::model::params::TABLE
            .iter()
            .map(|s| s.key)
            .collect()
    })
}

fn key_assignments() -> &'static [&'static str] {
    static KEYS: std::sync::OnceLock<Vec<&'static str>> = std::sync::OnceLock::new();
    suffixed(&KEYS, fullcar::model::params::all_keys(), "=")
}

fn state_assignments() -> &'static [&'static str] {
    static NAMES: std::sync::OnceLock<Vec<&'static str>> = std::sync::OnceLock::new();
    suffixed(&NAMES, fullcar::model::STATE_NAMES.iter().copied(), "=")
}

fn panels() -> &'static [&'static str] {
    static NAMES: std::sync::OnceLock<Vec<&'static str>> = std::sync::OnceLock::new();
    let dof = &fullcar::model::STATE_NAMES[..fullcar::model::state::DOF];
    NAMES.get_or_init(|| dof.iter().copied().chain(["all"]).collect())
}

/// [`key`], completing parameter keys.
pub fn key_parser() -> Completing<Key> {
    Completing {
        parse: key,
        offer: keys,
    }
}

/// [`setting`], completing `KEY=`.
pub fn setting_parser() -> Completing<Setting> {
    Completing {
        parse: setting,
        offer: key_assignments,
    }
}

/// [`entry`], completing `NAME=`.
pub fn entry_parser() -> Completing<Entry> {
    Completing {
        parse: entry,
        offer: state_assignments,
    }
}

/// [`panel`], completing the displacements and `all`.
pub fn panel_parser() -> Completing<Panel> {
    Completing {
        parse: panel,
        offer: panels,
    }
}

/// A parameter key (`--param`, each of `--params`): resolved to the
/// table's spelling, refused with the nearest key. Which keys a command may
/// vary is the command's to say.
#[derive(Debug, Clone, PartialEq)]
pub struct Key {
    text: String,
    /// The key as the parameter table spells it.
    pub key: &'static str,
}
as_typed!(Key);

/// Parses a parameter key.
pub fn key(text: &str) -> Result<Key, Refused> {
    Ok(Key {
        text: text.to_string(),
        key: param_key(text.trim())?,
    })
}

/// `--vars`: the displacements a sweep's figure shows, as state indices
/// (`all`: every one).
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    text: String,
    /// The displacements' indices (every one for `all`).
    pub indices: Vec<usize>,
}
as_typed!(Panel);

/// Parses one name of `--vars`: a displacement, or `all`.
pub fn panel(text: &str) -> Result<Panel, Refused> {
    let n = text.trim();
    let dof = fullcar::model::state::DOF;
    let indices = match fullcar::model::state::state_index(n) {
        _ if n == "all" => (0..dof).collect(),
        Ok(i) if i < dof => vec![i],
        Ok(_) => return Err(Refused(format!("{n}: the panels show displacements (z_s, phi, theta, z_ufl, z_ufr, z_url, z_urr), not rates"))),
        Err(near) => {
            return Err(Refused(format!(
                "{n} is no displacement{}",
                near.map_or(String::new(), |k| format!(" (did you mean `{k}`?)"))
            )))
        }
    };
    Ok(Panel {
        text: text.to_string(),
        indices,
    })
}

/// `--set KEY=VALUE`: a parameter key and its value's text (whether the
/// key exists and takes the value is said when it is applied, with the
/// nearest key).
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    text: String,
    /// The key as typed (trimmed).
    pub key: String,
    /// The value's text (trimmed).
    pub value: String,
}
as_typed!(Setting);

/// Parses `--set`: text before and after the first `=`, the key not empty.
pub fn setting(text: &str) -> Result<Setting, Refused> {
    match text.split_once('=') {
        Some((key, value)) if !key.trim().is_empty() => Ok(Setting {
            text: text.to_string(),
            key: key.trim().to_string(),
            value: value.trim().to_string(),
        }),
        _ => Err(Refused(format!(
            "override `{text}` is not of the form KEY=VALUE"
        ))),
    }
}

/// `--initial NAME=VALUE`: a state entry and its finite value.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    text: String,
    /// The entry's index in the state (MODEL.md's order).
    pub index: usize,
    /// Its value.
    pub value: f64,
}
as_typed!(Entry);

/// Parses `--initial`: a state entry's name (the CSV columns', refused
/// with the nearest) and a finite number.
pub fn entry(text: &str) -> Result<Entry, Refused> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| Refused(format!("`{text}` is not of the form NAME=VALUE")))?;
    let name = name.trim();
    let index = fullcar::model::state::state_entry(name).map_err(|e| Refused(e.to_string()))?;
    let value = value
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| {
            Refused(format!(
                "{name} = `{}` is not a finite number",
                value.trim()
            ))
        })?;
    Ok(Entry {
        text: text.to_string(),
        index,
        value,
    })
}

/// `--seat X,Y`: metres ahead of and to the left of the centre of gravity.
#[derive(Debug, Clone)]
pub struct Seat {
    text: String,
    /// Ahead (m).
    pub x: f64,
    /// To the left (m).
    pub y: f64,
}
as_typed!(Seat);

/// Parses `--seat`: two finite numbers, each within 10 m.
pub fn seat(text: &str) -> Result<Seat, Refused> {
    seat_shape(text).map_err(Refused)
}

fn seat_shape(text: &str) -> Result<Seat, String> {
    let parsed = text
        .split_once(',')
        .and_then(|(x, y)| Some((x.trim().parse::<f64>().ok()?, y.trim().parse::<f64>().ok()?)));
    match parsed {
        Some((x, y)) if x.is_finite() && y.is_finite() && x.abs() <= 10.0 && y.abs() <= 10.0 => {
            Ok(Seat {
                text: text.to_string(),
                x,
                y,
            })
        }
        _ => Err(format!(
            "--seat {text} is not X,Y in metres (e.g. 0.3,0.35), each within 10 m"
        )),
    }
}

/// Parses `--shard K/N` with 1 <= K <= N.
pub fn shard(text: &str) -> Result<Shard, Refused> {
    shard_shape(text).map_err(Refused)
}

fn shard_shape(text: &str) -> Result<Shard, String> {
    let bad = || format!("--shard `{text}` is not of the form K/N with 1 <= K <= N (e.g. 3/8)");
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok(Shard { k, n })
}

/// `--size WxH`: a figure's size (pixels at 100 dpi, or points).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

/// Parses `--size` (its range is the figures' to check).
pub fn size(text: &str) -> Result<Size, Refused> {
    size_shape(text).map_err(Refused)
}

fn size_shape(text: &str) -> Result<Size, String> {
    text.split_once(['x', 'X'])
        .and_then(|(w, h)| {
            Some(Size {
                width: w.trim().parse().ok()?,
                height: h.trim().parse().ok()?,
            })
        })
        .ok_or_else(|| format!("--size {text} is not WIDTHxHEIGHT, e.g. 2400x1600"))
}

/// Parses `--class`: an ISO 8608 class letter, A to H in either case.
pub fn class(text: &str) -> Result<char, Refused> {
    class_shape(text).map_err(Refused)
}

fn class_shape(text: &str) -> Result<char, String> {
    let c = text.trim().to_ascii_uppercase();
    match c.chars().collect::<Vec<_>>()[..] {
        [l] if fullcar::model::iso8608::class_gd(l).is_some() => Ok(l),
        _ => Err(fullcar::model::road::RoadError::Class(text.to_string()).to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_parse_and_keep_their_text() {
        let v = vary("d_n=0.5:2:4").unwrap();
        assert_eq!((v.key().unwrap(), v.grid.count), ("d_n", 4));
        assert_eq!(vary("D_N=0.5:2:4").unwrap().key().unwrap(), "d_n");
        assert_eq!(serde_json::to_value(&v).unwrap(), "d_n=0.5:2:4");
        let a = param_axis("frequency:1:2:3").unwrap();
        assert_eq!(
            (a.name.as_str(), a.grid.values()),
            ("frequency", vec![1.0, 1.5, 2.0])
        );
        assert_eq!(speeds("5:10:2").unwrap().values, vec![5.0, 10.0]);
        assert_eq!(speeds("12").unwrap().values, vec![12.0]);
        let s = seat("0.3,-0.2").unwrap();
        assert_eq!((s.x, s.y), (0.3, -0.2));
        assert_eq!(shard("2/3").unwrap(), Shard { k: 2, n: 3 });
        assert_eq!(
            size("800x600").unwrap(),
            Size {
                width: 800,
                height: 600
            }
        );
        assert_eq!(class("d").unwrap(), 'D');
    }

    #[test]
    fn a_malformed_value_is_refused_naming_it() {
        for (got, says) in [
            (vary("d_n=0:1").err(), "FROM:TO:COUNT"),
            (vary("dn=0:1:3").unwrap().key().err(), "d_n"),
            (vary("d_n=1:0:3").err(), "reversed"),
            (param_axis("d_n").err(), "KEY:FROM:TO:N"),
            (state_axis("z_s:0:1").err(), "STATE:FROM:TO:N"),
            (speeds("-3").err(), "--speed -3"),
            (speeds("nan").err(), "--speed NaN"),
            (speeds("fast").err(), "--speed fast"),
            (seat("0.3").err(), "--seat 0.3"),
            (seat("nan,0").err(), "--seat nan,0"),
            (shard("0/3").err(), "K/N"),
            (shard("4/3").err(), "4/3"),
            (size("big").err(), "--size big"),
            (class("Q").err(), "`Q`"),
            (class("CD").err(), "`CD`"),
        ] {
            let got = got.unwrap_or_else(|| panic!("`{says}` case accepted"));
            assert!(got.0.contains(says), "`{says}` not in {got}");
        }
    }

    /// `--set` and `--initial` keep their text and give the parts typed.
    #[test]
    fn assignments_are_split_and_checked() {
        let s = setting("d_n = 0.7").unwrap();
        assert_eq!((s.key.as_str(), s.value.as_str()), ("d_n", "0.7"));
        assert_eq!(s.to_string(), "d_n = 0.7");
        assert_eq!(setting("tire=linear").unwrap().value, "linear");
        for bad in ["d_n", "=1", " =1"] {
            let e = setting(bad).unwrap_err();
            assert!(e.0.contains("KEY=VALUE") && e.0.contains(bad), "{e}");
        }
        let e = entry("z_s=0.01").unwrap();
        assert_eq!((e.index, e.value), (0, 0.01));
        assert_eq!(
            entry("phi_dot = -2").unwrap().index,
            fullcar::model::DOF + 1
        );
        assert!(entry("z_sprung=1").unwrap_err().0.contains("z_sprung"));
        assert!(entry("z_s").unwrap_err().0.contains("NAME=VALUE"));
        for bad in ["z_s=", "z_s=nan", "z_s=1e999", "z_s=abc"] {
            assert!(
                entry(bad).unwrap_err().0.contains("not a finite number"),
                "{bad}"
            );
        }
    }

    proptest::proptest! {
        #[test]
        fn assignments_never_panic(text in "[a-z_ =]{0,10}[-0-9.eE:naif]{0,12}|.{0,20}") {
            if let Ok(s) = setting(&text) {
                proptest::prop_assert!(!s.key.is_empty() && s.to_string() == text);
            }
            if let Ok(e) = entry(&text) {
                proptest::prop_assert!(e.index < fullcar::model::STATE_LEN && e.value.is_finite());
            }
        }

        #[test]
        fn grid_specs_never_panic(text in ".{0,40}") {
            if let Ok(r) = parse_range("--x", &text) {
                proptest::prop_assert!(r.count >= 1 && r.from <= r.to);
            }
            let _ = vary(&text);
            let _ = speeds(&text);
            let _ = seat(&text);
            let _ = shard(&text);
            let _ = size(&text);
            let _ = class(&text);
        }

        #[test]
        fn accepted_axes_are_finite_ordered_and_complete(text in "[a-z_]{1,8}:[-0-9.e]{1,8}:[-0-9.e]{1,8}:[0-9e]{1,6}") {
            if let Ok(a) = param_axis(&text) {
                let (v, r) = (a.grid.values(), a.grid);
                proptest::prop_assert_eq!(v.len(), r.count);
                proptest::prop_assert!(v.iter().all(|x| x.is_finite()));
                proptest::prop_assert!(v.windows(2).all(|w| w[0] <= w[1]));
                proptest::prop_assert!(v[0] == r.from && (r.count == 1 || v[r.count - 1] == r.to));
            }
        }

        #[test]
        fn accepted_shards_are_within_their_count(k in 0usize..12, n in 0usize..12) {
            if let Ok(s) = shard(&format!("{k}/{n}")) {
                proptest::prop_assert!(s.k >= 1 && s.k <= s.n);
            }
        }
    }
}
