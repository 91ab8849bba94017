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

/// Shortest representation that reads back to the same f64: plain decimals
/// for ordinary magnitudes, scientific notation for tiny and huge ones.
pub fn fmt_f64(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

use crate::analysis::bifurcation::Bifurcation;
use crate::analysis::sweep::{Jump, SweepRow};
use crate::ensemble::Status;
use crate::model::DOF;

/// Column names `max_z_s … max_z_urr`.
pub fn max_columns() -> Vec<String> {
    STATE_NAMES[..DOF]
        .iter()
        .map(|n| format!("max_{n}"))
        .collect()
}

/// Sweep rows: `direction,[KEY,]frequency,max_z_s,…,max_z_urr,status`;
/// the max columns are empty for members that failed.
pub fn write_sweep(w: &mut dyn Write, key: Option<&str>, rows: &[SweepRow]) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    let mut header = vec!["direction".to_string()];
    header.extend(key.map(String::from));
    header.push("frequency".into());
    header.extend(max_columns());
    header.push("status".into());
    out.write_record(&header)?;
    for r in rows {
        let mut rec = vec![r.direction.name().to_string()];
        rec.extend(r.vary.map(fmt_f64));
        rec.push(fmt_f64(r.frequency));
        let ok = r.status == Status::Ok;
        rec.extend(
            r.max_abs
                .iter()
                .map(|v| if ok { fmt_f64(*v) } else { String::new() }),
        );
        rec.push(r.status.name().into());
        out.write_record(&rec)?;
    }
    out.flush()?;
    Ok(())
}

/// Jumps: `direction,[KEY,]frequency_before,frequency_after,max_z_s_before,max_z_s_after`.
pub fn write_jumps(w: &mut dyn Write, key: Option<&str>, jumps: &[Jump]) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    let mut header = vec!["direction".to_string()];
    header.extend(key.map(String::from));
    header.extend(
        [
            "frequency_before",
            "frequency_after",
            "max_z_s_before",
            "max_z_s_after",
        ]
        .map(String::from),
    );
    out.write_record(&header)?;
    for j in jumps {
        let mut rec = vec![j.direction.name().to_string()];
        rec.extend(j.vary.map(fmt_f64));
        rec.extend([j.f_before, j.f_after, j.before, j.after].map(fmt_f64));
        out.write_record(&rec)?;
    }
    out.flush()?;
    Ok(())
}

/// Poincaré points: the 14 state columns.
pub fn write_points(w: &mut dyn Write, points: &[State]) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    out.write_record(STATE_NAMES)?;
    for p in points {
        out.write_record(p.iter().map(|v| fmt_f64(*v)))?;
    }
    out.flush()?;
    Ok(())
}

/// Header of the bifurcation CSV: `KEY,k,z_s,…,z_urr,status`.
pub fn bifurcation_header<W: Write>(out: &mut csv::Writer<W>, key: &str) -> Result<()> {
    let mut header = vec![key, "k"];
    header.extend(&STATE_NAMES[..DOF]);
    header.push("status");
    out.write_record(&header)?;
    Ok(())
}

/// Bifurcation points, long format, one row per point. A failed value has one
/// row with empty k and displacements.
pub fn bifurcation_rows<W: Write>(out: &mut csv::Writer<W>, b: &Bifurcation) -> Result<()> {
    for ((v, status), points) in b.values.iter().zip(&b.status).zip(&b.points) {
        if *status != Status::Ok {
            let mut rec = vec![fmt_f64(*v), String::new()];
            rec.extend(std::iter::repeat_n(String::new(), DOF));
            rec.push(status.name().into());
            out.write_record(&rec)?;
            continue;
        }
        for (k, p) in points.iter().enumerate() {
            let mut rec = vec![fmt_f64(*v), k.to_string()];
            rec.extend(p[..DOF].iter().map(|x| fmt_f64(*x)));
            rec.push(status.name().into());
            out.write_record(&rec)?;
        }
    }
    Ok(())
}

use crate::analysis::basin::Basin;
use crate::analysis::chaos::ChaosMap;

/// Chaos map cells: `X,Y,lyapunov,lyapunov_se,status` (exponent empty on failure).
pub fn write_chaos_map(w: &mut dyn Write, keys: (&str, &str), map: &ChaosMap) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    out.write_record([keys.0, keys.1, "lyapunov", "lyapunov_se", "status"])?;
    let nx = map.x.len();
    for (c, k) in map.cells.iter().zip(map.first..) {
        let ok = c.status == Status::Ok;
        let num = |v: f64| if ok { fmt_f64(v) } else { String::new() };
        out.write_record([
            fmt_f64(map.x[k % nx]),
            fmt_f64(map.y[k / nx]),
            num(c.value),
            num(c.se),
            c.status.name().into(),
        ])?;
    }
    out.flush()?;
    Ok(())
}

/// Basin cells: `X,Y,attractor,class`.
pub fn write_basin(w: &mut dyn Write, names: (&str, &str), basin: &Basin) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    out.write_record([names.0, names.1, "attractor", "class"])?;
    let nx = basin.x.len();
    for (id, k) in basin.labels.iter().zip(basin.first..) {
        out.write_record([
            fmt_f64(basin.x[k % nx]),
            fmt_f64(basin.y[k / nx]),
            id.to_string(),
            basin.attractors[*id].class.to_string(),
        ])?;
    }
    out.flush()?;
    Ok(())
}
