//! Ride metrics against independent answers: a linear car (exponents 1,
//! symmetric dampers) on an ISO 8608 road, its RMS body acceleration from
//! the time-domain ride engine against the frequency-domain value of the
//! same linear model over the same road harmonics; halving the step; and a
//! converged member against a run four times longer.

use fullcar::analysis::ride::{RideRequest, Settle};
use fullcar::backend::CpuBackend;
use fullcar::ensemble::{Backend, NoProgress, RideMember, RideSchedule, RideStage, Status};
use fullcar::model::road::{RoadInput, RoadKind, RoadSpec};
use fullcar::model::{iso8608, Params, Vehicle};
use fullcar::signal::weighting::W_K;
use nalgebra::{Complex, DMatrix, DVector};
use rustfft::FftPlanner;
use std::f64::consts::PI;
use std::sync::Arc;

/// Time domain and frequency domain agree on the RMS accelerations (4e-6
/// measured: RK4, the profile's interpolation and the discrete W_k).
const RMS_REL: f64 = 5e-4;

fn linear_car() -> Params {
    crate::common::linear_params()
}

fn road(seed: u64, speed: f64) -> RoadSpec {
    let mut spec = RoadSpec {
        kind: RoadKind::Iso8608,
        seed,
        speed,
        ..RoadSpec::default()
    };
    spec.set_class("C").unwrap();
    spec
}

