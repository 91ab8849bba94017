//! Why a road was refused, and the sampling rule a step must meet on one.

/// Refuses setting `key` = `value` with `rule` unless it is finite and `ok`.
pub(crate) fn check(
    key: &'static str,
    value: f64,
    ok: bool,
    rule: &'static str,
) -> Result<(), RoadError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(RoadError::Invalid { key, value, rule })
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
    /// A road kind name that is none of [`RoadKind::NAMES`](super::RoadKind::NAMES).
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
