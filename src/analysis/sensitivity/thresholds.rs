//! Where scaling one parameter changes the class. Each key's row of
//! members (the scan's, the unscaled baseline at 1, and those added here)
//! is refined in rounds, every key's new members settled together:
//! - a chaotic and a settled (periodic or quasi-periodic) neighbour more
//!   than [`THRESHOLD_REL`] apart are bisected in ln(scale) ([`FAR_REL`]
//!   beyond the ranked change's stretch, where edges are reported, not
//!   ranked); a member that
//!   is neither (unsettled) ends that bisection, its edges known to the
//!   bracket only;
//! - the change nearest 1 past which the response is settled for a factor
//!   1 + [`STRETCH_REL`] has that stretch sampled until no two members in it
//!   are more than [`STRETCH_SPACING`] apart: chaos that returns within it
//!   (a narrow settled window) is found, ends the window, and the search
//!   goes on outward;
//! - between 1 and that change, on both sides, members are at most
//!   √(1 + [`STRETCH_REL`]) apart, so no settled stretch nearer 1 fits
//!   between two of them unseen; and out to the stretch's end two settled
//!   neighbours of different classes more than [`STRETCH_SPACING`] apart
//!   are bisected (chaos may lie between them).
//!
//! The windows of one class lie between neighbours of different classes.

/// Bisection stops where a threshold's bracket is this narrow (relative:
/// the upper scale over the lower, less 1).
pub const THRESHOLD_REL: f64 = 1e-3;
/// Edges of chaos beyond the ranked change's stretch are bisected to this
/// (relative): they are reported, not ranked.
pub const FAR_REL: f64 = 1e-2;
/// A change leaves chaos where the settled response lasts at least this
/// far beyond its threshold (relative, in the scale), within the range.
pub const STRETCH_REL: f64 = 0.05;
/// Neighbouring members in that stretch are at most this far apart
/// (relative): a chaotic window narrower than this inside it can be missed.
pub const STRETCH_SPACING: f64 = 0.005;

use crate::analysis::verdict::Class;

/// What a class says of the chaos.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Chaotic.
    Chaotic,
    /// Periodic or quasi-periodic.
    Settled,
    /// Unsettled or failed: neither.
    Neither,
}

/// The side of a class.
pub fn side(c: Class) -> Side {
    match c {
        Class::Chaotic => Side::Chaotic,
        Class::Periodic(_) | Class::QuasiPeriodic => Side::Settled,
        _ => Side::Neither,
    }
}

/// A key's members: (scale, class), increasing in scale.
pub type Row = Vec<(f64, Class)>;

/// Puts member (scale, class) into its place in `row`.
pub fn insert(row: &mut Row, scale: f64, class: Class) {
    let at = row.partition_point(|m| m.0 < scale);
    row.insert(at, (scale, class));
}

/// How a window's end is known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Edge {
    /// The end of the scanned range.
    Range(f64),
    /// Between two neighbouring members of different classes: their middle
    /// in ln(scale), within ± `error` (half their ratio less 1).
    Between {
        /// The middle.
        scale: f64,
        /// Half the ratio less 1.
        error: f64,
    },
}

impl Edge {
    /// Where the edge lies.
    pub fn scale(&self) -> f64 {
        match *self {
            Edge::Range(s) | Edge::Between { scale: s, .. } => s,
        }
    }

    /// Its relative error (None at the range's end).
    pub fn error(&self) -> Option<f64> {
        match *self {
            Edge::Range(_) => None,
            Edge::Between { error, .. } => Some(error),
        }
    }

    /// How it is known: `range`; `bisection` where its members are at most
    /// [`FAR_REL`] apart (bisection narrows an edge of chaos to
    /// [`THRESHOLD_REL`] near 1, to [`FAR_REL`] beyond); else `bracket`,
    /// an edge next to an unsettled member or the scan's.
    pub fn by(&self) -> &'static str {
        match self {
            Edge::Range(_) => "range",
            Edge::Between { error, .. } if 2.0 * error <= FAR_REL * (1.0 + 1e-9) => "bisection",
            Edge::Between { .. } => "bracket",
        }
    }
}

fn between(a: f64, b: f64) -> Edge {
    Edge::Between {
        scale: (a * b).sqrt(),
        error: (b / a).sqrt() - 1.0,
    }
}

