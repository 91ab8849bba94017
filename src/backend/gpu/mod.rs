//! The GPU backend: wgpu compute, one invocation per member, state in
//! registers, records written back in structure-of-arrays buffers; the
//! ensemble kernel, and the ride kernel (f64) for members driving roads. Device,
//! pipeline and buffers are built once and reused; between continuation stages
//! the states stay on the device.

#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod bindings;
mod buffers;
mod device;
mod engine;
mod host;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod layout;
mod pipeline;
mod planning;
mod probe;
mod ride;
mod ride_kernel;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod ride_layout;

pub use device::{configure, discover, AdapterReport, GpuContext, GpuSetup};
pub use engine::{GpuBackend, GpuOptions, RunPhases};
pub use ride::{plan_chunks, RideChunkPlan};
