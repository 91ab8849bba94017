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

use super::table::{ColumnType::*, Field, Table, TableFormat};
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

/// A value that may be absent, written as it is where present.
fn maybe(v: Option<f64>) -> Field {
    v.map_or(Field::Null, Field::Float)
}

/// `table` with the exponent's columns `lyapunov`, `lyapunov_se` and, with
/// `sign`, `exponent_sign` (empty where none was computed).
fn exponent_columns<'a, R>(
    table: Table<'a, R>,
    get: impl Fn(&R) -> Option<Estimate> + Clone + 'a,
    sign: bool,
) -> Table<'a, R> {
    let (g, h) = (get.clone(), get.clone());
    let t = table
        .col("lyapunov", Float, move |r| {
            Field::opt(g(r).map(|e| e.value))
        })
        .col("lyapunov_se", Float, move |r| {
            Field::opt(h(r).map(|e| e.se))
        });
    if !sign {
        return t;
    }
    t.col("exponent_sign", Text, move |r| {
        get(r).map_or(Field::Null, |e| Field::text(Sign::of(&e).name()))
    })
}

/// `ok`, or the failure's status name.
fn status_of(class: Class) -> Field {
    Field::text(match class {
        Class::Failed(s) => s.name(),
        _ => "ok",
    })
}

/// `table` with the column `key` (a varied parameter's value) where there is one.
fn key_column<'a, R>(
    table: Table<'a, R>,
    key: Option<&str>,
    get: impl Fn(&R) -> Option<f64> + 'a,
) -> Table<'a, R> {
    match key {
        Some(k) => table.col(k, Float, move |r| maybe(get(r))),
        None => table,
    }
}

/// Sweep rows: `direction,[KEY,]frequency,class,periods,max_z_s,…,max_z_urr,
/// lyapunov,lyapunov_se,exponent_sign,start,status`; the max columns are
/// empty for members that failed, the exponent's where none was computed;
/// `start` says where the frequency's integration began (initial,
/// continued, predicted, restarted).
pub fn sweep_table<'a>(key: Option<&str>) -> Table<'a, SweepRow> {
    let t = Table::new().col("direction", Text, |r: &SweepRow| {
        Field::text(r.direction.name())
    });
    let t = key_column(t, key, |r| r.vary)
        .col("frequency", Float, |r| Field::Float(r.frequency))
        .col("class", Text, |r| Field::text(r.class.to_string()))
        .col("periods", Integer, |r| Field::count(r.periods))
        .cols(max_columns(), Float, |r: &SweepRow, i| match r.class {
            Class::Failed(_) => Field::Null,
            _ => Field::Float(r.max_abs[i]),
        });
    exponent_columns(t, |r| r.exponent, true)
        .col("start", Text, |r| Field::text(r.start.name()))
        .col("status", Text, |r| status_of(r.class))
}

/// Jumps: `direction,[KEY,]frequency_before,frequency_after,max_z_s_before,
/// max_z_s_after,class_before,class_after`.
pub fn jumps_table<'a>(key: Option<&str>) -> Table<'a, Jump> {
    let t = Table::new().col("direction", Text, |j: &Jump| {
        Field::text(j.direction.name())
    });
    key_column(t, key, |j| j.vary)
        .col("frequency_before", Float, |j| Field::Float(j.f_before))
        .col("frequency_after", Float, |j| Field::Float(j.f_after))
        .col("max_z_s_before", Float, |j| Field::Float(j.before))
        .col("max_z_s_after", Float, |j| Field::Float(j.after))
        .col("class_before", Text, |j| {
            Field::text(j.class_before.to_string())
        })
        .col("class_after", Text, |j| {
            Field::text(j.class_after.to_string())
        })
}

/// Writes [`jumps_table`] as CSV.
pub fn write_jumps(w: &mut dyn Write, key: Option<&str>, jumps: &[Jump]) -> Result<()> {
    jumps_table(key).write_csv(w, jumps)
}

/// Bands: `direction,[KEY,]frequency_from,frequency_to,rows,class,composition`.
pub fn bands_table<'a>(key: Option<&str>) -> Table<'a, Band> {
    let t = Table::new().col("direction", Text, |b: &Band| {
        Field::text(b.direction.name())
    });
    key_column(t, key, |b| b.vary)
        .col("frequency_from", Float, |b| Field::Float(b.from))
        .col("frequency_to", Float, |b| Field::Float(b.to))
        .col("rows", Integer, |b| Field::count(b.rows()))
        .col("class", Text, |b| Field::text(b.label()))
        .col("composition", Text, |b| Field::text(b.composition()))
}