/// A stretch of scales over which a key's members share one class.
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    /// The class.
    pub class: Class,
    /// Members in it.
    pub members: usize,
    /// Its lower end.
    pub from: Edge,
    /// Its upper end.
    pub to: Edge,
    /// Its lowest and highest member's scale.
    pub span: (f64, f64),
}

/// A row's windows, lowest scale first.
pub fn windows(row: &[(f64, Class)]) -> Vec<Window> {
    let mut out: Vec<Window> = Vec::new();
    for (i, &(s, c)) in row.iter().enumerate() {
        match out.last_mut() {
            Some(w) if w.class == c => {
                w.members += 1;
                w.span.1 = s;
            }
            _ => {
                let from = if i == 0 {
                    Edge::Range(s)
                } else {
                    between(row[i - 1].0, s)
                };
                if let Some(w) = out.last_mut() {
                    w.to = from;
                }
                out.push(Window {
                    class: c,
                    members: 1,
                    from,
                    to: Edge::Range(s),
                    span: (s, s),
                });
            }
        }
    }
    if let (Some(w), Some(last)) = (out.last_mut(), row.last()) {
        w.to = Edge::Range(last.0);
    }
    out
}

/// The smallest change of one key that leaves chaos.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leaving {
    /// Where the chaos ends: the edge before the first settled member.
    pub edge: Edge,
    /// The class of that member.
    pub class: Class,
    /// Where the settled stretch beyond it ends.
    pub until: Edge,
    /// Settled stretches nearer 1 on the same side, passed over because
    /// chaos (or an undecided member) came back within [`STRETCH_REL`].
    pub narrower: usize,
    /// The scales from the first settled member on that the stretch must
    /// hold to (1 + [`STRETCH_REL`] beyond the edge): (first, target).
    pub needs: (f64, f64),
}

/// The settled stretch nearest 1 on one side that lasts [`STRETCH_REL`].
fn leaving_towards(w: &[Window], start: usize, up: bool) -> Option<Leaving> {
    let order: Vec<usize> = if up {
        (start + 1..w.len()).collect()
    } else {
        (0..start).rev().collect()
    };
    let mut narrower = 0;
    let mut i = 0;
    while i < order.len() {
        if side(w[order[i]].class) != Side::Settled {
            i += 1;
            continue;
        }
        let mut j = i;
        while j + 1 < order.len() && side(w[order[j + 1]].class) == Side::Settled {
            j += 1;
        }
        let (first, last) = (&w[order[i]], &w[order[j]]);
        let (edge, until, near, far) = if up {
            (first.from, last.to, first.span.0, last.span.1)
        } else {
            (first.to, last.from, first.span.1, last.span.0)
        };
        let target = if up {
            edge.scale() * (1.0 + STRETCH_REL)
        } else {
            edge.scale() / (1.0 + STRETCH_REL)
        };
        // The stretch's settled members reach the target.
        let lasts = if up { far >= target } else { far <= target };
        if lasts {
            return Some(Leaving {
                edge,
                class: first.class,
                until,
                narrower,
                needs: (near, target),
            });
        }
        narrower += 1;
        i = j + 1;
    }
    None
}

/// The change nearest 1 (in ln) past which the response is settled for
/// [`STRETCH_REL`] on the members so far; None where the unscaled response
/// is not chaotic, or no such change lies in the range.
pub fn leaving(row: &[(f64, Class)]) -> Option<Leaving> {
    let at = row.iter().position(|(s, _)| (s - 1.0).abs() < 1e-12)?;
    if side(row[at].1) != Side::Chaotic {
        return None;
    }
    let w = windows(row);
    // The window holding scale 1: windows cover the row's members in order.
    let mut seen = 0;
    let start = w.iter().position(|x| {
        seen += x.members;
        seen > at
    })?;
    let (up, down) = (
        leaving_towards(&w, start, true),
        leaving_towards(&w, start, false),
    );
    match (up, down) {
        (Some(u), Some(d)) => Some(if d.edge.scale().ln().abs() < u.edge.scale().ln().abs() {
            d
        } else {
            u
        }),
        (u, d) => u.or(d),
    }
}

