//! Signal processing on the CPU's f64 results: ISO 2631-1 frequency
//! weightings (analog and discretised) and Welch's spectral density.

pub mod psd;
pub mod weighting;
