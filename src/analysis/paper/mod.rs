//! The paper's own figures ("Dynamic Response of a Nonlinear Vehicle Model",
//! Figs. 2–4) and their comparison with fullcar's verdicts: each paper
//! figure matched with the nearest transition fullcar found in the same
//! sweep direction.

use super::sweep::{Band, Direction, Jump};
use super::verdict::Class;

pub mod findings;
pub use findings::{Evidence, Findings};

/// Jump frequencies of the paper's sweeps (Hz).
pub const JUMPS_UP: [f64; 2] = [4.00, 4.45];
/// Jump frequencies of the paper's downward sweep (Hz).
pub const JUMPS_DOWN: [f64; 2] = [5.00, 3.30];
/// The unstable region of the paper's downward sweep (Hz).
pub const UNSTABLE_DOWN: (f64, f64) = (3.30, 3.85);
/// The paper's beats (Hz), up and down.
pub const BEATS_UP: (f64, f64) = (7.55, 8.20);
/// The paper's beats (Hz) on the downward sweep.
pub const BEATS_DOWN: (f64, f64) = (7.35, 8.00);
/// The paper's chaotic range of D_N at 3.4 Hz.
pub const CHAOS_D_N: (f64, f64) = (0.5, 1.6);
/// Fig. 4's D_N range.
pub const D_N_RANGE: (f64, f64) = (0.3, 2.0);
/// The stiffness check's frequency range (Hz): the paper's jumps and
/// unstable region.
pub const STIFFNESS_RANGE: (f64, f64) = (3.0, 5.2);

/// A place where fullcar's sweep changes branch or regime.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// Midway between the frequencies on either side (Hz).
    pub frequency: f64,
    /// "jump", or "band edge" (where an aperiodic band begins or ends).
    pub kind: &'static str,
}

/// Whether a band is aperiodic: most of its rows quasi-periodic, chaotic or
/// unsettled (a period-2 band is a periodic branch, not an unstable region).
pub fn is_aperiodic(b: &Band) -> bool {
    let total = b.rows();
    let aperiodic: usize = b
        .classes
        .iter()
        .filter(|(c, _)| !c.is_periodic())
        .map(|c| c.1)
        .sum();
    2 * aperiodic > total
}

/// The jumps and aperiodic band edges of one direction, in sweep order.
pub fn transitions(
    direction: Direction,
    jumps: &[Jump],
    bands: &[Band],
    step: f64,
) -> Vec<Transition> {
    let mut out: Vec<Transition> = jumps
        .iter()
        .filter(|j| j.direction == direction)
        .map(|j| Transition {
            frequency: 0.5 * (j.f_before + j.f_after),
            kind: "jump",
        })
        .collect();
    // A band edge lies half a step outside the band's first and last rows.
    let sign = if direction == Direction::Up {
        1.0
    } else {
        -1.0
    };
    for b in bands
        .iter()
        .filter(|b| b.direction == direction && is_aperiodic(b))
    {
        for f in [b.from - 0.5 * sign * step, b.to + 0.5 * sign * step] {
            out.push(Transition {
                frequency: f,
                kind: "band edge",
            });
        }
    }
    out
}

/// One of the paper's figures beside fullcar's nearest counterpart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match {
    /// What the paper reports (e.g. "jump up").
    pub what: &'static str,
    /// The paper's frequency (Hz).
    pub paper: f64,
    /// fullcar's nearest transition, if it found one.
    pub fullcar: Option<Transition>,
}

impl Match {
    /// fullcar's frequency less the paper's (Hz), where fullcar has a match.
    pub fn difference(&self) -> Option<f64> {
        self.fullcar.map(|t| t.frequency - self.paper)
    }
}

/// Each paper figure with the nearest transition of fullcar's (None if it found none).
pub fn match_nearest(what: &'static str, paper: &[f64], ours: &[Transition]) -> Vec<Match> {
    paper
        .iter()
        .map(|&p| Match {
            what,
            paper: p,
            fullcar: ours
                .iter()
                .min_by(|a, b| (a.frequency - p).abs().total_cmp(&(b.frequency - p).abs()))
                .copied(),
        })
        .collect()
}

