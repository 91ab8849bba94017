//! Ride studies: ensembles over speeds × road realizations × the values of
//! one parameter, each member a car driving its road from rest; the
//! settling time (or distance) discarded; then the ISO 2631-1 metrics
//! recorded until the seat's mean-square W_k acceleration has converged
//! (batch means) or the time is up. Realization r of a random road has the
//! seed `seed + r`, so every speed and parameter value drives the same
//! roads. The groups' spread over realizations and ISO 2631-1's comfort
//! words for the means summarise it.

use crate::ensemble::{
    Backend, BackendError, Progress, RideMember, RideRecord, RideSchedule, RideStage,
};
use crate::model::road::{Profile, RoadError, RoadInput, RoadKind, RoadSpec};
use crate::model::{iso8608, Params};
use std::sync::Arc;

/// How the start from rest is discarded.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Settle {
    /// These many seconds.
    Time(f64),
    /// The time to drive these many metres at the member's speed.
    Distance(f64),
}

impl Settle {
    /// Seconds at `speed`.
    pub fn seconds(self, speed: f64) -> f64 {
        match self {
            Settle::Time(t) => t,
            Settle::Distance(d) => d / speed,
        }
    }
}

/// Seconds recorded after a bump's rear wheels have left it.
pub const AFTER_BUMP: f64 = 3.0;