/// The scales to settle next in `row`: the middle of every chaotic and
/// settled pair of neighbours wider than [`THRESHOLD_REL`] (out to the end
/// of the stretch of the change nearest 1; [`FAR_REL`] beyond); once there are
/// none, for the change nearest 1, the middle of every gap wider than
/// [`STRETCH_SPACING`] in its stretch, of every gap wider than
/// √(1 + [`STRETCH_REL`]) between 1 and it, and of every pair of different
/// settled classes wider than [`STRETCH_SPACING`] out to the stretch's end
/// (chaos may lie between them). Empty: the row is done.
pub fn next_scales(row: &[(f64, Class)]) -> Vec<f64> {
    let middle = |p: &[(f64, Class)]| (p[0].0 * p[1].0).sqrt();
    let l = leaving(row);
    // Edges out to the ranked stretch's end to THRESHOLD_REL, the rest to FAR_REL.
    let reach = l.map_or(0.0, |l| l.needs.1.ln().abs());
    let open: Vec<f64> = row
        .windows(2)
        .filter(|p| {
            let (a, b) = (side(p[0].1), side(p[1].1));
            let near = p[1].0.ln() >= -reach && p[0].0.ln() <= reach;
            let tol = if near { THRESHOLD_REL } else { FAR_REL };
            a != b && a != Side::Neither && b != Side::Neither && p[1].0 / p[0].0 - 1.0 > tol
        })
        .map(middle)
        .collect();
    if !open.is_empty() {
        return open;
    }
    let Some(l) = l else {
        return Vec::new();
    };
    // Members from the last at or below lo to the first at or above hi,
    // in neighbouring pairs.
    let pairs = |lo: f64, hi: f64| {
        let first = row.partition_point(|m| m.0 <= lo).saturating_sub(1);
        let last = row.partition_point(|m| m.0 < hi).min(row.len() - 1);
        row[first..=last].windows(2)
    };
    let (near, target) = l.needs;
    let (lo, hi) = (near.min(target), near.max(target));
    // The stretch, at STRETCH_SPACING.
    let mut next: Vec<f64> = pairs(lo, hi)
        .filter(|p| p[1].0 / p[0].0 > 1.0 + STRETCH_SPACING)
        .map(middle)
        .collect();
    let mut add = |m: f64| {
        if !next.contains(&m) {
            next.push(m);
        }
    };
    // Both sides of 1 out to the change at less than the stretch, so no
    // settled stretch nearer 1 fits between two members: √(1 + STRETCH_REL).
    let reach = l.edge.scale().ln().abs();
    for p in pairs((-reach).exp(), reach.exp()) {
        if p[1].0 / p[0].0 > (1.0 + STRETCH_REL).sqrt() {
            add(middle(p));
        }
    }
    // Out to the stretch's end, two settled neighbours of different
    // classes at STRETCH_SPACING: chaos may lie between them.
    let reach = target.ln().abs();
    for p in pairs((-reach).exp(), reach.exp()) {
        let settled = side(p[0].1) == Side::Settled && side(p[1].1) == Side::Settled;
        if settled && p[0].1 != p[1].1 && p[1].0 / p[0].0 > 1.0 + STRETCH_SPACING {
            add(middle(p));
        }
    }
    next
}

#[cfg(test)]
mod tests {
    use super::*;

    const C: Class = Class::Chaotic;
    const P1: Class = Class::Periodic(1);
    const P18: Class = Class::Periodic(18);
    const U: Class = Class::Unsettled;

    /// Refines `row` against a known response until it is done.
    fn refine(mut row: Row, truth: impl Fn(f64) -> Class) -> Row {
        for _ in 0..200 {
            let next = next_scales(&row);
            if next.is_empty() {
                return row;
            }
            for s in next {
                insert(&mut row, s, truth(s));
            }
        }
        panic!("not done in 200 rounds");
    }

    /// Scan members at factors of 1.07 from 0.5 to 2, and 1.
    fn scan(truth: &impl Fn(f64) -> Class) -> Row {
        let mut row: Row = (0..=20)
            .map(|i| 0.5 * 4f64.powf(i as f64 / 20.0))
            .map(|s| (s, truth(s)))
            .collect();
        if !row.iter().any(|m| (m.0 - 1.0).abs() < 1e-12) {
            insert(&mut row, 1.0, truth(1.0));
        }
        row
    }

    #[test]
    fn a_threshold_is_bisected_to_its_tolerance() {
        // chaotic below 1.12, period 1 above
        let truth = |s: f64| if s < 1.12 { C } else { P1 };
        let row = refine(scan(&truth), truth);
        let l = leaving(&row).unwrap();
        let e = l.edge.error().unwrap();
        assert!((l.edge.scale() / 1.12 - 1.0).abs() <= e && 2.0 * e <= THRESHOLD_REL);
        assert_eq!(l.edge.by(), "bisection");
        assert_eq!((l.class, l.narrower), (P1, 0));
    }

