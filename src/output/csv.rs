//! CSV exporters: pure functions from results to any `impl Write`.

use crate::analysis::simulate::Trajectory;
use crate::ensemble::Status;
use crate::model::{State, STATE_NAMES};
use anyhow::Result;
use std::io::Write;

/// Writes a trajectory: column `t`, the 14 state names of MODEL.md, and
/// `status` (`ok`; the last row of a failed member says how it failed).
pub fn write_trajectory(w: &mut dyn Write, traj: &Trajectory) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    let mut header = vec!["t"];
    header.extend(STATE_NAMES);
    header.push("status");
    out.write_record(&header)?;
    let mut record = csv::ByteRecord::with_capacity(512, 16);
    let last = traj.t.len().saturating_sub(1);
    for (i, (ti, y)) in traj.t.iter().zip(&traj.states).enumerate() {
        record.clear();
        record.push_field(fmt_f64(*ti).as_bytes());
        for v in y {
            record.push_field(fmt_f64(*v).as_bytes());
        }
        let status = if i == last { traj.status } else { Status::Ok };
        record.push_field(status.name().as_bytes());
        out.write_byte_record(&record)?;
    }
    out.flush()?;
    Ok(())
}

/// The columns `--derived` adds to a trajectory, after the states.
pub fn derived_columns() -> Vec<String> {
    let corners = crate::model::rhs::CORNERS;
    let mut c: Vec<String> = corners.iter().map(|k| format!("road_{k}")).collect();
    c.extend(["z_s_ddot", "phi_ddot", "theta_ddot"].map(String::from));
    c.extend(corners.iter().map(|k| format!("suspension_force_{k}")));
    c.extend(corners.iter().map(|k| format!("tire_load_{k}")));
    c
}

/// A trajectory with [`derived_columns`] after the states, from `derive`
/// at each row's time and state.
pub fn write_trajectory_derived(
    w: &mut dyn Write,
    traj: &Trajectory,
    derive: impl Fn(f64, &State) -> crate::model::rhs::Derived,
) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    let mut header = vec!["t".to_string()];
    header.extend(STATE_NAMES.map(String::from));
    header.extend(derived_columns());
    header.push("status".into());
    out.write_record(&header)?;
    let last = traj.t.len().saturating_sub(1);
    for (i, (ti, y)) in traj.t.iter().zip(&traj.states).enumerate() {
        let d = derive(*ti, y);
        let mut rec: Vec<String> = vec![fmt_f64(*ti)];
        let values = y
            .iter()
            .chain(&d.road)
            .chain(&d.accel)
            .chain(&d.suspension)
            .chain(&d.tire_load);
        rec.extend(values.map(|v| fmt_f64(*v)));
        let status = if i == last { traj.status } else { Status::Ok };
        rec.push(status.name().into());
        out.write_record(&rec)?;
    }
    out.flush()?;
    Ok(())
}

/// A value an engine of `precision` computed, with the digits that
/// precision has: an f32 result as the shortest f32 that reads back to it
/// (not 17 digits of an f64 that only holds an f32).
pub fn fmt_value(v: f64, precision: crate::ensemble::Precision) -> String {
    match precision {
        crate::ensemble::Precision::F64 => fmt_f64(v),
        crate::ensemble::Precision::F32 => {
            let x = v as f32;
            let a = x.abs();
            if a == 0.0 || (1e-5..1e16).contains(&a) || !a.is_finite() {
                format!("{x}")
            } else {
                format!("{x:e}")
            }
        }
    }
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
use crate::analysis::sweep::{Band, Jump, SweepRow};
use crate::analysis::verdict::{Class, Sign};
use crate::integrate::lyapunov::Estimate;
use crate::model::{DOF, STATE_LEN};

/// Column names `max_z_s … max_z_urr`.
pub fn max_columns() -> Vec<String> {
    STATE_NAMES[..DOF]
        .iter()
        .map(|n| format!("max_{n}"))
        .collect()
}

/// A number, or an empty field where there is none.
pub(crate) fn opt(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite()).map_or(String::new(), fmt_f64)
}

