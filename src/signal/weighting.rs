//! ISO 2631-1 frequency weightings (W_k vertical, W_d horizontal, W_e
//! rotational) as the standard defines them: band limiting (a second-order
//! high pass at f1 and low pass at f2, Q = 1/√2), the acceleration–velocity
//! transition (f3, f4, Q4) and, for W_k, the upward step (f5, Q5, f6, Q6).
//! [`Weighting::gain`] is the analog response; [`WeightingFilter`] is the
//! same cascade discretised for a fixed sampling step by the bilinear
//! transform (each section pre-warped at its own corner frequency), run on
//! a signal one sample at a time.

use std::f64::consts::{FRAC_1_SQRT_2, PI};

/// One ISO 2631-1 weighting's constants (Hz, and the sections' Q).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weighting {
    /// The weighting's name in the standard.
    pub name: &'static str,
    /// High-pass corner of the band limiting.
    pub f1: f64,
    /// Low-pass corner of the band limiting.
    pub f2: f64,
    /// Acceleration–velocity transition: numerator corner.
    pub f3: f64,
    /// Transition: denominator corner.
    pub f4: f64,
    /// Transition: denominator Q.
    pub q4: f64,
    /// Upward step (f5, Q5, f6, Q6), where the weighting has one.
    pub step: Option<(f64, f64, f64, f64)>,
}

/// Vertical whole-body vibration, seated (ISO 2631-1 Table 3).
pub const W_K: Weighting = Weighting {
    name: "W_k",
    f1: 0.4,
    f2: 100.0,
    f3: 12.5,
    f4: 12.5,
    q4: 0.63,
    step: Some((2.37, 0.91, 3.35, 0.91)),
};

/// Horizontal whole-body vibration (ISO 2631-1 Table 3).
pub const W_D: Weighting = Weighting {
    name: "W_d",
    f1: 0.4,
    f2: 100.0,
    f3: 2.0,
    f4: 2.0,
    q4: 0.63,
    step: None,
};

/// Rotational vibration, seated: roll and pitch (ISO 2631-1 Table 3).
pub const W_E: Weighting = Weighting {
    name: "W_e",
    f1: 0.4,
    f2: 100.0,
    f3: 1.0,
    f4: 1.0,
    q4: 0.63,
    step: None,
};

/// A rational section b(s)/a(s) of degree two, coefficients from s⁰ up.
#[derive(Debug, Clone, Copy)]
struct Analog {
    b: [f64; 3],
    a: [f64; 3],
    /// The frequency (Hz) the bilinear transform is pre-warped at.
    warp: f64,
}

impl Analog {
    fn at(&self, s: (f64, f64)) -> (f64, f64) {
        let poly = |c: &[f64; 3]| {
            // c0 + c1 s + c2 s², s complex
            let s2 = (s.0 * s.0 - s.1 * s.1, 2.0 * s.0 * s.1);
            (c[0] + c[1] * s.0 + c[2] * s2.0, c[1] * s.1 + c[2] * s2.1)
        };
        div(poly(&self.b), poly(&self.a))
    }
}

fn div(n: (f64, f64), d: (f64, f64)) -> (f64, f64) {
    let m = d.0 * d.0 + d.1 * d.1;
    ((n.0 * d.0 + n.1 * d.1) / m, (n.1 * d.0 - n.0 * d.1) / m)
}

fn mul(x: (f64, f64), y: (f64, f64)) -> (f64, f64) {
    (x.0 * y.0 - x.1 * y.1, x.0 * y.1 + x.1 * y.0)
}

