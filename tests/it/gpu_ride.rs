//! The GPU's ride kernel (f64) against the CPU's ride path: the road under
//! every wheel at given times (the same seed, the same road), and whole
//! rides member by member — every road kind, other exponents, unilateral
//! tires, the convergence test and a member that runs away.

use crate::gpu_common::gpu;
use crate::robustness::Notices;
use fullcar::backend::select::{EngineSettings, WithFallback};
use fullcar::backend::CpuBackend;
use fullcar::ensemble::{
    Backend, NoProgress, Precision, RideMember, RideRecord, RideSchedule, RideStage, Status,
};
use fullcar::model::road::{BumpSide, Profile, RoadInput, RoadKind, RoadSpec};
use fullcar::model::{iso8608, Params, TireContact};
use std::sync::Arc;

/// Road heights and rates, GPU against CPU, relative to the road's scale:
/// both evaluate the same f64 expressions (the GPU's sine by the CPU
/// engine's polynomials), so only rounding and fused multiply-adds differ.
const ROAD_REL: f64 = 1e-11;

/// Ride metrics, GPU against CPU: 2e-10 measured on lavapipe; the
/// bound leaves room for another driver's contractions.
const METRIC_REL: f64 = 1e-7;

fn iso(seed: u64, speed: f64, coherence: f64) -> RoadSpec {
    let mut spec = RoadSpec {
        kind: RoadKind::Iso8608,
        seed,
        speed,
        coherence,
        ..RoadSpec::default()
    };
    spec.set_class("C").unwrap();
    spec
}

/// A measured-looking profile (not periodic): two tracks of 600 samples.
fn measured() -> Arc<Profile> {
    Arc::new(Profile {
        periodic: false,
        x0: -2.0,
        dx: 0.07,
        left: (0..600)
            .map(|i| 0.01 * (i as f64 * 0.13).sin() + 0.004 * (i as f64 * 0.71).cos())
            .collect(),
        right: (0..600)
            .map(|i| 0.012 * (i as f64 * 0.09).cos() - 0.003 * (i as f64 * 0.53).sin())
            .collect(),
    })
}

/// One member of every road kind, and some variants, each with its car.
fn members() -> Vec<RideMember> {
    let p = Params::default();
    let mut out = Vec::new();
    let mut add = |params: Params, spec: &RoadSpec, profile: Option<Arc<Profile>>, max: f64| {
        out.push(RideMember {
            params,
            road: RoadInput::build(spec, &params, profile).unwrap(),
            seat: (0.3, 0.35),
            settle: 1.0,
            max_time: max,
        });
    };
    let spec = iso(7, 20.0, 0.0);
    let shared = Arc::new(iso8608::generate(&spec.realization(), 300.0).unwrap());
    add(p, &spec, Some(shared.clone()), 8.0);
    let stiff = Params {
        n_sf: 1.75,
        d_n: 0.7,
        ..p
    };
    add(stiff, &spec, Some(shared), 8.0);
    let mut spec = iso(8, 25.0, 0.6);
    spec.set_class("F").unwrap();
    let lifting = Params {
        tire_contact: TireContact::Unilateral,
        ..p
    };
    add(
        lifting,
        &spec,
        Some(Arc::new(
            iso8608::generate(&spec.realization(), 300.0).unwrap(),
        )),
        9.0,
    );
    let sine = RoadSpec {
        kind: RoadKind::SineSpeed,
        speed: 15.0,
        wavelength: 4.0,
        ..RoadSpec::default()
    };
    add(
        Params {
            amplitude: 0.02,
            ..p
        },
        &sine,
        None,
        6.0,
    );
    let bump = RoadSpec {
        kind: RoadKind::Bump,
        speed: 8.0,
        bump_height: 0.08,
        bump_side: BumpSide::Left,
        ..RoadSpec::default()
    };
    add(p, &bump, None, 4.0);
    let profile = RoadSpec {
        kind: RoadKind::Profile,
        speed: 10.0,
        ..RoadSpec::default()
    };
    add(p, &profile, Some(measured()), 60.0);
    out
}

fn schedule(tolerance: Option<f64>) -> RideSchedule {
    RideSchedule {
        dt: 1e-3,
        batch: 1.0,
        min_batches: 3,
        tolerance,
    }
}

