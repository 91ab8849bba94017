//! Analyses: what a user asks for, built on the integrators (and later the
//! ensemble engine). Nothing here imports wgpu.

pub mod attractor;
pub mod basin;
pub mod bench;
pub mod bifurcation;
pub mod chaos;
pub mod classify;
pub mod grid;
pub mod poincare;
pub mod shard;
pub mod simulate;
pub mod sweep;
pub mod validate;
