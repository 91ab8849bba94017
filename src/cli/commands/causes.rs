//! The causes of a sweep's jumps and band edges (`analysis::explain`) as
//! the summary's sentences and JSON, and the continued branches'
//! bifurcations the summary lists.

use fullcar::analysis::branches::Family;
use fullcar::analysis::explain::{Cited, Edge, Explanation};
use fullcar::analysis::sweep::{Band, Direction};
use serde_json::{json, Value};

fn side(c: &Cited) -> &'static str {
    if c.stable_below {
        "stable below it"
    } else {
        "stable above it"
    }
}

fn cited(c: &Cited) -> String {
    format!(
        "the {} of the period-{} orbit at {:.6} Hz ({})",
        c.kind.name(),
        c.period,
        c.value,
        side(c)
    )
}

/// The explanation of the edge between `last` and `first` in `list`, if any.
pub fn find(
    list: &[Explanation],
    edge: Edge,
    direction: Direction,
    last: f64,
    first: f64,
) -> Option<&Explanation> {
    list.iter()
        .find(|e| e.edge == edge && e.direction == direction && e.last == last && e.first == first)
}

/// The explanation of `edge` of the band `band`.
pub fn of_band<'a>(list: &'a [Explanation], band: &Band, edge: Edge) -> Option<&'a Explanation> {
    let (lo, hi) = (band.from.min(band.to), band.from.max(band.to));
    list.iter().find(|e| {
        let row = match edge {
            Edge::BandStart => e.first,
            _ => e.last,
        };
        e.direction == band.direction && e.edge == edge && (lo..=hi).contains(&row)
    })
}

/// The sentences for one edge, each to be indented by the caller.
pub fn lines(e: &Explanation) -> Vec<String> {
    let mut out = Vec::new();
    let (lo, hi) = (e.last.min(e.first), e.last.max(e.first));
    let verb = match e.edge {
        Edge::Jump => "caused by",
        Edge::BandStart => "begins at",
        Edge::BandEnd => "ends at",
    };
    for c in &e.causes {
        out.push(format!("{verb} {}", cited(c)));
    }
    if e.causes.is_empty() {
        let what = match e.edge {
            Edge::BandEnd => "regains stability",
            _ => "loses stability",
        };
        let mut s = format!(
            "no bifurcation of the continued branches explains it: no orbit the sweep was on {what} between {lo:.4} and {hi:.4} Hz"
        );
        if e.edge == Edge::BandEnd {
            s.push_str(" (the aperiodic attractor ends without a bifurcation of these orbits, e.g. in a crisis, which continuation does not locate)");
        }
        if let Some((c, d)) = &e.nearest {
            s.push_str(&format!("; nearest: {}, {d:.4} Hz away", cited(c)));
        }
        out.push(s);
    }
    for (c, why) in &e.rejected {
        out.push(format!("not {}: {why}", cited(c)));
    }
    if e.edge != Edge::BandStart {
        out.push(match &e.lands_on {
            Some(l) => format!(
                "lands on the stable period-{} orbit of branch {} (branch max|z_s| {:.4} m, sweep {:.4} m)",
                l.period, l.branch, l.amplitude, e.after
            ),
            None => "lands on no stable orbit of the continued branches (another attractor)".into(),
        });
    }
    out
}

fn cited_json(c: &Cited) -> Value {
    json!({
        "type": c.kind.name(),
        "frequency_hz": c.value,
        "period": c.period,
        "branch": c.branch,
        "stable_side": if c.stable_below { "below" } else { "above" },
        "branch_max_z_s_m": c.amplitude,
    })
}

/// One explanation as JSON.
pub fn json(e: &Explanation) -> Value {
    json!({
        "direction": e.direction.name(),
        "edge": match e.edge { Edge::Jump => "jump", Edge::BandStart => "band start", Edge::BandEnd => "band end" },
        "band": e.band,
        "last_row_hz": e.last,
        "first_row_hz": e.first,
        "max_z_s_before_m": e.before,
        "max_z_s_after_m": e.after,
        "causes": e.causes.iter().map(cited_json).collect::<Vec<_>>(),
        "rejected": e.rejected.iter().map(|(c, why)| json!({"landmark": cited_json(c), "why": why})).collect::<Vec<_>>(),
        "nearest": e.nearest.as_ref().map(|(c, d)| json!({"landmark": cited_json(c), "distance_hz": d})),
        "lands_on": e.lands_on.map(|l| json!({"period": l.period, "branch": l.branch, "branch_max_z_s_m": l.amplitude})),
    })
}

/// The branches' bifurcations where stability changes, as summary lines.
pub fn branch_lines(family: &Family) -> Vec<String> {
    let mut out = Vec::new();
    for (i, f) in family.branches.iter().enumerate() {
        let b = &f.branch;
        let born = f.born_at.map_or(String::new(), |v| {
            format!(", born at the doubling at {v:.6} Hz")
        });
        out.push(format!(
            "branch {i}: period-{} over {:.4}-{:.4} Hz{born}, {} points",
            f.period,
            b.points
                .iter()
                .map(|p| p.value)
                .fold(f64::INFINITY, f64::min),
            b.points
                .iter()
                .map(|p| p.value)
                .fold(f64::NEG_INFINITY, f64::max),
            b.points.len()
        ));
        let mut hidden = 0;
        for x in &b.bifurcations {
            let side = match b.stable_below(x) {
                Some(true) => "stable below",
                Some(_) => "stable above",
                None => {
                    hidden += 1;
                    continue;
                }
            };
            out.push(format!(
                "  {:<15} {:.6} Hz  ({side})",
                x.kind.name(),
                x.value
            ));
        }
        if hidden > 0 {
            out.push(format!(
                "  and {hidden} between unstable stretches (fig2_branches.points.json)"
            ));
        }
    }
    for s in &family.skipped {
        out.push(s.describe());
    }
    out
}