/// The same seed gives the same road on both engines: every wheel's
/// height and rate at times inside the surface, at its ends, before its
/// start and beyond it (a periodic ISO 8608 surface wraps around; a
/// measured one is held flat).
#[test]
fn the_gpu_drives_the_same_roads_as_the_cpu() {
    let Some(mut g) = gpu(Precision::F64) else {
        return;
    };
    let road_members = members();
    let times = [
        0.0, 1e-3, 0.0137, 0.5, 2.0, 7.77, 14.9, 15.0, 31.3, 77.0, 400.0,
    ];
    let (mut ms, mut ts) = (Vec::new(), Vec::new());
    for m in &road_members {
        for &t in &times {
            ms.push(m.clone());
            ts.push(t);
        }
    }
    let got = g.probe_road(&ms, &ts).unwrap();
    for ((m, &t), (r, rd)) in ms.iter().zip(&ts).zip(&got) {
        let (wr, wrd) = m.road.wheels(t);
        let scale = wr.iter().chain(&wrd).fold(1e-3f64, |a, b| a.max(b.abs()));
        for c in 0..4 {
            for (a, b, what) in [(r[c], wr[c], "height"), (rd[c], wrd[c], "rate")] {
                assert!(
                    (a - b).abs() <= ROAD_REL * scale,
                    "{what} of wheel {c} at t = {t} on {:?}: gpu {a}, cpu {b}",
                    m.road.speed
                );
            }
        }
    }
}

fn assert_same(got: &RideRecord, want: &RideRecord, i: usize) {
    assert_eq!(
        (got.status, got.steps, got.converged),
        (want.status, want.steps, want.converged),
        "member {i}"
    );
    let close = |a: f64, b: f64| (a - b).abs() <= METRIC_REL * b.abs().max(1e-6);
    let mut pairs = vec![
        (got.recorded, want.recorded, "recorded"),
        (got.rms_cg, want.rms_cg, "rms_cg"),
        (got.wk_cg, want.wk_cg, "wk_cg"),
        (got.wk_seat, want.wk_seat, "wk_seat"),
        (got.we_roll, want.we_roll, "we_roll"),
        (got.we_pitch, want.we_pitch, "we_pitch"),
        (got.vdv_seat, want.vdv_seat, "vdv_seat"),
        (got.peak_seat, want.peak_seat, "peak_seat"),
    ];
    for c in 0..4 {
        pairs.push((got.travel_rms[c], want.travel_rms[c], "travel_rms"));
        pairs.push((got.travel_max[c], want.travel_max[c], "travel_max"));
        pairs.push((got.load_rms[c], want.load_rms[c], "load_rms"));
        pairs.push((got.off_ground[c], want.off_ground[c], "off_ground"));
    }
    for (a, b, what) in pairs {
        assert!(close(a, b), "member {i} {what}: gpu {a}, cpu {b}");
    }
    match (got.rel_se, want.rel_se) {
        (Some(a), Some(b)) => assert!(close(a, b), "member {i} rel_se: gpu {a}, cpu {b}"),
        (a, b) => assert_eq!(a.is_some(), b.is_some(), "member {i} rel_se"),
    }
}

/// Whole rides measure on the GPU what they measure on the CPU, member by
/// member: every road kind, a shared surface, other exponents, tires that
/// leave the ground, the batch-means stop, a profile's end and a bump.
#[test]
fn gpu_rides_measure_what_the_cpu_measures() {
    let Some(mut g) = gpu(Precision::F64) else {
        return;
    };
    let mut cpu = CpuBackend::new(0).unwrap();
    for tolerance in [None, Some(0.1)] {
        let stage = RideStage {
            members: members(),
            schedule: schedule(tolerance),
        };
        let want = cpu.ride(&stage, &NoProgress).unwrap();
        let got = g.ride(&stage, &NoProgress).unwrap();
        assert_eq!(got.len(), want.len());
        for (i, (a, b)) in got.iter().zip(&want).enumerate() {
            assert_same(a, b, i);
        }
        if tolerance.is_some() {
            assert!(
                want.iter().any(|r| r.converged),
                "the test stops some member"
            );
        }
        // The unilateral member leaves the ground; the profile's ends the ride.
        assert!(want[2].off_ground.iter().any(|&f| f > 0.0) || tolerance.is_some());
        assert!(want[5].steps < 40_000, "the measured profile ends the ride");
    }
}

/// A member that runs away is stopped with its status on both engines,
/// and the others are measured as without it.
#[test]
fn a_runaway_ride_member_is_data_on_the_gpu_too() {
    let Some(mut g) = gpu(Precision::F64) else {
        return;
    };
    let mut ms = members();
    ms.truncate(2);
    // A road climbing 30 m over 300 m: the wheels follow it past the
    // runaway bound of 10 m.
    let ramp: Vec<f64> = (0..3000).map(|i| 0.01 * i as f64).collect();
    let climb = Arc::new(Profile {
        periodic: false,
        x0: 0.0,
        dx: 0.1,
        left: ramp.clone(),
        right: ramp,
    });
    let spec = RoadSpec {
        kind: RoadKind::Profile,
        speed: 30.0,
        ..RoadSpec::default()
    };
    let p = Params::default();
    ms.insert(
        1,
        RideMember {
            params: p,
            road: RoadInput::build(&spec, &p, Some(climb)).unwrap(),
            seat: (0.0, 0.0),
            settle: 0.0,
            max_time: 9.0,
        },
    );
    let stage = RideStage {
        members: ms,
        schedule: schedule(None),
    };
    let want = CpuBackend::new(0)
        .unwrap()
        .ride(&stage, &NoProgress)
        .unwrap();
    let got = g.ride(&stage, &NoProgress).unwrap();
    assert_ne!(
        want[1].status,
        Status::Ok,
        "the car climbing 30 m runs away"
    );
    for (i, (a, b)) in got.iter().zip(&want).enumerate() {
        assert_same(a, b, i);
    }
}

