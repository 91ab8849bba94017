//! ISO 8608 random road profiles. The displacement density of a class is
//! G_d(n) = G_d(n0)·(n/n0)^−w with n0 = 0.1 cycles/m and waviness w = 2;
//! the classes A–H have the geometric means G_d(n0) = 16·4^i × 10⁻⁶ m³.
//!
//! A profile is a sum of harmonics with random phases over the standard's
//! band [`BAND`]: on a grid of spacing [`DX`] and length L (a power of two
//! of samples), harmonic k at n_k = k/L has the amplitude √(2·G_d(n_k)/L)
//! and a phase drawn uniformly from a ChaCha8 generator seeded with the
//! realization's seed, summed by one inverse FFT. The left and right tracks
//! have coherence c: the right track's harmonic is c times the left's plus
//! √(1−c²) times an independent one. The same seed gives the same profile
//! on every machine (and so on every backend, which all drive the profile
//! generated here). The profile is periodic (its length is the FFT's), so
//! it is evaluated wrapped around; [`generate`] makes it at least as long
//! as the drive, so no stretch of road is driven twice.

use super::road::error::RoadError;
use super::road::profile::Profile;
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustfft::{num_complex::Complex, FftPlanner};

/// The reference spatial frequency n0 (cycles/m).
pub const N0: f64 = 0.1;
/// The standard's waviness.
pub const WAVINESS: f64 = 2.0;
/// The spatial frequencies a profile holds (cycles/m): ISO 8608's band.
pub const BAND: (f64, f64) = (0.011, 2.83);
/// Grid spacing of a generated profile (m): 7 samples per shortest wave.
pub const DX: f64 = 0.05;
/// The longest profile generated (m).
pub const MAX_LENGTH: f64 = 200_000.0;

/// The classes' letters.
pub const CLASSES: [char; 8] = ['A', 'B', 'C', 'D', 'E', 'F', 'G', 'H'];

/// G_d(n0) of a class (its geometric mean, m³), or None for another letter.
pub fn class_gd(class: char) -> Option<f64> {
    let i = CLASSES
        .iter()
        .position(|c| *c == class.to_ascii_uppercase())?;
    Some(16e-6 * 4f64.powi(i as i32))
}

/// What decides one ISO 8608 realization: the density's level and slope,
/// the tracks' coherence and the phases' seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Realization {
    /// G_d(n0) (m³).
    pub gd: f64,
    /// The waviness w.
    pub waviness: f64,
    /// Coherence of the left and right tracks, 0 to 1.
    pub coherence: f64,
    /// The phases' seed.
    pub seed: u64,
}

impl Realization {
    /// G_d(n) (m³).
    pub fn density(&self, n: f64) -> f64 {
        self.gd * (n / N0).powf(-self.waviness)
    }

    /// Checks each setting, by the road's names (`gd`, `waviness`, `coherence`).
    pub fn validate(&self) -> Result<(), RoadError> {
        use super::road::error::check;
        check(
            "gd",
            self.gd,
            self.gd >= 0.0,
            "must be finite and >= 0 (m^3)",
        )?;
        check(
            "waviness",
            self.waviness,
            self.waviness > 0.0,
            "must be finite and > 0",
        )?;
        check(
            "coherence",
            self.coherence,
            (0.0..=1.0).contains(&self.coherence),
            "must be from 0 to 1",
        )
    }
}

