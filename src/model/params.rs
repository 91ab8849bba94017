//! The parameter table of MODEL.md — the one place that names every key, its
//! default, unit, meaning and validation rule. CLI, config files, CSV headers and
//! `fullcar params` all read it.
//!
//! **Invariant.** Every parameter key, default, unit and rule exists once,
//! in this table.

use std::fmt;

/// What a parameter's value must satisfy (MODEL.md, "Physical validation").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// finite and > 0
    Positive,
    /// finite and ≥ 0
    NonNegative,
    /// finite
    Finite,
}

impl Rule {
    /// Whether `v` satisfies the rule.
    pub fn admits(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Rule::Positive => v > 0.0,
                Rule::NonNegative => v >= 0.0,
                Rule::Finite => true,
            }
    }
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Rule::Positive => "must be finite and > 0",
            Rule::NonNegative => "must be finite and >= 0",
            Rule::Finite => "must be finite",
        })
    }
}

/// One row of the parameter table.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// The key, as config files, `--set` and `--vary` name it.
    pub key: &'static str,
    /// The default (the paper's value where it prints one).
    pub default: f64,
    /// The unit, e.g. `N/m^n`.
    pub unit: &'static str,
    /// The values it admits.
    pub rule: Rule,
    /// What it is, in words.
    pub meaning: &'static str,
}

/// How the tire acts on the wheel (MODEL.md, "Extension").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TireContact {
    /// The paper's model: the tire spring pushes and pulls.
    #[default]
    Bilateral,
    /// The tire force is clamped so it never pulls the wheel down.
    Unilateral,
}

impl TireContact {
    /// The key of the contact mode in config files and `--set`.
    pub const KEY: &'static str = "tire_contact";
    /// The values it takes.
    pub const CHOICES: [&'static str; 2] = ["bilateral", "unilateral"];

    /// `bilateral` or `unilateral`.
    pub fn name(self) -> &'static str {
        match self {
            TireContact::Bilateral => "bilateral",
            TireContact::Unilateral => "unilateral",
        }
    }

    /// The mode of that name.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "bilateral" => Some(TireContact::Bilateral),
            "unilateral" => Some(TireContact::Unilateral),
            _ => None,
        }
    }
}

macro_rules! param_table {
    ($( $key:ident = $default:expr, $unit:literal, $rule:ident, $meaning:literal; )*) => {
        /// Every numeric parameter of the model and its road input, by MODEL.md key.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct Params {
            $(#[doc = $meaning] pub $key: f64,)*
            /// Tire contact law.
            pub tire_contact: TireContact,
        }

        /// The numeric keys in table order.
        pub const TABLE: &[ParamSpec] = &[
            $(ParamSpec { key: stringify!($key), default: $default, unit: $unit,
                          rule: Rule::$rule, meaning: $meaning },)*
        ];

        impl Default for Params {
            fn default() -> Self {
                Params { $($key: $default,)* tire_contact: TireContact::Bilateral }
            }
        }

        impl Params {
            /// The value of a numeric key.
            pub fn get(&self, key: &str) -> Option<f64> {
                match key { $(stringify!($key) => Some(self.$key),)* _ => None }
            }

            fn slot(&mut self, key: &str) -> Option<&mut f64> {
                match key { $(stringify!($key) => Some(&mut self.$key),)* _ => None }
            }
        }
    };
}

param_table! {
    m_s = 1500.0, "kg", Positive, "sprung mass";
    i_phi = 460.0, "kg m^2", Positive, "roll moment of inertia";
    i_theta = 2160.0, "kg m^2", Positive, "pitch moment of inertia";
    m_uf = 59.0, "kg", Positive, "each front unsprung mass";
    m_ur = 59.0, "kg", Positive, "each rear unsprung mass";
    k_sf = 35000.0, "N/m", Positive, "front suspension spring (stiffness at 1 cm)";
    k_sr = 38000.0, "N/m", Positive, "rear suspension spring";
    n_sf = 1.5, "-", Positive, "front suspension spring exponent";
    n_sr = 1.5, "-", Positive, "rear suspension spring exponent";
    c_suf = 1000.0, "N s/m", NonNegative, "front damper, extension (tension)";
    c_sdf = 720.0, "N s/m", NonNegative, "front damper, compression";
    c_sur = 1000.0, "N s/m", NonNegative, "rear damper, extension";
    c_sdr = 720.0, "N s/m", NonNegative, "rear damper, compression";
    k_usf = 190000.0, "N/m", Positive, "front tire spring (at 1 cm)";
    k_usr = 190000.0, "N/m", Positive, "rear tire spring";
    n_usf = 1.25, "-", Positive, "front tire spring exponent";
    n_usr = 1.25, "-", Positive, "rear tire spring exponent";
    c_usf = 10.0, "N s/m", NonNegative, "front tire damping";
    c_usr = 10.0, "N s/m", NonNegative, "rear tire damping";
    a = 1.4, "m", Positive, "centre of gravity to front axle";
    b = 1.7, "m", Positive, "centre of gravity to rear axle";
    s = 1.5, "m", Positive, "track width (left to right wheel)";
    g = 9.81, "m/s^2", Positive, "gravity";
    d_n = 1.0, "-", NonNegative, "damping scale: multiplies all six damping coefficients";
    amplitude = 0.08, "m", NonNegative, "road amplitude";
    frequency = 3.4, "Hz", Positive, "road frequency; omega = 2 pi f";
    alpha = 58.0, "deg", Finite, "front-to-rear phase delay";
    beta = 9.0, "deg", Finite, "right-to-left phase delay";
}

