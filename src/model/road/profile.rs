//! Sampled road surfaces: cubic Hermite interpolation of two tracks,
//! periodic or held flat beyond their ends, and measured ones read from CSV.

use super::error::RoadError;

/// A road surface sampled every `dx` metres from `x0`: the left and the
/// right track's heights, evaluated between samples by cubic Hermite
/// interpolation with central-difference slopes (height and slope
/// continuous). A periodic surface (a generated ISO 8608 profile, whose
/// sample n would be sample 0 again) wraps around; another is held flat
/// beyond its ends, and a ride stops at its end.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Whether the surface repeats after its samples.
    pub periodic: bool,
    /// Distance of the first sample (m).
    pub x0: f64,
    /// Spacing of the samples (m).
    pub dx: f64,
    /// Left track heights (m).
    pub left: Vec<f64>,
    /// Right track heights (m).
    pub right: Vec<f64>,
}

/// The largest measured profile read (1 GiB: tens of millions of rows).
pub const MAX_PROFILE_BYTES: u64 = 1 << 30;

impl Profile {
    /// Distance of the last sample (m).
    pub fn end(&self) -> f64 {
        self.x0 + (self.left.len() - 1) as f64 * self.dx
    }

    /// Height and slope of the left and the right track at `x` (what
    /// [`Profile::at`] gives for each, the interpolation weights formed once
    /// for both away from the ends).
    #[inline]
    pub fn at_both(&self, x: f64) -> [(f64, f64); 2] {
        let n = self.left.len();
        let u = (x - self.x0) / self.dx;
        if !(u >= 1.0 && u < (n - 2) as f64) {
            return [self.at(&self.left, x), self.at(&self.right, x)];
        }
        let i = u.floor() as usize;
        let s = u - i as f64;
        let (s2, s3) = (s * s, s * s * s);
        // Hermite basis with m0 = (y1 − y₋₁)/2 and m1 = (y2 − y0)/2 folded in.
        let (h00, h10, h01, h11) = (
            2.0 * s3 - 3.0 * s2 + 1.0,
            s3 - 2.0 * s2 + s,
            -2.0 * s3 + 3.0 * s2,
            s3 - s2,
        );
        let (d00, d10, d01, d11) = (
            6.0 * s2 - 6.0 * s,
            3.0 * s2 - 4.0 * s + 1.0,
            -6.0 * s2 + 6.0 * s,
            3.0 * s2 - 2.0 * s,
        );
        let w = [-0.5 * h10, h00 - 0.5 * h11, h01 + 0.5 * h10, 0.5 * h11];
        let dw = [-0.5 * d10, d00 - 0.5 * d11, d01 + 0.5 * d10, 0.5 * d11];
        let inv_dx = 1.0 / self.dx;
        let eval = |t: &[f64]| {
            let y = [t[i - 1], t[i], t[i + 1], t[i + 2]];
            let h = w[0] * y[0] + w[1] * y[1] + w[2] * y[2] + w[3] * y[3];
            let dh = dw[0] * y[0] + dw[1] * y[1] + dw[2] * y[2] + dw[3] * y[3];
            (h, dh * inv_dx)
        };
        [eval(&self.left), eval(&self.right)]
    }

    /// Height and slope of `track` at distance `x`.
    #[inline]
    pub fn at(&self, track: &[f64], x: f64) -> (f64, f64) {
        let n = track.len();
        let mut u = (x - self.x0) / self.dx;
        let inside = u >= 1.0 && u < (n - 2) as f64;
        if self.periodic && !inside {
            u = u.rem_euclid(n as f64);
        } else if u <= 0.0 {
            return (track[0], 0.0);
        } else if u >= (n - 1) as f64 {
            return (track[n - 1], 0.0);
        }
        let i = (u.floor() as usize).min(n - 1);
        let s = u - i as f64;
        let (m0, m1, y0, y1);
        if inside {
            // Away from the ends: all four neighbours exist (the usual case).
            (y0, y1) = (track[i], track[i + 1]);
            m0 = 0.5 * (y1 - track[i - 1]);
            m1 = 0.5 * (track[i + 2] - y0);
        } else if self.periodic {
            let p = |j: isize| track[(i as isize + j).rem_euclid(n as isize) as usize];
            (y0, y1) = (p(0), p(1));
            m0 = 0.5 * (y1 - p(-1));
            m1 = 0.5 * (p(2) - y0);
        } else {
            let p = |j: isize| track[(i as isize + j).clamp(0, n as isize - 1) as usize];
            (y0, y1) = (p(0), p(1));
            // Slopes per sample (central differences; one-sided at the ends).
            m0 = 0.5 * (y1 - p(-1)) * if i == 0 { 2.0 } else { 1.0 };
            m1 = 0.5 * (p(2) - y0) * if i + 2 >= n { 2.0 } else { 1.0 };
        }
        let (s2, s3) = (s * s, s * s * s);
        let h = (2.0 * s3 - 3.0 * s2 + 1.0) * y0
            + (s3 - 2.0 * s2 + s) * m0
            + (-2.0 * s3 + 3.0 * s2) * y1
            + (s3 - s2) * m1;
        let dh = (6.0 * s2 - 6.0 * s) * y0
            + (3.0 * s2 - 4.0 * s + 1.0) * m0
            + (-6.0 * s2 + 6.0 * s) * y1
            + (3.0 * s2 - 2.0 * s) * m1;
        (h, dh / self.dx)
    }

