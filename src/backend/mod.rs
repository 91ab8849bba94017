//! The engines behind [`crate::ensemble::Backend`]: the f64 CPU reference and
//! the wgpu GPU backend, and the `auto` choice between them.

mod batch;
pub mod cpu;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod crossover;
#[cfg(feature = "gpu")]
pub mod gpu;
pub(crate) mod lanes;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod peak;
pub mod ride;
pub mod select;
mod settings;
mod units;
pub(crate) mod vector;

pub use cpu::{CpuBackend, VectorUnit};
pub use select::BackendChoice;
pub use settings::EngineSettings;
