//! Attractor classification of a member from its Poincaré sequence and
//! exponent, and deduplication of attractors across members.

use super::classify::{bounding_box, period_of};
use crate::ensemble::Status;
use crate::model::{State, DOF};
use std::fmt;

/// Points repeating within this (m or rad) make a member periodic …
pub const PERIOD_TOL: f64 = 1e-5;
/// … with a period of at most this many forcing periods.
pub const MAX_PERIOD: usize = 32;
/// A clearly positive exponent: above this many standard errors …
pub const CHAOS_SIGMAS: f64 = 3.0;
/// … and above this rate (1/s).
pub const CHAOS_MIN_RATE: f64 = 0.01;
/// Periodic attractors match when their points match within this (m or rad).
pub const MATCH_TOL: f64 = 1e-3;
/// Aperiodic attractors match when their bounding boxes agree within this
/// fraction of their span in every displacement (a few hundred points sample a
/// chaotic cloud's extremes only roughly).
pub const BOX_MATCH_REL: f64 = 0.25;

/// What a member settled onto.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    Periodic(usize),
    QuasiPeriodic,
    Chaotic,
    Divergent,
}

impl fmt::Display for Class {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Class::Periodic(k) => write!(f, "period-{k}"),
            Class::QuasiPeriodic => f.write_str("quasi-periodic"),
            Class::Chaotic => f.write_str("chaotic"),
            Class::Divergent => f.write_str("divergent"),
        }
    }
}

impl Class {
    pub fn period(self) -> Option<usize> {
        match self {
            Class::Periodic(k) => Some(k),
            _ => None,
        }
    }
}

/// Classifies one member from its status, Poincaré points and exponent ± se.
pub fn classify(status: Status, points: &[State], exponent: f64, se: f64) -> Class {
    if status != Status::Ok {
        return Class::Divergent;
    }
    if let Some(k) = period_of(points, MAX_PERIOD, PERIOD_TOL) {
        return Class::Periodic(k);
    }
    if exponent > CHAOS_SIGMAS * se && exponent > CHAOS_MIN_RATE {
        Class::Chaotic
    } else {
        Class::QuasiPeriodic
    }
}

/// One member's view for deduplication.
#[derive(Debug, Clone, Copy)]
pub struct MemberView<'a> {
    pub class: Class,
    pub points: &'a [State],
    pub exponent: f64,
    pub se: f64,
    pub max_z_s: f64,
}

/// Members are compared within families: a slowly converging orbit may read
/// as period 18 in one member and 9 in another, and a short chaotic record may
/// not show its exponent clearly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Family {
    Periodic,
    Aperiodic,
    Divergent,
}

fn family(c: Class) -> Family {
    match c {
        Class::Periodic(_) => Family::Periodic,
        Class::QuasiPeriodic | Class::Chaotic => Family::Aperiodic,
        Class::Divergent => Family::Divergent,
    }
}

/// The last `period` points of a periodic member, or all points.
fn signature_of(m: &MemberView) -> Vec<State> {
    match m.class {
        Class::Periodic(k) => m.points[m.points.len() - k..].to_vec(),
        _ => m.points.to_vec(),
    }
}

/// Every point of `a` has a neighbour in `b` within MATCH_TOL.
fn covered(a: &[State], b: &[State]) -> bool {
    a.iter().all(|p| {
        b.iter()
            .any(|q| (0..DOF).all(|i| (p[i] - q[i]).abs() <= MATCH_TOL))
    })
}

/// A distinct attractor and the members that reached it.
#[derive(Debug, Clone)]
pub struct Attractor {
    pub id: usize,
    pub class: Class,
    /// Mean exponent (1/s) and mean max |z_s| (m) over its members.
    pub exponent: f64,
    pub max_z_s: f64,
    pub members: usize,
    /// The first member's points (its last `period` points if periodic).
    signature: Vec<State>,
    bbox: [(f64, f64); DOF],
    se_sq: f64,
}

impl Attractor {
    /// Fraction of `total` members in this attractor's basin.
    pub fn fraction(&self, total: usize) -> f64 {
        self.members as f64 / total.max(1) as f64
    }

    fn matches(&self, m: &MemberView) -> bool {
        if family(self.class) != family(m.class) {
            return false;
        }
        match family(m.class) {
            Family::Divergent => true,
            Family::Periodic => {
                let theirs = signature_of(m);
                covered(&theirs, &self.signature) && covered(&self.signature, &theirs)
            }
            Family::Aperiodic => {
                let other = bounding_box(m.points);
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

    /// The class of the group: the shortest period seen, or chaotic when the
    /// pooled exponent is clearly positive.
    fn settle_class(&mut self) {
        if family(self.class) == Family::Aperiodic {
            let pooled_se = self.se_sq.sqrt() / self.members as f64;
            self.class =
                if self.exponent > CHAOS_SIGMAS * pooled_se && self.exponent > CHAOS_MIN_RATE {
                    Class::Chaotic
                } else {
                    Class::QuasiPeriodic
                };
        }
    }
}

/// Groups members into distinct attractors; returns them (ids from 0, in order
/// of first appearance) and each member's attractor id.
pub fn deduplicate(members: &[MemberView]) -> (Vec<Attractor>, Vec<usize>) {
    let mut attractors: Vec<Attractor> = Vec::new();
    let mut labels = Vec::with_capacity(members.len());
    for m in members {
        let id = match attractors.iter().position(|a| a.matches(m)) {
            Some(id) => id,
            None => {
                attractors.push(Attractor {
                    id: attractors.len(),
                    class: m.class,
                    exponent: 0.0,
                    max_z_s: 0.0,
                    members: 0,
                    bbox: bounding_box(m.points),
                    signature: signature_of(m),
                    se_sq: 0.0,
                });
                attractors.len() - 1
            }
        };
        let a = &mut attractors[id];
        if let (Class::Periodic(k), Class::Periodic(mine)) = (m.class, a.class) {
            if k < mine {
                a.class = m.class;
                a.signature = signature_of(m);
            }
        }
        a.se_sq += m.se * m.se;
        a.members += 1;
        a.exponent += m.exponent;
        a.max_z_s += m.max_z_s;
        labels.push(id);
    }
    for a in &mut attractors {
        a.exponent /= a.members as f64;
        a.max_z_s /= a.members as f64;
        a.settle_class();
    }
    (attractors, labels)
}
