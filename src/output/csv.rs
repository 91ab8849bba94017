//! CSV exporters: pure functions from results to any `impl Write`.

use crate::model::{State, STATE_NAMES};
use anyhow::Result;
use std::io::Write;

/// Writes a trajectory: column `t` then the 14 state names of MODEL.md.
pub fn write_trajectory(w: &mut dyn Write, t: &[f64], states: &[State]) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    let mut header = vec!["t"];
    header.extend(STATE_NAMES);
    out.write_record(&header)?;
    let mut record = csv::ByteRecord::with_capacity(512, 15);
    for (ti, y) in t.iter().zip(states) {
        record.clear();
        record.push_field(fmt_f64(*ti).as_bytes());
        for v in y {
            record.push_field(fmt_f64(*v).as_bytes());
        }
        out.write_byte_record(&record)?;
    }
    out.flush()?;
    Ok(())
}

/// Shortest representation that reads back to the same f64.
pub fn fmt_f64(v: f64) -> String {
    format!("{v:e}")
}