impl Weighting {
    /// The cascade's sections: high pass, low pass, transition, step.
    fn sections(&self) -> Vec<Analog> {
        let w = |f: f64| 2.0 * PI * f;
        let (w1, w2, w3, w4) = (w(self.f1), w(self.f2), w(self.f3), w(self.f4));
        let q1 = FRAC_1_SQRT_2;
        let mut s = vec![
            Analog {
                b: [0.0, 0.0, 1.0],
                a: [w1 * w1, w1 / q1, 1.0],
                warp: self.f1,
            },
            Analog {
                b: [w2 * w2, 0.0, 0.0],
                a: [w2 * w2, w2 / q1, 1.0],
                warp: self.f2,
            },
            Analog {
                b: [1.0, 1.0 / w3, 0.0],
                a: [1.0, 1.0 / (self.q4 * w4), 1.0 / (w4 * w4)],
                warp: self.f4,
            },
        ];
        if let Some((f5, q5, f6, q6)) = self.step {
            let (w5, w6) = (w(f5), w(f6));
            let k = (w5 / w6).powi(2);
            s.push(Analog {
                b: [k, k / (q5 * w5), k / (w5 * w5)],
                a: [1.0, 1.0 / (q6 * w6), 1.0 / (w6 * w6)],
                warp: f6,
            });
        }
        s
    }

    /// |W(j2πf)|: the analog weighting's gain at `f` Hz.
    pub fn gain(&self, f: f64) -> f64 {
        let s = (0.0, 2.0 * PI * f);
        let h = self
            .sections()
            .iter()
            .fold((1.0, 0.0), |h, sec| mul(h, sec.at(s)));
        h.0.hypot(h.1)
    }
}

/// One discretised second-order section (transposed direct form II).
#[derive(Debug, Clone, Copy)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    z: [f64; 2],
}

impl Biquad {
    /// `sec` by the bilinear transform at step `dt`, pre-warped at its
    /// corner (so the corner's gain is exact); corners at or above the
    /// Nyquist frequency are warped at 0.9 of it.
    fn bilinear(sec: &Analog, dt: f64) -> Biquad {
        let nyquist = 0.5 / dt;
        let f = sec.warp.min(0.9 * nyquist);
        let wd = 2.0 * PI * f;
        let k = wd / (wd * dt / 2.0).tan();
        // s = k (1 − z⁻¹)/(1 + z⁻¹): multiply through by (1 + z⁻¹)².
        let expand = |c: &[f64; 3]| {
            let (c0, c1, c2) = (c[0], c[1] * k, c[2] * k * k);
            [c0 + c1 + c2, 2.0 * c0 - 2.0 * c2, c0 - c1 + c2]
        };
        let (b, a) = (expand(&sec.b), expand(&sec.a));
        Biquad {
            b: [b[0] / a[0], b[1] / a[0], b[2] / a[0]],
            a: [a[1] / a[0], a[2] / a[0]],
            z: [0.0; 2],
        }
    }

    #[inline]
    fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }

    /// The section's response at `f` Hz for step `dt`.
    fn response(&self, f: f64, dt: f64) -> (f64, f64) {
        let w = 2.0 * PI * f * dt;
        // z⁻¹ = e^{−jw}
        let zi = (w.cos(), -w.sin());
        let zi2 = mul(zi, zi);
        let num = (
            self.b[0] + self.b[1] * zi.0 + self.b[2] * zi2.0,
            self.b[1] * zi.1 + self.b[2] * zi2.1,
        );
        let den = (
            1.0 + self.a[0] * zi.0 + self.a[1] * zi2.0,
            self.a[0] * zi.1 + self.a[1] * zi2.1,
        );
        div(num, den)
    }
}

/// A weighting discretised for sampling step `dt`, holding its state: feed
/// it a signal sample by sample.
#[derive(Debug, Clone)]
pub struct WeightingFilter {
    sections: Vec<Biquad>,
    dt: f64,
}

impl WeightingFilter {
    /// `weighting` at sampling step `dt` (s), state at rest.
    pub fn new(weighting: &Weighting, dt: f64) -> WeightingFilter {
        WeightingFilter {
            sections: weighting
                .sections()
                .iter()
                .map(|s| Biquad::bilinear(s, dt))
                .collect(),
            dt,
        }
    }

    /// Each section's coefficients ([b0, b1, b2], [a1, a2], a0 = 1), for
    /// engines that run the same cascade on their own number types (the
    /// CPU's lanes run it on every lane at once).
    pub fn coefficients(&self) -> Vec<([f64; 3], [f64; 2])> {
        self.sections.iter().map(|s| (s.b, s.a)).collect()
    }

