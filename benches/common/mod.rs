//! What the criterion benches share: `FULLCAR_BENCH_QUICK=1` for short runs,
//! and the criterion set-up (ten samples; a short warm-up and measurement
//! when quick, else `measure`).

use criterion::Criterion;
use std::time::Duration;

/// Whether `FULLCAR_BENCH_QUICK` asks for short runs.
pub fn quick() -> bool {
    std::env::var_os("FULLCAR_BENCH_QUICK").is_some()
}

/// Ten samples, each measured for `measure` (or briefly when quick).
pub fn config(measure: Duration) -> Criterion {
    let c = Criterion::default().sample_size(10);
    if quick() {
        c.warm_up_time(Duration::from_millis(200))
            .measurement_time(Duration::from_millis(800))
    } else {
        c.measurement_time(measure)
    }
}