/// The paper's jumps, up then down, each beside the nearest transition of
/// a sweep's `jumps` and `bands` at `step` in the same direction.
pub fn paper_matches(jumps: &[Jump], bands: &[Band], step: f64) -> Vec<Match> {
    let ts = |d| transitions(d, jumps, bands, step);
    let mut m = match_nearest("jump up", &JUMPS_UP, &ts(Direction::Up));
    m.extend(match_nearest(
        "jump down",
        &JUMPS_DOWN,
        &ts(Direction::Down),
    ));
    m
}

/// The largest |difference| of `matches` (Hz): infinite where a figure has
/// no counterpart, 0 for none.
pub fn largest_difference(matches: &[Match]) -> f64 {
    matches.iter().fold(0.0f64, |a, m| {
        a.max(m.difference().map_or(f64::INFINITY, f64::abs))
    })
}

/// The aperiodic band of `direction` that overlaps `range` most (or lies
/// nearest it): fullcar's counterpart of a region of the paper's.
pub fn counterpart(direction: Direction, bands: &[Band], range: (f64, f64)) -> Option<&Band> {
    let span = |b: &Band| (b.from.min(b.to), b.from.max(b.to));
    let overlap = |b: &Band| {
        let (lo, hi) = span(b);
        hi.min(range.1) - lo.max(range.0)
    };
    bands
        .iter()
        .filter(|b| b.direction == direction && is_aperiodic(b))
        .max_by(|a, b| overlap(a).total_cmp(&overlap(b)))
}

/// The extent of `class` among sorted stretches of one class
/// ([`Classes::stretches`](super::bifurcation::Classes::stretches)): (first, last).
pub fn extent(stretches: &[(f64, f64, usize, Class)], class: Class) -> Option<(f64, f64)> {
    let mine: Vec<_> = stretches.iter().filter(|r| r.3 == class).collect();
    Some((mine.first()?.0, mine.last()?.1))
}

/// One sweep of the stiffness check: the suspension springs scaled by
/// `scale`, swept at `step` over [`STIFFNESS_RANGE`], with its jumps and bands.
#[derive(Debug, Clone, PartialEq)]
pub struct StiffnessSweep {
    /// The springs' scale factor.
    pub scale: f64,
    /// The sweep's step (Hz).
    pub step: f64,
    /// Its jumps.
    pub jumps: Vec<Jump>,
    /// Its bands.
    pub bands: Vec<Band>,
}

/// Jumps of one direction and class change, per stiffness scale: the i-th
/// jump of a group at one scale is the i-th at another.
#[derive(Debug, Clone, PartialEq)]
pub struct StiffnessGroup {
    /// The direction and the classes before and after.
    pub key: (Direction, Class, Class),
    /// Each scale's jump frequencies (Hz), in sweep order.
    pub per_scale: Vec<Vec<f64>>,
}

/// The stiffness sweeps' jumps, grouped by direction and class change, each
/// group in sweep order.
pub fn stiffness_groups(runs: &[StiffnessSweep]) -> Vec<StiffnessGroup> {
    let mut groups: Vec<StiffnessGroup> = Vec::new();
    for (r, run) in runs.iter().enumerate() {
        for j in &run.jumps {
            let key = (j.direction, j.class_before, j.class_after);
            let g = match groups.iter_mut().position(|g| g.key == key) {
                Some(i) => &mut groups[i],
                None => {
                    groups.push(StiffnessGroup {
                        key,
                        per_scale: vec![Vec::new(); runs.len()],
                    });
                    groups.last_mut().expect("pushed")
                }
            };
            g.per_scale[r].push(0.5 * (j.f_before + j.f_after));
        }
    }
    groups
}

/// Each run's counterpart of the paper's unstable region on the down sweep
/// (its band's low and high frequency), by scale.
pub fn stiffness_bands(runs: &[StiffnessSweep]) -> Vec<(f64, Option<(f64, f64)>)> {
    runs.iter()
        .map(|r| {
            let b = counterpart(Direction::Down, &r.bands, UNSTABLE_DOWN);
            (r.scale, b.map(|b| (b.from.min(b.to), b.from.max(b.to))))
        })
        .collect()
}

