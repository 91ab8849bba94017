//! Integration tests, compiled into one binary: physics against known answers,
//! integrators on closed-form problems, the reference trajectories, and the CLI.

mod cli;
mod common;
mod ensemble;
mod gpu;
mod gpu_common;
mod integrators;
mod physics;
mod reference;
mod shaders;
