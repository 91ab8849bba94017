//! Roads other than the paper's sinusoid in time: a road is a surface
//! (a height along the distance for the left and the right track) driven
//! at a speed, so that the rear wheels see the front wheels' road delayed
//! by wheelbase/speed. [`RoadSpec`] is what a user chooses; [`RoadInput`]
//! is the built road the engines evaluate, giving each wheel's height and
//! its rate (speed × slope) at any time.
//!
//! At t = 0 the rear wheels stand at the surface's start and the front
//! wheels a wheelbase ahead, except for the analytic roads (`sine-speed`,
//! `bump`), where the front wheels start at distance 0. Corner order is
//! [`super::rhs::CORNERS`]: fl, fr, rl, rr (left track for fl and rl).

use super::iso8608;
use super::Params;
use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::Arc;

/// The road kinds a user chooses by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RoadKind {
    /// The paper's road: A sin(ωt + phase) per wheel (MODEL.md), no speed.
    Sine,
    /// The same sinusoid in space, wavelength λ, driven at a speed: its
    /// frequency is speed/λ and the rear's phase delay 360°·wheelbase/λ.
    SineSpeed,
    /// An ISO 8608 random profile of a class or a G_d(n0), from a seed.
    Iso8608,
    /// A half-sine bump of a height and length, at a distance ahead.
    Bump,
    /// A measured profile from a CSV (distance, left, right).
    Profile,
}

impl RoadKind {
    /// Every kind, as its name.
    pub const NAMES: [&'static str; 5] = ["sine", "sine-speed", "iso8608", "bump", "profile"];

    /// The kind's name.
    pub fn name(self) -> &'static str {
        match self {
            RoadKind::Sine => "sine",
            RoadKind::SineSpeed => "sine-speed",
            RoadKind::Iso8608 => "iso8608",
            RoadKind::Bump => "bump",
            RoadKind::Profile => "profile",
        }
    }

    /// The kind of that name.
    pub fn parse(s: &str) -> Option<RoadKind> {
        Self::NAMES
            .iter()
            .position(|n| n.eq_ignore_ascii_case(s.trim()))
            .map(|i| {
                [
                    RoadKind::Sine,
                    RoadKind::SineSpeed,
                    RoadKind::Iso8608,
                    RoadKind::Bump,
                    RoadKind::Profile,
                ][i]
            })
    }
}

/// Which tracks a bump lies across.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BumpSide {
    /// Across the whole lane.
    Both,
    /// Under the left wheels only.
    Left,
    /// Under the right wheels only.
    Right,
}

/// A road as the user chose it (config `[road]`, or the command's flags).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoadSpec {
    /// Which road.
    pub kind: RoadKind,
    /// Driving speed (m/s).
    pub speed: f64,
    /// `sine-speed`: the wavelength (m); the amplitude and the left/right
    /// phase β are the parameters' `amplitude` and `beta`.
    pub wavelength: f64,
    /// `iso8608`: the class (A–H), which sets `gd` to the class's
    /// geometric mean; or None where `gd` is given.
    pub class: Option<char>,
    /// `iso8608`: G_d(n0), the displacement density at n0 = 0.1 cycles/m (m³).
    pub gd: f64,
    /// `iso8608`: the waviness w of G_d(n) = G_d(n0)·(n/n0)^−w.
    pub waviness: f64,
    /// `iso8608`: coherence of the left and right tracks, 0 (independent)
    /// to 1 (identical), the same at every spatial frequency.
    pub coherence: f64,
    /// `iso8608`: the realization's seed.
    pub seed: u64,
    /// `bump`: height (m).
    pub bump_height: f64,
    /// `bump`: length along the road (m).
    pub bump_length: f64,
    /// `bump`: distance from the front wheels to the bump's start at t = 0 (m).
    pub bump_at: f64,
    /// `bump`: the tracks it lies across.
    pub bump_side: BumpSide,
    /// `profile`: the CSV of distance (m), left and right height (m).
    pub profile: Option<PathBuf>,
}

