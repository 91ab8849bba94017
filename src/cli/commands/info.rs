//! `fullcar info`: every adapter found and what `--backend auto` would do.

use anyhow::Result;
use fullcar::backend::crossover::auto_threshold;
use fullcar::backend::gpu::discover;
use fullcar::backend::VectorUnit;
use fullcar::ensemble::Precision;

pub fn run() -> Result<()> {
    let adapters = discover();
    let threads = fullcar::backend::cpu::cores();
    let unit = crate::cli::env::cpu_unit()?.unwrap_or_else(VectorUnit::detect);
    outln!(
        "cpu: f64 reference, {threads} threads, {} vector unit",
        unit.name()
    );
    if adapters.is_empty() {
        outln!("no GPU adapter found (install a Vulkan driver, e.g. mesa-vulkan-drivers)");
    }
    for (i, a) in adapters.iter().enumerate() {
        outln!("adapter {i}: {}", a.name);
        outln!(
            "  backend: {}, type: {}, driver: {}",
            a.backend,
            a.device_type,
            a.driver
        );
        outln!("  f64 in shaders: {}", if a.f64 { "yes" } else { "no" });
        outln!(
            "  max storage binding: {} MiB, max buffer: {} MiB, workgroups per dimension: {}, invocations per workgroup: {}",
            a.max_storage_binding >> 20,
            a.max_buffer >> 20,
            a.max_workgroups_per_dim,
            a.max_invocations_per_workgroup
        );
    }
    match adapters.first() {
        Some(a) if !a.is_software => {
            for p in [Precision::F32, Precision::F64] {
                let (from, how) =
                    auto_threshold(crate::cli::env::cache_dir().as_deref(), &a.name, p);
                outln!(
                    "auto ({}): gpu on {} for ensembles of {from} members or more, cpu below ({how})",
                    p.name(),
                    a.name
                );
            }
        }
        Some(a) => outln!(
            "auto: cpu ({} is a software renderer; --backend gpu uses it anyway)",
            a.name
        ),
        None => outln!("auto: cpu"),
    }
    Ok(())
}
