//! Why a sweep jumps: each jump and each band edge of a sweep (one track per
//! direction, no `--vary`) named by the bifurcation of the continued
//! branches that causes it, by a stated test, or said to have none.
//!
//! A sweep leaves a periodic orbit between its rows at `last` and `first`
//! (a jump, or the start of a band). A landmark (a bifurcation with one
//! stable side, see `branches`) *causes* it when all of these hold:
//! 1. it lies in the bracket [last, first] (widened by its own location width);
//! 2. its stable side faces the way the sweep comes from (below it for an
//!    upward sweep, above it for a downward one);
//! 3. it lies on an orbit of the row's period, and that stable stretch's
//!    max |z_s| at `last` matches the row's within [`MATCH_REL`] — the
//!    sweep really was on this branch.
//!
//! At a band's edge the bracket runs from the periodic row outside it to
//! the band's first (or last) row whose verdict is decided: unsettled rows
//! next to a bifurcation (multipliers near the unit circle converge too
//! slowly to settle) do not show where the sweep left the orbit.
//!
//! A band's end (the sweep arriving on a periodic orbit at `first`) is
//! caused by a landmark in the bracket whose stable side faces the other
//! way and whose stretch matches the row at `first`. Where a sweep lands on
//! a periodic orbit, the stable stretch it lands on is named by the same
//! amplitude test. Where no landmark passes, the explanation says so and
//! gives the nearest one that faces the right way.

use super::branches::{interpolate, stable_stretches, Family, Landmark};
use super::continuation::Kind;
use super::sweep::{Band, Direction, Jump, SweepRow};
use super::verdict::Class;

/// A branch's max |z_s| matches a sweep row's when they differ by at most
/// this fraction of the row's. Settled sweep rows and branch points are the
/// same orbits on the same grid (to Newton's 1e-10); what separates them is
/// the linear interpolation between branch points, a few per mille at the
/// default arclength step, and a different coexisting orbit differs by far
/// more (tens of per cent on this car's folded branches).
pub const MATCH_REL: f64 = 0.05;

/// Where nothing passes, the nearest landmark facing the right way is named
/// if it lies within this fraction of the edge's frequency of its bracket
/// (farther ones belong to other parts of the response).
pub const NEAREST_REL: f64 = 0.05;

/// What a sweep does between two of its rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edge {
    /// A jump between two periodic rows.
    Jump,
    /// The sweep leaves a period-1 orbit into a band.
    BandStart,
    /// The sweep arrives on a period-1 orbit out of a band.
    BandEnd,
}

/// A landmark cited for an edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cited {
    /// What bifurcates.
    pub kind: Kind,
    /// Where (Hz).
    pub value: f64,
    /// The orbit's period.
    pub period: u32,
    /// The branch of the family it lies on.
    pub branch: usize,
    /// Whether the orbit is stable below it (else above).
    pub stable_below: bool,
    /// The stable stretch's max |z_s| at the row compared, where it reaches it.
    pub amplitude: Option<f64>,
    /// The step grid's error of `value` (Hz), where it was measured.
    pub error: Option<f64>,
}

/// The stable orbit a sweep lands on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landing {
    /// Its period.
    pub period: u32,
    /// The branch of the family.
    pub branch: usize,
    /// The branch's max |z_s| at the row.
    pub amplitude: f64,
}

/// One edge of a sweep and what explains it.
#[derive(Debug, Clone, PartialEq)]
pub struct Explanation {
    /// The sweep's direction.
    pub direction: Direction,
    /// What happens.
    pub edge: Edge,
    /// The band's label (for band edges).
    pub band: Option<String>,
    /// The last row before the edge, in sweep order (Hz).
    pub last: f64,
    /// The first row after it (Hz).
    pub first: f64,
    /// max |z_s| of those rows (m).
    pub before: f64,
    /// max |z_s| of the row after.
    pub after: f64,
    /// Landmarks that pass the module's test.
    pub causes: Vec<Cited>,
    /// Landmarks in the bracket that fail it, each with the reason.
    pub rejected: Vec<(Cited, &'static str)>,
    /// Where nothing passes: the nearest landmark facing the right way on
    /// an orbit of the row's period within [`NEAREST_REL`], and its
    /// distance from the bracket (Hz).
    pub nearest: Option<(Cited, f64)>,
    /// The stable orbit the sweep arrives on (jumps and band ends).
    pub lands_on: Option<Landing>,
}

fn matches(branch: Option<f64>, row: f64) -> bool {
    branch.is_some_and(|a| (a - row).abs() <= MATCH_REL * row.abs())
}

fn period_of(c: Class) -> Option<u32> {
    match c {
        Class::Periodic(k) => u32::try_from(k).ok(),
        _ => None,
    }
}

/// The edge between rows `a` (before, in sweep order) and `b`.
struct Between<'r> {
    direction: Direction,
    edge: Edge,
    a: &'r SweepRow,
    b: &'r SweepRow,
}

