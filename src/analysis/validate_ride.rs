//! `fullcar validate`'s roads: a built-in ride stage with one or two members
//! of every road kind (a sinusoid in space, ISO 8608 realizations from
//! seeds with and without coherence, a bump on one track, a measured-style
//! profile that ends) driven on two backends, compared road by road: the
//! same status, steps and convergence, and every metric within
//! [`RIDE_REL`]. The road itself is the same on both (each backend
//! evaluates it from the same seed's surface), so only arithmetic differs.

use crate::ensemble::{RideMember, RideRecord, RideSchedule, RideStage};
use crate::model::road::{BumpSide, Profile, RoadError, RoadInput, RoadKind, RoadSpec};
use crate::model::{iso8608, Params};
use std::sync::Arc;

/// Largest relative difference of any ride metric between the backends
/// (relative to the metric, or to 1e-6 of its unit where it is smaller).
/// Both integrate the same f64 expressions; the GPU's ride kernel came
/// within 2e-10 of the CPU on llvmpipe.
pub const RIDE_REL: f64 = 1e-7;

/// The built-in ride stage, each member with the name of its road.
pub fn ride_cases() -> Result<(Vec<String>, RideStage), RoadError> {
    let p = Params::default();
    let (mut names, mut members) = (Vec::new(), Vec::new());
    let mut add = |name: &str, spec: &RoadSpec, profile: Option<Arc<Profile>>, max_time: f64| {
        names.push(name.to_string());
        members.push(RideMember {
            params: p,
            road: RoadInput::build(spec, &p, profile)?,
            seat: (0.3, 0.35),
            settle: 1.0,
            max_time,
        });
        Ok::<(), RoadError>(())
    };
    let sine = RoadSpec {
        kind: RoadKind::SineSpeed,
        speed: 15.0,
        wavelength: 4.0,
        ..RoadSpec::default()
    };
    add("sine-speed", &sine, None, 5.0)?;
    for (seed, coherence) in [(1, 0.0), (2, 0.7)] {
        let mut spec = RoadSpec {
            kind: RoadKind::Iso8608,
            speed: 20.0,
            seed,
            coherence,
            ..RoadSpec::default()
        };
        spec.set_class("C")?;
        let surface = Arc::new(iso8608::generate(&spec.realization(), 200.0)?);
        add("iso8608", &spec, Some(surface), 5.0)?;
    }
    let bump = RoadSpec {
        kind: RoadKind::Bump,
        speed: 8.0,
        bump_side: BumpSide::Left,
        ..RoadSpec::default()
    };
    add("bump", &bump, None, 3.0)?;
    let measured = Arc::new(Profile {
        periodic: false,
        x0: 0.0,
        dx: 0.05,
        left: (0..1200).map(|i| 0.01 * (i as f64 * 0.021).sin()).collect(),
        right: (0..1200)
            .map(|i| 0.008 * (i as f64 * 0.034).cos())
            .collect(),
    });
    let profile = RoadSpec {
        kind: RoadKind::Profile,
        speed: 10.0,
        ..RoadSpec::default()
    };
    add("profile", &profile, Some(measured), 10.0)?;
    let stage = RideStage {
        members,
        schedule: RideSchedule {
            dt: 1e-3,
            batch: 1.0,
            min_batches: 2,
            tolerance: None,
        },
    };
    Ok((names, stage))
}

/// One road kind's comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct RideRow {
    /// The road kind.
    pub road: String,
    /// Its members.
    pub members: usize,
    /// Members with the same status, steps and convergence on both.
    pub same_run: usize,
    /// The largest relative difference of any metric.
    pub worst: f64,
    /// Whether every member agreed within [`RIDE_REL`].
    pub pass: bool,
}

/// Every metric of a record, in a fixed order.
fn metrics(r: &RideRecord) -> Vec<f64> {
    let mut v = vec![
        r.recorded,
        r.rms_cg,
        r.wk_cg,
        r.wk_seat,
        r.we_roll,
        r.we_pitch,
        r.vdv_seat,
        r.peak_seat,
    ];
    for c in 0..4 {
        v.extend([
            r.travel_rms[c],
            r.travel_max[c],
            r.load_rms[c],
            r.off_ground[c],
        ]);
    }
    v
}

/// The largest relative difference of any metric of `a` from `b`.
pub fn worst_difference(a: &RideRecord, b: &RideRecord) -> f64 {
    metrics(a)
        .iter()
        .zip(metrics(b))
        .map(|(x, y)| {
            let d = (x - y).abs() / y.abs().max(1e-6);
            if d.is_nan() {
                f64::INFINITY
            } else {
                d
            }
        })
        .fold(0.0, f64::max)
}

/// Compares `tested` with `reference`, road by road in the order of `names`.
pub fn compare_rides(
    names: &[String],
    reference: &[RideRecord],
    tested: &[RideRecord],
) -> Vec<RideRow> {
    let mut rows: Vec<RideRow> = Vec::new();
    for ((name, a), b) in names.iter().zip(tested).zip(reference) {
        let i = match rows.iter().position(|r| &r.road == name) {
            Some(i) => i,
            None => {
                rows.push(RideRow {
                    road: name.clone(),
                    members: 0,
                    same_run: 0,
                    worst: 0.0,
                    pass: true,
                });
                rows.len() - 1
            }
        };
        let row = &mut rows[i];
        row.members += 1;
        let same = (a.status, a.steps, a.converged) == (b.status, b.steps, b.converged);
        row.same_run += usize::from(same);
        let worst = worst_difference(a, b);
        row.worst = row.worst.max(worst);
        row.pass &= same && worst <= RIDE_REL;
    }
    if tested.len() != reference.len() {
        for r in &mut rows {
            r.pass = false;
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ensemble::Status;

    fn record(wk_seat: f64, steps: u64) -> RideRecord {
        RideRecord {
            status: Status::Ok,
            recorded: 2.0,
            distance: 20.0,
            rms_cg: 1.0,
            wk_cg: 0.8,
            wk_seat,
            we_roll: 0.3,
            we_pitch: 0.2,
            vdv_seat: 2.0,
            peak_seat: 4.0,
            travel_rms: [0.01; 4],
            travel_max: [0.03; 4],
            load_rms: [0.2; 4],
            off_ground: [0.0; 4],
            rel_se: None,
            converged: false,
            steps,
        }
    }

    /// The comparison fails on a metric beyond the tolerance, on another
    /// number of steps, and on a NaN; it passes within the tolerance.
    #[test]
    fn a_ride_comparison_can_fail() {
        let names = vec!["bump".to_string(), "bump".to_string()];
        let reference = [record(1.0, 100), record(2.0, 100)];
        let within = [record(1.0 + 1e-9, 100), record(2.0, 100)];
        let rows = compare_rides(&names, &reference, &within);
        assert_eq!(rows.len(), 1);
        assert!(rows[0].pass && rows[0].members == 2 && rows[0].same_run == 2);
        for bad in [
            [record(1.0 + 1e-5, 100), record(2.0, 100)],
            [record(1.0, 101), record(2.0, 100)],
            [record(f64::NAN, 100), record(2.0, 100)],
        ] {
            assert!(!compare_rides(&names, &reference, &bad)[0].pass, "{bad:?}");
        }
    }

    /// Every road kind but the paper's sinusoid is in the built-in stage.
    #[test]
    fn the_ride_cases_cover_every_road_kind() {
        let (names, stage) = ride_cases().unwrap();
        assert_eq!(names.len(), stage.members.len());
        for kind in ["sine-speed", "iso8608", "bump", "profile"] {
            assert!(names.iter().any(|n| n == kind), "{kind}");
        }
    }
}
