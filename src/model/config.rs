//! Reading parameter assignments from TOML config files and `KEY=VALUE` overrides.

use super::params::{ParamError, Params, Value};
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
    /// A `--set` that is not `KEY=VALUE`.
    #[error("override `{0}` is not of the form KEY=VALUE")]
    NotAnAssignment(String),
    /// A `--set` the table refuses.
    #[error("override `{text}`: {source}")]
    Override {
        /// The text given.
        text: String,
        /// Why.
        source: ParamError,
    },
}

/// Applies every key of the TOML file at `path` to `params`.
pub fn load_config(path: &Path, params: &mut Params) -> Result<(), ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    apply_toml(&text, path, params)
}

/// Applies the TOML text `text` (read from `path`, named in errors) to `params`.
pub fn apply_toml(text: &str, path: &Path, params: &mut Params) -> Result<(), ConfigError> {
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| ConfigError::Syntax {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().replace('\n', "\n  "),
        })?;
    for (key, item) in &table {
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

/// Applies one `KEY=VALUE` override from the command line.
pub fn apply_override(text: &str, params: &mut Params) -> Result<(), ConfigError> {
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| ConfigError::NotAnAssignment(text.to_string()))?;
    if key.trim().is_empty() {
        return Err(ConfigError::NotAnAssignment(text.to_string()));
    }
    params
        .set(key.trim(), &Value::Text(value.trim().to_string()))
        .map_err(|source| ConfigError::Override {
            text: text.to_string(),
            source,
        })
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

    #[test]
    fn override_later_wins() {
        let mut p = Params::default();
        apply_override("d_n=0.5", &mut p).unwrap();
        apply_override("d_n = 0.7", &mut p).unwrap();
        assert_eq!(p.d_n, 0.7);
        assert!(apply_override("d_n", &mut p).is_err());
    }
}
