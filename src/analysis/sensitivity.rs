//! The paper's open question, which parameter removes the chaos: every
//! parameter of the table scaled over a range (the others at their values),
//! each member settled and classified, as one ensemble; and for each
//! parameter the smallest change that makes the response non-chaotic.

/// The frequency `sensitivity` studies unless told otherwise: the paper's chaotic 3.4 Hz (Hz).
pub const FREQUENCY: f64 = 3.4;

use super::settle::{settle, Policy, Track, Verdict};
use super::verdict::Class;
use crate::ensemble::{Backend, BackendError, Progress};
use crate::model::params::{Value, TABLE};
use crate::model::Params;

/// A validated sensitivity study.
#[derive(Debug, Clone)]
pub struct SensitivityRequest {
    /// The vehicle whose parameters are scaled.
    pub base: Params,
    /// The parameter keys scaled, one at a time.
    pub keys: Vec<&'static str>,
    /// Scale factors, increasing; 1 among them.
    pub scales: Vec<f64>,
    /// How each member settles.
    pub policy: Policy,
}

/// Every numeric key of the table except the forcing frequency, whose
/// response is the one studied.
pub fn default_keys() -> Vec<&'static str> {
    TABLE
        .iter()
        .map(|s| s.key)
        .filter(|k| *k != "frequency")
        .collect()
}

/// `count` scale factors spaced evenly in ln from `from` to `to`.
pub fn scales(from: f64, to: f64, count: usize) -> Vec<f64> {
    if count == 1 {
        return vec![from];
    }
    (0..count)
        .map(|i| from * (to / from).powf(i as f64 / (count - 1) as f64))
        .collect()
}

/// Verdicts key-major: key `r` at scale `i` is `verdicts[r * scales.len() + i]`.
#[derive(Debug, Clone)]
pub struct Sensitivity {
    /// The keys scaled.
    pub keys: Vec<&'static str>,
    /// The scale factors.
    pub scales: Vec<f64>,
    /// The verdict of each key at each scale, key-major.
    pub verdicts: Vec<Verdict>,
    /// The unscaled parameters' verdict.
    pub baseline: Verdict,
}

/// The smallest change of one parameter that leaves the response non-chaotic.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// The key.
    pub key: &'static str,
    /// The scale (nearest 1 in ln) at which the class is periodic or
    /// quasi-periodic, and that class; None if no scale in the range is.
    pub nearest: Option<(f64, Class)>,
}

impl Change {
    /// The change in percent, e.g. −13.0 for ×0.87.
    pub fn percent(&self) -> Option<f64> {
        self.nearest.map(|(s, _)| 100.0 * (s - 1.0))
    }
}

impl SensitivityRequest {
    fn params(&self, key: &str, scale: f64) -> Result<Params, BackendError> {
        let mut p = self.base;
        let v = p
            .get(key)
            .ok_or_else(|| BackendError::Shape(format!("`{key}` is not a numeric parameter")))?;
        p.set(key, &Value::Number(v * scale))?;
        Ok(p)
    }

    /// Checks that every scaled value is a valid parameter.
    pub fn check(&self) -> Result<(), BackendError> {
        for key in &self.keys {
            for s in [self.scales[0], self.scales[self.scales.len() - 1]] {
                self.params(key, s)?;
            }
        }
        Ok(())
    }

    /// Members of the run: one per key and scale, and the baseline.
    pub fn members(&self) -> usize {
        self.keys.len() * self.scales.len() + 1
    }

    /// Settles every key at every scale, and the baseline, on `backend`.
    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
    ) -> Result<Sensitivity, BackendError> {
        let mut tracks = Vec::with_capacity(self.members());
        for key in &self.keys {
            for &s in &self.scales {
                tracks.push(Track {
                    points: vec![self.params(key, s)?],
                    initial: [0.0; 14],
                });
            }
        }
        tracks.push(Track {
            points: vec![self.base],
            initial: [0.0; 14],
        });
        let mut verdicts: Vec<Verdict> = settle(backend, &tracks, &self.policy, progress)?
            .into_iter()
            .flatten()
            .collect();
        let baseline = verdicts.pop().expect("the baseline member");
        Ok(Sensitivity {
            keys: self.keys.clone(),
            scales: self.scales.clone(),
            verdicts,
            baseline,
        })
    }
}

impl Sensitivity {
    /// Key `r`'s verdicts over the scales.
    pub fn row(&self, r: usize) -> &[Verdict] {
        let n = self.scales.len();
        &self.verdicts[r * n..(r + 1) * n]
    }

    /// For each key, the scale nearest 1 (in ln) whose member settled
    /// periodic or quasi-periodic; ranked from the smallest change up, keys
    /// with none in the range last. Unsettled members count as neither.
    pub fn ranking(&self) -> Vec<Change> {
        let mut out: Vec<Change> = (0..self.keys.len())
            .map(|r| {
                let nearest = self
                    .scales
                    .iter()
                    .zip(self.row(r))
                    .filter(|(_, v)| v.class.is_periodic() || v.class == Class::QuasiPeriodic)
                    .min_by(|a, b| a.0.ln().abs().total_cmp(&b.0.ln().abs()))
                    .map(|(s, v)| (*s, v.class));
                Change {
                    key: self.keys[r],
                    nearest,
                }
            })
            .collect();
        out.sort_by(|a, b| {
            let d = |c: &Change| c.nearest.map_or(f64::INFINITY, |(s, _)| s.ln().abs());
            d(a).total_cmp(&d(b))
        });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_are_even_in_log_with_one_in_the_middle() {
        let s = scales(0.5, 2.0, 101);
        assert_eq!(s.len(), 101);
        assert!((s[50] - 1.0).abs() < 1e-12);
        assert!((s[0] - 0.5).abs() < 1e-15 && (s[100] - 2.0).abs() < 1e-12);
        assert!((s[75] / s[50] - s[50] / s[25]).abs() < 1e-12);
    }

    #[test]
    fn every_numeric_key_but_the_frequency_is_studied() {
        let keys = default_keys();
        assert!(!keys.contains(&"frequency"));
        assert!(keys.contains(&"d_n") && keys.contains(&"k_sf") && keys.contains(&"beta"));
        assert_eq!(keys.len(), TABLE.len() - 1);
    }
}
