//! The ride command's tables: one row per member, and the groups' spread.

use super::csv::{fmt_f64, opt};
use crate::analysis::ride::RideRow;
use crate::ensemble::Status;
use anyhow::Result;
use std::io::Write;

/// Ride rows, one per member: `speed,realization,seed,[KEY,]recorded,
/// distance,rms_cg,wk_cg,wk_seat,we_roll,we_pitch,vdv_seat,peak_seat`, then
/// per corner `travel_rms_*`, `travel_max_*`, `load_rms_*`, `off_ground_*`,
/// then `rel_se,converged,steps,status`; a failed member's metrics empty.
pub fn write_ride(w: &mut dyn Write, key: Option<&str>, rows: &[RideRow]) -> Result<()> {
    let corners = crate::model::rhs::CORNERS;
    let mut out = csv::Writer::from_writer(w);
    let mut header: Vec<String> = ["speed", "realization", "seed"].map(String::from).to_vec();
    header.extend(key.map(String::from));
    header.extend(
        [
            "recorded",
            "distance",
            "rms_cg",
            "wk_cg",
            "wk_seat",
            "we_roll",
            "we_pitch",
            "vdv_seat",
            "peak_seat",
        ]
        .map(String::from),
    );
    for what in ["travel_rms", "travel_max", "load_rms", "off_ground"] {
        header.extend(corners.iter().map(|c| format!("{what}_{c}")));
    }
    header.extend(["rel_se", "converged", "steps", "status"].map(String::from));
    out.write_record(&header)?;
    for r in rows {
        let m = &r.record;
        let ok = m.status == Status::Ok;
        let mut rec = vec![
            fmt_f64(r.speed),
            r.realization.to_string(),
            r.seed.to_string(),
        ];
        rec.extend(r.vary.map(fmt_f64));
        let metrics = [
            m.recorded,
            m.distance,
            m.rms_cg,
            m.wk_cg,
            m.wk_seat,
            m.we_roll,
            m.we_pitch,
            m.vdv_seat,
            m.peak_seat,
        ]
        .into_iter()
        .chain(m.travel_rms)
        .chain(m.travel_max)
        .chain(m.load_rms)
        .chain(m.off_ground);
        rec.extend(metrics.map(|v| if ok { fmt_f64(v) } else { String::new() }));
        rec.push(opt(m.rel_se.filter(|_| ok)));
        rec.push(m.converged.to_string());
        rec.push(m.steps.to_string());
        rec.push(m.status.name().into());
        out.write_record(&rec)?;
    }
    out.flush()?;
    Ok(())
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
    let mut out = csv::Writer::from_writer(w);
    let mut header: Vec<String> = vec!["speed".into()];
    header.extend(key.map(String::from));
    header.extend(
        [
            "members",
            "ok",
            "wk_seat_mean",
            "wk_seat_sd",
            "wk_seat_min",
            "wk_seat_max",
            "vdv_seat_mean",
            "travel_max",
            "off_ground_max",
            "comfort",
        ]
        .map(String::from),
    );
    out.write_record(&header)?;
    let seat = groups(rows, |m| m.wk_seat);
    let vdv = groups(rows, |m| m.vdv_seat);
    let travel = groups(rows, |m| m.travel_max.iter().copied().fold(0.0, f64::max));
    let off = groups(rows, |m| m.off_ground.iter().copied().fold(0.0, f64::max));
    for (k, (speed, vary, s)) in seat.iter().enumerate() {
        let members = rows
            .iter()
            .filter(|r| r.speed == *speed && r.vary == *vary)
            .count();
        let mut rec = vec![fmt_f64(*speed)];
        rec.extend(vary.map(fmt_f64));
        rec.push(members.to_string());
        rec.push(s.map_or(0, |s| s.members).to_string());
        rec.extend(
            [
                s.map(|s| s.mean),
                s.map(|s| s.sd),
                s.map(|s| s.min),
                s.map(|s| s.max),
            ]
            .map(opt),
        );
        rec.push(opt(vdv[k].2.map(|s| s.mean)));
        rec.push(opt(travel[k].2.map(|s| s.max)));
        rec.push(opt(off[k].2.map(|s| s.max)));
        rec.push(match s {
            None => "undecided".into(),
            Some(_) if !sustained => "single event".into(),
            Some(s) => comfort(s.mean),
        });
        out.write_record(&rec)?;
    }
    out.flush()?;
    Ok(())
}
