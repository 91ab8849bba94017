//! A built road, ready to drive: its surface, speed and wheelbase, giving
//! each wheel's height and rate at any time.

use super::error::RoadError;
use super::profile::Profile;
use super::spec::{BumpSide, RoadKind, RoadSpec};
use crate::model::Params;
use std::f64::consts::PI;
use std::sync::Arc;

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
