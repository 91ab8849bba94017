//! Sweeps settled as windows side by side against the serial sweep they
//! stand for (docs/VERDICTS.md, "Sweeps as windows"): the same jumps and
//! bands; the serial sweep's class at every row outside the bands and its
//! settled maxima within the settling tolerance there; inside a band its
//! dominant class.

use fullcar::analysis::grid::frequency_steps;
use fullcar::analysis::sweep::{detect_bands, detect_jumps, policy, SweepRequest, SweepRow};
use fullcar::analysis::verdict::Class;
use fullcar::analysis::Steps;
use fullcar::backend::CpuBackend;
use fullcar::ensemble::NoProgress;
use fullcar::model::Params;

/// Settled maxima of one orbit reached from two nearby states agree within
/// this fraction (both runs stop within their integration error of it,
/// about 1e-7 m; the windowed run starts some rows from other states).
const SETTLED_REL: f64 = 1e-4;

#[test]
fn windows_give_the_serial_sweeps_jumps_bands_and_periodic_rows() {
    // 3-4 Hz: the chaotic band of the downward sweep, the up sweep's jump
    // at 3.84 Hz and the hysteresis between them.
    let req = SweepRequest::new(
        Params::default(),
        frequency_steps(3.0, 4.0, 0.01).unwrap(),
        policy(Steps::default(), fullcar::analysis::sweep::MAX_PERIODS),
    );
    let mut cpu = CpuBackend::new(0).unwrap();
    let serial = req.run(&mut cpu, &NoProgress).unwrap();
    let (windowed, report) = req.run_windowed(&mut cpu, &NoProgress, None).unwrap();
    assert!(report.windows > 4, "{report:?}");
    assert!(report.held > 0 && report.statistical > 0, "{report:?}");
    assert_eq!(serial.len(), windowed.len());
    let key = |r: &SweepRow| (r.direction, r.frequency);
    let jumps = |rows: &[SweepRow]| {
        detect_jumps(rows)
            .iter()
            .map(|j| {
                (
                    j.direction,
                    j.f_before,
                    j.f_after,
                    j.class_before,
                    j.class_after,
                )
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(jumps(&serial), jumps(&windowed));
    assert!(!jumps(&serial).is_empty(), "the range holds a jump");
    let (bs, bw) = (detect_bands(&serial), detect_bands(&windowed));
    let ends = |b: &[fullcar::analysis::sweep::Band]| {
        b.iter()
            .map(|b| (b.direction, b.from, b.to, b.label()))
            .collect::<Vec<_>>()
    };
    assert_eq!(ends(&bs), ends(&bw));
    assert!(bs.iter().any(|b| b.label() == "chaotic"), "{bs:?}");
    let in_band = |r: &SweepRow| {
        bs.iter().any(|b| {
            b.direction == r.direction
                && r.frequency >= b.from.min(b.to)
                && r.frequency <= b.from.max(b.to)
        })
    };
    for (s, w) in serial.iter().zip(&windowed) {
        assert_eq!(key(s), key(w));
        if in_band(s) {
            continue;
        }
        assert_eq!(s.class, w.class, "{s:?} {w:?}");
        if s.class == Class::Periodic(1) {
            for (a, b) in s.max_abs.iter().zip(&w.max_abs) {
                assert!(
                    (a - b).abs() <= SETTLED_REL * a.abs().max(b.abs()),
                    "{s:?} {w:?}"
                );
            }
        }
    }
}