impl Between<'_> {
    /// Whether the edge is the sweep leaving the orbit at `a` (else
    /// arriving on the orbit at `b`).
    fn leaves(&self) -> bool {
        self.edge != Edge::BandEnd
    }

    /// The orbit's row: the one left or arrived on.
    fn orbit_row(&self) -> &SweepRow {
        if self.leaves() {
            self.a
        } else {
            self.b
        }
    }

    /// Whether a landmark's stable side faces as this edge needs.
    fn faces(&self, m: &Landmark) -> bool {
        let from_below = self.direction == Direction::Up;
        m.stable_below() == (from_below == self.leaves())
    }

    fn bracket(&self) -> (f64, f64) {
        let (x, y) = (self.a.frequency, self.b.frequency);
        (x.min(y), x.max(y))
    }

    fn cite(&self, m: &Landmark) -> Cited {
        Cited {
            kind: m.kind(),
            value: m.value(),
            period: m.period,
            branch: m.branch,
            stable_below: m.stable_below(),
            amplitude: m.amplitude_at(self.orbit_row().frequency),
            error: m.bifurcation.grid.map(|g| g.error),
        }
    }

    fn explain(&self, family: &Family, marks: &[Landmark], band: Option<&Band>) -> Explanation {
        let (lo, hi) = self.bracket();
        let row = self.orbit_row();
        let period = period_of(row.class);
        let (mut causes, mut rejected) = (Vec::new(), Vec::new());
        let mut nearest: Option<(Cited, f64)> = None;
        for m in marks {
            let w = m.bifurcation.width;
            let inside = (lo - w..=hi + w).contains(&m.value());
            let c = self.cite(m);
            let same_period = Some(m.period) == period;
            if inside {
                if !self.faces(m) {
                    rejected.push((c, "its stable side faces away from the sweep"));
                } else if !same_period {
                    rejected.push((c, "it lies on an orbit of another period"));
                } else if c.amplitude.is_none() {
                    rejected.push((c, "its stable stretch does not reach the sweep's row"));
                } else if !matches(c.amplitude, row.max_abs[0]) {
                    rejected.push((c, "its orbit is not the one the sweep was on"));
                } else {
                    causes.push(c);
                }
            } else if self.faces(m) && same_period {
                let d = (lo - m.value()).max(m.value() - hi);
                if d <= NEAREST_REL * hi && nearest.is_none_or(|(_, e)| d < e) {
                    nearest = Some((c, d));
                }
            }
        }
        Explanation {
            direction: self.direction,
            edge: self.edge,
            band: band.map(Band::label),
            last: self.a.frequency,
            first: self.b.frequency,
            before: self.a.max_abs[0],
            after: self.b.max_abs[0],
            nearest: if causes.is_empty() { nearest } else { None },
            causes,
            rejected,
            lands_on: (self.edge != Edge::BandStart)
                .then(|| landing(family, self.b))
                .flatten(),
        }
    }
}

/// The stable stretch of the family the periodic row `row` lies on.
fn landing(family: &Family, row: &SweepRow) -> Option<Landing> {
    let period = period_of(row.class)?;
    let z = row.max_abs[0];
    family
        .branches
        .iter()
        .enumerate()
        .filter(|(_, f)| f.period == period)
        .flat_map(|(i, f)| {
            stable_stretches(&f.branch)
                .into_iter()
                .filter_map(move |s| Some((i, interpolate(&s, row.frequency)?)))
        })
        .filter(|&(_, a)| matches(Some(a), z))
        .min_by(|x, y| (x.1 - z).abs().total_cmp(&(y.1 - z).abs()))
        .map(|(branch, amplitude)| Landing {
            period,
            branch,
            amplitude,
        })
}

/// The rows of one direction (no `--vary`), in sweep order.
fn track(rows: &[SweepRow], direction: Direction) -> Vec<&SweepRow> {
    let mut t: Vec<&SweepRow> = rows
        .iter()
        .filter(|r| r.direction == direction && r.vary.is_none())
        .collect();
    t.sort_by(|a, b| a.frequency.total_cmp(&b.frequency));
    if direction == Direction::Down {
        t.reverse();
    }
    t
}

