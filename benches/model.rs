//! Criterion benches of the f64 model: one right-hand-side evaluation and one
//! RK4 step of one member. `FULLCAR_BENCH_QUICK=1` shortens the runs for CI.

use criterion::{criterion_group, criterion_main, Criterion};
use fullcar::integrate::rk4_step;
use fullcar::model::{Params, Vehicle};
use std::hint::black_box;
use std::time::Duration;

fn config() -> Criterion {
    let quick = std::env::var_os("FULLCAR_BENCH_QUICK").is_some();
    let c = Criterion::default();
    if quick {
        c.warm_up_time(Duration::from_millis(200))
            .measurement_time(Duration::from_millis(500))
            .sample_size(10)
    } else {
        c
    }
}

fn model(c: &mut Criterion) {
    let v = Vehicle::new(&Params::default());
    let mut y = [0.0; 14];
    y[0] = 0.01;
    y[3] = 0.02;
    let mut dy = [0.0; 14];
    c.bench_function("rhs_eval", |b| {
        b.iter(|| v.derivative(black_box(0.1), black_box(&y), &mut dy))
    });
    c.bench_function("rk4_step_one_member", |b| {
        b.iter(|| rk4_step(&v, black_box(0.1), black_box(1e-3), &mut y))
    });
}

criterion_group! { name = benches; config = config(); targets = model }
criterion_main!(benches);
