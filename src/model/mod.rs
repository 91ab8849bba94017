//! The 7-DOF full-vehicle model of MODEL.md: parameters, state layout, forces and
//! the f64 right-hand side that every other engine is checked against; roads
//! other than the paper's sinusoid (ISO 8608 profiles, bumps, measured
//! profiles, the sinusoid in space).

pub mod config;
pub mod iso8608;
pub mod jacobian;
pub mod params;
pub mod rhs;
pub mod road;
pub mod state;

pub use params::{ParamError, Params, TireContact};
pub use rhs::Vehicle;
pub use road::{RoadInput, RoadKind, RoadSpec};
pub use state::{State, DOF, STATE_LEN, STATE_NAMES};