/// The exponent's fields: value, standard error, sign (empty where none).
fn exponent_fields(e: Option<&Estimate>) -> [String; 3] {
    [
        opt(e.map(|e| e.value)),
        opt(e.map(|e| e.se)),
        e.map_or(String::new(), |e| Sign::of(e).name().to_string()),
    ]
}

/// `ok`, or the failure's status name.
fn status_of(class: Class) -> &'static str {
    match class {
        Class::Failed(s) => s.name(),
        _ => "ok",
    }
}

/// Sweep rows: `direction,[KEY,]frequency,class,periods,max_z_s,…,max_z_urr,
/// lyapunov,lyapunov_se,exponent_sign,start,status`; the max columns are
/// empty for members that failed, the exponent's where none was computed;
/// `start` says where the frequency's integration began (initial,
/// continued, predicted, restarted).
pub fn write_sweep(w: &mut dyn Write, key: Option<&str>, rows: &[SweepRow]) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    let mut header = vec!["direction".to_string()];
    header.extend(key.map(String::from));
    header.extend(["frequency", "class", "periods"].map(String::from));
    header.extend(max_columns());
    header.extend(
        [
            "lyapunov",
            "lyapunov_se",
            "exponent_sign",
            "start",
            "status",
        ]
        .map(String::from),
    );
    out.write_record(&header)?;
    for r in rows {
        let mut rec = vec![r.direction.name().to_string()];
        rec.extend(r.vary.map(fmt_f64));
        rec.extend([
            fmt_f64(r.frequency),
            r.class.to_string(),
            r.periods.to_string(),
        ]);
        let ok = !matches!(r.class, Class::Failed(_));
        rec.extend(
            r.max_abs
                .iter()
                .map(|v| if ok { fmt_f64(*v) } else { String::new() }),
        );
        rec.extend(exponent_fields(r.exponent.as_ref()));
        rec.push(r.start.name().into());
        rec.push(status_of(r.class).into());
        out.write_record(&rec)?;
    }
    out.flush()?;
    Ok(())
}

/// Jumps: `direction,[KEY,]frequency_before,frequency_after,max_z_s_before,
/// max_z_s_after,class_before,class_after`.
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
            "class_before",
            "class_after",
        ]
        .map(String::from),
    );
    out.write_record(&header)?;
    for j in jumps {
        let mut rec = vec![j.direction.name().to_string()];
        rec.extend(j.vary.map(fmt_f64));
        rec.extend([j.f_before, j.f_after, j.before, j.after].map(fmt_f64));
        rec.extend([j.class_before.to_string(), j.class_after.to_string()]);
        out.write_record(&rec)?;
    }
    out.flush()?;
    Ok(())
}

/// Bands: `direction,[KEY,]frequency_from,frequency_to,rows,class,composition`.
pub fn write_bands(w: &mut dyn Write, key: Option<&str>, bands: &[Band]) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    let mut header = vec!["direction".to_string()];
    header.extend(key.map(String::from));
    header.extend(
        [
            "frequency_from",
            "frequency_to",
            "rows",
            "class",
            "composition",
        ]
        .map(String::from),
    );
    out.write_record(&header)?;
    for b in bands {
        let mut rec = vec![b.direction.name().to_string()];
        rec.extend(b.vary.map(fmt_f64));
        rec.extend([
            fmt_f64(b.from),
            fmt_f64(b.to),
            b.rows().to_string(),
            b.label(),
            b.composition(),
        ]);
        out.write_record(&rec)?;
    }
    out.flush()?;
    Ok(())
}

/// Poincaré points: `period` (the forcing period at whose end the point was
/// taken, counted from the start; the first is `first_period`), then the 14
/// state columns with the digits of the engine's `precision`.
pub fn write_points(
    w: &mut dyn Write,
    points: &[State],
    first_period: u64,
    precision: crate::ensemble::Precision,
) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    let mut header = vec!["period"];
    header.extend(STATE_NAMES);
    out.write_record(&header)?;
    for (p, period) in points.iter().zip(first_period..) {
        let mut rec = vec![period.to_string()];
        rec.extend(p.iter().map(|v| fmt_value(*v, precision)));
        out.write_record(&rec)?;
    }
    out.flush()?;
    Ok(())
}

