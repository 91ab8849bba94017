//! Parameter and frequency grids from the command line, refused with a clear
//! message when reversed, empty or malformed. Values are computed from the
//! index, never accumulated.

use crate::model::params::{nearest, TABLE};
use std::fmt;

/// Why a grid was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridSpecError {
    /// A value not of the form its setting expects.
    #[error("{what} `{text}` is not of the form {form}")]
    Form {
        /// The setting, as the user names it (a flag, or `--vary KEY`).
        what: String,
        /// The text given.
        text: String,
        /// The form expected, e.g. `FROM:TO:COUNT`.
        form: &'static str,
    },
    /// A value that is not a finite number.
    #[error("{what}: `{text}` is not a finite number")]
    Number {
        /// The setting.
        what: String,
        /// The text given.
        text: String,
    },
    /// A range whose end lies below its start.
    #[error("{what}: the range {from} to {to} is reversed (FROM must be below TO)")]
    Reversed {
        /// The setting.
        what: String,
        /// The start given.
        from: f64,
        /// The end given.
        to: f64,
    },
    /// A range of zero width asked for more than one value.
    #[error("{what}: the range {from} to {to} is empty but asks for {count} values")]
    Empty {
        /// The setting.
        what: String,
        /// The start given.
        from: f64,
        /// The end given (equal to the start).
        to: f64,
        /// The values asked for.
        count: usize,
    },
    /// A count of zero.
    #[error("{what}: count {count} must be at least 1")]
    Count {
        /// The setting.
        what: String,
        /// The count given.
        count: usize,
    },
    /// A count that is not a whole number.
    #[error("{what}: count `{text}` is not a whole number")]
    Whole {
        /// The setting.
        what: String,
        /// The text given.
        text: String,
    },
    /// A value that must be positive and is not.
    #[error("{what} = {value} must be > 0")]
    NotPositive {
        /// The setting.
        what: String,
        /// The value given.
        value: f64,
    },
    /// A frequency sweep whose end is not above its start by a step.
    #[error("sweep frequencies: {} {to} must be above {} {from}, by at least one {}", .names.to, .names.from, .names.step)]
    NoSpan {
        /// The start.
        from: f64,
        /// The end.
        to: f64,
        /// What the bounds are called.
        names: RangeNames,
    },
    /// A range whose width overflows f64.
    #[error("{what}: the span from {from:e} to {to:e} overflows (is not a finite number)")]
    Span {
        /// The setting.
        what: String,
        /// The start given.
        from: f64,
        /// The end given.
        to: f64,
    },
    /// A step that is not finite, not positive, or wider than its range.
    #[error("{what}: step {step} must be finite, > 0 and no larger than the range {from} to {to}")]
    Step {
        /// The setting.
        what: String,
        /// The step given.
        step: f64,
        /// The range's start.
        from: f64,
        /// The range's end.
        to: f64,
    },
    /// A grid of more values than [`MAX_GRID_VALUES`].
    #[error("{what}: {count} values is more than the {max} one grid may hold")]
    TooLarge {
        /// The setting.
        what: String,
        /// The values it would hold (as f64: it may exceed any integer).
        count: f64,
        /// The most one grid may hold.
        max: usize,
    },
    /// A parameter key that is not in the parameter table.
    #[error("unknown parameter key `{key}`{}", .suggestion.map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default())]
    Key {
        /// The key given.
        key: String,
        /// The nearest known key, if one is close.
        suggestion: Option<&'static str>,
    },
}

/// Most values one axis or sweep may hold (a guard against typos such as a
/// step of 1e-9, which would otherwise try to allocate without end).
pub const MAX_GRID_VALUES: usize = 10_000_000;

/// `count` evenly spaced values from `from` to `to` inclusive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linspace {
    /// First value.
    pub from: f64,
    /// Last value (equal to `from` when `count` is 1).
    pub to: f64,
    /// Number of values.
    pub count: usize,
}

impl Linspace {
    /// Checks the range: finite, not reversed, not empty, count ≥ 1.
    pub fn new(what: &str, from: f64, to: f64, count: usize) -> Result<Linspace, GridSpecError> {
        let what = what.to_string();
        for v in [from, to] {
            if !v.is_finite() {
                return Err(GridSpecError::Number {
                    what,
                    text: v.to_string(),
                });
            }
        }
        if count == 0 {
            return Err(GridSpecError::Count { what, count });
        }
        if count > MAX_GRID_VALUES {
            return Err(GridSpecError::TooLarge {
                what,
                count: count as f64,
                max: MAX_GRID_VALUES,
            });
        }
        if from > to {
            return Err(GridSpecError::Reversed { what, from, to });
        }
        if !(to - from).is_finite() {
            return Err(GridSpecError::Span { what, from, to });
        }
        if from == to && count > 1 {
            return Err(GridSpecError::Empty {
                what,
                from,
                to,
                count,
            });
        }
        Ok(Linspace { from, to, count })
    }

