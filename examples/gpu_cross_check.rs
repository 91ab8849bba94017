//! A GPU ensemble checked against the f64 CPU reference: 512 vehicles forced
//! from 0.5 to 3 Hz (below the paper's jumps, where every member settles onto
//! its period-1 orbit), run on the GPU and on the CPU, their largest body
//! heave compared member by member.
//!
//!     cargo run --release --example gpu_cross_check
//!
//! Without a GPU adapter it says so and exits 0, or 1 if
//! `FULLCAR_REQUIRE_GPU=1` (as CI sets it). Mesa's lavapipe is enough.

use fullcar::backend::gpu::{GpuBackend, GpuOptions};
use fullcar::backend::CpuBackend;
use fullcar::ensemble::{Backend, Initial, NoProgress, PerPeriod, Precision, Schedule, Stage};
use fullcar::model::{Params, STATE_LEN};
use std::process::ExitCode;

/// Largest difference of max |z_s| allowed, relative to the CPU's, per
/// precision. After 150 periods on a settled orbit the engines differ by
/// their rounding: measured on lavapipe, f32 within 2.4e-6 and f64 within
/// 3.9e-15 of the CPU; the tolerances leave a wide margin above that.
fn tolerance(p: Precision) -> f64 {
    match p {
        Precision::F32 => 1e-4,
        Precision::F64 => 1e-10,
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<ExitCode, Box<dyn std::error::Error>> {
    let members = 512;
    let params: Vec<Params> = (0..members)
        .map(|i| Params {
            frequency: 0.5 + 2.5 * i as f64 / (members - 1) as f64,
            ..Params::default()
        })
        .collect();
    let stage = Stage::new(
        params.clone(),
        Initial::Given(vec![[0.0; STATE_LEN]; members]),
        Schedule::new(120, 30, 1e-3, 100),
        PerPeriod {
            max_abs: true,
            ..PerPeriod::default()
        },
    );
    let reference = CpuBackend::new(0)?.run(&stage, &NoProgress)?;

    let mut failed = false;
    let mut ran = false;
    for precision in [Precision::F32, Precision::F64] {
        let mut gpu = match GpuBackend::new(GpuOptions {
            precision,
            ..GpuOptions::default()
        }) {
            Ok(g) => g,
            Err(e) => {
                println!("gpu {}: not run ({e})", precision.name());
                continue;
            }
        };
        ran = true;
        let result = gpu.run(&stage, &NoProgress)?;
        let mut worst = (0.0f64, 0);
        for m in 0..members {
            let (a, b) = (result.max_abs_of(m)[0], reference.max_abs_of(m)[0]);
            // A NaN (a member that failed on one engine) counts as the worst.
            let rel = ((a - b) / b).abs();
            if rel.is_nan() || rel > worst.0 {
                worst = (rel, m);
            }
        }
        let ok = worst.0 <= tolerance(precision);
        failed |= !ok;
        println!(
            "{} vs cpu f64: largest relative difference of max|z_s| {:.2e} at {:.3} Hz (allowed {:.0e}): {}",
            gpu.describe(),
            worst.0,
            params[worst.1].frequency,
            tolerance(precision),
            if ok { "ok" } else { "FAILED" }
        );
    }
    if !ran {
        let required = std::env::var_os("FULLCAR_REQUIRE_GPU").is_some_and(|v| v == "1");
        println!("no GPU could be opened; nothing was compared");
        return Ok(if required {
            ExitCode::FAILURE
        } else {
            ExitCode::SUCCESS
        });
    }
    Ok(if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}