/// Header of the bifurcation CSV: `KEY,k,z_s,…,z_urr,class,periods,lyapunov,
/// lyapunov_se,status`, with the rates `z_s_dot,…,z_urr_dot` after the
/// displacements where `entries` is 14.
pub fn bifurcation_header<W: Write>(
    out: &mut csv::Writer<W>,
    key: &str,
    entries: usize,
) -> Result<()> {
    let mut header = vec![key, "k"];
    header.extend(&STATE_NAMES[..entries.clamp(DOF, STATE_LEN)]);
    header.extend(["class", "periods", "lyapunov", "lyapunov_se", "status"]);
    out.write_record(&header)?;
    Ok(())
}

/// Bifurcation points, long format, one row per point with the value's
/// verdict, its first `entries` state entries (7 or 14) with the digits of
/// the engine's `precision`.
/// A failed value has one row with empty k and displacements.
pub fn bifurcation_rows<W: Write>(
    out: &mut csv::Writer<W>,
    b: &Bifurcation,
    precision: crate::ensemble::Precision,
    entries: usize,
) -> Result<()> {
    let entries = entries.clamp(DOF, STATE_LEN);
    for (v, verdict) in b.values.iter().zip(&b.verdicts) {
        let e = verdict.exponent.as_ref();
        let tail = [
            verdict.class.to_string(),
            verdict.periods.to_string(),
            opt(e.map(|e| e.value)),
            opt(e.map(|e| e.se)),
            status_of(verdict.class).to_string(),
        ];
        if matches!(verdict.class, Class::Failed(_)) || verdict.points.is_empty() {
            let mut rec = vec![fmt_f64(*v), String::new()];
            rec.extend(std::iter::repeat_n(String::new(), entries));
            rec.extend(tail.iter().cloned());
            out.write_record(&rec)?;
            continue;
        }
        for (k, p) in verdict.points.iter().enumerate() {
            let mut rec = vec![fmt_f64(*v), k.to_string()];
            rec.extend(p[..entries].iter().map(|x| fmt_value(*x, precision)));
            rec.extend(tail.iter().cloned());
            out.write_record(&rec)?;
        }
    }
    Ok(())
}

use crate::analysis::basin::Basin;
use crate::analysis::chaos::ChaosMap;

/// Chaos map cells: `X,Y,class,periods,lyapunov,lyapunov_se,exponent_sign,status`
/// (the exponent empty on failure).
pub fn write_chaos_map(w: &mut dyn Write, keys: (&str, &str), map: &ChaosMap) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    out.write_record([
        keys.0,
        keys.1,
        "class",
        "periods",
        "lyapunov",
        "lyapunov_se",
        "exponent_sign",
        "status",
    ])?;
    let nx = map.x.len();
    for (c, k) in map.cells.iter().zip(map.first..) {
        let failed = matches!(c.class, Class::Failed(_));
        let e = if failed { None } else { c.exponent.as_ref() };
        let [value, se, sign] = exponent_fields(e);
        out.write_record([
            fmt_f64(map.x[k % nx]),
            fmt_f64(map.y[k / nx]),
            c.class.to_string(),
            c.periods.to_string(),
            value,
            se,
            sign,
            status_of(c.class).to_string(),
        ])?;
    }
    out.flush()?;
    Ok(())
}

