//! Criterion benches of whole ensembles, readback included: the CPU backend on
//! one thread and on all threads, and the GPU backend at 1k, 16k, 256k and 1M
//! members (skipped with a notice when there is no adapter). Throughput is in
//! member-steps. `FULLCAR_BENCH_QUICK=1` keeps runs short (and sizes ≤ 16k).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use fullcar::analysis::bench::bench_stage;
use fullcar::backend::gpu::{GpuBackend, GpuOptions};
use fullcar::backend::CpuBackend;
use fullcar::ensemble::{member_steps, Backend, NoProgress};
use std::time::Duration;

mod common;
use common::{config, quick};

fn run_sizes(c: &mut Criterion, name: &str, backend: &mut dyn Backend, sizes: &[usize]) {
    let mut group = c.benchmark_group(name);
    for &members in sizes {
        let stage = bench_stage(members, 1);
        group.throughput(Throughput::Elements(member_steps(&stage)));
        group.bench_with_input(BenchmarkId::from_parameter(members), &stage, |b, stage| {
            b.iter(|| backend.run(stage, &NoProgress).unwrap())
        });
    }
    group.finish();
}

fn cpu(c: &mut Criterion) {
    let sizes: &[usize] = if quick() { &[256] } else { &[1024, 16_384] };
    run_sizes(c, "cpu_1_thread", &mut CpuBackend::new(1).unwrap(), sizes);
    run_sizes(
        c,
        "cpu_all_threads",
        &mut CpuBackend::new(0).unwrap(),
        sizes,
    );
}

fn gpu(c: &mut Criterion) {
    let mut gpu = match GpuBackend::new(GpuOptions::default()) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("notice: skipping GPU benches: {e}");
            return;
        }
    };
    let sizes: &[usize] = if quick() {
        &[1024, 16_384]
    } else {
        &[1024, 16_384, 262_144, 1_048_576]
    };
    run_sizes(c, "gpu_f32", &mut gpu, sizes);
}

criterion_group! { name = benches; config = config(Duration::from_secs(5)); targets = cpu, gpu }
criterion_main!(benches);
