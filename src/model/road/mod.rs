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

pub(crate) mod error;
mod input;
pub(crate) mod profile;
mod spec;

pub use error::{RoadError, ROAD_STEPS_PER_WAVE};
pub use input::{RoadInput, Surface, Wheels};
pub use profile::{Profile, MAX_PROFILE_BYTES};
pub use spec::{BumpSide, RoadKind, RoadSpec};

#[cfg(test)]
mod tests;