/// ∂f/∂y, ∂f/∂r and ∂f/∂ṙ of the car at rest on a flat road, by central
/// differences (exact up to rounding for the linear car).
fn linearise(v: &Vehicle) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let f = |y: &[f64; 14], r: &[f64; 4], rd: &[f64; 4]| {
        let mut dy = [0.0; 14];
        v.derivative_on(r, rd, y, &mut dy);
        dy
    };
    let h = 1e-6;
    let zero4 = [0.0; 4];
    let mut a = DMatrix::zeros(14, 14);
    for j in 0..14 {
        let (mut yp, mut ym) = ([0.0; 14], [0.0; 14]);
        yp[j] = h;
        ym[j] = -h;
        let (fp, fm) = (f(&yp, &zero4, &zero4), f(&ym, &zero4, &zero4));
        for i in 0..14 {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let input = |rate: bool| {
        let mut b = DMatrix::zeros(14, 4);
        for c in 0..4 {
            let mut up = [0.0; 4];
            up[c] = h;
            let down = up.map(|x| -x);
            let (fp, fm) = if rate {
                (f(&[0.0; 14], &zero4, &up), f(&[0.0; 14], &zero4, &down))
            } else {
                (f(&[0.0; 14], &up, &zero4), f(&[0.0; 14], &down, &zero4))
            };
            for i in 0..14 {
                b[(i, c)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        b
    };
    (a, input(false), input(true))
}

/// The mean squares of z̈_s, unweighted and W_k-weighted, of the linear
/// model's steady response to every harmonic of `profile` driven at `speed`
/// (front wheels starting at `start`): Σ |Z_k|²/2 over the harmonics.
fn frequency_domain(
    v: &Vehicle,
    profile: &fullcar::model::road::Profile,
    speed: f64,
    start: f64,
) -> (f64, f64) {
    let (a, br, brd) = linearise(v);
    let n = profile.left.len();
    let span = n as f64 * profile.dx;
    let spectrum = |track: &[f64]| {
        let mut buf: Vec<Complex<f64>> = track.iter().map(|x| Complex::new(*x, 0.0)).collect();
        FftPlanner::new().plan_fft_forward(n).process(&mut buf);
        buf
    };
    let (left, right) = (spectrum(&profile.left), spectrum(&profile.right));
    let wheelbase = v.params.a + v.params.b;
    let a_c = a.map(|x| Complex::new(x, 0.0));
    let (mut plain, mut weighted) = (0.0, 0.0);
    for k in 1..n / 2 {
        // track(x) = Σ Re(X_k · 2/n · e^{i 2π k x / span})
        let (l, r) = (left[k] * (2.0 / n as f64), right[k] * (2.0 / n as f64));
        if l.norm() == 0.0 && r.norm() == 0.0 {
            continue;
        }
        let nk = k as f64 / span;
        let w = 2.0 * PI * nk * speed;
        let at = |x: f64| Complex::from_polar(1.0, 2.0 * PI * nk * x);
        let u = DVector::from_vec(vec![
            l * at(start),
            r * at(start),
            l * at(start - wheelbase),
            r * at(start - wheelbase),
        ]);
        let iw = Complex::new(0.0, w);
        let drive =
            (br.map(|x| Complex::new(x, 0.0)) + brd.map(|x| Complex::new(x, 0.0)) * iw) * &u;
        let m = DMatrix::<Complex<f64>>::identity(14, 14) * iw - &a_c;
        let y = m.lu().solve(&drive).expect("not resonant");
        let accel = y[7] * iw; // z̈_s = d/dt of ż_s
        let power = accel.norm_sqr() / 2.0;
        plain += power;
        weighted += power * W_K.gain(w / (2.0 * PI)).powi(2);
    }
    (plain, weighted)
}

#[test]
fn a_linear_car_on_a_random_road_has_the_frequency_domain_rms() {
    let params = linear_car();
    let v = Vehicle::new(&params);
    let speed = 20.0;
    let spec = road(11, speed);
    let profile = Arc::new(iso8608::generate(&spec.realization(), 1000.0).unwrap());
    let span = profile.left.len() as f64 * profile.dx;
    let input = RoadInput::build(&spec, &params, Some(profile.clone())).unwrap();
    let dt = 1e-3;
    // Record exactly one period of the (periodic) road, so the harmonics'
    // cross terms vanish from the mean square.
    let period = span / speed;
    assert!((period / dt - (period / dt).round()).abs() < 1e-9);
    let stage = RideStage {
        members: vec![RideMember {
            params,
            road: input.clone(),
            seat: (0.0, 0.0),
            settle: 20.0,
            max_time: period,
        }],
        schedule: RideSchedule {
            dt,
            batch: 5.0,
            min_batches: 2,
            tolerance: None,
        },
    };
    let rec = CpuBackend::new(0)
        .unwrap()
        .ride(&stage, &NoProgress)
        .unwrap()
        .remove(0);
    assert_eq!(rec.status, Status::Ok);
    assert!((rec.recorded - period).abs() < 1e-9);
    // The recording starts 20 s in: the front wheels are at start + 20 v.
    let (plain, weighted) = frequency_domain(&v, &profile, speed, input.start);
    let (want_rms, want_wk) = (plain.sqrt(), weighted.sqrt());
    let rel = |got: f64, want: f64| (got - want).abs() / want;
    assert!(
        rel(rec.rms_cg, want_rms) < RMS_REL,
        "RMS {} vs {want_rms}",
        rec.rms_cg
    );
    assert!(
        rel(rec.wk_cg, want_wk) < RMS_REL,
        "W_k RMS {} vs {want_wk}",
        rec.wk_cg
    );
    assert!(
        rel(rec.wk_seat, rec.wk_cg) < 1e-12,
        "a seat at the centre of gravity"
    );
}

fn study(dt: f64, max_time: f64, tolerance: Option<f64>) -> RideRequest {
    RideRequest {
        base: Params::default(),
        road: road(5, 25.0),
        speeds: vec![25.0],
        realizations: 1,
        vary: None,
        seat: (0.3, 0.35),
        settle: Settle::Time(5.0),
        max_time,
        schedule: RideSchedule {
            dt,
            batch: 5.0,
            min_batches: 4,
            tolerance,
        },
        measured: None,
    }
}

/// The nonlinear car's metrics at half the step agree with the step's, and
/// a member stopped by the convergence test agrees with one run four times
/// as long within its stated error.
#[test]
fn ride_metrics_converge_in_the_step_and_the_length() {
    let mut cpu = CpuBackend::new(0).unwrap();
    let run =
        |cpu: &mut CpuBackend, r: RideRequest| r.run(cpu, &NoProgress).unwrap().remove(0).record;
    let coarse = run(&mut cpu, study(1e-3, 40.0, None));
    let fine = run(&mut cpu, study(5e-4, 40.0, None));
    for (a, b, what) in [
        (coarse.wk_seat, fine.wk_seat, "W_k seat"),
        (coarse.we_pitch, fine.we_pitch, "W_e pitch"),
        (coarse.travel_rms[0], fine.travel_rms[0], "travel"),
        (coarse.load_rms[3], fine.load_rms[3], "tire load"),
    ] {
        assert!((a - b).abs() / b < 5e-3, "{what}: {a} at dt, {b} at dt/2");
    }
    let stopped = run(&mut cpu, study(1e-3, 600.0, Some(0.05)));
    assert!(stopped.converged, "{stopped:?}");
    let se = stopped.rel_se.unwrap();
    assert!(se < 0.05);
    let long = run(&mut cpu, study(1e-3, 4.0 * stopped.recorded, None));
    let (ms, ml) = (stopped.wk_seat.powi(2), long.wk_seat.powi(2));
    assert!(
        (ms - ml).abs() / ml < 3.0 * se + 0.01,
        "mean square {ms} after {} s vs {ml} after {} s (rel. error {se})",
        stopped.recorded,
        long.recorded
    );
}

/// A half-sine bump: the pass is recorded whole, the peak comes from the
/// bump, and a higher bump shakes more.
#[test]
fn a_bump_is_recorded_through_its_pass() {
    let mut cpu = CpuBackend::new(0).unwrap();
    let mut bump = |h: f64| {
        let mut r = study(1e-3, 60.0, None);
        r.road = RoadSpec {
            kind: RoadKind::Bump,
            speed: 10.0,
            bump_height: h,
            ..RoadSpec::default()
        };
        r.speeds = vec![10.0];
        r.settle = Settle::Time(0.0);
        r.run(&mut cpu, &NoProgress).unwrap().remove(0).record
    };
    let (low, high) = (bump(0.03), bump(0.06));
    let p = Params::default();
    let pass = (5.0 + 0.5 + p.a + p.b) / 10.0 + fullcar::analysis::ride::AFTER_BUMP;
    assert!(
        (low.recorded - pass).abs() < 2e-3,
        "{} vs {pass}",
        low.recorded
    );
    assert!(low.peak_seat > 0.0 && high.peak_seat > 1.5 * low.peak_seat);
    assert!(high.vdv_seat > low.vdv_seat && high.travel_max[0] > low.travel_max[0]);
    let flat = bump(0.0);
    assert!(
        flat.peak_seat < 1e-12,
        "no bump, no shake: {}",
        flat.peak_seat
    );
}

/// The lanes (eight members per vector, and one lane for the rest) measure
/// what the scalar f64 model measures, member by member: other exponents,
/// unilateral tires, other dampings and seeds among them.
#[test]
fn the_lanes_measure_what_the_scalar_model_measures() {
    let mut members = Vec::new();
    for i in 0..9u64 {
        let mut params = Params {
            d_n: 0.6 + 0.1 * i as f64,
            ..Params::default()
        };
        if i == 3 {
            params.n_sf = 1.3;
        }
        if i == 5 {
            params.tire_contact = fullcar::model::TireContact::Unilateral;
        }
        let spec = road(20 + i, 15.0 + i as f64);
        let profile = Arc::new(iso8608::generate(&spec.realization(), 400.0).unwrap());
        members.push(RideMember {
            params,
            road: RoadInput::build(&spec, &params, Some(profile)).unwrap(),
            seat: (0.3, 0.35),
            settle: 2.0,
            max_time: 10.0 + i as f64,
        });
    }
    let stage = RideStage {
        members,
        schedule: RideSchedule {
            dt: 1e-3,
            batch: 2.0,
            min_batches: 3,
            tolerance: Some(0.2),
        },
    };
    let lanes = CpuBackend::new(0)
        .unwrap()
        .ride(&stage, &NoProgress)
        .unwrap();
    for (m, got) in stage.members.iter().zip(&lanes) {
        let want = fullcar::backend::ride::drive(m, &stage.schedule, &NoProgress);
        assert_eq!(
            (got.status, got.steps, got.converged),
            (want.status, want.steps, want.converged)
        );
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-7 * b.abs().max(1e-3);
        for (a, b, what) in [
            (got.wk_seat, want.wk_seat, "wk_seat"),
            (got.we_roll, want.we_roll, "we_roll"),
            (got.vdv_seat, want.vdv_seat, "vdv"),
            (got.travel_max[2], want.travel_max[2], "travel"),
            (got.load_rms[1], want.load_rms[1], "load"),
            (got.off_ground[3], want.off_ground[3], "off ground"),
        ] {
            assert!(close(a, b), "{what}: lanes {a}, scalar {b}");
        }
    }
}
