//! A frequency sweep driven from Rust: the paper's vehicle swept up and down
//! through its jumps and its chaotic band, each frequency settled from where the
//! previous one ended, then the jumps and bands the sweep found.
//!
//!     cargo run --release --example sweep -- [FROM TO STEP]
//!
//! (defaults: 3 to 5.5 Hz in steps of 0.05 Hz; 2.3 s on two cores, measured).

use fullcar::analysis::grid::frequency_steps;
use fullcar::analysis::sweep::{detect_bands, detect_jumps, policy, SweepRequest, MAX_PERIODS};
use fullcar::analysis::Steps;
use fullcar::backend::CpuBackend;
use fullcar::ensemble::NoProgress;
use fullcar::model::Params;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().map_err(|e| format!("`{a}`: {e}")))
        .collect::<Result<_, _>>()?;
    let (from, to, step) = match args[..] {
        [] => (3.0, 5.5, 0.05),
        [from, to, step] => (from, to, step),
        _ => return Err("give FROM TO STEP (Hz), or nothing".into()),
    };
    // The paper's settings: 1 ms steps, at least 100 a period, no transient
    // beyond what settling itself runs.
    let request = SweepRequest::new(
        Params::default(),
        frequency_steps(from, to, step)?,
        policy(Steps::default(), MAX_PERIODS),
    );
    let mut cpu = CpuBackend::new(0)?;
    let rows = request.run(&mut cpu, &NoProgress)?;

    println!("direction  f [Hz]  class           max|z_s| [m]");
    for r in &rows {
        println!(
            "{:<9}  {:>6.3}  {:<15} {:.5}",
            r.direction.name(),
            r.frequency,
            r.class.to_string(),
            r.max_abs[0]
        );
    }
    for j in detect_jumps(&rows) {
        println!(
            "jump {}: {:.3} -> {:.3} Hz, max|z_s| {:.4} -> {:.4} m ({} -> {})",
            j.direction.name(),
            j.f_before,
            j.f_after,
            j.before,
            j.after,
            j.class_before,
            j.class_after
        );
    }
    for b in detect_bands(&rows) {
        println!(
            "band {}: {:.3} to {:.3} Hz, {} ({})",
            b.direction.name(),
            b.from,
            b.to,
            b.label(),
            b.composition()
        );
    }
    Ok(())
}
