//! Writing results: CSV exporters (pure functions over `impl Write`), the
//! same tables as Parquet, PNG/SVG/PDF figures, atomic all-or-nothing commits of a run's files with the run
//! record that says how they were made, and the run identity that resumes
//! and merges check.

#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod atomic;
pub mod csv;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod lock;
#[doc(hidden)] // internal: public for the binary and the tests, not the API
pub mod manifest;
#[cfg(feature = "parquet")]
pub mod parquet;
#[cfg(feature = "plot")]
pub mod plot;
pub mod record;
pub mod ride;
pub mod run;
pub mod summary;
pub mod table;
