//! `--backend auto|cpu|gpu`: which engine runs an ensemble, and why.

use super::cpu::CpuBackend;
use super::crossover::auto_threshold;
#[cfg(feature = "gpu")]
use super::gpu::{discover, GpuBackend, GpuOptions};
pub use super::settings::EngineSettings;
use crate::ensemble::{Backend, BackendError, EnsembleResult, Initial, Precision, Progress, Stage};
use crate::model::State;

/// What the user asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendChoice {
    /// The GPU where it pays (a hardware adapter and an ensemble above the crossover), else the CPU; a GPU fault mid-run moves to the CPU.
    Auto,
    /// The f64 CPU engine.
    Cpu,
    /// The GPU engine; an error if there is none.
    Gpu,
}

/// A chosen engine and the reason, for stderr.
pub struct Chosen {
    /// The engine.
    pub backend: Box<dyn Backend>,
    /// Why it was chosen, in words.
    pub reason: String,
    /// The engine is the CPU (so independent work may run on several CPU engines at once).
    pub on_cpu: bool,
}

/// Which engine, and so which arithmetic, a run's results come from: part
/// of its identity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The f64 CPU engine.
    Cpu,
    /// The GPU engine at this precision.
    Gpu(Precision),
}

impl Kind {
    /// `cpu f64`, `gpu f32` or `gpu f64`.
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
    settings: &EngineSettings,
) -> Result<(Kind, String), BackendError> {
    let gpu_precision = precision.unwrap_or(Precision::F32);
    let cpu = |reason: String| {
        if precision == Some(Precision::F32) {
            return Err(BackendError::Refused {
                why: "the CPU engine computes in f64, not f32".into(),
                remedy: crate::ensemble::Remedy::F32OnGpu,
            });
        }
        Ok((Kind::Cpu, reason))
    };
    match choice {
        BackendChoice::Cpu => cpu("asked for".into()),
        BackendChoice::Gpu if !cfg!(feature = "gpu") => Err(BackendError::Unsupported(
            "this build of fullcar has no GPU backend (it was built without the `gpu` feature)"
                .into(),
        )),
        BackendChoice::Gpu => Ok((Kind::Gpu(gpu_precision), "asked for".into())),
        BackendChoice::Auto => {
            let adapters = adapters();
            let Some(best) = adapters.first() else {
                return cpu("auto: no GPU adapter found".into());
            };
            if best.is_software {
                return cpu(format!(
                    "auto: the only adapter, {}, is a software renderer",
                    best.name
                ));
            }
            let (from, how) =
                auto_threshold(settings.crossover_dir.as_deref(), &best.name, gpu_precision);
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

/// The adapters `auto` may choose from, best first (none in a build without the GPU).
#[cfg(feature = "gpu")]
fn adapters() -> Vec<super::gpu::AdapterReport> {
    discover()
}

/// The adapters `auto` may choose from: none in a build without the GPU.
#[cfg(not(feature = "gpu"))]
fn adapters() -> Vec<NoAdapter> {
    Vec::new()
}

/// Stands for an adapter in a build without the GPU; never constructed.
#[cfg(not(feature = "gpu"))]
struct NoAdapter {
    name: String,
    is_software: bool,
}

/// Opens the engine for an ensemble of `members` members.
pub fn choose(
    choice: BackendChoice,
    precision: Option<Precision>,
    members: usize,
    settings: &EngineSettings,
) -> Result<Chosen, BackendError> {
    let (kind, reason) = plan(choice, precision, members, settings)?;
    let Kind::Gpu(precision) = kind else {
        return Ok(Chosen {
            backend: Box::new(CpuBackend::from_settings(settings)?),
            reason,
            on_cpu: true,
        });
    };
    open_gpu(choice, precision, reason, settings)
}

/// Opens the GPU that [`plan`] chose; under `auto`, the CPU if it cannot be opened.
#[cfg(feature = "gpu")]
fn open_gpu(
    choice: BackendChoice,
    precision: Precision,
    reason: String,
    settings: &EngineSettings,
) -> Result<Chosen, BackendError> {
    let gpu = GpuBackend::new(GpuOptions {
        precision,
        ..Default::default()
    });
    match (choice, gpu) {
        (BackendChoice::Auto, Ok(g)) => Ok(Chosen {
            reason,
            backend: Box::new(WithFallback::new(Box::new(g), settings.clone())),
            on_cpu: false,
        }),
        (BackendChoice::Auto, Err(e)) => Ok(Chosen {
            backend: Box::new(CpuBackend::from_settings(settings)?),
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

/// [`plan`] never chooses the GPU in a build without it.
#[cfg(not(feature = "gpu"))]
fn open_gpu(
    _: BackendChoice,
    _: Precision,
    _: String,
    _: &EngineSettings,
) -> Result<Chosen, BackendError> {
    unreachable!("plan() chooses the GPU only in builds with the `gpu` feature")
}

/// Under `--backend auto`: the GPU, and if it faults mid-run (device lost, out
/// of memory), the CPU from the last states the GPU delivered, with a
/// warning through [`Progress::notice`].
pub struct WithFallback {
    primary: Box<dyn Backend>,
    settings: EngineSettings,
    cpu: Option<CpuBackend>,
    last: Option<Vec<State>>,
}

impl WithFallback {
    /// `primary`, falling back to a CPU engine as `settings` say.
    pub fn new(primary: Box<dyn Backend>, settings: EngineSettings) -> WithFallback {
        WithFallback {
            primary,
            settings,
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
                    progress.notice(&format!(
                        "warning: the GPU failed ({msg}); continuing on the CPU"
                    ));
                    let cpu = CpuBackend::from_settings(&self.settings)?;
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

    fn ride(
        &mut self,
        stage: &crate::ensemble::RideStage,
        progress: &dyn Progress,
    ) -> Result<Vec<crate::ensemble::RideRecord>, BackendError> {
        if self.cpu.is_none() {
            match self.primary.ride(stage, progress) {
                Err(BackendError::Gpu(msg)) => {
                    progress.notice(&format!(
                        "warning: the GPU failed ({msg}); driving the ride stage again on the CPU"
                    ));
                    self.cpu = Some(CpuBackend::from_settings(&self.settings)?);
                }
                // `auto` did not insist on the GPU: a stage its ride kernel
                // cannot drive (say, exponents it has no power for) runs on
                // the CPU, as said.
                Err(e @ (BackendError::Unsupported(_) | BackendError::Refused { .. })) => {
                    let why = e.to_string();
                    progress.notice(&format!(
                        "note: the GPU cannot drive this ride stage ({why}); driving it on the CPU"
                    ));
                    return CpuBackend::from_settings(&self.settings)?.ride(stage, progress);
                }
                other => return other,
            }
        }
        self.cpu.as_mut().expect("set above").ride(stage, progress)
    }
}