/// The profile of realization `spec` at least `length` metres long,
/// starting at 0.
pub fn generate(spec: &Realization, length: f64) -> Result<Profile, RoadError> {
    spec.validate()?;
    if !(length > 0.0 && length <= MAX_LENGTH) {
        return Err(RoadError::Invalid {
            key: "length",
            value: length,
            rule: "of a generated profile must be above 0 and at most 200 km (lower the speed or the time)",
        });
    }
    let samples = ((length / DX).ceil() as usize + 1)
        .next_power_of_two()
        .max(1024);
    let span = samples as f64 * DX;
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut phase =
        || 2.0 * std::f64::consts::PI * ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64);
    let c = spec.coherence;
    let s = (1.0 - c * c).max(0.0).sqrt();
    let zero = Complex::new(0.0, 0.0);
    let (mut left, mut right) = (vec![zero; samples], vec![zero; samples]);
    for k in 1..samples / 2 {
        let n = k as f64 / span;
        if n < BAND.0 || n > BAND.1 {
            continue;
        }
        let a = (2.0 * spec.density(n) / span).sqrt();
        let l = Complex::from_polar(a, phase());
        let own = Complex::from_polar(a, phase());
        left[k] = l;
        right[k] = l * c + own * s;
    }
    let fft = FftPlanner::new().plan_fft_inverse(samples);
    fft.process(&mut left);
    fft.process(&mut right);
    Ok(Profile {
        periodic: true,
        x0: 0.0,
        dx: DX,
        left: left.iter().map(|z| z.re).collect(),
        right: right.iter().map(|z| z.re).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::psd::welch;

    fn spec(class: char, seed: u64, coherence: f64) -> Realization {
        Realization {
            gd: class_gd(class).unwrap(),
            waviness: WAVINESS,
            coherence,
            seed,
        }
    }

    /// Welch's density of a generated profile, averaged over each octave
    /// of the band, within [`PSD_REL`] of G_d averaged over the same bins.
    const PSD_REL: f64 = 0.1;

    #[test]
    fn a_profiles_density_is_its_classs() {
        for class in ['A', 'C', 'E'] {
            let s = spec(class, 7, 0.0);
            let p = generate(&s, 20_000.0).unwrap();
            for track in [&p.left, &p.right] {
                let w = welch(track, p.dx, 8192);
                let mut lo = 0.04;
                while lo * 2.0 <= 2.5 {
                    let bins: Vec<usize> = (0..w.frequency.len())
                        .filter(|&i| w.frequency[i] >= lo && w.frequency[i] < 2.0 * lo)
                        .collect();
                    let got: f64 = bins.iter().map(|&i| w.density[i]).sum::<f64>();
                    let want: f64 = bins.iter().map(|&i| s.density(w.frequency[i])).sum();
                    let rel = (got - want).abs() / want;
                    assert!(
                        rel < PSD_REL,
                        "class {class}, {lo}-{} cycles/m: {rel}",
                        2.0 * lo
                    );
                    lo *= 2.0;
                }
            }
        }
    }

    /// The variance is the density's integral over the band (Parseval).
    #[test]
    fn a_profiles_variance_is_the_band_integral() {
        let s = spec('C', 1, 0.0);
        let p = generate(&s, 10_000.0).unwrap();
        let n = p.left.len() as f64;
        let mean = p.left.iter().sum::<f64>() / n;
        let var = p.left.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        // ∫ G_d(n0) (n/n0)^-2 dn over the band
        let want = s.gd * N0 * N0 * (1.0 / BAND.0 - 1.0 / BAND.1);
        assert!((var - want).abs() / want < 0.02, "{var} vs {want}");
    }

    #[test]
    fn the_seed_decides_the_profile_and_coherence_ties_the_tracks() {
        let a = generate(&spec('C', 3, 0.0), 500.0).unwrap();
        let b = generate(&spec('C', 3, 0.0), 500.0).unwrap();
        let c = generate(&spec('C', 4, 0.0), 500.0).unwrap();
        assert_eq!(a, b, "the same seed, the same road");
        assert_ne!(a.left, c.left);
        let same = generate(&spec('C', 3, 1.0), 500.0).unwrap();
        assert_eq!(same.left, same.right, "coherence 1: one track");
        assert_eq!(
            same.left, a.left,
            "the left track does not depend on the coherence"
        );
        let corr = |x: &[f64], y: &[f64]| {
            let sxy: f64 = x.iter().zip(y).map(|(a, b)| a * b).sum();
            let sxx: f64 = x.iter().map(|a| a * a).sum();
            let syy: f64 = y.iter().map(|b| b * b).sum();
            sxy / (sxx * syy).sqrt()
        };
        let long = generate(&spec('C', 3, 0.0), 20_000.0).unwrap();
        assert!(
            corr(&long.left, &long.right).abs() < 0.1,
            "independent tracks"
        );
        let half = generate(&spec('C', 3, 0.5), 20_000.0).unwrap();
        let r = corr(&half.left, &half.right);
        assert!((r - 0.5).abs() < 0.1, "coherence 0.5: correlation {r}");
    }
}
