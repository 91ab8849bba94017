//! A custom ensemble: user-chosen parameter sets and initial states, run on
//! the f64 CPU engine and written to CSV, one row per member.
//!
//!     cargo run --release --example custom_ensemble -- [OUT.csv]
//!
//! Twelve members: four damping scales D_N at 3.4 Hz, each from three initial
//! body heaves. The CSV holds each member's settings, its status, and the
//! largest |z_s|, |φ| and |θ| over the recorded periods.

use fullcar::backend::CpuBackend;
use fullcar::ensemble::{Backend, Initial, NoProgress, PerPeriod, Schedule, Stage};
use fullcar::model::{Params, State, STATE_LEN};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "custom_ensemble.csv".into());

    let mut params = Vec::new();
    let mut initial = Vec::new();
    for d_n in [0.3, 0.5, 0.8, 1.0] {
        for z0 in [-0.05, 0.0, 0.05] {
            params.push(Params {
                frequency: 3.4,
                d_n,
                ..Params::default()
            });
            let mut y: State = [0.0; STATE_LEN];
            y[0] = z0; // body heave z_s (m); the rest at static equilibrium
            initial.push(y);
        }
    }
    let stage = Stage::new(
        params.clone(),
        Initial::Given(initial.clone()),
        // 200 periods of transient, then 50 recorded
        Schedule::new(200, 50, 1e-3, 100),
        PerPeriod {
            max_abs: true,
            ..PerPeriod::default()
        },
    );
    let mut cpu = CpuBackend::new(0)?;
    let result = cpu.run(&stage, &NoProgress)?;

    let mut w = csv::Writer::from_path(&out)?;
    w.write_record([
        "member",
        "d_n",
        "frequency_hz",
        "z_s0_m",
        "status",
        "max_z_s_m",
        "max_phi_rad",
        "max_theta_rad",
    ])?;
    for (m, p) in params.iter().enumerate() {
        let max = result.max_abs_of(m);
        w.write_record([
            m.to_string(),
            p.d_n.to_string(),
            p.frequency.to_string(),
            initial[m][0].to_string(),
            result.status[m].name().to_string(),
            max[0].to_string(),
            max[1].to_string(),
            max[2].to_string(),
        ])?;
    }
    w.flush()?;
    println!("{} members on {}: {out}", params.len(), cpu.describe());
    Ok(())
}