/// Basin cells: `X,Y,attractor,class,periods,lyapunov` (the cell's own
/// class, the periods it ran, its exponent where computed).
pub fn write_basin(w: &mut dyn Write, names: (&str, &str), basin: &Basin) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    out.write_record([
        names.0,
        names.1,
        "attractor",
        "class",
        "periods",
        "lyapunov",
    ])?;
    let nx = basin.x.len();
    for (c, (id, k)) in basin.labels.iter().zip(basin.first..).enumerate() {
        out.write_record([
            fmt_f64(basin.x[k % nx]),
            fmt_f64(basin.y[k / nx]),
            id.to_string(),
            basin.classes[c].to_string(),
            basin.periods[c].to_string(),
            opt(basin.exponents[c]),
        ])?;
    }
    out.flush()?;
    Ok(())
}

/// The basin's attractor table: `id,class,period,members,fraction,lyapunov,
/// max_z_s, and the representative state's 14 entries`.
pub fn write_attractors(w: &mut dyn Write, basin: &Basin) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    let mut header: Vec<String> = [
        "id", "class", "period", "members", "fraction", "lyapunov", "max_z_s",
    ]
    .map(String::from)
    .to_vec();
    header.extend(STATE_NAMES.iter().map(|n| n.to_string()));
    out.write_record(&header)?;
    let total = basin.labels.len();
    for a in &basin.attractors {
        let mut rec = vec![
            a.id.to_string(),
            a.class.to_string(),
            a.class.period().map_or(String::new(), |k| k.to_string()),
            a.members.to_string(),
            fmt_f64(a.fraction(total)),
            opt(Some(a.exponent)),
            fmt_f64(a.max_z_s),
        ];
        rec.extend(a.representative.iter().map(|v| fmt_f64(*v)));
        out.write_record(&rec)?;
    }
    out.flush()?;
    Ok(())
}

use crate::analysis::sensitivity::{Change, Sensitivity};

/// Sensitivity members: `key,scale,value,class,periods,lyapunov,lyapunov_se,
/// exponent_sign,max_z_s,status`, key-major, then the unscaled baseline with
/// key `baseline`.
pub fn write_sensitivity(
    w: &mut dyn Write,
    s: &Sensitivity,
    base: &crate::model::Params,
) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    out.write_record([
        "key",
        "scale",
        "value",
        "class",
        "periods",
        "lyapunov",
        "lyapunov_se",
        "exponent_sign",
        "max_z_s",
        "status",
    ])?;
    let mut row = |key: &str, scale: f64, value: String, v: &crate::analysis::settle::Verdict| {
        let [l, se, sign] = exponent_fields(v.exponent.as_ref());
        out.write_record([
            key.to_string(),
            fmt_f64(scale),
            value,
            v.class.to_string(),
            v.periods.to_string(),
            l,
            se,
            sign,
            fmt_f64(v.max_abs[0]),
            status_of(v.class).to_string(),
        ])
    };
    for (r, key) in s.keys.iter().enumerate() {
        let unscaled = base.get(key).unwrap_or(f64::NAN);
        for (scale, v) in s.scales.iter().zip(s.row(r)) {
            row(key, *scale, fmt_f64(unscaled * scale), v)?;
        }
    }
    row("baseline", 1.0, String::new(), &s.baseline)?;
    out.flush()?;
    Ok(())
}

/// The ranking: `rank,key,scale,change_percent,class` (empty where no scale
/// in the range is non-chaotic).
pub fn write_ranking(w: &mut dyn Write, ranking: &[Change]) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    out.write_record(["rank", "key", "scale", "change_percent", "class"])?;
    for (i, c) in ranking.iter().enumerate() {
        out.write_record([
            (i + 1).to_string(),
            c.key.to_string(),
            opt(c.nearest.map(|n| n.0)),
            opt(c.percent()),
            c.nearest.map_or(String::new(), |n| n.1.to_string()),
        ])?;
    }
    out.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_f32_result_is_written_with_f32_digits() {
        use crate::ensemble::Precision;
        let v = f64::from(0.1f32);
        assert_eq!(fmt_f64(v), "0.10000000149011612");
        assert_eq!(fmt_value(v, Precision::F32), "0.1");
        assert_eq!(fmt_value(v, Precision::F64), "0.10000000149011612");
        assert_eq!(fmt_value(f64::from(3e-7f32), Precision::F32), "3e-7");
    }
}
