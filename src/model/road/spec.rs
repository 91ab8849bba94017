//! The road a user chooses ([`RoadSpec`]: its kind and the settings the
//! kind uses), checked setting by setting, and described in a few words.

use super::error::{RoadError, ROAD_STEPS_PER_WAVE};
use super::profile::Profile;
use crate::model::iso8608;
use std::path::PathBuf;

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
        use super::error::check;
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
            RoadKind::Iso8608 => self.realization().validate()?,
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

    /// `iso8608`: what decides the realization (its density, coherence and
    /// seed).
    pub fn realization(&self) -> iso8608::Realization {
        iso8608::Realization {
            gd: self.gd,
            waviness: self.waviness,
            coherence: self.coherence,
            seed: self.seed,
        }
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