impl Default for RoadSpec {
    fn default() -> RoadSpec {
        RoadSpec {
            kind: RoadKind::Sine,
            speed: 20.0,
            wavelength: 10.0,
            class: None,
            gd: iso8608::class_gd('C').expect("class C"),
            waviness: iso8608::WAVINESS,
            coherence: 0.0,
            seed: 0,
            bump_height: 0.1,
            bump_length: 0.5,
            bump_at: 5.0,
            bump_side: BumpSide::Both,
            profile: None,
        }
    }
}

/// Why a road was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RoadError {
    /// A setting out of its range.
    #[error("road setting `{key}` = {value} {rule}")]
    Invalid {
        /// The setting.
        key: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        rule: &'static str,
    },
    /// An ISO 8608 class other than A–H.
    #[error("road class `{0}` is not one of ISO 8608's A to H")]
    Class(String),
    /// A road kind name that is none of [`RoadKind::NAMES`].
    #[error("road `{0}` is none of sine, sine-speed, iso8608, bump, profile")]
    Kind(String),
    /// A step too long for the road's shortest wave at its speed.
    #[error("a step of {dt} s puts {steps:.1} steps in the road's shortest wave ({wave} m at {speed} m/s, {frequency:.4} Hz); at least {ROAD_STEPS_PER_WAVE} are needed: a step of at most {most:.3e} s, or a lower speed")]
    StepTooLong {
        /// The step (s).
        dt: f64,
        /// Steps per shortest wave.
        steps: f64,
        /// The shortest wave (m).
        wave: f64,
        /// The speed (m/s).
        speed: f64,
        /// The wave's frequency at the speed (Hz).
        frequency: f64,
        /// The longest step that resolves it (s).
        most: f64,
    },
    /// A measured profile that cannot be used.
    #[error("road profile {path}: {why}")]
    Profile {
        /// The file.
        path: String,
        /// What is wrong, with its line where there is one.
        why: String,
    },
}

/// The fewest RK4 steps a step must put in the shortest wave a road holds
/// at its speed. At 8 (ω·dt ≤ π/4) the forcing is sampled well inside its
/// Nyquist limit and RK4's error on a wave is below 0.2 % a step; fewer
/// alias it (a 999 Hz road at 1 ms steps reads as a slow one). The paper's
/// sinusoid in time has its own, finer rule (whole steps per period).
pub const ROAD_STEPS_PER_WAVE: f64 = 8.0;

impl RoadSpec {
    /// The shortest wave the road holds (m): `sine-speed`'s wavelength, the
    /// top of ISO 8608's band, twice a bump's length (its half-sine), twice
    /// a measured profile's sample spacing (its Nyquist wave); none for
    /// the sinusoid in time, or a profile not yet read.
    pub fn shortest_wave(&self, measured: Option<&Profile>) -> Option<f64> {
        match self.kind {
            RoadKind::Sine => None,
            RoadKind::SineSpeed => Some(self.wavelength),
            RoadKind::Iso8608 => Some(1.0 / iso8608::BAND.1),
            RoadKind::Bump => Some(2.0 * self.bump_length),
            RoadKind::Profile => measured.map(|p| 2.0 * p.dx),
        }
    }

    /// Refuses a step `dt` that puts fewer than [`ROAD_STEPS_PER_WAVE`]
    /// steps in the road's shortest wave at `speed`.
    pub fn check_step(
        &self,
        dt: f64,
        speed: f64,
        measured: Option<&Profile>,
    ) -> Result<(), RoadError> {
        let Some(wave) = self.shortest_wave(measured) else {
            return Ok(());
        };
        if !(speed > 0.0 && wave > 0.0) {
            return Ok(());
        }
        let frequency = speed / wave;
        let steps = 1.0 / (frequency * dt);
        if steps >= ROAD_STEPS_PER_WAVE {
            return Ok(());
        }
        Err(RoadError::StepTooLong {
            dt,
            steps,
            wave,
            speed,
            frequency,
            most: 1.0 / (frequency * ROAD_STEPS_PER_WAVE),
        })
    }

