//! Criterion bench of ride stages against the sinusoidal-road ensemble on
//! the CPU, side by side in one run: 256 members, each 20,000 RK4 steps
//! (20 s at dt = 1 ms) — a class C ISO 8608 road at 20 m/s with every ride
//! metric recorded, against the paper's sinusoid at 2 Hz for 40 periods of
//! 500 steps with max |q| and Poincaré points. Throughput in member-steps.
//! Then the same on the GPU in f64 with 16,384 members, where an adapter
//! with f64 exists (skipped with a notice elsewhere).
//! `FULLCAR_BENCH_QUICK=1` keeps runs short (64 members).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use fullcar::analysis::ride::{RideRequest, Settle};
use fullcar::backend::CpuBackend;
use fullcar::ensemble::{
    member_steps, Backend, Initial, NoProgress, PerPeriod, RideSchedule, Schedule, Stage,
};
use fullcar::integrate::StepGrid;
use fullcar::model::road::{RoadKind, RoadSpec};
use fullcar::model::Params;
use std::time::Duration;

mod common;
use common::{config, quick};

fn members() -> usize {
    if quick() {
        64
    } else {
        256
    }
}

/// 20 s of a class C road at 20 m/s for `n` members (realizations).
fn ride_request(n: usize) -> RideRequest {
    let mut road = RoadSpec {
        kind: RoadKind::Iso8608,
        speed: 20.0,
        ..RoadSpec::default()
    };
    road.set_class("C").unwrap();
    RideRequest {
        base: Params::default(),
        road,
        speeds: vec![20.0],
        realizations: n as u32,
        vary: None,
        seat: (0.3, 0.35),
        settle: Settle::Time(0.0),
        max_time: 20.0,
        schedule: RideSchedule {
            dt: 1e-3,
            batch: 5.0,
            min_batches: 4,
            tolerance: None,
        },
        measured: None,
    }
}

/// The sinusoid at 2 Hz (500 steps of 1 ms per period) for 40 periods.
fn sine_stage(n: usize) -> Stage {
    let params = Params {
        frequency: 2.0,
        ..Params::default()
    };
    let grid = StepGrid::new(2.0, 1e-3, 100).unwrap();
    assert_eq!(grid.steps_per_period, 500);
    Stage {
        params: vec![params; n],
        initial: Initial::Given(vec![[0.0; 14]; n]),
        schedule: Schedule {
            transient: 0,
            recorded: 40,
            ..Schedule::default()
        },
        record: PerPeriod {
            max_abs: true,
            poincare: true,
            lyapunov: false,
        },
        lengths: None,
        separation: None,
    }
}

/// The ride stage and the sinusoidal ensemble of `n` members on `engine`,
/// side by side in one group.
fn ride_and_sine(c: &mut Criterion, name: &str, engine: &mut dyn Backend, n: usize) {
    let mut group = c.benchmark_group(name);
    let (stage, _) = ride_request(n).stage().unwrap();
    group.throughput(Throughput::Elements(n as u64 * 20_000));
    group.bench_function("iso8608_ride", |b| {
        b.iter(|| engine.ride(&stage, &NoProgress).unwrap())
    });
    let sine = sine_stage(n);
    assert_eq!(member_steps(&sine), n as u64 * 20_000);
    group.throughput(Throughput::Elements(member_steps(&sine)));
    group.bench_function("sine_ensemble", |b| {
        b.iter(|| engine.run(&sine, &NoProgress).unwrap())
    });
    group.finish();
}

fn cpu(c: &mut Criterion) {
    let mut cpu = CpuBackend::new(0).unwrap();
    ride_and_sine(c, "cpu_all_threads_road", &mut cpu, members());
}

/// The same on the GPU in f64 (its ride kernel's precision), with more
/// members to fill a card; skipped with a notice where no f64 adapter is.
fn gpu(c: &mut Criterion) {
    #[cfg(feature = "gpu")]
    {
        use fullcar::backend::gpu::{GpuBackend, GpuOptions};
        use fullcar::ensemble::Precision;
        let options = GpuOptions {
            precision: Precision::F64,
            ..GpuOptions::default()
        };
        match GpuBackend::new(options) {
            Ok(mut gpu) => {
                let n = if quick() { 64 } else { 16_384 };
                ride_and_sine(c, "gpu_f64_road", &mut gpu, n);
            }
            Err(e) => eprintln!("notice: skipping the GPU ride bench: {e}"),
        }
    }
    #[cfg(not(feature = "gpu"))]
    {
        let _ = c;
        eprintln!("notice: skipping the GPU ride bench: built without the `gpu` feature");
    }
}

criterion_group! { name = benches; config = config(Duration::from_secs(8)); targets = cpu, gpu }
criterion_main!(benches);