/// A ride study, validated.
#[derive(Debug, Clone)]
pub struct RideRequest {
    /// The vehicle (the varied key's value replaced per member).
    pub base: Params,
    /// The road (its speed replaced per member, its seed per realization).
    pub road: RoadSpec,
    /// The speeds (m/s).
    pub speeds: Vec<f64>,
    /// Road realizations (1 for a deterministic road).
    pub realizations: u32,
    /// One parameter key and its values, if varied.
    pub vary: Option<(&'static str, Vec<f64>)>,
    /// The seat: metres ahead of and to the left of the centre of gravity.
    pub seat: (f64, f64),
    /// The start from rest discarded.
    pub settle: Settle,
    /// Most seconds recorded per member (a bump records its pass).
    pub max_time: f64,
    /// Step and convergence test.
    pub schedule: RideSchedule,
    /// A measured profile's surface, read once (for `profile` roads).
    pub measured: Option<Arc<Profile>>,
}

/// A member's place in the study: speed, realization, the road's seed, the
/// varied key's value.
pub type Place = (f64, u32, u64, Option<f64>);

/// One member's place in the study and its record.
#[derive(Debug, Clone)]
pub struct RideRow {
    /// Speed (m/s).
    pub speed: f64,
    /// Realization index.
    pub realization: u32,
    /// The road's seed for it.
    pub seed: u64,
    /// The varied key's value.
    pub vary: Option<f64>,
    /// What was measured.
    pub record: RideRecord,
}

/// Why a ride study could not run.
#[derive(Debug, thiserror::Error)]
pub enum RideError {
    /// The road cannot be built.
    #[error(transparent)]
    Road(#[from] RoadError),
    /// A parameter set is refused.
    #[error(transparent)]
    Param(#[from] crate::model::ParamError),
    /// The engine failed or refused.
    #[error(transparent)]
    Backend(#[from] BackendError),
    /// The request does not fit together.
    #[error("{0}")]
    Request(String),
}

impl RideRequest {
    /// The parameter sets: the base, or one per varied value.
    fn vehicles(&self) -> Result<Vec<(Option<f64>, Params)>, RideError> {
        match &self.vary {
            None => Ok(vec![(None, self.base)]),
            Some((key, values)) => values
                .iter()
                .map(|v| {
                    let mut p = self.base;
                    p.set(key, &crate::model::params::Value::Number(*v))?;
                    p.validate()?;
                    Ok((Some(*v), p))
                })
                .collect(),
        }
    }

    /// Members in the study: speeds × realizations × values.
    pub fn member_count(&self) -> usize {
        self.speeds.len()
            * self.realizations as usize
            * self.vary.as_ref().map_or(1, |(_, v)| v.len())
    }

    /// The most RK4 steps the whole ride takes (every member settling and
    /// recording to its limit): the work its guard checks.
    pub fn most_steps(&self) -> f64 {
        let wheelbase = self.base.a + self.base.b;
        let per_value: f64 = self
            .speeds
            .iter()
            .map(|&v| (self.settle.seconds(v) + self.record_time(v, wheelbase)) / self.schedule.dt)
            .sum();
        per_value
            * f64::from(self.realizations)
            * self.vary.as_ref().map_or(1, |(_, v)| v.len()) as f64
    }

    /// The seconds a member at `speed` of wheelbase `wheelbase` records at
    /// most: `max_time`, or for a bump its pass and [`AFTER_BUMP`].
    fn record_time(&self, speed: f64, wheelbase: f64) -> f64 {
        match self.road.kind {
            RoadKind::Bump => {
                (self.road.bump_at + self.road.bump_length + wheelbase) / speed + AFTER_BUMP
            }
            _ => self.max_time,
        }
    }

    /// The surface of realization `r` (iso8608: generated long enough for
    /// the fastest, longest member; profile: the measured one).
    fn surface(&self, r: u32, longest: f64) -> Result<Option<Arc<Profile>>, RideError> {
        Ok(match self.road.kind {
            RoadKind::Iso8608 => {
                let spec = iso8608::Realization {
                    seed: self.road.seed + r as u64,
                    ..self.road.realization()
                };
                Some(Arc::new(iso8608::generate(&spec, longest)?))
            }
            RoadKind::Profile => {
                Some(self.measured.clone().ok_or_else(|| {
                    RideError::Request("a profile road needs its CSV file".into())
                })?)
            }
            _ => None,
        })
    }

    /// The stage of every member, in row order (speed slowest, then
    /// realization, then the varied value), and each row's place.
    pub fn stage(&self) -> Result<(RideStage, Vec<Place>), RideError> {
        if self.road.kind == RoadKind::Sine {
            return Err(RideError::Request(
                "ride drives a road at a speed; the paper's sinusoid in time has none (use sine-speed, its sinusoid in space)".into(),
            ));
        }
        let vehicles = self.vehicles()?;
        let wheelbase = vehicles.iter().map(|(_, p)| p.a + p.b).fold(0.0, f64::max);
        let longest = self
            .speeds
            .iter()
            .map(|&v| v * (self.settle.seconds(v) + self.record_time(v, wheelbase)))
            .fold(0.0, f64::max)
            + wheelbase
            + 10.0;
        let surfaces = (0..self.realizations)
            .map(|r| self.surface(r, longest))
            .collect::<Result<Vec<_>, _>>()?;
        let mut members = Vec::with_capacity(self.member_count());
        let mut places = Vec::with_capacity(self.member_count());
        for &speed in &self.speeds {
            for (r, surface) in surfaces.iter().enumerate() {
                for (value, params) in &vehicles {
                    let spec = RoadSpec {
                        speed,
                        ..self.road.clone()
                    };
                    let road = RoadInput::build(&spec, params, surface.clone())?;
                    let settle = self.settle.seconds(speed);
                    let max_time = self.record_time(speed, params.a + params.b);
                    if let Some(t) = road.longest_time() {
                        if t < settle + self.schedule.batch * self.schedule.min_batches as f64 {
                            return Err(RideError::Request(format!(
                                "at {speed} m/s the road lasts {t:.1} s, less than the settling {settle:.1} s and {} batches of {} s",
                                self.schedule.min_batches, self.schedule.batch
                            )));
                        }
                    }
                    members.push(RideMember {
                        params: *params,
                        road,
                        seat: self.seat,
                        settle,
                        max_time,
                    });
                    places.push((speed, r as u32, self.road.seed + r as u64, *value));
                }
            }
        }
        Ok((
            RideStage {
                members,
                schedule: self.schedule,
            },
            places,
        ))
    }

    /// Runs the study on `backend`.
    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
    ) -> Result<Vec<RideRow>, RideError> {
        let (stage, places) = self.stage()?;
        let records = backend.ride(&stage, progress)?;
        Ok(places
            .into_iter()
            .zip(records)
            .map(|((speed, realization, seed, vary), record)| RideRow {
                speed,
                realization,
                seed,
                vary,
                record,
            })
            .collect())
    }

    /// An upper bound of the member-steps of the study (for progress).
    pub fn member_steps(&self) -> u64 {
        let per_speed = |v: f64| {
            ((self.settle.seconds(v) + self.record_time(v, self.base.a + self.base.b))
                / self.schedule.dt)
                .ceil() as u64
        };
        let per_value = self.member_count() as u64 / self.speeds.len().max(1) as u64;
        self.speeds.iter().map(|&v| per_speed(v) * per_value).sum()
    }
}

/// A group's spread over its realizations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Members in the group that ran to the end.
    pub members: usize,
    /// Their mean.
    pub mean: f64,
    /// Their standard deviation (0 for one).
    pub sd: f64,
    /// Smallest and largest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

/// The spread of `values` (None when empty).
pub fn spread(values: &[f64]) -> Option<Spread> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let sd = if n > 1 {
        (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    Some(Spread {
        members: n,
        mean,
        sd,
        min: values.iter().copied().fold(f64::INFINITY, f64::min),
        max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    })
}

/// A (speed, varied value) group of rows and the spread of `metric` over
/// its members that ran to the end.
pub fn groups(
    rows: &[RideRow],
    metric: impl Fn(&RideRecord) -> f64,
) -> Vec<(f64, Option<f64>, Option<Spread>)> {
    let mut keys: Vec<(f64, Option<f64>)> = Vec::new();
    for r in rows {
        if !keys.contains(&(r.speed, r.vary)) {
            keys.push((r.speed, r.vary));
        }
    }
    keys.into_iter()
        .map(|(speed, vary)| {
            let values: Vec<f64> = rows
                .iter()
                .filter(|r| r.speed == speed && r.vary == vary)
                .filter(|r| r.record.status == crate::ensemble::Status::Ok)
                .map(|r| metric(&r.record))
                .collect();
            (speed, vary, spread(&values))
        })
        .collect()
}

/// ISO 2631-1 Annex C's likely reactions to a weighted RMS acceleration
/// (m/s²), the ranges overlapping as the standard gives them: every range
/// `a` lies in, joined ("a little uncomfortable to fairly uncomfortable").
pub fn comfort(a: f64) -> String {
    const RANGES: [(f64, f64, &str); 6] = [
        (0.0, 0.315, "not uncomfortable"),
        (0.315, 0.63, "a little uncomfortable"),
        (0.5, 1.0, "fairly uncomfortable"),
        (0.8, 1.6, "uncomfortable"),
        (1.25, 2.5, "very uncomfortable"),
        (2.0, f64::INFINITY, "extremely uncomfortable"),
    ];
    let words: Vec<&str> = RANGES
        .iter()
        .filter(|(lo, hi, _)| a >= *lo && a < *hi)
        .map(|(_, _, w)| *w)
        .collect();
    match words[..] {
        [] => "undecided".into(),
        [one] => one.into(),
        [first, .., last] => format!("{first} to {last}"),
    }
}

/// The comfort bands' lower edges and names, for figures.
pub const COMFORT_BANDS: [(f64, &str); 6] = [
    (0.0, "not uncomfortable"),
    (0.315, "a little"),
    (0.5, "fairly"),
    (0.8, "uncomfortable"),
    (1.25, "very"),
    (2.0, "extremely"),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comfort_words_follow_annex_c_with_its_overlaps() {
        assert_eq!(comfort(0.2), "not uncomfortable");
        assert_eq!(comfort(0.4), "a little uncomfortable");
        assert_eq!(
            comfort(0.55),
            "a little uncomfortable to fairly uncomfortable"
        );
        assert_eq!(comfort(0.7), "fairly uncomfortable");
        assert_eq!(comfort(3.0), "extremely uncomfortable");
        assert_eq!(comfort(f64::NAN), "undecided");
    }

    #[test]
    fn the_spread_of_a_group() {
        let s = spread(&[1.0, 2.0, 3.0]).unwrap();
        assert_eq!((s.members, s.mean, s.min, s.max), (3, 2.0, 1.0, 3.0));
        assert!((s.sd - 1.0).abs() < 1e-15);
        assert!(spread(&[]).is_none());
    }
}
