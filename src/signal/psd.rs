//! Welch's estimate of a one-sided power spectral density: Hann-windowed
//! segments overlapping by half, their periodograms averaged. For a road
//! profile sampled every `dx` metres the density is in m³ (m² per cycle/m)
//! against spatial frequency in cycles/m, as ISO 8608 states G_d(n).

use rustfft::{num_complex::Complex, FftPlanner};

/// The spectral density's frequencies and values.
#[derive(Debug, Clone)]
pub struct Spectrum {
    /// Bin centres (cycles per unit of `dx`'s reciprocal).
    pub frequency: Vec<f64>,
    /// One-sided density at each bin.
    pub density: Vec<f64>,
}

/// Welch's estimate of `x`'s density, sampled every `dx`, from segments of
/// `segment` samples (the bin width is 1/(segment·dx)). The mean of each
/// segment is removed. Panics if `x` is shorter than one segment.
pub fn welch(x: &[f64], dx: f64, segment: usize) -> Spectrum {
    assert!(
        segment >= 8 && x.len() >= segment,
        "too short for a segment"
    );
    let window: Vec<f64> = (0..segment)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / segment as f64).cos())
        .collect();
    let power: f64 = window.iter().map(|w| w * w).sum();
    let fft = FftPlanner::new().plan_fft_forward(segment);
    let half = segment / 2;
    let mut sum = vec![0.0; half + 1];
    let mut count = 0usize;
    let mut start = 0;
    let mut buf = vec![Complex::new(0.0, 0.0); segment];
    while start + segment <= x.len() {
        let seg = &x[start..start + segment];
        let mean = seg.iter().sum::<f64>() / segment as f64;
        for (b, (v, w)) in buf.iter_mut().zip(seg.iter().zip(&window)) {
            *b = Complex::new((v - mean) * w, 0.0);
        }
        fft.process(&mut buf);
        for (k, s) in sum.iter_mut().enumerate() {
            *s += buf[k].norm_sqr();
        }
        count += 1;
        start += segment / 2;
    }
    let scale = dx / (power * count as f64);
    let density = sum
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let one_sided = if k == 0 || k == half { 1.0 } else { 2.0 };
            one_sided * s * scale
        })
        .collect();
    let frequency = (0..=half)
        .map(|k| k as f64 / (segment as f64 * dx))
        .collect();
    Spectrum { frequency, density }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sinusoid's density integrates to its variance, A²/2.
    #[test]
    fn the_density_integrates_to_the_variance() {
        let dx = 0.01;
        let a = 0.3;
        let x: Vec<f64> = (0..100_000)
            .map(|i| a * (2.0 * std::f64::consts::PI * 3.7 * i as f64 * dx).sin())
            .collect();
        let s = welch(&x, dx, 4096);
        let df = s.frequency[1] - s.frequency[0];
        let variance: f64 = s.density.iter().sum::<f64>() * df;
        assert!((variance - a * a / 2.0).abs() < 1e-3 * a * a, "{variance}");
    }
}