    #[test]
    fn chaos_that_returns_within_the_stretch_ends_a_window_not_the_chaos() {
        // the scan steps 7 %: a settled window at 1.02-1.04 between chaos,
        // then period 1 from 1.06 on; the first bracket (1 to 1.07) holds
        // all three edges
        let truth = |s: f64| match s {
            s if s < 1.02 => C,
            s if s < 1.04 => P18,
            s if s < 1.06 => C,
            _ => P1,
        };
        let row = refine(scan(&truth), truth);
        let l = leaving(&row).unwrap();
        assert_eq!((l.class, l.narrower), (P1, 1), "{l:?}");
        assert!(
            (l.edge.scale() / 1.06 - 1.0).abs() <= 2.0 * THRESHOLD_REL,
            "{l:?}"
        );
        let w = windows(&row);
        let classes: Vec<Class> = w.iter().map(|w| w.class).collect();
        assert!(classes.windows(3).any(|w| w == [C, P18, C]), "{classes:?}");
        assert_eq!(w[0].from, Edge::Range(0.5));
        assert!(matches!(w[w.len() - 1].to, Edge::Range(s) if (s - 2.0).abs() < 1e-12));
    }

    #[test]
    fn chaos_between_two_settled_classes_is_found() {
        // period 9 at 1.02-1.04, chaotic to 1.06, period 1 beyond (n_sf at
        // 3.4 Hz is of this kind): the scan's neighbours 1.0 (chaotic) and
        // 1.07 (period 1) bracket it, bisection meets period 9 first, and
        // the chaos between period 9 and period 1 is found. (A settled
        // window inside a chaotic bracket that no midpoint meets is not:
        // windows narrower than the scan's step can be missed there.)
        let truth = |s: f64| match s {
            s if s < 1.02 => C,
            s if s < 1.04 => Class::Periodic(9),
            s if s < 1.06 => C,
            _ => P1,
        };
        let row = refine(scan(&truth), truth);
        let classes: Vec<Class> = windows(&row).iter().map(|w| w.class).collect();
        assert!(
            classes.windows(3).any(|w| w == [Class::Periodic(9), C, P1]),
            "{classes:?}"
        );
    }

    #[test]
    fn an_unsettled_member_ends_a_bisection_and_the_edge_is_a_bracket() {
        let truth = |s: f64| match s {
            s if s < 1.1 => C,
            s if s < 1.11 => U,
            _ => P1,
        };
        let row = refine(scan(&truth), truth);
        let l = leaving(&row).unwrap();
        assert_eq!(l.class, P1);
        assert!(l.edge.scale() > 1.09);
    }

    #[test]
    fn a_stretch_too_short_within_the_range_or_no_chaos_leaves_nothing() {
        // settled only over the last 2 % of the range
        let truth = |s: f64| if s < 1.96 { C } else { P1 };
        let row = refine(scan(&truth), truth);
        assert_eq!(leaving(&row), None);
        let calm = |_: f64| P1;
        assert_eq!(leaving(&refine(scan(&calm), calm)), None);
    }

    #[test]
    fn a_settled_window_between_two_chaotic_scan_members_nearer_1_is_found() {
        // scan members at 1 and 1.07 both chaotic; a settled stretch of
        // 10 % at 1.02 lies between them, nearer than the change at 0.9
        let truth = |s: f64| match s {
            s if s < 0.9 => P1,
            s if (1.02..1.04).contains(&s) => P18,
            s if s < 1.3 => C,
            _ => P1,
        };
        let row = refine(scan(&truth), truth);
        let classes: Vec<Class> = windows(&row).iter().map(|w| w.class).collect();
        assert!(classes.windows(3).any(|w| w == [C, P18, C]), "{classes:?}");
        assert_eq!(leaving(&row).unwrap().narrower, 0);
    }

    #[test]
    fn the_nearer_side_wins() {
        let truth = |s: f64| if (0.8..1.3).contains(&s) { C } else { P1 };
        let row = refine(scan(&truth), truth);
        let l = leaving(&row).unwrap();
        assert!((l.edge.scale() / 0.8 - 1.0).abs() <= THRESHOLD_REL, "{l:?}");
    }
}
