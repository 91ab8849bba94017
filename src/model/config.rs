//! Reading parameter assignments from TOML config files and `KEY=VALUE`
//! overrides; a file's `[road]` table is the road ([`load_road`]).

use super::params::{ParamError, Params, Value};
use super::road::{RoadKind, RoadSpec};
use std::path::{Path, PathBuf};

/// Why a config file or an override could not be applied.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("cannot read config file {}: {source}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a regular file of a config's size.
    #[error("config file {} {why}; give a TOML file of `key = value` lines", .path.display())]
    NotAConfig {
        /// The file.
        path: PathBuf,
        /// What it is instead.
        why: String,
    },
    /// One key given twice, under two spellings (`d_n` and `D_N`).
    #[error("config file {} sets `{key}` twice (as `{first}` and as `{second}`); keep one", .path.display())]
    Duplicate {
        /// The file.
        path: PathBuf,
        /// The key both spellings name.
        key: String,
        /// The first spelling.
        first: String,
        /// The second.
        second: String,
    },
    /// The file is not TOML.
    #[error("config file {} is not valid TOML: {message}", .path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A key whose value is neither a number nor a string.
    #[error("config file {}: key `{key}` must be a number or a string, not {found}", .path.display())]
    Type {
        /// The file.
        path: PathBuf,
        /// The key.
        key: String,
        /// The TOML type found.
        found: &'static str,
    },
    /// A parameter the table refuses.
    #[error("config file {}: {source}", .path.display())]
    Param {
        /// The file.
        path: PathBuf,
        /// Why.
        source: ParamError,
    },
    /// The `[road]` table cannot be read as a road.
    #[error("config file {}: [road]: {message}", .path.display())]
    Road {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

/// Applies every key of the TOML file at `path` to `params`.
pub fn load_config(path: &Path, params: &mut Params) -> Result<(), ConfigError> {
    apply_toml(&read_config(path)?, path, params)
}

/// The largest config file read (a config is a few dozen lines).
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// The text of the config file at `path`: a regular file of at most
/// [`MAX_CONFIG_BYTES`] (a device, a FIFO or a huge file is refused, not read).
pub fn read_config(path: &Path) -> Result<String, ConfigError> {
    use std::io::Read;
    let read_err = |source| ConfigError::Read {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(read_err)?;
    let not = |why: String| ConfigError::NotAConfig {
        path: path.to_path_buf(),
        why,
    };
    if !meta.is_file() {
        return Err(not("is not a regular file".into()));
    }
    if meta.len() > MAX_CONFIG_BYTES {
        return Err(not(format!(
            "is {} bytes, more than a config's {MAX_CONFIG_BYTES}",
            meta.len()
        )));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_CONFIG_BYTES).read_to_end(&mut bytes))
        .map_err(read_err)?;
    String::from_utf8(bytes).map_err(|_| not("is not UTF-8 text".into()))
}

/// The parameter keys the config file at `path` sets, each as the
/// parameter table names it (aliases resolved).
pub fn config_keys(path: &Path) -> Result<Vec<&'static str>, ConfigError> {
    keys_of_toml(&read_config(path)?, path)
}

/// [`config_keys`] of a config file's text (`path` names it in errors).
pub fn keys_of_toml(text: &str, path: &Path) -> Result<Vec<&'static str>, ConfigError> {
    let table = parse_table(text, path)?;
    Ok(table
        .keys()
        .filter(|k| k.as_str() != ROAD_TABLE)
        .filter_map(|k| crate::model::params::resolve(k))
        .collect())
}

/// The TOML text `text` (read from `path`) as a table, or its syntax error.
fn parse_table(text: &str, path: &Path) -> Result<toml::Table, ConfigError> {
    text.parse()
        .map_err(|e: toml::de::Error| ConfigError::Syntax {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().replace('\n', "\n  "),
        })
}

/// Applies the TOML text `text` (read from `path`, named in errors) to `params`.
pub fn apply_toml(text: &str, path: &Path, params: &mut Params) -> Result<(), ConfigError> {
    let table = parse_table(text, path)?;
    let mut seen: Vec<(&str, &str)> = Vec::new();
    for (key, item) in &table {
        if key == ROAD_TABLE && item.is_table() {
            continue; // read by `load_road`
        }
        if let Some(name) = crate::model::params::resolve(key) {
            if let Some((first, _)) = seen.iter().find(|(_, n)| *n == name) {
                return Err(ConfigError::Duplicate {
                    path: path.to_path_buf(),
                    key: name.to_string(),
                    first: first.to_string(),
                    second: key.clone(),
                });
            }
            seen.push((key, name));
        }
        let value = match item {
            toml::Value::Integer(i) => Value::Number(*i as f64),
            toml::Value::Float(f) => Value::Number(*f),
            toml::Value::String(s) => Value::Text(s.clone()),
            other => {
                return Err(ConfigError::Type {
                    path: path.to_path_buf(),
                    key: key.clone(),
                    found: other.type_str(),
                })
            }
        };
        params
            .set(key, &value)
            .map_err(|source| ConfigError::Param {
                path: path.to_path_buf(),
                source,
            })?;
    }
    Ok(())
}