    /// Value `i` (0-based): the ends exactly as given, the values between
    /// computed from the index and rounded to 12 significant digits (a span
    /// far wider than its end, such as -1e20 to 1, would otherwise end on
    /// the rounding of the span, not on its end).
    pub fn value(&self, i: usize) -> f64 {
        if i == 0 {
            self.from
        } else if i + 1 >= self.count {
            self.to
        } else {
            round12(self.from + (self.to - self.from) * i as f64 / (self.count - 1) as f64)
        }
    }

    /// All values, in order.
    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|i| self.value(i)).collect()
    }
}

/// A numeric parameter key (or a spelling of one, see
/// [`resolve`](crate::model::params::resolve)), or the nearest one in the error.
pub fn param_key(key: &str) -> Result<&'static str, GridSpecError> {
    crate::model::params::resolve(key)
        .filter(|k| TABLE.iter().any(|s| s.key == *k))
        .ok_or_else(|| GridSpecError::Key {
            key: key.to_string(),
            suggestion: nearest(key, TABLE.iter().map(|s| s.key)),
        })
}

/// What a sweep's bounds are called in its errors: plain words in the
/// library ([`RangeNames::PLAIN`]); a caller with flags names its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RangeNames {
    /// The start's name.
    pub from: &'static str,
    /// The end's name.
    pub to: &'static str,
    /// The step's name.
    pub step: &'static str,
}

impl RangeNames {
    /// The library's words.
    pub const PLAIN: RangeNames = RangeNames {
        from: "the start",
        to: "the end",
        step: "step",
    };
}

/// Frequencies from `from` to `to` in steps of `step` (the last one ≤ to).
pub fn frequency_steps(from: f64, to: f64, step: f64) -> Result<Vec<f64>, GridSpecError> {
    frequency_steps_named(from, to, step, RangeNames::PLAIN)
}

/// [`frequency_steps`], its errors naming the bounds `names`.
pub fn frequency_steps_named(
    from: f64,
    to: f64,
    step: f64,
    names: RangeNames,
) -> Result<Vec<f64>, GridSpecError> {
    let what = "sweep frequencies".to_string();
    if from.is_nan() {
        return Err(GridSpecError::Number {
            what: names.from.into(),
            text: from.to_string(),
        });
    }
    if from <= 0.0 {
        return Err(GridSpecError::NotPositive {
            what: format!("{} (a frequency in Hz)", names.from),
            value: from,
        });
    }
    for (flag, v) in [(names.from, from), (names.to, to)] {
        if !v.is_finite() {
            return Err(GridSpecError::Number {
                what: flag.into(),
                text: v.to_string(),
            });
        }
    }
    if from > to {
        return Err(GridSpecError::Reversed { what, from, to });
    }
    if from == to {
        return Err(GridSpecError::NoSpan { from, to, names });
    }
    if !(to - from).is_finite() {
        return Err(GridSpecError::Span { what, from, to });
    }
    if !(step.is_finite() && step > 0.0 && step <= to - from) {
        return Err(GridSpecError::Step {
            what,
            step,
            from,
            to,
        });
    }
    let count = ((to - from) / step * (1.0 + 1e-12)).floor() + 1.0;
    if count > MAX_GRID_VALUES as f64 {
        return Err(GridSpecError::TooLarge {
            what,
            count,
            max: MAX_GRID_VALUES,
        });
    }
    let count = count as usize;
    Ok((0..count)
        .map(|i| round12(from + step * i as f64))
        .collect())
}

/// Rounds to 12 significant digits, so 0.1 + 0.1 + 0.1 reads as 0.3.
fn round12(v: f64) -> f64 {
    format!("{v:.11e}").parse().unwrap_or(v)
}

impl fmt::Display for Linspace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.from, self.to, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_refusals() {
        assert_eq!(
            Linspace::new("x", 0.0, 1.0, 3).unwrap().values(),
            vec![0.0, 0.5, 1.0]
        );
        assert!(matches!(
            Linspace::new("x", 1.0, 0.0, 3),
            Err(GridSpecError::Reversed { .. })
        ));
        assert!(matches!(
            Linspace::new("x", 1.0, 1.0, 3),
            Err(GridSpecError::Empty { .. })
        ));
        assert!(matches!(
            Linspace::new("x", 0.0, 1.0, 0),
            Err(GridSpecError::Count { .. })
        ));
        assert!(param_key("dn").unwrap_err().to_string().contains("d_n"));
        let f = frequency_steps(1.0, 2.0, 0.25).unwrap();
        assert_eq!(f, vec![1.0, 1.25, 1.5, 1.75, 2.0]);
        assert_eq!(frequency_steps(0.01, 15.0, 0.001).unwrap().len(), 14991);
        assert!(frequency_steps(1.0, 2.0, 5.0).is_err());
        assert!(frequency_steps(2.0, 1.0, 0.1).is_err());
    }
}