/// A value a parameter key was given, as read from a file or the command line.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A numeric value.
    Number(f64),
    /// A text value (the tire contact mode).
    Text(String),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Number(v) => write!(f, "{v}"),
            Value::Text(s) => write!(f, "{s:?}"),
        }
    }
}

/// Why a parameter assignment or a parameter set was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A key that is not in the table.
    #[error("unknown parameter key `{key}`{}", suggestion_text(.suggestion))]
    UnknownKey {
        /// The key given.
        key: String,
        /// The nearest known key, if one is close.
        suggestion: Option<&'static str>,
    },
    /// A state entry (`z_s`) given where a parameter belongs.
    #[error("`{key}` is a state entry (an initial condition), not a parameter")]
    StateEntry {
        /// The name given.
        key: String,
    },
    /// A value the key's rule refuses.
    #[error("parameter `{key}` = {value} {rule}")]
    Invalid {
        /// The key.
        key: &'static str,
        /// The value given.
        value: f64,
        /// The rule it breaks.
        rule: Rule,
    },
    /// A text where a number belongs.
    #[error("parameter `{key}` = {value} is not a number")]
    NotANumber {
        /// The key.
        key: &'static str,
        /// The text given.
        value: String,
    },
    /// A tire contact mode that is neither `bilateral` nor `unilateral`.
    #[error("parameter `tire_contact` = {value} must be one of \"bilateral\", \"unilateral\"")]
    BadChoice {
        /// The text given.
        value: String,
    },
}

fn suggestion_text(s: &Option<&'static str>) -> String {
    s.map(|k| format!(" (did you mean `{k}`?)"))
        .unwrap_or_default()
}

/// The valid key closest to `key` by edit distance, if close enough to be a
/// likely typo (ties broken by Jaro–Winkler similarity).
pub fn nearest<'a>(key: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    // Case is no spelling mistake: `Dn` is as near `d_n` as `dn` is.
    let key = &key.to_ascii_lowercase();
    let limit = ((key.chars().count() + 1) / 3).max(1);
    let candidates: Vec<&'a str> = candidates.into_iter().collect();
    // An abbreviation (`freq`) names the one key it begins.
    let begun: Vec<&'a str> = candidates
        .iter()
        .copied()
        .filter(|c| key.len() >= 3 && c.starts_with(key))
        .collect();
    if let [only] = begun[..] {
        return Some(only);
    }
    candidates
        .into_iter()
        .map(|c| {
            (
                strsim::damerau_levenshtein(key, c),
                -strsim::jaro_winkler(key, c),
                c,
            )
        })
        .filter(|(d, _, _)| *d <= limit)
        .min_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)))
        .map(|(_, _, c)| c)
}

/// An axis label for a key, with the paper's symbol and the unit:
/// `frequency [Hz]`, `D_N [–]`, `α [deg]`.
pub fn axis_label(key: &str) -> String {
    let symbol = match key {
        "d_n" => "D_N",
        "amplitude" => "A",
        "alpha" => "α",
        "beta" => "β",
        "i_phi" => "I_φ",
        "i_theta" => "I_θ",
        k => k,
    };
    match spec(key) {
        Some(s) if s.unit == "-" => format!("{symbol} [–]"),
        Some(s) => format!("{symbol} [{}]", s.unit),
        None => symbol.to_string(),
    }
}

/// Every key a config file or `--set` accepts.
pub fn all_keys() -> impl Iterator<Item = &'static str> {
    TABLE
        .iter()
        .map(|s| s.key)
        .chain(std::iter::once(TireContact::KEY))
}

/// Spellings the paper and the docs use for keys: the paper's symbols
/// (D_N, A, f, α, β). Other near misses (`dn`, `freq`) are refused with the
/// key suggested.
pub const ALIASES: [(&str, &str); 5] = [
    ("D_N", "d_n"),
    ("A", "amplitude"),
    ("f", "frequency"),
    ("α", "alpha"),
    ("β", "beta"),
];

