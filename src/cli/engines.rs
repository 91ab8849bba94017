//! The engines a command runs on, opened from `--backend`, `--precision` and
//! `--threads` (with the environment's settings from `cli::env`), and said on
//! stderr.

use super::args::{BackendArg, EngineArgs};
use super::settings::precision;
use anyhow::Result;
use fullcar::backend::select::{choose, plan, BackendChoice, Chosen, Kind};

/// Opens the engine an ensemble of `members` runs on and says which on stderr.
pub fn engine(args: &EngineArgs, members: usize) -> Result<Chosen> {
    let choice = backend_choice(args);
    let settings = super::env::engine_settings(args.threads)?;
    let mut chosen = choose(choice, args.precision.map(precision), members, &settings)?;
    if super::progress::verbose() {
        chosen.backend = Box::new(super::progress::Verbose::new(chosen.backend));
    }
    let reason = match args.backend {
        BackendArg::Auto => chosen.reason.clone(),
        BackendArg::Cpu => "--backend cpu".into(),
        BackendArg::Gpu => "--backend gpu".into(),
    };
    errln!("backend: {} ({reason})", chosen.backend.describe());
    fullcar::output::record::note_engine(chosen.backend.describe());
    Ok(chosen)
}

fn backend_choice(args: &EngineArgs) -> BackendChoice {
    match args.backend {
        BackendArg::Auto => BackendChoice::Auto,
        BackendArg::Cpu => BackendChoice::Cpu,
        BackendArg::Gpu => BackendChoice::Gpu,
    }
}

/// The engine an ensemble of `members` runs on, as its identity names it.
pub fn engine_kind(args: &EngineArgs, members: usize) -> Result<Kind> {
    let settings = super::env::engine_settings(args.threads)?;
    Ok(plan(
        backend_choice(args),
        args.precision.map(precision),
        members,
        &settings,
    )?
    .0)
}

/// Independent CPU engines for `tracks` tracks settled side by side: as many
/// as there are tracks and threads (`threads`, or one per core), the threads
/// shared out among them.
pub fn cpu_engines(
    threads: usize,
    tracks: usize,
) -> Result<Vec<Box<dyn fullcar::ensemble::Backend + Send>>> {
    let settings = super::env::engine_settings(threads)?;
    let total = fullcar::backend::cpu::thread_count(settings.threads)?;
    let n = tracks.min(total).max(1);
    (0..n)
        .map(|i| {
            let mine = fullcar::backend::EngineSettings {
                threads: total / n + usize::from(i < total % n),
                ..settings.clone()
            };
            let cpu: Box<dyn fullcar::ensemble::Backend + Send> =
                Box::new(fullcar::backend::CpuBackend::from_settings(&mine)?);
            Ok(if super::progress::verbose() {
                Box::new(super::progress::Verbose::new(cpu)) as Box<_>
            } else {
                cpu
            })
        })
        .collect()
}
