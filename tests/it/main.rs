//! Integration tests, compiled into one binary: physics against known answers,
//! integrators on closed-form problems, the reference trajectories, and the CLI.

mod analyses;
mod cli;
mod cli_common;
mod cli_outputs;
mod cli_refusals;
mod cli_ride;
mod cli_runs;
mod common;
mod continuation;
mod ensemble;
mod fuzz;
mod gpu;
mod gpu_common;
mod gpu_ride;
#[cfg(unix)]
mod hostile;
#[cfg(unix)]
mod hostile_io;
mod integrators;
mod lyapunov;
mod orbit;
mod parquet;
mod physics;
mod reference;
mod ride;
mod robustness;
mod shaders;
mod spectrum;
mod tangent;
mod verdicts;
mod windows;
