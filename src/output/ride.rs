//! The ride command's tables: one row per member, and the groups' spread.

use super::table::{ColumnType::*, Field, Table};
use crate::analysis::ride::RideRow;
use crate::ensemble::ride::RideRecord;
use crate::ensemble::Status;
use anyhow::Result;
use std::io::Write;

/// A metric of a member's record.
type Metric = fn(&RideRecord) -> f64;
/// A metric per corner.
type Corners = fn(&RideRecord) -> [f64; 4];

/// A ride metric of a member that ran to the end; empty for a failed one.
fn metric(r: &RideRow, get: impl Fn(&RideRecord) -> f64) -> Field {
    if r.record.status == Status::Ok {
        Field::Float(get(&r.record))
    } else {
        Field::Null
    }
}

/// Ride rows, one per member: `speed,realization,seed,[KEY,]recorded,
/// distance,rms_cg,wk_cg,wk_seat,we_roll,we_pitch,vdv_seat,peak_seat`, then
/// per corner `travel_rms_*`, `travel_max_*`, `load_rms_*`, `off_ground_*`,
/// then `rel_se,converged,steps,status`; a failed member's metrics empty.
pub fn ride_table<'a>(key: Option<&str>) -> Table<'a, RideRow> {
    let corners = crate::model::rhs::CORNERS;
    let mut t = Table::new()
        .col("speed", Float, |r: &RideRow| Field::Float(r.speed))
        .col("realization", Integer, |r| Field::count(r.realization))
        .col("seed", Integer, |r| Field::count(r.seed));
    if let Some(k) = key {
        t = t.col(k, Float, |r| r.vary.map_or(Field::Null, Field::Float));
    }
    let scalars: [(&str, Metric); 9] = [
        ("recorded", |m| m.recorded),
        ("distance", |m| m.distance),
        ("rms_cg", |m| m.rms_cg),
        ("wk_cg", |m| m.wk_cg),
        ("wk_seat", |m| m.wk_seat),
        ("we_roll", |m| m.we_roll),
        ("we_pitch", |m| m.we_pitch),
        ("vdv_seat", |m| m.vdv_seat),
        ("peak_seat", |m| m.peak_seat),
    ];
    for (name, get) in scalars {
        t = t.col(name, Float, move |r| metric(r, get));
    }
    let corner: [(&str, Corners); 4] = [
        ("travel_rms", |m| m.travel_rms),
        ("travel_max", |m| m.travel_max),
        ("load_rms", |m| m.load_rms),
        ("off_ground", |m| m.off_ground),
    ];
    for (what, get) in corner {
        let names = corners.iter().map(|c| format!("{what}_{c}"));
        t = t.cols(names, Float, move |r: &RideRow, i| metric(r, |m| get(m)[i]));
    }
    t.col("rel_se", Float, |r| {
        Field::opt(r.record.rel_se.filter(|_| r.record.status == Status::Ok))
    })
    .col("converged", Boolean, |r| Field::Bool(r.record.converged))
    .col("steps", Integer, |r| Field::count(r.record.steps))
    .col("status", Text, |r| Field::text(r.record.status.name()))
}

/// The ride's groups (speed × value): `speed,[KEY,]members,ok,wk_seat_mean,
/// wk_seat_sd,wk_seat_min,wk_seat_max,vdv_seat_mean,travel_max,
/// off_ground_max,comfort` over the members that ran to the end; `comfort`
/// is ISO 2631-1 Annex C's words for the mean where the vibration is
/// `sustained`, `single event` otherwise (a bump: Annex C rates sustained
/// vibration).
pub fn write_ride_summary(
    w: &mut dyn Write,
    key: Option<&str>,
    rows: &[RideRow],
    sustained: bool,
) -> Result<()> {
    use crate::analysis::ride::{comfort, groups};
    let seat = groups(rows, |m| m.wk_seat);
    let vdv = groups(rows, |m| m.vdv_seat);
    let travel = groups(rows, |m| m.travel_max.iter().copied().fold(0.0, f64::max));
    let off = groups(rows, |m| m.off_ground.iter().copied().fold(0.0, f64::max));
    let members = |k: usize| {
        let (speed, vary, _) = &seat[k];
        rows.iter()
            .filter(|r| r.speed == *speed && r.vary == *vary)
            .count()
    };
    let stat = |k: &usize, get: fn(&crate::analysis::ride::Spread) -> f64| {
        Field::opt(seat[*k].2.map(|s| get(&s)))
    };
    let mut t = Table::new().col("speed", Float, |k: &usize| Field::Float(seat[*k].0));
    if let Some(name) = key {
        t = t.col(name, Float, |k: &usize| {
            seat[*k].1.map_or(Field::Null, Field::Float)
        });
    }
    let t = t
        .col("members", Integer, |k: &usize| Field::count(members(*k)))
        .col("ok", Integer, |k: &usize| {
            Field::count(seat[*k].2.map_or(0, |s| s.members))
        })
        .col("wk_seat_mean", Float, move |k: &usize| stat(k, |s| s.mean))
        .col("wk_seat_sd", Float, move |k: &usize| stat(k, |s| s.sd))
        .col("wk_seat_min", Float, move |k: &usize| stat(k, |s| s.min))
        .col("wk_seat_max", Float, move |k: &usize| stat(k, |s| s.max))
        .col("vdv_seat_mean", Float, |k: &usize| {
            Field::opt(vdv[*k].2.map(|s| s.mean))
        })
        .col("travel_max", Float, |k: &usize| {
            Field::opt(travel[*k].2.map(|s| s.max))
        })
        .col("off_ground_max", Float, |k: &usize| {
            Field::opt(off[*k].2.map(|s| s.max))
        })
        .col("comfort", Text, |k: &usize| {
            Field::text(match seat[*k].2 {
                None => "undecided".into(),
                Some(_) if !sustained => "single event".into(),
                Some(s) => comfort(s.mean),
            })
        });
    let groups: Vec<usize> = (0..seat.len()).collect();
    t.write_csv(w, &groups)
}
