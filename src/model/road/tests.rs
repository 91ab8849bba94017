//! The roads against their definitions: delays, interpolation, wrapping, refusals.

use super::*;
use crate::model::Params;
use std::f64::consts::PI;

/// `sine-speed` is the paper's sinusoid at frequency v/λ with the rear
/// delayed by 360°·L/λ.
#[test]
fn a_sinusoid_in_space_is_the_papers_road_at_its_frequency_and_delay() {
    let p = Params::default();
    let spec = RoadSpec {
        kind: RoadKind::SineSpeed,
        speed: 17.0,
        wavelength: 4.3,
        ..RoadSpec::default()
    };
    let road = RoadInput::build(&spec, &p, None).unwrap();
    let l = p.a + p.b;
    let sine = Params {
        frequency: spec.speed / spec.wavelength,
        alpha: -360.0 * l / spec.wavelength,
        ..p
    };
    let v = super::super::Vehicle::new(&sine);
    for t in [0.0, 0.013, 0.4, 2.77] {
        let (r, rd) = road.wheels(t);
        let (rs, rsd) = v.road(v.road_phase(t));
        for c in 0..4 {
            assert!((r[c] - rs[c]).abs() < 1e-12, "height {c} at {t}");
            assert!((rd[c] - rsd[c]).abs() < 1e-10, "rate {c} at {t}");
        }
    }
}

/// The rear wheels meet the bump wheelbase/speed after the front ones,
/// and its rate is the speed times its slope.
#[test]
fn the_rear_wheels_meet_the_bump_a_wheelbase_later() {
    let p = Params::default();
    let spec = RoadSpec {
        kind: RoadKind::Bump,
        speed: 10.0,
        bump_at: 2.0,
        bump_length: 0.5,
        bump_height: 0.08,
        ..RoadSpec::default()
    };
    let road = RoadInput::build(&spec, &p, None).unwrap();
    let top_front = (2.0 + 0.25) / 10.0;
    let top_rear = top_front + (p.a + p.b) / 10.0;
    let (r, rd) = road.wheels(top_front);
    assert!((r[0] - 0.08).abs() < 1e-12 && (r[1] - 0.08).abs() < 1e-12);
    assert_eq!([r[2], r[3]], [0.0, 0.0]);
    assert!(rd[0].abs() < 1e-9);
    let (r, _) = road.wheels(top_rear);
    assert!((r[2] - 0.08).abs() < 1e-12 && r[0] == 0.0);
    let (_, rd) = road.wheels(2.0 / 10.0 + 1e-9);
    assert!((rd[0] - 10.0 * 0.08 * PI / 0.5).abs() < 1e-6);
}

/// Interpolation is exact for a cubic's samples away from the ends, and
/// the slope is the height's derivative.
#[test]
fn a_sampled_track_interpolates_smoothly() {
    let dx = 0.1;
    let f = |x: f64| 0.01 * x * x - 0.002 * x * x * x + 0.3;
    let xs: Vec<f64> = (0..60).map(|i| f(i as f64 * dx)).collect();
    let p = Profile {
        periodic: false,
        x0: 0.0,
        dx,
        left: xs.clone(),
        right: xs,
    };
    for x in [1.03, 2.5, 3.77] {
        let (h, s) = p.at(&p.left, x);
        // Catmull-Rom reproduces quadratics exactly; a cubic to O(dx²).
        assert!((h - f(x)).abs() < 1e-5, "{x}: {h} vs {}", f(x));
        let e = 1e-6;
        let (h2, _) = p.at(&p.left, x + e);
        assert!(((h2 - h) / e - s).abs() < 1e-4, "slope at {x}");
    }
}

/// A periodic surface wraps around continuously: its last sample runs
/// into its first.
#[test]
fn a_periodic_track_wraps_around() {
    let n = 64;
    let dx = 0.25;
    let wave: Vec<f64> = (0..n)
        .map(|i| (2.0 * PI * i as f64 / n as f64).sin())
        .collect();
    let p = Profile {
        periodic: true,
        x0: 0.0,
        dx,
        left: wave.clone(),
        right: wave,
    };
    let span = n as f64 * dx;
    let e = 1e-9;
    let (before, s_before) = p.at(&p.left, span - e);
    let (after, s_after) = p.at(&p.left, e);
    assert!((before - after).abs() < 1e-8 && (s_before - s_after).abs() < 1e-6);
    for x in [-3.3, 0.1, 7.77, span + 2.0] {
        let (h, _) = p.at(&p.left, x);
        let want = (2.0 * PI * x / span).sin();
        assert!((h - want).abs() < 2e-3, "{x}: {h} vs {want}");
    }
}

/// Both tracks at once are each track alone, to rounding.
#[test]
fn both_tracks_at_once_are_each_alone() {
    let p = Profile {
        periodic: false,
        x0: 0.0,
        dx: 0.05,
        left: (0..200).map(|i| (i as f64 * 0.37).sin()).collect(),
        right: (0..200).map(|i| (i as f64 * 0.11).cos()).collect(),
    };
    for x in [-1.0, 0.01, 0.07, 3.333, 9.93, 9.99, 12.0] {
        let [l, r] = p.at_both(x);
        let (el, er) = (p.at(&p.left, x), p.at(&p.right, x));
        for (a, b) in [(l.0, el.0), (l.1, el.1), (r.0, er.0), (r.1, er.1)] {
            assert!((a - b).abs() < 1e-12 * b.abs().max(1.0), "{x}: {a} vs {b}");
        }
    }
}

#[test]
fn bad_settings_are_refused_by_name() {
    let mut spec = RoadSpec {
        kind: RoadKind::Iso8608,
        coherence: 1.5,
        ..RoadSpec::default()
    };
    let err = spec.validate().unwrap_err().to_string();
    assert!(err.contains("coherence") && err.contains("1.5"), "{err}");
    assert!(spec.set_class("Q").unwrap_err().to_string().contains("`Q`"));
    spec.set_class("d").unwrap();
    assert_eq!((spec.class, spec.gd), (Some('D'), 1024e-6));
    assert_eq!(RoadKind::parse("ISO8608"), Some(RoadKind::Iso8608));
    assert_eq!(RoadKind::parse("gravel"), None);
}

#[test]
fn a_step_that_aliases_the_shortest_wave_is_refused_on_every_spatial_road() {
    let sine = RoadSpec {
        kind: RoadKind::SineSpeed,
        wavelength: 20.0 / 999.0,
        ..RoadSpec::default()
    };
    let err = sine.check_step(1e-3, 20.0, None).unwrap_err();
    assert!(matches!(err, RoadError::StepTooLong { steps, .. } if (steps - 1.001).abs() < 1e-3));
    assert!(sine.check_step(1.0 / (999.0 * 8.0), 20.0, None).is_ok());
    let iso = RoadSpec {
        kind: RoadKind::Iso8608,
        ..RoadSpec::default()
    };
    assert!(iso.check_step(1e-3, 20.0, None).is_ok());
    assert!(iso.check_step(1e-3, 60.0, None).is_err());
    let bump = RoadSpec {
        kind: RoadKind::Bump,
        bump_length: 0.02,
        ..RoadSpec::default()
    };
    assert!(bump.check_step(1e-3, 20.0, None).is_err());
    let time = RoadSpec::default();
    assert!(
        time.check_step(1.0, 1e3, None).is_ok(),
        "the sinusoid in time has its own rule"
    );
}
