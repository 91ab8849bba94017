//! Deduplication of attractors across members: members whose verdicts have
//! the same class and whose settled points coincide (periodic) or whose
//! Poincaré clouds cover the same region (the others) reached one attractor.

use super::settle::Verdict;
use super::verdict::Class;
use crate::model::{State, DOF};

/// Periodic attractors match when their orbit points match within this
/// fraction of the orbit's size (far above the settling tolerance, far below
/// the distance between coexisting orbits, measured at 3.2 Hz).
pub const MATCH_REL: f64 = 1e-3;
/// Other attractors match when their bounding boxes agree within this
/// fraction of their span in every displacement (a few hundred points sample
/// a chaotic cloud's extremes only roughly).
pub const BOX_MATCH_REL: f64 = 0.25;

/// Per-displacement (min, max) over a set of points.
pub fn bounding_box<'a>(points: impl IntoIterator<Item = &'a State>) -> [(f64, f64); DOF] {
    let mut bx = [(f64::INFINITY, f64::NEG_INFINITY); DOF];
    for p in points {
        for (b, q) in bx.iter_mut().zip(p) {
            *b = (b.0.min(*q), b.1.max(*q));
        }
    }
    bx
}

/// The orbit of a period-k verdict: its last k points.
fn orbit(v: &Verdict) -> &[State] {
    let k = v
        .class
        .period()
        .unwrap_or(v.points.len())
        .min(v.points.len());
    &v.points[v.points.len() - k..]
}

/// Every point of `a` has a neighbour in `b` within `tol` in every displacement.
fn covered(a: &[State], b: &[State], tol: f64) -> bool {
    a.iter().all(|p| {
        b.iter()
            .any(|q| (0..DOF).all(|i| (p[i] - q[i]).abs() <= tol))
    })
}

fn size(points: &[State]) -> f64 {
    points
        .iter()
        .flat_map(|p| p[..DOF].iter())
        .fold(0.0, |a, q| a.max(q.abs()))
}

/// A distinct attractor and the members that reached it.
#[derive(Debug, Clone)]
pub struct Attractor {
    /// Its number in the basin's labels (0, 1, … in order of discovery).
    pub id: usize,
    /// Its class (period-k, torus, chaotic…).
    pub class: Class,
    /// Mean exponent (1/s, NaN where none was computed) and mean max |z_s| (m)
    /// over its members.
    pub exponent: f64,
    /// Mean max |z_s| over its members (m).
    pub max_z_s: f64,
    /// How many members reached it.
    pub members: usize,
    /// The first member's orbit (periodic) or points, and its final state.
    signature: Vec<State>,
    /// The first member's final state.
    pub representative: State,
    bbox: [(f64, f64); DOF],
}

impl Attractor {
    /// Fraction of `total` members in this attractor's basin.
    pub fn fraction(&self, total: usize) -> f64 {
        self.members as f64 / total.max(1) as f64
    }

    fn matches(&self, v: &Verdict) -> bool {
        if self.class != v.class {
            return false;
        }
        match v.class {
            Class::Failed(_) => true,
            Class::Periodic(_) => {
                let theirs = orbit(v);
                let tol = MATCH_REL * size(theirs).max(size(&self.signature));
                covered(theirs, &self.signature, tol) && covered(&self.signature, theirs, tol)
            }
            _ => {
                let other = bounding_box(&v.points);
                (0..DOF).all(|i| {
                    let span = (self.bbox[i].1 - self.bbox[i].0)
                        .max(other[i].1 - other[i].0)
                        .max(1e-9);
                    (self.bbox[i].0 - other[i].0).abs() <= BOX_MATCH_REL * span
                        && (self.bbox[i].1 - other[i].1).abs() <= BOX_MATCH_REL * span
                })
            }
        }
    }
}

/// Groups members into distinct attractors; returns them (ids from 0, in order
/// of first appearance) and each member's attractor id.
pub fn deduplicate(members: &[Verdict]) -> (Vec<Attractor>, Vec<usize>) {
    let mut attractors: Vec<Attractor> = Vec::new();
    let mut labels = Vec::with_capacity(members.len());
    let mut exponents: Vec<(f64, usize)> = Vec::new();
    for v in members {
        let id = match attractors.iter().position(|a| a.matches(v)) {
            Some(id) => id,
            None => {
                attractors.push(Attractor {
                    id: attractors.len(),
                    class: v.class,
                    exponent: 0.0,
                    max_z_s: 0.0,
                    members: 0,
                    bbox: bounding_box(&v.points),
                    signature: orbit(v).to_vec(),
                    representative: v.final_state,
                });
                exponents.push((0.0, 0));
                attractors.len() - 1
            }
        };
        let a = &mut attractors[id];
        a.members += 1;
        a.max_z_s += v.max_abs[0];
        if let Some(e) = &v.exponent {
            exponents[id].0 += e.value;
            exponents[id].1 += 1;
        }
        labels.push(id);
    }
    for (a, (sum, n)) in attractors.iter_mut().zip(exponents) {
        a.max_z_s /= a.members as f64;
        a.exponent = if n > 0 { sum / n as f64 } else { f64::NAN };
    }
    (attractors, labels)
}
