//! Analyses: what a user asks for, built on the integrators (and later the
//! ensemble engine). Nothing here imports wgpu.

pub mod attractor;
pub mod basin;
pub mod batched;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod bench;
pub mod bifurcation;
pub mod branches;
pub mod chaos;
pub mod continuation;
pub mod explain;
pub mod grid;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod identity;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod journal;
mod judging;
pub mod maps;
pub mod orbit;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod outlook;
pub mod paper;
pub mod poincare;
pub mod ride;
pub mod rotation;
pub mod rounding;
pub mod sensitivity;
pub mod settle;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod shard;
pub mod simulate;
pub mod steps;
pub mod sweep;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod validate;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod validate_ride;
pub mod verdict;
pub mod windows;

pub use steps::Steps;