/// The largest shift (Hz) of a jump or of the unstable band's edges from
/// the unscaled run's; NaN without an unscaled run.
pub fn stiffness_largest_shift(runs: &[StiffnessSweep]) -> f64 {
    let Some(unit) = runs.iter().position(|r| r.scale == 1.0) else {
        return f64::NAN;
    };
    let mut largest = 0.0f64;
    for g in stiffness_groups(runs) {
        for (r, fs) in g.per_scale.iter().enumerate() {
            if r != unit && fs.len() == g.per_scale[unit].len() {
                for (a, b) in fs.iter().zip(&g.per_scale[unit]) {
                    largest = largest.max((a - b).abs());
                }
            }
        }
    }
    let bands = stiffness_bands(runs);
    if let Some((lo, hi)) = bands[unit].1 {
        for (_, b) in &bands {
            if let Some((a, z)) = b {
                largest = largest.max((a - lo).abs()).max((z - hi).abs());
            }
        }
    }
    largest
}

/// Sweep results made by hand, for the tests here and in `output`.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::{Band, Class, Direction, Jump};

    /// A band of `direction` from `from` to `to` (sweep order) of `classes`.
    pub fn band(direction: Direction, from: f64, to: f64, classes: Vec<(Class, usize)>) -> Band {
        Band {
            direction,
            vary: None,
            from,
            to,
            classes,
        }
    }

    /// A jump midway at `at` between rows a millihertz apart, from a
    /// settled max |z_s| of 0.0412 m to 0.0663 m.
    pub fn jump(direction: Direction, at: f64, before: Class, after: Class) -> Jump {
        Jump {
            direction,
            vary: None,
            f_before: at - 0.0005,
            f_after: at + 0.0005,
            before: 0.0412,
            after: 0.0663,
            class_before: before,
            class_after: after,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{band, jump};
    use super::*;

    #[test]
    fn paper_figures_meet_the_nearest_jump_or_band_edge() {
        let jumps = [Jump {
            direction: Direction::Down,
            vary: None,
            f_before: 4.937,
            f_after: 4.934,
            before: 0.04,
            after: 0.066,
            class_before: Class::Periodic(1),
            class_after: Class::Periodic(2),
        }];
        let bands = [
            band(
                Direction::Down,
                3.579,
                3.143,
                vec![(Class::Chaotic, 300), (Class::Periodic(9), 40)],
            ),
            band(
                Direction::Down,
                4.936,
                4.382,
                vec![(Class::Periodic(2), 550)],
            ),
        ];
        let t = transitions(Direction::Down, &jumps, &bands, 0.001);
        assert_eq!(t.len(), 3, "the period-2 band has no edges here: {t:?}");
        let m = match_nearest("jump down", &JUMPS_DOWN, &t);
        assert_eq!(m[0].fullcar.unwrap().kind, "jump");
        assert!((m[0].difference().unwrap() + 0.0645).abs() < 1e-9);
        assert_eq!(m[1].fullcar.unwrap().kind, "band edge");
        assert!((m[1].fullcar.unwrap().frequency - 3.1425).abs() < 1e-9);
        let c = counterpart(Direction::Down, &bands, UNSTABLE_DOWN).unwrap();
        assert_eq!(c.from, 3.579);
    }

    /// Jumps are grouped by direction and class change across the scales,
    /// and the largest shift is read against the unscaled run, band edges
    /// included.
    #[test]
    fn the_stiffness_check_groups_jumps_and_finds_the_largest_shift() {
        let p1 = Class::Periodic(1);
        let p2 = Class::Periodic(2);
        let run = |scale: f64, up: f64, down: f64, band_lo: f64| StiffnessSweep {
            scale,
            step: 0.005,
            jumps: vec![
                jump(Direction::Up, up, p1, p2),
                jump(Direction::Down, down, p2, p1),
            ],
            bands: vec![band(
                Direction::Down,
                3.8,
                band_lo,
                vec![(Class::Chaotic, 40)],
            )],
        };
        let runs = [
            run(0.9, 3.90, 4.80, 3.40),
            run(1.0, 4.00, 5.00, 3.30),
            run(1.1, 4.12, 5.05, 3.28),
        ];
        let g = stiffness_groups(&runs);
        assert_eq!(g.len(), 2);
        assert_eq!(g[0].key, (Direction::Up, p1, p2));
        assert_eq!(g[0].per_scale, vec![vec![3.90], vec![4.00], vec![4.12]]);
        let b = stiffness_bands(&runs);
        assert_eq!(b[1], (1.0, Some((3.30, 3.8))));
        // the down jump at 0.9 moved by 0.20 Hz, more than any band edge
        assert!((stiffness_largest_shift(&runs) - 0.20).abs() < 1e-9);
        assert!(stiffness_largest_shift(&runs[..1]).is_nan());
    }
}
