//! fullcar: ensemble integration of the nonlinear 7-DOF full-vehicle model of
//! MODEL.md, with an f64 CPU reference. The binary's `main` is a thin wrapper
//! around [`cli::main`].

pub mod analysis;
pub mod backend;
pub mod ensemble;
pub mod integrate;
pub mod model;
pub mod output;