    /// Checks every setting the kind uses.
    pub fn validate(&self) -> Result<(), RoadError> {
        let check = |key, value: f64, ok: bool, rule| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(RoadError::Invalid { key, value, rule })
            }
        };
        check(
            "speed",
            self.speed,
            self.speed > 0.0,
            "must be finite and > 0 (m/s)",
        )?;
        match self.kind {
            RoadKind::SineSpeed => check(
                "wavelength",
                self.wavelength,
                self.wavelength > 0.0,
                "must be finite and > 0 (m)",
            )?,
            RoadKind::Iso8608 => {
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
                )?;
            }
            RoadKind::Bump => {
                check(
                    "bump_height",
                    self.bump_height,
                    self.bump_height.abs() <= 1.0,
                    "must be finite and at most 1 m either way",
                )?;
                check(
                    "bump_length",
                    self.bump_length,
                    self.bump_length > 0.0,
                    "must be finite and > 0 (m)",
                )?;
                check(
                    "bump_at",
                    self.bump_at,
                    self.bump_at >= 0.0,
                    "must be finite and >= 0 (m)",
                )?;
            }
            RoadKind::Sine | RoadKind::Profile => {}
        }
        Ok(())
    }

    /// Sets the ISO 8608 class, and G_d(n0) to its geometric mean.
    pub fn set_class(&mut self, class: &str) -> Result<(), RoadError> {
        let c = class.trim().to_ascii_uppercase();
        let gd = (c.chars().count() == 1)
            .then(|| c.chars().next().and_then(iso8608::class_gd))
            .flatten()
            .ok_or_else(|| RoadError::Class(class.to_string()))?;
        self.class = c.chars().next();
        self.gd = gd;
        Ok(())
    }

    /// A description in a few words, e.g. "iso8608 class C, G_d(n0) =
    /// 2.56e-4 m³, w = 2, coherence 0, seed 3, at 20 m/s".
    pub fn describe(&self) -> String {
        match self.kind {
            RoadKind::Sine => self.surface(),
            _ => format!("{}, at {} m/s", self.surface(), self.speed),
        }
    }

    /// [`RoadSpec::describe`] without the speed.
    pub fn surface(&self) -> String {
        match self.kind {
            RoadKind::Sine => "the paper's sinusoid".into(),
            RoadKind::SineSpeed => format!("sine-speed λ = {} m", self.wavelength),
            RoadKind::Iso8608 => format!(
                "iso8608 {}G_d(n0) = {:e} m³, w = {}, coherence {}, seed {}",
                self.class.map_or(String::new(), |c| format!("class {c}, ")),
                self.gd,
                self.waviness,
                self.coherence,
                self.seed
            ),
            RoadKind::Bump => format!(
                "half-sine bump {} m high, {} m long, {} m ahead ({})",
                self.bump_height,
                self.bump_length,
                self.bump_at,
                match self.bump_side {
                    BumpSide::Both => "both tracks",
                    BumpSide::Left => "left track",
                    BumpSide::Right => "right track",
                }
            ),
            RoadKind::Profile => format!(
                "profile {}",
                self.profile
                    .as_ref()
                    .map_or("?".into(), |p| p.display().to_string())
            ),
        }
    }
}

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

/// The surface of a built road, as the engines evaluate it (the GPU's ride
/// kernel packs it into its member record).
#[derive(Debug, Clone)]
pub enum Surface {
    /// amp·sin(k x + phase), the left track's phase β, the right's 0.
    Sine {
        /// Amplitude (m).
        amp: f64,
        /// Wavenumber 2π/λ (rad/m).
        k: f64,
        /// The left track's phase (rad).
        beta: f64,
    },
    /// A half-sine bump over [at, at + length] on the chosen tracks.
    Bump {
        /// Height (m).
        height: f64,
        /// Length along the road (m).
        length: f64,
        /// Distance of its start (m).
        at: f64,
        /// Whether it lies under the left and the right track.
        tracks: [bool; 2],
    },
    /// A sampled surface (shared by the members that drive it).
    Table(Arc<Profile>),
}

