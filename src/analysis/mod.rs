//! Analyses: what a user asks for, built on the integrators (and later the
//! ensemble engine). Nothing here imports wgpu.

pub mod classify;
pub mod simulate;
pub mod validate;