/// The f32 GPU has no ride path, and says to open it in f64.
#[test]
fn the_f32_gpu_refuses_ride_stages_naming_f64() {
    let Some(mut g) = gpu(Precision::F32) else {
        return;
    };
    let stage = RideStage {
        members: members(),
        schedule: schedule(None),
    };
    let e = g.ride(&stage, &NoProgress).unwrap_err().to_string();
    assert!(e.contains("f64"), "{e}");
}

/// Under `auto`, a ride stage the GPU cannot drive (here: a GPU opened in
/// f32) runs on the CPU, and measures exactly what the CPU measures.
#[test]
fn auto_drives_on_the_cpu_what_the_gpu_cannot() {
    let Some(g) = gpu(Precision::F32) else {
        return;
    };
    let mut auto = WithFallback::new(Box::new(g), EngineSettings::default());
    let stage = RideStage {
        members: members()[..2].to_vec(),
        schedule: schedule(None),
    };
    let got = auto.ride(&stage, &NoProgress).unwrap();
    let want = CpuBackend::new(0)
        .unwrap()
        .ride(&stage, &NoProgress)
        .unwrap();
    assert_eq!(got, want);
}

/// A device that cannot drive a ride stage, or that is lost while it
/// drives one: what `auto` must cope with, on any machine, GPU or none.
struct FakeDevice {
    lost: bool,
}

impl Backend for FakeDevice {
    fn describe(&self) -> String {
        "fake device".into()
    }

    fn precision(&self) -> Precision {
        Precision::F64
    }

    fn run(
        &mut self,
        _: &fullcar::ensemble::Stage,
        _: &dyn fullcar::ensemble::Progress,
    ) -> Result<fullcar::ensemble::EnsembleResult, fullcar::ensemble::BackendError> {
        unreachable!("a ride test runs no ensemble stage")
    }

    fn ride(
        &mut self,
        _: &RideStage,
        _: &dyn fullcar::ensemble::Progress,
    ) -> Result<Vec<RideRecord>, fullcar::ensemble::BackendError> {
        Err(if self.lost {
            fullcar::ensemble::GpuError::Lost("injected by the test".into()).into()
        } else {
            fullcar::ensemble::BackendError::Unsupported("a stage it cannot drive".into())
        })
    }
}

/// Under `auto`, a ride stage the device refuses, or loses, is driven on
/// the CPU, said once, with exactly the CPU's records — tested on a fake
/// device, so on every machine (the real GPU's case is above).
#[test]
fn auto_drives_on_the_cpu_what_a_device_refuses_or_loses() {
    let stage = RideStage {
        members: members()[..2].to_vec(),
        schedule: schedule(None),
    };
    let want = CpuBackend::new(0)
        .unwrap()
        .ride(&stage, &NoProgress)
        .unwrap();
    for (lost, says, fell_back) in [
        (false, "cannot drive this ride stage", false),
        (true, "driving the ride stage again on the CPU", true),
    ] {
        let mut auto = WithFallback::new(Box::new(FakeDevice { lost }), EngineSettings::default());
        let notices = Notices::default();
        let got = auto.ride(&stage, &notices).unwrap();
        assert_eq!(got, want, "lost: {lost}");
        let said = notices.0.lock().unwrap().clone();
        assert!(said.len() == 1 && said[0].contains(says), "{said:?}");
        assert_eq!(auto.fell_back(), fell_back);
    }
}

/// An exponent the f64 kernel has no power for is refused by name, with
/// the engine that can drive it.
#[test]
fn the_ride_kernel_refuses_exponents_it_cannot_raise_to() {
    let Some(mut g) = gpu(Precision::F64) else {
        return;
    };
    let mut ms = members();
    ms[1].params.n_sf = 1.3;
    let stage = RideStage {
        members: ms,
        schedule: schedule(None),
    };
    let err = g.ride(&stage, &NoProgress).unwrap_err();
    let e = err.to_string();
    assert!(e.contains("n_sf = 1.3") && e.contains("CPU engine"), "{e}");
    assert!(matches!(
        err,
        fullcar::ensemble::BackendError::Refused {
            remedy: fullcar::ensemble::Remedy::CpuEngine,
            ..
        }
    ));
}
