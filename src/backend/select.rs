//! `--backend auto|cpu|gpu`: which engine runs an ensemble, and why.

use super::cpu::CpuBackend;
use super::crossover::auto_threshold;
use super::gpu::{discover, GpuBackend, GpuOptions};
use crate::ensemble::{Backend, BackendError, EnsembleResult, Initial, Precision, Progress, Stage};
use crate::model::State;

/// What the user asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendChoice {
    Auto,
    Cpu,
    Gpu,
}

/// A chosen engine and the reason, for stderr.
pub struct Chosen {
    pub backend: Box<dyn Backend>,
    pub reason: String,
    /// The engine is the CPU (so independent work may run on several CPU engines at once).
    pub on_cpu: bool,
}

/// Which engine, and so which arithmetic, a run's results come from: part
/// of its identity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Cpu,
    Gpu(Precision),
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Cpu => "cpu f64",
            Kind::Gpu(Precision::F32) => "gpu f32",
            Kind::Gpu(Precision::F64) => "gpu f64",
        }
    }
}

/// The engine an ensemble of `members` would run on, and why, decided
/// without opening it (adapters are probed once per process, under `auto` only).
pub fn plan(
    choice: BackendChoice,
    precision: Option<Precision>,
    members: usize,
) -> Result<(Kind, String), BackendError> {
    let gpu_precision = precision.unwrap_or(Precision::F32);
    let cpu = |reason: String| {
        if precision == Some(Precision::F32) {
            return Err(BackendError::Unsupported(
                "the cpu backend computes in f64; --precision f32 applies to the gpu backend"
                    .into(),
            ));
        }
        Ok((Kind::Cpu, reason))
    };
    match choice {
        BackendChoice::Cpu => cpu("--backend cpu".into()),
        BackendChoice::Gpu => Ok((Kind::Gpu(gpu_precision), "--backend gpu".into())),
        BackendChoice::Auto => {
            let adapters = discover();
            let Some(best) = adapters.first() else {
                return cpu("auto: no GPU adapter found".into());
            };
            if best.is_software {
                return cpu(format!(
                    "auto: the only adapter, {}, is a software renderer",
                    best.name
                ));
            }
            let (from, how) = auto_threshold(&best.name, gpu_precision);
            if members < from {
                return cpu(format!(
                    "auto: {members} members is below the {from} from which {} runs them ({how})",
                    best.name
                ));
            }
            Ok((
                Kind::Gpu(gpu_precision),
                format!(
                    "auto: {members} members on {} (it runs ensembles from {from}; {how})",
                    best.name
                ),
            ))
        }
    }
}

/// Opens the engine for an ensemble of `members` members.
pub fn choose(
    choice: BackendChoice,
    precision: Option<Precision>,
    members: usize,
    threads: usize,
) -> Result<Chosen, BackendError> {
    let (kind, reason) = plan(choice, precision, members)?;
    let Kind::Gpu(precision) = kind else {
        return Ok(Chosen {
            backend: Box::new(CpuBackend::new(threads)?),
            reason,
            on_cpu: true,
        });
    };
    let gpu = GpuBackend::new(GpuOptions {
        precision,
        ..Default::default()
    });
    match (choice, gpu) {
        (BackendChoice::Auto, Ok(g)) => Ok(Chosen {
            reason,
            backend: Box::new(WithFallback::new(Box::new(g), threads)),
            on_cpu: false,
        }),
        (BackendChoice::Auto, Err(e)) => Ok(Chosen {
            backend: Box::new(CpuBackend::new(threads)?),
            reason: format!("auto: the GPU could not be opened ({e})"),
            on_cpu: true,
        }),
        (_, gpu) => Ok(Chosen {
            reason,
            backend: Box::new(gpu?),
            on_cpu: false,
        }),
    }
}

/// Under `--backend auto`: the GPU, and if it faults mid-run (device lost, out
/// of memory), the CPU from the last states the GPU delivered, with a warning.
pub struct WithFallback {
    primary: Box<dyn Backend>,
    threads: usize,
    cpu: Option<CpuBackend>,
    last: Option<Vec<State>>,
}

impl WithFallback {
    pub fn new(primary: Box<dyn Backend>, threads: usize) -> WithFallback {
        WithFallback {
            primary,
            threads,
            cpu: None,
            last: None,
        }
    }

    /// Whether the run has moved to the CPU.
    pub fn fell_back(&self) -> bool {
        self.cpu.is_some()
    }
}

impl Backend for WithFallback {
    fn describe(&self) -> String {
        match &self.cpu {
            Some(c) => format!("{} (after a GPU fault)", c.describe()),
            None => self.primary.describe(),
        }
    }

    fn precision(&self) -> Precision {
        match &self.cpu {
            Some(c) => c.precision(),
            None => self.primary.precision(),
        }
    }

    fn run(
        &mut self,
        stage: &Stage,
        progress: &dyn Progress,
    ) -> Result<EnsembleResult, BackendError> {
        if self.cpu.is_none() {
            match self.primary.run(stage, progress) {
                Ok(r) => {
                    self.last = Some(r.final_state.clone());
                    return Ok(r);
                }
                Err(BackendError::Gpu(msg)) => {
                    eprintln!("warning: the GPU failed ({msg}); continuing on the CPU");
                    let cpu = CpuBackend::new(self.threads)?;
                    self.cpu = Some(cpu);
                    if stage.initial == Initial::Continue {
                        let last = self.last.take();
                        let states = stage.initial.states(last.as_deref(), stage.len())?;
                        let restart = Stage {
                            initial: Initial::Given(states.to_vec()),
                            ..stage.clone()
                        };
                        return self.cpu.as_mut().unwrap().run(&restart, progress);
                    }
                }
                Err(e) => return Err(e),
            }
        }
        self.cpu.as_mut().unwrap().run(stage, progress)
    }
}
