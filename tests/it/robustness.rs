//! Faults and determinism: a GPU that fails mid-run under `auto` hands over to
//! the CPU without changing the result; the GPU repeats itself exactly.

use super::ensemble::mixed_stage;
use super::gpu_common::gpu;
use fullcar::analysis::grid::frequency_steps;
use fullcar::analysis::sweep::{Direction, SweepRequest};
use fullcar::analysis::Steps;
use fullcar::backend::select::WithFallback;
use fullcar::backend::{CpuBackend, EngineSettings};
use fullcar::ensemble::{
    Backend, BackendError, EnsembleResult, GpuError, NoProgress, Precision, Progress, Stage,
};
use fullcar::model::Params;

/// A backend that works like the CPU until its `fail_at`-th stage, where it
/// reports a device loss, as a GPU would.
struct Faulty {
    inner: CpuBackend,
    runs: usize,
    fail_at: usize,
}

impl Backend for Faulty {
    fn describe(&self) -> String {
        "faulty test device".into()
    }
    fn precision(&self) -> Precision {
        Precision::F64
    }
    fn run(
        &mut self,
        stage: &Stage,
        progress: &dyn Progress,
    ) -> Result<EnsembleResult, BackendError> {
        self.runs += 1;
        if self.runs == self.fail_at {
            return Err(GpuError::Lost("injected by the test".into()).into());
        }
        self.inner.run(stage, progress)
    }
}

/// A progress sink that keeps the notices it is given.
#[derive(Default)]
pub struct Notices(pub std::sync::Mutex<Vec<String>>);

impl Progress for Notices {
    fn advance(&self, _: u64) {}

    fn notice(&self, message: &str) {
        self.0.lock().unwrap().push(message.to_string());
    }
}

#[test]
fn a_gpu_fault_mid_sweep_continues_on_the_cpu_with_the_same_result() {
    let req = SweepRequest {
        base: Params::default(),
        frequencies: frequency_steps(3.0, 3.6, 0.1).unwrap(),
        directions: vec![Direction::Up, Direction::Down],
        vary: None,
        policy: fullcar::analysis::sweep::policy(Steps::new(1e-3, 100, 0), 200),
        slice: None,
    };
    let reference = req
        .run(&mut CpuBackend::new(0).unwrap(), &NoProgress)
        .unwrap();
    let faulty = Faulty {
        inner: CpuBackend::new(0).unwrap(),
        runs: 0,
        fail_at: 4,
    };
    let mut backend = WithFallback::new(Box::new(faulty), EngineSettings::default());
    let notices = Notices::default();
    let rows = req.run(&mut backend, &notices).unwrap();
    assert!(backend.fell_back());
    let said = notices.0.lock().unwrap().clone();
    assert_eq!(
        said.len(),
        1,
        "one warning, through the caller's progress: {said:?}"
    );
    assert!(said[0].contains("continuing on the CPU"), "{said:?}");
    assert!(backend.describe().contains("after a GPU fault"));
    assert_eq!(rows, reference);
}

#[test]
fn the_gpu_repeats_itself_exactly() {
    let (Some(mut a), Some(mut b)) = (gpu(Precision::F32), gpu(Precision::F32)) else {
        return;
    };
    let stage = mixed_stage(70, 3, 4);
    let first = a.run(&stage, &NoProgress).unwrap();
    assert_eq!(
        first,
        a.run(&stage, &NoProgress).unwrap(),
        "same backend, twice"
    );
    assert_eq!(
        first,
        b.run(&stage, &NoProgress).unwrap(),
        "a second backend"
    );
}
