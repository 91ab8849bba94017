//! The 7-DOF full-vehicle model of MODEL.md: parameters, state layout, forces and
//! the f64 right-hand side that every other engine is checked against.

pub mod config;
pub mod jacobian;
pub mod params;
pub mod rhs;
pub mod state;

pub use params::{ParamError, Params, TireContact};
pub use rhs::Vehicle;
pub use state::{State, DOF, STATE_LEN, STATE_NAMES};
