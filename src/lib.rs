//! # fullcar
//!
//! Ensemble integration of the nonlinear seven-degree-of-freedom full-vehicle
//! model ("Dynamic Response of a Nonlinear Vehicle Model"; the model is Zhu and
//! Ishitobi's): thousands to millions of vehicles at once, on the GPU through
//! wgpu compute shaders or on the CPU in f64, and the analyses built on them —
//! frequency sweeps with their jumps and bands, bifurcation diagrams, Poincaré
//! maps, basins of attraction, Lyapunov exponents and chaos maps. The model, its
//! parameters and procedures are set out in `docs/MODEL.md`.
//!
//! ## The layers
//!
//! - [`model`]: the parameter table ([`Params`]), the state layout ([`State`])
//!   and the f64 right-hand side ([`Vehicle`]) every engine is checked against.
//! - [`integrate`]: the step grid, RK4, the adaptive reference and Lyapunov
//!   estimates.
//! - [`ensemble`]: a [`Stage`] of members (parameters and initial states), its
//!   [`Schedule`] and [`PerPeriod`], and the [`Backend`] trait, the only door from
//!   analyses to the engines. A failed member is a [`Status`] in the
//!   [`EnsembleResult`], not an error.
//! - [`backend`]: the engines — [`CpuBackend`] (f64, vectorised, threaded) and,
//!   with the `gpu` feature, `backend::gpu::GpuBackend` — and `auto`'s choice
//!   between them ([`backend::select`]).
//! - [`analysis`]: sweeps, bifurcation diagrams, basins, chaos maps… each a
//!   request run on any [`Backend`], with verdicts that rest on stated tests.
//! - [`output`]: CSV and JSON writers, run records, all-or-nothing commits and,
//!   with the `plot` feature, figures.
//!
//! ## Features
//!
//! `gpu` (wgpu), `plot` (plotters) and `cli` (the `fullcar` binary) are on by
//! default; with `default-features = false` the crate is the f64 CPU core
//! alone. The library reads no environment variable and prints nothing: a
//! program passes its settings ([`backend::EngineSettings`]) and receives
//! notices through [`ensemble::Progress`].
//!
//! ## An ensemble in a few lines
//!
//! Sixty-four vehicles forced from 1 to 7.3 Hz, fifty periods of transient,
//! then the largest body heave of ten periods:
//!
//! ```
//! use fullcar::backend::CpuBackend;
//! use fullcar::ensemble::{Backend, Initial, NoProgress, PerPeriod, Schedule, Stage};
//! use fullcar::model::{Params, State};
//!
//! let params: Vec<Params> = (0..64)
//!     .map(|i| Params { frequency: 1.0 + 0.1 * i as f64, ..Params::default() })
//!     .collect();
//! let at_rest: State = [0.0; fullcar::model::STATE_LEN];
//! let stage = Stage::new(
//!     params.clone(),
//!     Initial::Given(vec![at_rest; params.len()]),
//!     // 50 transient periods, 10 recorded; steps of at most 1 ms, at least 100 a period
//!     Schedule::new(50, 10, 1e-3, 100),
//!     PerPeriod { max_abs: true, ..PerPeriod::default() },
//! );
//! let result = CpuBackend::new(0)?.run(&stage, &NoProgress)?;
//! for (m, p) in params.iter().enumerate() {
//!     assert!(result.status[m].name() == "ok");
//!     let heave = result.max_abs_of(m)[0]; // max |z_s| (m)
//!     assert!(heave > 0.0 && heave < 1.0, "{} Hz: {heave} m", p.frequency);
//! }
//! # Ok::<(), fullcar::ensemble::BackendError>(())
//! ```
//!
//! The same stage runs on the GPU by opening another engine; `auto` picks
//! the GPU only where it pays:
//!
//! ```no_run
//! # use fullcar::ensemble::{Initial, PerPeriod, Schedule, Stage, NoProgress};
//! # let stage = Stage::new(vec![], Initial::Given(vec![]), Schedule::default(), PerPeriod::default());
//! use fullcar::backend::select::{choose, BackendChoice};
//! use fullcar::backend::EngineSettings;
//!
//! let mut chosen = choose(BackendChoice::Auto, None, stage.len(), &EngineSettings::default())?;
//! println!("{} ({})", chosen.backend.describe(), chosen.reason);
//! let result = chosen.backend.run(&stage, &NoProgress)?;
//! # Ok::<(), fullcar::ensemble::BackendError>(())
//! ```
//!
//! The analyses take requests, built once from the shared settings; a
//! frequency sweep up and down, with the steps held in one [`analysis::Steps`]:
//!
//! ```
//! use fullcar::analysis::grid::frequency_steps;
//! use fullcar::analysis::sweep::{detect_jumps, policy, SweepRequest};
//! use fullcar::analysis::Steps;
//! use fullcar::backend::CpuBackend;
//! use fullcar::ensemble::NoProgress;
//! use fullcar::model::Params;
//!
//! // steps of at most 1 ms, at least 100 a period, no transient; at most 200
//! // periods at each frequency
//! let settle = policy(Steps::default(), 200);
//! let request = SweepRequest::new(Params::default(), frequency_steps(1.0, 1.2, 0.1)?, settle);
//! let rows = request.run(&mut CpuBackend::new(0)?, &NoProgress)?;
//! assert_eq!(rows.len(), 6); // three frequencies, up and down
//! for row in &rows {
//!     println!("{} {} Hz: {}, max |z_s| {:.4} m", row.direction.name(), row.frequency, row.class, row.max_abs[0]);
//! }
//! assert!(detect_jumps(&rows).is_empty());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod analysis;
pub mod backend;
pub mod ensemble;
pub mod integrate;
pub mod model;
pub mod output;
pub mod signal;

pub use backend::CpuBackend;
#[allow(deprecated)]
pub use ensemble::Record;
pub use ensemble::{Backend, EnsembleResult, Initial, PerPeriod, Schedule, Stage, Status};
pub use model::{Params, State, Vehicle};