/// Writes [`bands_table`] as CSV.
pub fn write_bands(w: &mut dyn Write, key: Option<&str>, bands: &[Band]) -> Result<()> {
    bands_table(key).write_csv(w, bands)
}

/// Poincaré points: `period` (the forcing period at whose end the point was
/// taken, counted from the start; the first is `first_period`), then the 14
/// state columns with the digits of the engine's `precision`. A row is the
/// point's index.
pub fn points_table(
    points: &[State],
    first_period: u64,
    precision: crate::ensemble::Precision,
) -> Table<'_, usize> {
    Table::new()
        .col("period", Integer, move |i: &usize| {
            Field::count(first_period + *i as u64)
        })
        .cols(STATE_NAMES, Float, move |i: &usize, c| {
            Field::Digits(points[*i][c], precision)
        })
}

/// Writes [`points_table`] as CSV.
pub fn write_points(
    w: &mut dyn Write,
    points: &[State],
    first_period: u64,
    precision: crate::ensemble::Precision,
) -> Result<()> {
    let rows: Vec<usize> = (0..points.len()).collect();
    points_table(points, first_period, precision).write_csv(w, &rows)
}

/// One row of the bifurcation table: a point of a value's verdict, or the
/// one row of a value without points (failed, or none recorded).
#[derive(Debug, Clone)]
pub struct BifurcationRow {
    /// The parameter's value.
    pub value: f64,
    /// The point's index and state (None: the value has no points).
    pub point: Option<(usize, State)>,
    /// The value's class.
    pub class: Class,
    /// Periods it ran.
    pub periods: u32,
    /// Its exponent, where computed.
    pub exponent: Option<Estimate>,
}

/// The rows of `b`, value by value, point by point.
pub fn bifurcation_rows(b: &Bifurcation) -> Vec<BifurcationRow> {
    let mut rows = Vec::new();
    for (v, verdict) in b.values.iter().zip(&b.verdicts) {
        let row = |point| BifurcationRow {
            value: *v,
            point,
            class: verdict.class,
            periods: verdict.periods,
            exponent: verdict.exponent,
        };
        if matches!(verdict.class, Class::Failed(_)) || verdict.points.is_empty() {
            rows.push(row(None));
            continue;
        }
        rows.extend(
            verdict
                .points
                .iter()
                .enumerate()
                .map(|(k, p)| row(Some((k, *p)))),
        );
    }
    rows
}

/// Bifurcation points, long format, one row per point with the value's
/// verdict: `KEY,k,z_s,…,z_urr,class,periods,lyapunov,lyapunov_se,status`,
/// with the rates `z_s_dot,…,z_urr_dot` after the displacements where
/// `entries` is 14, in the digits of the engine's `precision`. A value
/// without points has one row with empty k and entries.
pub fn bifurcation_table<'a>(
    key: &str,
    entries: usize,
    precision: crate::ensemble::Precision,
) -> Table<'a, BifurcationRow> {
    let entries = entries.clamp(DOF, STATE_LEN);
    let t = Table::new()
        .col(key, Float, |r: &BifurcationRow| Field::Float(r.value))
        .col("k", Integer, |r| {
            r.point.map_or(Field::Null, |p| Field::count(p.0))
        })
        .cols(
            STATE_NAMES[..entries].iter().copied(),
            Float,
            move |r: &BifurcationRow, c| {
                r.point
                    .map_or(Field::Null, |p| Field::Digits(p.1[c], precision))
            },
        )
        .col("class", Text, |r| Field::text(r.class.to_string()))
        .col("periods", Integer, |r| Field::count(r.periods));
    exponent_columns(t, |r| r.exponent, false).col("status", Text, |r| status_of(r.class))
}

use crate::analysis::basin::Basin;
use crate::analysis::chaos::ChaosMap;

/// Chaos map cells: `X,Y,class,periods,lyapunov,lyapunov_se,exponent_sign,status`
/// (the exponent empty on failure); a row is a cell's index in `map.cells`.
pub fn chaos_map_table<'a>(keys: (&str, &str), map: &'a ChaosMap) -> Table<'a, usize> {
    let nx = map.x.len();
    let t = Table::new()
        .col(keys.0, Float, move |c: &usize| {
            Field::Float(map.x[(map.first + c) % nx])
        })
        .col(keys.1, Float, move |c: &usize| {
            Field::Float(map.y[(map.first + c) / nx])
        })
        .col("class", Text, |c: &usize| {
            Field::text(map.cells[*c].class.to_string())
        })
        .col("periods", Integer, |c: &usize| {
            Field::count(map.cells[*c].periods)
        });
    exponent_columns(
        t,
        |c: &usize| {
            let cell = &map.cells[*c];
            cell.exponent
                .filter(|_| !matches!(cell.class, Class::Failed(_)))
        },
        true,
    )
    .col("status", Text, |c: &usize| status_of(map.cells[*c].class))
}