/// Each wheel's road height (m) and its rate (m/s), corners fl, fr, rl, rr.
pub type Wheels = ([f64; 4], [f64; 4]);

/// A road ready to drive: its surface, the speed and the wheelbase.
#[derive(Debug, Clone)]
pub struct RoadInput {
    surface: Surface,
    /// Speed (m/s).
    pub speed: f64,
    /// Wheelbase a + b (m).
    pub wheelbase: f64,
    /// Distance of the front wheels at t = 0 (m).
    pub start: f64,
}

impl RoadInput {
    /// The road of `spec` (not `sine`, which the vehicle itself evaluates)
    /// for a car of `params`, long enough for `duration` seconds (iso8608);
    /// `profile` is the surface where one was generated or read already
    /// (shared by the members driving it).
    pub fn build(
        spec: &RoadSpec,
        params: &Params,
        profile: Option<Arc<Profile>>,
    ) -> Result<RoadInput, RoadError> {
        spec.validate()?;
        let wheelbase = params.a + params.b;
        let (surface, start) = match spec.kind {
            RoadKind::Sine => {
                return Err(RoadError::Kind(
                    "sine (the vehicle's own sinusoid in time)".into(),
                ))
            }
            RoadKind::SineSpeed => (
                Surface::Sine {
                    amp: params.amplitude,
                    k: 2.0 * PI / spec.wavelength,
                    beta: params.beta.to_radians(),
                },
                0.0,
            ),
            RoadKind::Bump => (
                Surface::Bump {
                    height: spec.bump_height,
                    length: spec.bump_length,
                    at: spec.bump_at,
                    tracks: match spec.bump_side {
                        BumpSide::Both => [true, true],
                        BumpSide::Left => [true, false],
                        BumpSide::Right => [false, true],
                    },
                },
                0.0,
            ),
            RoadKind::Iso8608 | RoadKind::Profile => {
                let p = profile.ok_or_else(|| RoadError::Profile {
                    path: "?".into(),
                    why: "no surface was generated or read for this road".into(),
                })?;
                let start = p.x0 + wheelbase;
                (Surface::Table(p), start)
            }
        };
        Ok(RoadInput {
            surface,
            speed: spec.speed,
            wheelbase,
            start,
        })
    }

    /// Its surface.
    pub fn surface(&self) -> &Surface {
        &self.surface
    }

    /// The longest time the road can be driven before the front wheels
    /// leave a sampled surface (None: without end, or periodic).
    pub fn longest_time(&self) -> Option<f64> {
        match &self.surface {
            Surface::Table(p) if !p.periodic => {
                Some(((p.end() - self.start) / self.speed).max(0.0))
            }
            _ => None,
        }
    }

    /// Height and slope of the left (`side` 0) or right (1) track at `x`.
    #[inline]
    fn track(&self, side: usize, x: f64) -> (f64, f64) {
        match &self.surface {
            Surface::Sine { amp, k, beta } => {
                let phase = k * x + if side == 0 { *beta } else { 0.0 };
                let (s, c) = phase.sin_cos();
                (amp * s, amp * k * c)
            }
            Surface::Bump {
                height,
                length,
                at,
                tracks,
            } => {
                let u = (x - at) / length;
                if !tracks[side] || !(0.0..=1.0).contains(&u) {
                    return (0.0, 0.0);
                }
                let (s, c) = (PI * u).sin_cos();
                (height * s, height * PI / length * c)
            }
            Surface::Table(p) => p.at(if side == 0 { &p.left } else { &p.right }, x),
        }
    }