/// The key `key` names: a key itself, an alias of [`ALIASES`], or a key
/// written in other case (`I_phi`, `K_sf`; keys of one letter — a, b, s, g —
/// only as written, since `A` is the paper's road amplitude, not `a`).
pub fn resolve(key: &str) -> Option<&'static str> {
    let key = key.trim();
    all_keys()
        .find(|k| *k == key)
        .or_else(|| ALIASES.iter().find(|(a, _)| *a == key).map(|(_, k)| *k))
        .or_else(|| {
            (key.chars().count() > 1)
                .then(|| all_keys().find(|k| k.eq_ignore_ascii_case(key)))
                .flatten()
        })
}

fn spec(key: &str) -> Option<&'static ParamSpec> {
    TABLE.iter().find(|s| s.key == key)
}

impl Params {
    /// Assigns one key; the value is checked against the key's rule.
    pub fn set(&mut self, key: &str, value: &Value) -> Result<(), ParamError> {
        let key = resolve(key).unwrap_or(key);
        if key == TireContact::KEY {
            let text = match value {
                Value::Text(s) => s.clone(),
                Value::Number(v) => v.to_string(),
            };
            self.tire_contact =
                TireContact::parse(&text).ok_or(ParamError::BadChoice { value: text })?;
            return Ok(());
        }
        if crate::model::state::state_index(key).is_ok() {
            return Err(ParamError::StateEntry {
                key: key.to_string(),
            });
        }
        let spec = spec(key).ok_or_else(|| ParamError::UnknownKey {
            key: key.to_string(),
            suggestion: nearest(key, all_keys()),
        })?;
        let v = match value {
            Value::Number(v) => *v,
            Value::Text(s) => s
                .trim()
                .parse::<f64>()
                .map_err(|_| ParamError::NotANumber {
                    key: spec.key,
                    value: s.clone(),
                })?,
        };
        if !spec.rule.admits(v) {
            return Err(ParamError::Invalid {
                key: spec.key,
                value: v,
                rule: spec.rule,
            });
        }
        *self.slot(key).expect("key from TABLE") = v;
        Ok(())
    }

    /// Checks every key against its rule (for sets built in code).
    pub fn validate(&self) -> Result<(), ParamError> {
        for spec in TABLE {
            let v = self.get(spec.key).expect("key from TABLE");
            if !spec.rule.admits(v) {
                return Err(ParamError::Invalid {
                    key: spec.key,
                    value: v,
                    rule: spec.rule,
                });
            }
        }
        Ok(())
    }

    /// Forcing period T = 1/f in seconds.
    pub fn period(&self) -> f64 {
        1.0 / self.frequency
    }

    /// `(key, value, unit, meaning)` for every key, in table order, tire contact last.
    pub fn rows(&self) -> Vec<(&'static str, String, &'static str, &'static str)> {
        let mut rows: Vec<_> = TABLE
            .iter()
            .map(|s| {
                (
                    s.key,
                    self.get(s.key).unwrap().to_string(),
                    s.unit,
                    s.meaning,
                )
            })
            .collect();
        rows.push((
            TireContact::KEY,
            self.tire_contact.name().to_string(),
            "-",
            "tire contact law: bilateral (paper) or unilateral (no pull)",
        ));
        rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_spellings_name_their_keys_and_one_letter_keys_keep_their_case() {
        for (text, key) in [
            ("D_N", Some("d_n")),
            ("A", Some("amplitude")),
            ("a", Some("a")),
            ("I_PHI", Some("i_phi")),
            ("K_sf", Some("k_sf")),
            ("β", Some("beta")),
            ("S", None),
            ("dn2", None),
        ] {
            assert_eq!(resolve(text), key, "{text}");
        }
        let mut p = Params::default();
        p.set("D_N", &Value::Number(1.2)).unwrap();
        p.set("A", &Value::Number(0.05)).unwrap();
        assert_eq!((p.d_n, p.amplitude), (1.2, 0.05));
    }

    #[test]
    fn table_defaults_are_valid_and_complete() {
        assert_eq!(TABLE.len(), 28);
        Params::default().validate().unwrap();
        assert_eq!(Params::default().get("k_usf"), Some(190000.0));
    }

    #[test]
    fn typo_suggests_nearest_key() {
        let err = Params::default()
            .set("dn", &Value::Number(1.0))
            .unwrap_err();
        assert!(err.to_string().contains("did you mean `d_n`"), "{err}");
    }

    #[test]
    fn rule_names_key_value_and_rule() {
        let err = Params::default()
            .set("m_s", &Value::Number(-3.0))
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "parameter `m_s` = -3 must be finite and > 0"
        );
        let err = Params::default()
            .set("d_n", &Value::Text("nan".into()))
            .unwrap_err();
        assert!(err.to_string().contains("d_n"), "{err}");
    }
}
