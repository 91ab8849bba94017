//! Writing results: CSV exporters (pure functions over `impl Write`), PNG
//! figures, and atomic file replacement so no output is ever half-written.

pub mod atomic;
pub mod csv;
pub mod manifest;
pub mod plot;
pub mod progress;