/// Every jump and band edge of the sweep (`rows`, with its `jumps` and
/// `bands`; tracks with a `--vary` value are left out) explained by the
/// continued `family` at the sweep's parameters, in sweep order per direction.
pub fn explain(
    rows: &[SweepRow],
    jumps: &[Jump],
    bands: &[Band],
    family: &Family,
) -> Vec<Explanation> {
    let marks = family.landmarks();
    let mut out = Vec::new();
    for direction in [Direction::Up, Direction::Down] {
        let t = track(rows, direction);
        let at = |f: f64| t.iter().position(|r| r.frequency == f);
        let mut edges: Vec<(usize, Between, Option<&Band>)> = Vec::new();
        for j in jumps
            .iter()
            .filter(|j| j.direction == direction && j.vary.is_none())
        {
            if let (Some(a), Some(b)) = (at(j.f_before), at(j.f_after)) {
                let edge = Edge::Jump;
                edges.push((
                    a,
                    Between {
                        direction,
                        edge,
                        a: t[a],
                        b: t[b],
                    },
                    None,
                ));
            }
        }
        for band in bands
            .iter()
            .filter(|b| b.direction == direction && b.vary.is_none())
        {
            let (Some(s), Some(e)) = (at(band.from), at(band.to)) else {
                continue;
            };
            // Unsettled rows do not show where the sweep left (or reached)
            // the orbit: the bracket runs to the band's first (last) decided row.
            let decided = |i: &usize| t[*i].class != Class::Unsettled;
            let between = |edge, a: usize, b: usize| Between {
                direction,
                edge,
                a: t[a],
                b: t[b],
            };
            if s > 0 {
                let b = (s..=e).find(decided).unwrap_or(s);
                edges.push((s - 1, between(Edge::BandStart, s - 1, b), Some(band)));
            }
            if e + 1 < t.len() {
                let a = (s..=e).rev().find(decided).unwrap_or(e);
                edges.push((e, between(Edge::BandEnd, a, e + 1), Some(band)));
            }
        }
        edges.sort_by_key(|e| e.0);
        out.extend(
            edges
                .iter()
                .map(|(_, e, band)| e.explain(family, &marks, *band)),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::branches::tests::point;
    use crate::analysis::branches::Followed;
    use crate::analysis::continuation::{Bifurcation, Branch, End};
    use crate::analysis::orbit::Stability;
    use crate::analysis::settle::Start;

    /// Stable from 1.0 to a fold at 2.0 (max |z_s| 0.1 → 0.5), back unstable
    /// to a fold at 1.2, then stable again, small, up to 3.0.
    fn family() -> Family {
        use Stability::*;
        let points = vec![
            point(1.0, Stable, 0.1),
            point(1.8, Stable, 0.42),
            point(1.9, Unstable, 0.55),
            point(1.3, Unstable, 0.3),
            point(1.4, Stable, 0.05),
            point(3.0, Stable, 0.05),
        ];
        let fold = |value: f64, index: usize, z: f64| Bifurcation {
            kind: Kind::Fold,
            value,
            width: 1e-6,
            point: point(value, Undecided, z),
            index,
            grid: None,
        };
        let branch = Branch {
            points,
            bifurcations: vec![fold(2.0, 1, 0.5), fold(1.2, 3, 0.05)],
            end: End::RangeEnd,
        };
        Family {
            branches: vec![Followed {
                period: 1,
                born_at: None,
                born_error: None,
                range: (1.0, 3.0),
                branch,
            }],
            skipped: vec![],
        }
    }

    fn row(direction: Direction, frequency: f64, z: f64) -> SweepRow {
        SweepRow {
            direction,
            vary: None,
            frequency,
            class: Class::Periodic(1),
            periods: 10,
            max_abs: [z; crate::model::state::DOF],
            exponent: None,
            start: Start::Continued,
        }
    }

    fn jump(direction: Direction, a: &SweepRow, b: &SweepRow) -> Jump {
        Jump {
            direction,
            vary: None,
            f_before: a.frequency,
            f_after: b.frequency,
            before: a.max_abs[0],
            after: b.max_abs[0],
            class_before: a.class,
            class_after: b.class,
        }
    }

    #[test]
    fn the_fold_in_the_bracket_on_the_swept_orbit_causes_the_jump() {
        let (a, b) = (
            row(Direction::Up, 1.95, 0.48),
            row(Direction::Up, 2.05, 0.05),
        );
        let e = explain(&[a, b], &[jump(Direction::Up, &a, &b)], &[], &family());
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].causes.len(), 1, "{e:?}");
        assert_eq!(e[0].causes[0].value, 2.0);
        assert_eq!(e[0].lands_on.map(|l| l.amplitude), Some(0.05));
        // The other fold faces the other way: it explains the downward jump.
        let (c, d) = (
            row(Direction::Down, 1.25, 0.05),
            row(Direction::Down, 1.15, 0.16),
        );
        let e = explain(&[c, d], &[jump(Direction::Down, &c, &d)], &[], &family());
        assert_eq!(
            e[0].causes.iter().map(|c| c.value).collect::<Vec<_>>(),
            [1.2]
        );
    }

    #[test]
    fn a_fold_outside_the_bracket_or_on_another_orbit_causes_nothing() {
        // Bracket 2.1-2.2 holds no fold: the nearest facing the right way is named.
        let (a, b) = (row(Direction::Up, 2.1, 0.05), row(Direction::Up, 2.2, 0.4));
        let e = explain(&[a, b], &[jump(Direction::Up, &a, &b)], &[], &family());
        assert!(e[0].causes.is_empty());
        let (near, d) = e[0].nearest.unwrap();
        assert_eq!(near.value, 2.0);
        assert!((d - 0.1).abs() < 1e-12);
        // The fold at 2.0 in the bracket, but the sweep rides the small orbit.
        let (a, b) = (
            row(Direction::Up, 1.95, 0.05),
            row(Direction::Up, 2.05, 0.3),
        );
        let e = explain(&[a, b], &[jump(Direction::Up, &a, &b)], &[], &family());
        assert!(e[0].causes.is_empty());
        assert_eq!(e[0].rejected.len(), 1);
        assert_eq!(
            e[0].rejected[0].1,
            "its orbit is not the one the sweep was on"
        );
        // A downward sweep through 2.0 meets the fold's stable side from the wrong side.
        let (a, b) = (
            row(Direction::Down, 2.05, 0.05),
            row(Direction::Down, 1.95, 0.48),
        );
        let e = explain(&[a, b], &[jump(Direction::Down, &a, &b)], &[], &family());
        assert_eq!(
            e[0].rejected[0].1,
            "its stable side faces away from the sweep"
        );
    }

    #[test]
    fn a_band_end_is_caused_only_where_the_orbit_regains_stability_in_its_bracket() {
        // Up sweep: a band from 1.1 to 1.3, arriving at 1.45 on the small orbit:
        // the fold at 1.2 lies outside 1.3-1.45, so the band end has no cause
        // and the landing is named.
        let p1 = Class::Periodic(1);
        let rows = vec![
            row(Direction::Up, 1.05, 0.12),
            SweepRow {
                class: Class::Chaotic,
                ..row(Direction::Up, 1.1, 0.3)
            },
            SweepRow {
                class: Class::Chaotic,
                ..row(Direction::Up, 1.3, 0.3)
            },
            row(Direction::Up, 1.45, 0.05),
        ];
        let e = explain(&rows, &[], &[e_band()], &family());
        assert_eq!(e.len(), 2);
        assert_eq!(e[0].edge, Edge::BandStart);
        assert_eq!(e[1].edge, Edge::BandEnd);
        assert!(e[1].causes.is_empty());
        assert_eq!(e[1].lands_on.map(|l| l.amplitude), Some(0.05));
        assert_eq!(rows[3].class, p1);
        // Ending between 1.15 and 1.25 instead, the band ends at the fold at
        // 1.2, above which the small orbit is stable.
        let mut rows = rows;
        rows[2].frequency = 1.15;
        rows[3].frequency = 1.25;
        let band = Band {
            to: 1.15,
            ..e_band()
        };
        let e = explain(&rows, &[], &[band], &family());
        assert_eq!(
            e[1].causes.iter().map(|c| c.value).collect::<Vec<_>>(),
            [1.2]
        );
    }

    #[test]
    fn unsettled_rows_at_a_band_edge_widen_its_bracket() {
        // The fold at 2.0 lies past the band's first row (1.95, unsettled)
        // but before its first decided one (2.05): the band begins there.
        let rows = vec![
            row(Direction::Up, 1.9, 0.46),
            SweepRow {
                class: Class::Unsettled,
                ..row(Direction::Up, 1.95, 0.47)
            },
            SweepRow {
                class: Class::Chaotic,
                ..row(Direction::Up, 2.05, 0.3)
            },
            row(Direction::Up, 2.1, 0.05),
        ];
        let band = Band {
            from: 1.95,
            to: 2.05,
            ..e_band()
        };
        let e = explain(&rows, &[], &[band], &family());
        assert_eq!((e[0].edge, e[0].first), (Edge::BandStart, 2.05));
        assert_eq!(
            e[0].causes.iter().map(|c| c.value).collect::<Vec<_>>(),
            [2.0]
        );
    }

    fn e_band() -> Band {
        Band {
            direction: Direction::Up,
            vary: None,
            from: 1.1,
            to: 1.3,
            classes: vec![(Class::Chaotic, 2)],
        }
    }
}