    /// The weighted value of the next sample `x`.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |v, s| s.step(v))
    }

    /// The discrete filter's gain at `f` Hz (what the standard's tables are
    /// compared with).
    pub fn gain(&self, f: f64) -> f64 {
        let h = self
            .sections
            .iter()
            .fold((1.0, 0.0), |h, s| mul(h, s.response(f, self.dt)));
        h.0.hypot(h.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ISO 2631-1 Table 3's gains (×1000) at its one-third-octave centre
    /// frequencies: W_k and W_d.
    const TABLE_K: [(f64, f64); 16] = [
        (0.1, 31.2),
        (0.5, 418.0),
        (1.0, 482.0),
        (1.6, 494.0),
        (2.0, 531.0),
        (4.0, 967.0),
        (5.0, 1039.0),
        (6.3, 1054.0),
        (8.0, 1036.0),
        (10.0, 988.0),
        (12.5, 902.0),
        (16.0, 768.0),
        (20.0, 636.0),
        (31.5, 405.0),
        (63.0, 186.0),
        (100.0, 88.7),
    ];
    const TABLE_D: [(f64, f64); 9] = [
        (0.1, 62.4),
        (0.5, 853.0),
        (1.0, 1011.0),
        (2.0, 890.0),
        (4.0, 512.0),
        (8.0, 253.0),
        (16.0, 125.0),
        (31.5, 63.2),
        (80.0, 21.1),
    ];

    /// The table rounds to three significant figures.
    const TABLE_REL: f64 = 0.005;
    /// The bilinear transform at 1 kHz within 2 % of the table up to 31.5 Hz.
    const DISCRETE_REL: f64 = 0.02;

    #[test]
    fn the_analog_weightings_have_the_tabulated_gains() {
        for (w, table) in [(W_K, &TABLE_K[..]), (W_D, &TABLE_D[..])] {
            for &(f, g) in table {
                let rel = (1000.0 * w.gain(f) - g).abs() / g;
                assert!(
                    rel < TABLE_REL,
                    "{} at {f} Hz: {} vs {g}",
                    w.name,
                    1000.0 * w.gain(f)
                );
            }
        }
    }

    #[test]
    fn the_discrete_filters_keep_the_gains_within_the_band_used() {
        let dt = 1e-3;
        for (w, table) in [(W_K, &TABLE_K[..]), (W_D, &TABLE_D[..])] {
            let filter = WeightingFilter::new(&w, dt);
            for &(f, g) in table.iter().filter(|(f, _)| *f <= 31.5) {
                let rel = (1000.0 * filter.gain(f) - g).abs() / g;
                assert!(
                    rel < DISCRETE_REL,
                    "{} at {f} Hz: {}",
                    w.name,
                    1000.0 * filter.gain(f)
                );
            }
        }
        // W_e: the same cascade with the standard's constants, discrete
        // against analog.
        let filter = WeightingFilter::new(&W_E, dt);
        for f in [0.5, 1.0, 2.0, 5.0, 10.0, 20.0] {
            let rel = (filter.gain(f) - W_E.gain(f)).abs() / W_E.gain(f);
            assert!(rel < DISCRETE_REL, "W_e at {f} Hz");
        }
    }

    /// A sinusoid run through the filter comes out scaled by the filter's
    /// gain: the sample loop is the transfer function it claims.
    #[test]
    fn a_sinusoid_is_weighted_by_the_gain() {
        let dt = 1e-3;
        for f in [1.0, 6.3, 16.0] {
            let mut filter = WeightingFilter::new(&W_K, dt);
            let n = (200.0 / f / dt) as usize;
            let (mut sum_in, mut sum_out) = (0.0, 0.0);
            for i in 0..n {
                let x = (2.0 * PI * f * i as f64 * dt).sin();
                let y = filter.step(x);
                if i >= n / 2 {
                    sum_in += x * x;
                    sum_out += y * y;
                }
            }
            let ratio = (sum_out / sum_in).sqrt();
            let want = filter.gain(f);
            assert!(
                (ratio - want).abs() / want < 2e-3,
                "{f} Hz: {ratio} vs {want}"
            );
        }
    }
}
