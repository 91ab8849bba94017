//! Opening the GPU in tests: skip with a notice when there is no adapter,
//! fail instead when FULLCAR_REQUIRE_GPU=1 (as CI sets).

use fullcar::backend::gpu::{GpuBackend, GpuOptions};
use fullcar::ensemble::Precision;

pub fn require_gpu() -> bool {
    std::env::var("FULLCAR_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

/// The GPU backend with `options`, or None (with a printed notice) if this
/// machine has no adapter and the GPU is not required.
pub fn gpu_with(options: GpuOptions) -> Option<GpuBackend> {
    match GpuBackend::new(options) {
        Ok(b) => Some(b),
        Err(e) if require_gpu() => panic!("FULLCAR_REQUIRE_GPU=1 but the GPU backend failed: {e}"),
        Err(e) => {
            skip_notice(&e.to_string());
            None
        }
    }
}

/// Says in the test output (past the harness's capture, which hides what a
/// passing test prints) that a GPU test is skipping, and why.
pub fn skip_notice(why: &str) {
    use std::io::Write;
    let test = std::thread::current()
        .name()
        .unwrap_or("a GPU test")
        .to_string();
    let _ = writeln!(std::io::stderr(), "notice: {test} SKIPPED, no GPU: {why}");
}

/// The GPU backend at `precision`, or None (with a notice) where there is none.
pub fn gpu(precision: Precision) -> Option<GpuBackend> {
    gpu_with(GpuOptions {
        precision,
        ..Default::default()
    })
}