    /// A measured profile: CSV rows of distance (m), left and right height
    /// (m), distances increasing; a header row is skipped. Resampled
    /// linearly onto its smallest spacing (exact at the samples of an
    /// evenly spaced file).
    pub fn from_csv(path: &std::path::Path) -> Result<Profile, RoadError> {
        let fail = |why: String| RoadError::Profile {
            path: path.display().to_string(),
            why,
        };
        // Only a regular file of bounded size: a device or FIFO named as a
        // profile is refused, not read forever.
        let meta = std::fs::metadata(path).map_err(|e| fail(e.to_string()))?;
        if !meta.is_file() {
            return Err(fail("not a regular file".into()));
        }
        if meta.len() > MAX_PROFILE_BYTES {
            return Err(fail(format!(
                "{} bytes, more than the {MAX_PROFILE_BYTES} a profile may have",
                meta.len()
            )));
        }
        let file = std::fs::File::open(path).map_err(|e| fail(e.to_string()))?;
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(std::io::Read::take(file, MAX_PROFILE_BYTES));
        let mut rows: Vec<[f64; 3]> = Vec::new();
        for (line, record) in reader.records().enumerate() {
            let record = record.map_err(|e| fail(e.to_string()))?;
            let values: Vec<Option<f64>> = record.iter().map(|f| f.parse().ok()).collect();
            if line == 0 && values.iter().any(Option::is_none) {
                continue; // the header
            }
            let row = match values[..] {
                [Some(x), Some(l), Some(r)] if x.is_finite() && l.is_finite() && r.is_finite() => {
                    [x, l, r]
                }
                _ => {
                    return Err(fail(format!(
                        "line {}: want three numbers (distance, left, right), got {:?}",
                        line + 1,
                        record.iter().collect::<Vec<_>>()
                    )))
                }
            };
            if let Some(last) = rows.last() {
                if row[0] <= last[0] {
                    return Err(fail(format!(
                        "line {}: distance {} does not increase (previous {})",
                        line + 1,
                        row[0],
                        last[0]
                    )));
                }
            }
            rows.push(row);
        }
        if rows.len() < 4 {
            return Err(fail(format!("{} rows; at least 4 are needed", rows.len())));
        }
        let dx = rows
            .windows(2)
            .map(|w| w[1][0] - w[0][0])
            .fold(f64::INFINITY, f64::min);
        let (x0, x1) = (rows[0][0], rows[rows.len() - 1][0]);
        let n = ((x1 - x0) / dx).floor() as usize + 1;
        if n > 50_000_000 {
            return Err(fail(format!(
                "resampled at its smallest spacing {dx} m it would have {n} samples"
            )));
        }
        let (mut left, mut right) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut j = 0;
        for i in 0..n {
            let x = x0 + i as f64 * dx;
            while j + 2 < rows.len() && rows[j + 1][0] < x {
                j += 1;
            }
            let (a, b) = (rows[j], rows[(j + 1).min(rows.len() - 1)]);
            let s = ((x - a[0]) / (b[0] - a[0])).clamp(0.0, 1.0);
            left.push(a[1] + s * (b[1] - a[1]));
            right.push(a[2] + s * (b[2] - a[2]));
        }
        Ok(Profile {
            periodic: false,
            x0,
            dx,
            left,
            right,
        })
    }
}