/// The name of a config file's road table.
pub const ROAD_TABLE: &str = "road";

/// The road of the config file at `path`'s `[road]` table, if it has one:
/// the keys of [`RoadSpec`] (`kind`, `speed`, `class` or `gd`, …), the rest
/// at their defaults.
pub fn load_road(path: &Path) -> Result<Option<RoadSpec>, ConfigError> {
    road_of_toml(&read_config(path)?, path)
}

/// The road of the TOML text `text`'s `[road]` table (read from `path`).
pub fn road_of_toml(text: &str, path: &Path) -> Result<Option<RoadSpec>, ConfigError> {
    let fail = |message: String| ConfigError::Road {
        path: path.to_path_buf(),
        message,
    };
    let table = parse_table(text, path)?;
    let Some(item) = table.get(ROAD_TABLE) else {
        return Ok(None);
    };
    let Some(road) = item.as_table() else {
        return Err(fail(
            "`road` must be a table ([road]), with `kind = \"…\"` and its settings".into(),
        ));
    };
    let class = road.get("class").cloned();
    if class.is_some() && road.contains_key("gd") {
        return Err(fail("give `class` or `gd`, not both".into()));
    }
    let mut rest = road.clone();
    rest.remove("class");
    // The kind by the same rule as `--road` (any case: "ISO8608" too).
    if let Some(kind) = rest.get("kind").and_then(toml::Value::as_str) {
        let named = RoadKind::parse(kind).ok_or_else(|| {
            fail(format!(
                "kind = {kind:?} is not one of {}",
                RoadKind::NAMES.join(", ")
            ))
        })?;
        rest.insert("kind".into(), toml::Value::String(named.name().into()));
    }
    let mut spec: RoadSpec = rest
        .try_into()
        .map_err(|e: toml::de::Error| fail(e.to_string().trim_end().to_string()))?;
    if let Some(c) = class {
        let text = c
            .as_str()
            .map(String::from)
            .unwrap_or_else(|| c.to_string());
        spec.set_class(&text).map_err(|e| fail(e.to_string()))?;
    }
    spec.validate().map_err(|e| fail(e.to_string()))?;
    Ok(Some(spec))
}

#[cfg(test)]
mod road_tests {
    use super::*;
    use crate::model::road::RoadKind;

    #[test]
    fn a_road_table_is_read_and_left_out_of_the_parameters() {
        let text = "d_n = 1.5\n[road]\nkind = \"iso8608\"\nclass = \"D\"\nspeed = 30\nseed = 4\n";
        let path = Path::new("car.toml");
        let mut p = Params::default();
        apply_toml(text, path, &mut p).unwrap();
        assert_eq!(p.d_n, 1.5);
        let road = road_of_toml(text, path).unwrap().unwrap();
        assert_eq!(
            (road.kind, road.class, road.gd),
            (RoadKind::Iso8608, Some('D'), 1024e-6)
        );
        assert_eq!((road.speed, road.seed), (30.0, 4));
        assert!(road_of_toml("d_n = 1\n", path).unwrap().is_none());
        for (bad, says) in [
            ("[road]\nkind = \"gravel\"\n", "gravel"),
            ("[road]\nkind = \"bump\"\nbump_lenght = 1\n", "bump_lenght"),
            ("[road]\nclass = \"C\"\ngd = 1e-4\n", "not both"),
            ("[road]\nkind = \"iso8608\"\ncoherence = 2\n", "coherence"),
            ("road = 3\n", "must be a table"),
        ] {
            let err = road_of_toml(bad, path).unwrap_err().to_string();
            assert!(err.contains(says), "{bad}: {err}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_subset_and_types() {
        let mut p = Params::default();
        apply_toml(
            "d_n = 2\nfrequency = 5.5\ntire_contact = \"unilateral\"\n",
            Path::new("x.toml"),
            &mut p,
        )
        .unwrap();
        assert_eq!(p.d_n, 2.0);
        assert_eq!(p.frequency, 5.5);
        assert_eq!(
            p.tire_contact,
            super::super::params::TireContact::Unilateral
        );
    }

    #[test]
    fn malformed_toml_names_the_line() {
        let err = apply_toml(
            "d_n = 1\nfrequency = = 3\n",
            Path::new("x.toml"),
            &mut Params::default(),
        )
        .unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
    }
}