/// Basin cells: `X,Y,attractor,class,periods,lyapunov` (the cell's own
/// class, the periods it ran, its exponent where computed); a row is a
/// cell's index in `basin.labels`.
pub fn basin_table<'a>(names: (&str, &str), basin: &'a Basin) -> Table<'a, usize> {
    let nx = basin.x.len();
    Table::new()
        .col(names.0, Float, move |c: &usize| {
            Field::Float(basin.x[(basin.first + c) % nx])
        })
        .col(names.1, Float, move |c: &usize| {
            Field::Float(basin.y[(basin.first + c) / nx])
        })
        .col("attractor", Integer, |c: &usize| {
            Field::count(basin.labels[*c])
        })
        .col("class", Text, |c: &usize| {
            Field::text(basin.classes[*c].to_string())
        })
        .col("periods", Integer, |c: &usize| {
            Field::count(basin.periods[*c])
        })
        .col("lyapunov", Float, |c: &usize| {
            Field::opt(basin.exponents[*c])
        })
}

/// Writes [`basin_table`] in `format`.
pub fn write_basin(
    w: &mut dyn Write,
    format: TableFormat,
    names: (&str, &str),
    basin: &Basin,
) -> Result<()> {
    let rows: Vec<usize> = (0..basin.labels.len()).collect();
    basin_table(names, basin).write(format, w, &rows)
}

use crate::analysis::attractor::Attractor;

/// The basin's attractor table: `id,class,period,members,fraction,lyapunov,
/// max_z_s, and the representative state's 14 entries`; `total` members
/// in all.
pub fn attractors_table<'a>(total: usize) -> Table<'a, Attractor> {
    Table::new()
        .col("id", Integer, |a: &Attractor| Field::count(a.id))
        .col("class", Text, |a| Field::text(a.class.to_string()))
        .col("period", Integer, |a| {
            a.class.period().map_or(Field::Null, Field::count)
        })
        .col("members", Integer, |a| Field::count(a.members))
        .col("fraction", Float, move |a| Field::Float(a.fraction(total)))
        .col("lyapunov", Float, |a| Field::opt(Some(a.exponent)))
        .col("max_z_s", Float, |a| Field::Float(a.max_z_s))
        .cols(STATE_NAMES, Float, |a: &Attractor, i| {
            Field::Float(a.representative[i])
        })
}

/// Writes [`attractors_table`] of `basin` as CSV.
pub fn write_attractors(w: &mut dyn Write, basin: &Basin) -> Result<()> {
    attractors_table(basin.labels.len()).write_csv(w, &basin.attractors)
}

use crate::analysis::sensitivity::thresholds::{Edge, Window};
use crate::analysis::sensitivity::{Change, Sensitivity};

/// One member of a sensitivity study: a key scaled (its value where the
/// key has one), or the unscaled baseline.
#[derive(Debug, Clone, Copy)]
pub struct SensitivityRow<'a> {
    /// The key scaled, or `baseline`.
    pub key: &'a str,
    /// The scale.
    pub scale: f64,
    /// The key's scaled value (None: the baseline).
    pub value: Option<f64>,
    /// The member's verdict.
    pub verdict: &'a crate::analysis::settle::Verdict,
}

/// Sensitivity members: `key,scale,value,class,periods,lyapunov,lyapunov_se,
/// exponent_sign,max_z_s,status`.
pub fn sensitivity_table<'a>() -> Table<'a, SensitivityRow<'a>> {
    let t = Table::new()
        .col("key", Text, |r: &SensitivityRow| {
            Field::text(r.key.to_string())
        })
        .col("scale", Float, |r| Field::Float(r.scale))
        .col("value", Float, |r| maybe(r.value))
        .col("class", Text, |r| Field::text(r.verdict.class.to_string()))
        .col("periods", Integer, |r| Field::count(r.verdict.periods));
    exponent_columns(t, |r| r.verdict.exponent, true)
        .col("max_z_s", Float, |r| Field::Float(r.verdict.max_abs[0]))
        .col("status", Text, |r| status_of(r.verdict.class))
}