    /// Each wheel's road height and its rate at time `t`.
    #[inline]
    pub fn wheels(&self, t: f64) -> Wheels {
        let front = self.start + self.speed * t;
        let rear = front - self.wheelbase;
        if let Surface::Table(p) = &self.surface {
            let ([fl, fr], [rl, rr]) = (p.at_both(front), p.at_both(rear));
            let v = self.speed;
            return (
                [fl.0, fr.0, rl.0, rr.0],
                [v * fl.1, v * fr.1, v * rl.1, v * rr.1],
            );
        }
        let mut r = [0.0; 4];
        let mut r_dot = [0.0; 4];
        for (c, (x, side)) in [(front, 0), (front, 1), (rear, 0), (rear, 1)]
            .into_iter()
            .enumerate()
        {
            let (h, slope) = self.track(side, x);
            r[c] = h;
            r_dot[c] = self.speed * slope;
        }
        (r, r_dot)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `sine-speed` is the paper's sinusoid at frequency v/λ with the rear
    /// delayed by 360°·L/λ.
    #[test]
    fn a_sinusoid_in_space_is_the_papers_road_at_its_frequency_and_delay() {
        let p = Params::default();
        let spec = RoadSpec {
            kind: RoadKind::SineSpeed,
            speed: 17.0,
            wavelength: 4.3,
            ..RoadSpec::default()
        };
        let road = RoadInput::build(&spec, &p, None).unwrap();
        let l = p.a + p.b;
        let sine = Params {
            frequency: spec.speed / spec.wavelength,
            alpha: -360.0 * l / spec.wavelength,
            ..p
        };
        let v = super::super::Vehicle::new(&sine);
        for t in [0.0, 0.013, 0.4, 2.77] {
            let (r, rd) = road.wheels(t);
            let (rs, rsd) = v.road(v.road_phase(t));
            for c in 0..4 {
                assert!((r[c] - rs[c]).abs() < 1e-12, "height {c} at {t}");
                assert!((rd[c] - rsd[c]).abs() < 1e-10, "rate {c} at {t}");
            }
        }
    }

    /// The rear wheels meet the bump wheelbase/speed after the front ones,
    /// and its rate is the speed times its slope.
    #[test]
    fn the_rear_wheels_meet_the_bump_a_wheelbase_later() {
        let p = Params::default();
        let spec = RoadSpec {
            kind: RoadKind::Bump,
            speed: 10.0,
            bump_at: 2.0,
            bump_length: 0.5,
            bump_height: 0.08,
            ..RoadSpec::default()
        };
        let road = RoadInput::build(&spec, &p, None).unwrap();
        let top_front = (2.0 + 0.25) / 10.0;
        let top_rear = top_front + (p.a + p.b) / 10.0;
        let (r, rd) = road.wheels(top_front);
        assert!((r[0] - 0.08).abs() < 1e-12 && (r[1] - 0.08).abs() < 1e-12);
        assert_eq!([r[2], r[3]], [0.0, 0.0]);
        assert!(rd[0].abs() < 1e-9);
        let (r, _) = road.wheels(top_rear);
        assert!((r[2] - 0.08).abs() < 1e-12 && r[0] == 0.0);
        let (_, rd) = road.wheels(2.0 / 10.0 + 1e-9);
        assert!((rd[0] - 10.0 * 0.08 * PI / 0.5).abs() < 1e-6);
    }

    /// Interpolation is exact for a cubic's samples away from the ends, and
    /// the slope is the height's derivative.
    #[test]
    fn a_sampled_track_interpolates_smoothly() {
        let dx = 0.1;
        let f = |x: f64| 0.01 * x * x - 0.002 * x * x * x + 0.3;
        let xs: Vec<f64> = (0..60).map(|i| f(i as f64 * dx)).collect();
        let p = Profile {
            periodic: false,
            x0: 0.0,
            dx,
            left: xs.clone(),
            right: xs,
        };
        for x in [1.03, 2.5, 3.77] {
            let (h, s) = p.at(&p.left, x);
            // Catmull-Rom reproduces quadratics exactly; a cubic to O(dx²).
            assert!((h - f(x)).abs() < 1e-5, "{x}: {h} vs {}", f(x));
            let e = 1e-6;
            let (h2, _) = p.at(&p.left, x + e);
            assert!(((h2 - h) / e - s).abs() < 1e-4, "slope at {x}");
        }
    }

    /// A periodic surface wraps around continuously: its last sample runs
    /// into its first.
    #[test]
    fn a_periodic_track_wraps_around() {
        let n = 64;
        let dx = 0.25;
        let wave: Vec<f64> = (0..n)
            .map(|i| (2.0 * PI * i as f64 / n as f64).sin())
            .collect();
        let p = Profile {
            periodic: true,
            x0: 0.0,
            dx,
            left: wave.clone(),
            right: wave,
        };
        let span = n as f64 * dx;
        let e = 1e-9;
        let (before, s_before) = p.at(&p.left, span - e);
        let (after, s_after) = p.at(&p.left, e);
        assert!((before - after).abs() < 1e-8 && (s_before - s_after).abs() < 1e-6);
        for x in [-3.3, 0.1, 7.77, span + 2.0] {
            let (h, _) = p.at(&p.left, x);
            let want = (2.0 * PI * x / span).sin();
            assert!((h - want).abs() < 2e-3, "{x}: {h} vs {want}");
        }
    }

    /// Both tracks at once are each track alone, to rounding.
    #[test]
    fn both_tracks_at_once_are_each_alone() {
        let p = Profile {
            periodic: false,
            x0: 0.0,
            dx: 0.05,
            left: (0..200).map(|i| (i as f64 * 0.37).sin()).collect(),
            right: (0..200).map(|i| (i as f64 * 0.11).cos()).collect(),
        };
        for x in [-1.0, 0.01, 0.07, 3.333, 9.93, 9.99, 12.0] {
            let [l, r] = p.at_both(x);
            let (el, er) = (p.at(&p.left, x), p.at(&p.right, x));
            for (a, b) in [(l.0, el.0), (l.1, el.1), (r.0, er.0), (r.1, er.1)] {
                assert!((a - b).abs() < 1e-12 * b.abs().max(1.0), "{x}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn bad_settings_are_refused_by_name() {
        let mut spec = RoadSpec {
            kind: RoadKind::Iso8608,
            coherence: 1.5,
            ..RoadSpec::default()
        };
        let err = spec.validate().unwrap_err().to_string();
        assert!(err.contains("coherence") && err.contains("1.5"), "{err}");
        assert!(spec.set_class("Q").unwrap_err().to_string().contains("`Q`"));
        spec.set_class("d").unwrap();
        assert_eq!((spec.class, spec.gd), (Some('D'), 1024e-6));
        assert_eq!(RoadKind::parse("ISO8608"), Some(RoadKind::Iso8608));
        assert_eq!(RoadKind::parse("gravel"), None);
    }

    #[test]
    fn a_step_that_aliases_the_shortest_wave_is_refused_on_every_spatial_road() {
        let sine = RoadSpec {
            kind: RoadKind::SineSpeed,
            wavelength: 20.0 / 999.0,
            ..RoadSpec::default()
        };
        let err = sine.check_step(1e-3, 20.0, None).unwrap_err();
        assert!(
            matches!(err, RoadError::StepTooLong { steps, .. } if (steps - 1.001).abs() < 1e-3)
        );
        assert!(sine.check_step(1.0 / (999.0 * 8.0), 20.0, None).is_ok());
        let iso = RoadSpec {
            kind: RoadKind::Iso8608,
            ..RoadSpec::default()
        };
        assert!(iso.check_step(1e-3, 20.0, None).is_ok());
        assert!(iso.check_step(1e-3, 60.0, None).is_err());
        let bump = RoadSpec {
            kind: RoadKind::Bump,
            bump_length: 0.02,
            ..RoadSpec::default()
        };
        assert!(bump.check_step(1e-3, 20.0, None).is_err());
        let time = RoadSpec::default();
        assert!(
            time.check_step(1.0, 1e3, None).is_ok(),
            "the sinusoid in time has its own rule"
        );
    }
}
