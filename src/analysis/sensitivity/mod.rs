//! The paper's open question, which parameter removes the chaos: every
//! parameter of the table scaled over a range (the others at their values),
//! each member settled and classified, as one ensemble; each threshold
//! between chaos and a settled response bisected (all of them together, one
//! ensemble a round); and for each parameter the windows of one class and
//! the smallest change that leaves chaos for a stated stretch
//! ([`thresholds`]).

pub mod thresholds;

/// The frequency `sensitivity` studies unless told otherwise: the paper's chaotic 3.4 Hz (Hz).
pub const FREQUENCY: f64 = 3.4;

use super::settle::{settle, Policy, Track, Verdict};
use crate::ensemble::{Backend, BackendError, Progress};
use crate::model::params::{Value, TABLE};
use crate::model::Params;
use thresholds::{insert, leaving, next_scales, windows, Leaving, Row, Window};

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
    /// Each key's members, increasing in scale: the scan's, the baseline
    /// at 1, and those the refinement added ([`thresholds`]).
    pub rows: Vec<Row>,
    /// Members the refinement added, over all keys.
    pub refined: usize,
}

/// The smallest change of one parameter that leaves the chaos.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// The key.
    pub key: &'static str,
    /// The threshold nearest 1 (in ln) past which the response is settled
    /// for [`thresholds::STRETCH_REL`]; None if the unscaled response is not
    /// chaotic or no such change lies in the range.
    pub nearest: Option<Leaving>,
}

impl Change {
    /// The change in percent, e.g. −13.0 for ×0.87.
    pub fn percent(&self) -> Option<f64> {
        self.nearest.map(|l| 100.0 * (l.edge.scale() - 1.0))
    }

    /// Its error in percentage points (the threshold's half bracket).
    pub fn percent_error(&self) -> Option<f64> {
        self.nearest
            .and_then(|l| l.edge.error().map(|e| 100.0 * e * l.edge.scale()))
    }
}

/// A change in words: `x0.930 (-7.0 % ± 0.05): period-1, settled to
/// x0.820; 1 narrower window before` (the error in percentage points, to
/// its first digit; "at the scan's resolution" where there is none).
pub fn describe_change(
    scale: f64,
    percent: f64,
    error: Option<f64>,
    class: &str,
    settled_to: f64,
    narrower: usize,
) -> String {
    let err = match error {
        Some(e) if e > 0.0 => format!(" ± {e:.0e}"),
        _ => String::new(),
    };
    let mut s = format!("x{scale:.4} ({percent:+.2} %{err}): {class}, settled to x{settled_to:.3}");
    if narrower > 0 {
        let w = if narrower == 1 { "window" } else { "windows" };
        s.push_str(&format!(
            "; {narrower} narrower settled {w} nearer x1, where the chaos returned"
        ));
    }
    s
}

impl Change {
    /// [`describe_change`] of this change (None where there is none).
    pub fn describe(&self) -> Option<String> {
        let l = self.nearest?;
        Some(describe_change(
            l.edge.scale(),
            self.percent()?,
            self.percent_error(),
            &l.class.to_string(),
            l.until.scale(),
            l.narrower,
        ))
    }
}

/// The progress of refinement rounds: their integration and notices go
/// through, not their decided points or work left (the progress counts the
/// scan's members, which a refinement's are not).
struct Refining<'a>(&'a dyn Progress);

impl Progress for Refining<'_> {
    fn advance(&self, member_steps: u64) {
        self.0.advance(member_steps);
    }

    fn notice(&self, message: &str) {
        self.0.notice(message);
    }
}

/// Refinement rounds at most: each halves every open bracket in ln, so 40
/// narrow a factor 2 to 1e-12, and every gap of a stretch.
const MAX_ROUNDS: usize = 60;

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
        let mut s = Sensitivity {
            keys: self.keys.clone(),
            scales: self.scales.clone(),
            verdicts,
            baseline,
            rows: Vec::new(),
            refined: 0,
        };
        s.rows = (0..s.keys.len()).map(|r| s.scan_row(r)).collect();
        s.refined = self.refine(backend, &mut s.rows, progress)?;
        Ok(s)
    }

    /// Refines every key's row ([`thresholds::next_scales`]), all keys' new
    /// members as one ensemble a round; returns the members added.
    fn refine(
        &self,
        backend: &mut dyn Backend,
        rows: &mut [Row],
        progress: &dyn Progress,
    ) -> Result<usize, BackendError> {
        let mut added = 0;
        for _ in 0..MAX_ROUNDS {
            let next: Vec<(usize, f64)> = rows
                .iter()
                .enumerate()
                .flat_map(|(r, row)| next_scales(row).into_iter().map(move |s| (r, s)))
                .collect();
            if next.is_empty() {
                break;
            }
            let tracks = next
                .iter()
                .map(|&(r, scale)| {
                    Ok(Track {
                        points: vec![self.params(self.keys[r], scale)?],
                        initial: [0.0; 14],
                    })
                })
                .collect::<Result<Vec<_>, BackendError>>()?;
            let settled = settle(backend, &tracks, &self.policy, &Refining(progress))?;
            for (&(r, scale), v) in next.iter().zip(settled) {
                insert(&mut rows[r], scale, v[0].class);
            }
            added += next.len();
        }
        Ok(added)
    }
}

impl Sensitivity {
    /// Key `r`'s verdicts over the scales.
    pub fn row(&self, r: usize) -> &[Verdict] {
        let n = self.scales.len();
        &self.verdicts[r * n..(r + 1) * n]
    }

    /// Key `r`'s scan members in increasing scale, the baseline at 1 among
    /// them (a scan member at 1 stands for it).
    fn scan_row(&self, r: usize) -> Row {
        let mut row: Row = self
            .scales
            .iter()
            .copied()
            .zip(self.row(r).iter().map(|v| v.class))
            .collect();
        if !self.scales.iter().any(|s| (s - 1.0).abs() < 1e-12) {
            insert(&mut row, 1.0, self.baseline.class);
        }
        row
    }

    /// Key `r`'s windows of one class, lowest scale first.
    pub fn windows(&self, r: usize) -> Vec<Window> {
        windows(&self.rows[r])
    }

    /// For each key, the smallest change that leaves chaos for the stated
    /// stretch; ranked from the smallest change up, keys with none last.
    pub fn ranking(&self) -> Vec<Change> {
        let mut out: Vec<Change> = (0..self.keys.len())
            .map(|r| Change {
                key: self.keys[r],
                nearest: leaving(&self.rows[r]),
            })
            .collect();
        out.sort_by(|a, b| {
            let d = |c: &Change| {
                c.nearest
                    .map_or(f64::INFINITY, |l| l.edge.scale().ln().abs())
            };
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