/// The rows of a sensitivity study, key-major, then the unscaled baseline
/// with key `baseline`.
pub fn sensitivity_rows<'a>(
    s: &'a Sensitivity,
    base: &crate::model::Params,
) -> Vec<SensitivityRow<'a>> {
    let mut rows = Vec::new();
    for (r, key) in s.keys.iter().enumerate() {
        let unscaled = base.get(key).unwrap_or(f64::NAN);
        for (scale, v) in s.scales.iter().zip(s.row(r)) {
            rows.push(SensitivityRow {
                key,
                scale: *scale,
                value: Some(unscaled * scale),
                verdict: v,
            });
        }
    }
    rows.push(SensitivityRow {
        key: "baseline",
        scale: 1.0,
        value: None,
        verdict: &s.baseline,
    });
    rows
}

/// Writes [`sensitivity_table`] of `s` as CSV.
pub fn write_sensitivity(
    w: &mut dyn Write,
    s: &Sensitivity,
    base: &crate::model::Params,
) -> Result<()> {
    sensitivity_table().write_csv(w, &sensitivity_rows(s, base))
}

/// The ranking: `rank,key,scale,change_percent,change_error_percent,class,
/// settled_to,narrower_windows` (empty where no change in the range leaves
/// chaos for the stated stretch); a row is a change's index.
pub fn ranking_table(ranking: &[Change]) -> Table<'_, usize> {
    let at = |i: &usize| ranking[*i].nearest;
    Table::new()
        .col("rank", Integer, |i: &usize| Field::count(i + 1))
        .col("key", Text, |i: &usize| {
            Field::text(ranking[*i].key.to_string())
        })
        .col("scale", Float, move |i: &usize| {
            Field::opt(at(i).map(|n| n.edge.scale()))
        })
        .col("change_percent", Float, |i: &usize| {
            Field::opt(ranking[*i].percent())
        })
        .col("change_error_percent", Float, |i: &usize| {
            Field::opt(ranking[*i].percent_error())
        })
        .col("class", Text, move |i: &usize| {
            at(i).map_or(Field::Null, |n| Field::text(n.class.to_string()))
        })
        .col("settled_to", Float, move |i: &usize| {
            Field::opt(at(i).map(|n| n.until.scale()))
        })
        .col("narrower_windows", Integer, move |i: &usize| {
            at(i).map_or(Field::Null, |n| Field::count(n.narrower))
        })
}

/// The windows of a sensitivity study: `key,window,class,members,
/// from_scale,from_error_percent,from_by,to_scale,to_error_percent,to_by`
/// (`by`: `range`, `bisection` (to the threshold tolerance) or `bracket`
/// (between two members farther apart); the error empty at the range's end).
pub fn windows_table<'a>(keys: &'a [&'static str]) -> Table<'a, (usize, usize, Window)> {
    let percent = |e: &Edge| e.error().map(|x| 100.0 * x * e.scale());
    Table::new()
        .col("key", Text, move |r: &(usize, usize, Window)| {
            Field::text(keys[r.0].to_string())
        })
        .col("window", Integer, |r: &(usize, usize, Window)| {
            Field::count(r.1 + 1)
        })
        .col("class", Text, |r| Field::text(r.2.class.to_string()))
        .col("members", Integer, |r| Field::count(r.2.members))
        .col("from_scale", Float, |r| Field::Float(r.2.from.scale()))
        .col("from_error_percent", Float, move |r| {
            Field::opt(percent(&r.2.from))
        })
        .col("from_by", Text, |r| Field::text(r.2.from.by().to_string()))
        .col("to_scale", Float, |r| Field::Float(r.2.to.scale()))
        .col("to_error_percent", Float, move |r| {
            Field::opt(percent(&r.2.to))
        })
        .col("to_by", Text, |r| Field::text(r.2.to.by().to_string()))
}

/// Writes [`windows_table`] of every key of `s` as CSV.
pub fn write_windows(w: &mut dyn Write, s: &Sensitivity) -> Result<()> {
    let rows: Vec<(usize, usize, Window)> = (0..s.keys.len())
        .flat_map(|r| {
            s.windows(r)
                .into_iter()
                .enumerate()
                .map(move |(i, w)| (r, i, w))
        })
        .collect();
    windows_table(&s.keys).write_csv(w, &rows)
}

/// Writes [`ranking_table`] as CSV.
pub fn write_ranking(w: &mut dyn Write, ranking: &[Change]) -> Result<()> {
    let rows: Vec<usize> = (0..ranking.len()).collect();
    ranking_table(ranking).write_csv(w, &rows)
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
