//! The summary of `fullcar reproduce`, as text and as JSON: the jumps with
//! settled amplitudes, the bands, whether beats exist, the class of 3.4 Hz
//! with its exponent, the D_N ranges per class — each beside the paper's
//! own figure and the difference — what the differences likely come from
//! (measured: how far ±10 % suspension stiffness moves the jumps), and which
//! parameter removes the chaos.

use super::causes;
use super::sweep::Swept;
use fullcar::analysis::bifurcation::Classes;
use fullcar::analysis::branches::Family;
use fullcar::analysis::chaos::Cell;
use fullcar::analysis::explain::{Edge, Explanation};
use fullcar::analysis::paper::{
    self, counterpart, extent, match_nearest, transitions, Match, StiffnessGroup, StiffnessRun,
    Transition,
};
use fullcar::analysis::sensitivity::Change;
use fullcar::analysis::sweep::{Band, Direction, Jump, SweepRow};
use fullcar::analysis::verdict::Class;
use fullcar::model::Params;
use serde_json::{json, Value};
use std::fmt::Write as _;

/// Everything the summary states.
pub struct Findings<'a> {
    pub base: Params,
    pub dt_max: f64,
    pub min_steps: u32,
    pub step: f64,
    pub swept: &'a Swept,
    /// The period-1 branch over the sweep's range and its doublings' branches.
    pub family: &'a Family,
    /// The sweep's jumps and band edges, explained by the branches.
    pub explained: &'a [Explanation],
    pub at_3_4: Cell,
    /// Exponent runs at frequencies inside the paper's beat ranges.
    pub beats: Vec<(f64, Cell)>,
    pub classes: &'a Classes,
    pub stiffness: &'a [StiffnessRun],
    pub ranking: Vec<Change>,
    pub baseline: Class,
    pub timing: Vec<(&'static str, f64)>,
}

/// Bands shorter than this many rows (flickers next to a bifurcation) are
/// counted, not listed, in the text.
const SHORT_BAND: usize = 3;

fn dir_name(d: Direction) -> &'static str {
    d.name()
}

impl Findings<'_> {
    fn transitions(&self, d: Direction) -> Vec<Transition> {
        transitions(d, &self.swept.jumps, &self.swept.bands, self.step)
    }

    fn matches(&self) -> Vec<Match> {
        let mut m = match_nearest(
            "jump up",
            &paper::JUMPS_UP,
            &self.transitions(Direction::Up),
        );
        m.extend(match_nearest(
            "jump down",
            &paper::JUMPS_DOWN,
            &self.transitions(Direction::Down),
        ));
        m
    }

    fn quasi_periodic_bands(&self) -> Vec<&Band> {
        self.swept
            .bands
            .iter()
            .filter(|b| b.label() == Class::QuasiPeriodic.to_string())
            .collect()
    }

    /// Rows of both sweeps inside the paper's beat ranges.
    fn beat_rows(&self) -> Vec<&SweepRow> {
        let inside = |r: &SweepRow| {
            let (lo, hi) = match r.direction {
                Direction::Up => paper::BEATS_UP,
                Direction::Down => paper::BEATS_DOWN,
            };
            (lo..=hi).contains(&r.frequency)
        };
        self.swept.rows.iter().filter(|r| inside(r)).collect()
    }

    fn stiffness_groups(&self) -> Vec<StiffnessGroup> {
        paper::stiffness_groups(self.stiffness)
    }

    fn stiffness_bands(&self) -> Vec<(f64, Option<(f64, f64)>)> {
        paper::stiffness_bands(self.stiffness)
    }

    fn stiffness_largest_shift(&self) -> f64 {
        paper::stiffness_largest_shift(self.stiffness)
    }
}

fn band_line(b: &Band) -> String {
    format!(
        "{:.3} -> {:.3} Hz  {} ({})",
        b.from,
        b.to,
        b.label(),
        b.composition()
    )
}

fn jump_line(j: &Jump) -> String {
    format!(
        "{:.4} Hz  settled max|z_s| {:.4} m ({}) -> {:.4} m ({})",
        0.5 * (j.f_before + j.f_after),
        j.before,
        j.class_before,
        j.after,
        j.class_after
    )
}

/// The human summary.
pub fn text(f: &Findings) -> String {
    let p = &f.base;
    let mut s = format!(
        "fullcar reproduce: A = {} m, alpha = {} deg, beta = {} deg, dt_max = {} s, min_steps = {}\n\
         Every frequency and D_N value ran until its verdict was decided (docs/VERDICTS.md).\n\n",
        p.amplitude, p.alpha, p.beta, f.dt_max, f.min_steps
    );
    let _ = writeln!(
        s,
        "Fig. 2, frequency response 0.01-15 Hz, step {} Hz, up and down:",
        f.step
    );
    if let Some(w) = &f.swept.windows {
        let _ = writeln!(
            s,
            "  settled as {} windows side by side (docs/VERDICTS.md, Sweeps as windows): {} junctions on one periodic orbit, {} statistical (inside aperiodic bands: their rows have the band's class and statistics, not the serial sweep's trajectory, so an escape from such a band can lie a few rows from the serial sweep's; --serial gives it), {} windows run again from the serial state",
            w.windows, w.held, w.statistical, w.rerun
        );
    }
    let _ = writeln!(
        s,
        "  the periodic orbits, continued through their folds (fig2_branches.csv; stability by the Floquet multipliers):"
    );
    for line in causes::branch_lines(f.family) {
        let _ = writeln!(s, "    {line}");
    }
    let matches = f.matches();
    for d in [Direction::Up, Direction::Down] {
        let _ = writeln!(s, "  jumps {}:", dir_name(d));
        let mine: Vec<&Jump> = f.swept.jumps.iter().filter(|j| j.direction == d).collect();
        if mine.is_empty() {
            let _ = writeln!(s, "    none");
        }
        for j in mine {
            let _ = writeln!(s, "    {}", jump_line(j));
            if let Some(e) = causes::find(f.explained, Edge::Jump, d, j.f_before, j.f_after) {
                for line in causes::lines(e) {
                    let _ = writeln!(s, "      {line}");
                }
            }
        }
        for m in matches.iter().filter(|m| m.what.ends_with(dir_name(d))) {
            match m.fullcar {
                Some(t) => {
                    let _ = writeln!(
                        s,
                        "    paper {:.2} Hz  <->  fullcar {} at {:.4} Hz  ({:+.3} Hz)",
                        m.paper,
                        t.kind,
                        t.frequency,
                        t.frequency - m.paper
                    );
                }
                None => {
                    let _ = writeln!(s, "    paper {:.2} Hz  <->  no counterpart", m.paper);
                }
            }
        }
    }
    let down: Vec<&Band> = f
        .swept
        .bands
        .iter()
        .filter(|b| b.direction == Direction::Down)
        .collect();
    let _ = writeln!(
        s,
        "  bands of the downward sweep (frequencies in sweep order):"
    );
    let short = down.iter().filter(|b| b.rows() < SHORT_BAND).count();
    for b in down.iter().filter(|b| b.rows() >= SHORT_BAND) {
        let _ = writeln!(s, "    {}", band_line(b));
        for edge in [Edge::BandStart, Edge::BandEnd] {
            if let Some(e) = causes::of_band(f.explained, b, edge) {
                for line in causes::lines(e) {
                    let _ = writeln!(s, "      {line}");
                }
            }
        }
    }
    if short > 0 {
        let _ = writeln!(
            s,
            "    and {short} bands of fewer than {SHORT_BAND} rows next to bifurcations (fig2_sweep.bands.csv)"
        );
    }
    match counterpart(Direction::Down, &f.swept.bands, paper::UNSTABLE_DOWN) {
        Some(b) => {
            let (lo, hi) = (b.from.min(b.to), b.from.max(b.to));
            let _ = writeln!(
                s,
                "    paper: unstable region {}-{} Hz  <->  fullcar {} band {lo:.3}-{hi:.3} Hz ({:+.3} / {:+.3} Hz)",
                paper::UNSTABLE_DOWN.0,
                paper::UNSTABLE_DOWN.1,
                b.label(),
                lo - paper::UNSTABLE_DOWN.0,
                hi - paper::UNSTABLE_DOWN.1
            );
        }
        None => {
            let _ = writeln!(
                s,
                "    paper: unstable region 3.30-3.85 Hz  <->  fullcar: no aperiodic band"
            );
        }
    }
    let qp = f.quasi_periodic_bands();
    let _ = writeln!(
        s,
        "  beats (quasi-periodic bands) anywhere in 0.01-15 Hz: {}",
        if qp.is_empty() { "none" } else { "yes" }
    );
    for b in &qp {
        let _ = writeln!(s, "    {}: {}", dir_name(b.direction), band_line(b));
    }
    let _ = writeln!(
        s,
        "    paper: beats {}-{} Hz up, {}-{} Hz down",
        paper::BEATS_UP.0,
        paper::BEATS_UP.1,
        paper::BEATS_DOWN.1,
        paper::BEATS_DOWN.0
    );
    let rows = f.beat_rows();
    if !rows.is_empty() {
        let count = |c: &dyn Fn(&SweepRow) -> bool| rows.iter().filter(|r| c(r)).count();
        let _ = writeln!(
            s,
            "    in the paper's beat ranges fullcar's {} rows are {} periodic, {} quasi-periodic, {} chaotic, {} unsettled",
            rows.len(),
            count(&|r| r.class.is_periodic()),
            count(&|r| r.class == Class::QuasiPeriodic),
            count(&|r| r.class == Class::Chaotic),
            count(&|r| r.class == Class::Unsettled),
        );
    }
    for (freq, c) in &f.beats {
        let _ = write!(s, "    {freq} Hz from rest: {}", c.class);
        if let Some(e) = c.exponent {
            let _ = write!(
                s,
                ", exponent {:.4} ± {:.4} 1/s ({})",
                e.value,
                e.se,
                c.sign().name()
            );
            if e.value < 0.0 && e.value > -0.1 {
                let _ = write!(
                    s,
                    ": a weakly damped response, e-folding in {:.0} s ({:.0} periods), beats in a short transient",
                    -1.0 / e.value,
                    -freq / e.value
                );
            }
        }
        s.push('\n');
    }
    let c = &f.at_3_4;
    let _ = write!(s, "\nFig. 3, Poincare map at 3.4 Hz: {}", c.class);
    if let Some(e) = c.exponent {
        let _ = write!(
            s,
            ", largest Lyapunov exponent {:.3} ± {:.3} 1/s ({}), after {} periods",
            e.value,
            e.se,
            c.sign().name(),
            c.periods
        );
    }
    let _ = writeln!(s, "  (paper: chaotic)\n");
    let runs = f.classes.runs();
    let _ = writeln!(
        s,
        "Fig. 4, bifurcation over D_N {}-{} at 3.4 Hz, {} values:",
        fullcar::analysis::paper::D_N_RANGE.0,
        fullcar::analysis::paper::D_N_RANGE.1,
        f.classes.values.len()
    );
    for (a, z, n, class) in &runs {
        let _ = writeln!(s, "  D_N {a:.4}..{z:.4} ({n} values): {class}");
    }
    match extent(&runs, Class::Chaotic) {
        Some((lo, hi)) => {
            let _ = writeln!(
                s,
                "  chaotic values lie in D_N {lo:.4}..{hi:.4} (with windows of other classes); paper: chaos for {} <= D_N <= {} ({:+.3} / {:+.3})",
                paper::CHAOS_D_N.0,
                paper::CHAOS_D_N.1,
                lo - paper::CHAOS_D_N.0,
                hi - paper::CHAOS_D_N.1
            );
        }
        None => {
            let _ = writeln!(s, "  no chaotic value; paper: chaos for 0.5 <= D_N <= 1.6");
        }
    }
    let _ = writeln!(s, "\nWhy fullcar and the paper differ:");
    let _ = writeln!(
        s,
        "  the paper's Table I came damaged and its parameters are reconstructed (docs/MODEL.md). Measured here: sweeps of {}-{} Hz at a {} Hz step with both suspension springs (k_sf, k_sr) scaled:",
        fullcar::analysis::paper::STIFFNESS_RANGE.0,
        fullcar::analysis::paper::STIFFNESS_RANGE.1,
        f.stiffness.first().map_or(0.0, |r| r.step)
    );
    let scales: Vec<String> = f
        .stiffness
        .iter()
        .map(|r| format!("x{}", r.scale))
        .collect();
    for g in f.stiffness_groups() {
        let cells: Vec<String> = g
            .per_scale
            .iter()
            .zip(&scales)
            .map(|(fs, sc)| {
                let list: Vec<String> = fs.iter().map(|x| format!("{x:.3}")).collect();
                format!(
                    "{sc} {}",
                    if list.is_empty() {
                        "none".into()
                    } else {
                        list.join(", ")
                    }
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "    jumps {} ({} -> {}): {} Hz",
            g.key.0.name(),
            g.key.1,
            g.key.2,
            cells.join("; ")
        );
    }
    let bands: Vec<String> = f
        .stiffness_bands()
        .iter()
        .map(|(sc, b)| match b {
            Some((lo, hi)) => format!("x{sc} {lo:.3}-{hi:.3}"),
            None => format!("x{sc} none"),
        })
        .collect();
    let _ = writeln!(
        s,
        "    aperiodic band of the downward sweep: {} Hz",
        bands.join("; ")
    );
    let gap = f
        .matches()
        .iter()
        .filter_map(|m| m.difference())
        .fold(0.0f64, |a, d| a.max(d.abs()));
    let _ = writeln!(
        s,
        "  a 10 % change of the springs moves the jumps and band edges by up to {:.3} Hz, against differences from the paper of up to {gap:.3} Hz: a parameter set within the reconstruction's uncertainty accounts for the differences.",
        f.stiffness_largest_shift()
    );
    let _ = writeln!(
        s,
        "\nBeyond the paper, Fig. 5: which single parameter change makes 3.4 Hz non-chaotic (all unscaled: {}):",
        f.baseline
    );
    for (i, ch) in f.ranking.iter().take(10).enumerate() {
        match ch.nearest {
            Some((scale, class)) => {
                let _ = writeln!(
                    s,
                    "  {:>2}. {:<10} x{scale:.3} ({:+.1} %): {class}",
                    i + 1,
                    ch.key,
                    ch.percent().unwrap_or(f64::NAN)
                );
            }
            None => {
                let _ = writeln!(s, "  {:>2}. {:<10} none within x0.5..x2", i + 1, ch.key);
            }
        }
    }
    let _ = writeln!(s, "  (the full ranking: fig5_sensitivity.ranking.csv)");
    let _ = write!(s, "\nRun time:");
    for (what, secs) in &f.timing {
        let _ = write!(s, " {what} {secs:.1} s;");
    }
    s.push('\n');
    s
}

fn band_json(b: &Band) -> Value {
    json!({
        "direction": b.direction.name(),
        "from_hz": b.from,
        "to_hz": b.to,
        "rows": b.rows(),
        "class": b.label(),
        "composition": b.classes.iter().map(|(c, n)| json!({"class": c.to_string(), "rows": n})).collect::<Vec<_>>(),
    })
}

fn jump_json(j: &Jump) -> Value {
    json!({
        "direction": j.direction.name(),
        "frequency_before_hz": j.f_before,
        "frequency_after_hz": j.f_after,
        "max_z_s_before_m": j.before,
        "max_z_s_after_m": j.after,
        "class_before": j.class_before.to_string(),
        "class_after": j.class_after.to_string(),
    })
}

/// The machine-readable summary.
pub fn json(f: &Findings) -> Value {
    let p = &f.base;
    let matches: Vec<Value> = f
        .matches()
        .iter()
        .map(|m| {
            json!({
                "what": m.what,
                "paper_hz": m.paper,
                "fullcar_hz": m.fullcar.map(|t| t.frequency),
                "fullcar_kind": m.fullcar.map(|t| t.kind),
                "difference_hz": m.difference(),
            })
        })
        .collect();
    let unstable = counterpart(Direction::Down, &f.swept.bands, paper::UNSTABLE_DOWN);
    let runs = f.classes.runs();
    let e = f.at_3_4.exponent;
    json!({
        "settings": {
            "amplitude_m": p.amplitude, "alpha_deg": p.alpha, "beta_deg": p.beta,
            "dt_max_s": f.dt_max, "min_steps": f.min_steps, "sweep_step_hz": f.step,
        },
        "sweep": {
            "windows": f.swept.windows,
            "jumps": f.swept.jumps.iter().map(jump_json).collect::<Vec<_>>(),
            "bands": f.swept.bands.iter().map(band_json).collect::<Vec<_>>(),
            "beats": {
                "exist": !f.quasi_periodic_bands().is_empty(),
                "bands": f.quasi_periodic_bands().iter().map(|b| band_json(b)).collect::<Vec<_>>(),
                "paper_up_hz": [paper::BEATS_UP.0, paper::BEATS_UP.1],
                "paper_down_hz": [paper::BEATS_DOWN.0, paper::BEATS_DOWN.1],
                "exponents_in_paper_range": f.beats.iter().map(|(freq, c)| json!({
                    "frequency_hz": freq,
                    "class": c.class.to_string(),
                    "lyapunov": c.exponent.map(|e| e.value),
                    "lyapunov_se": c.exponent.map(|e| e.se),
                    "exponent_sign": c.sign().name(),
                    "periods": c.periods,
                })).collect::<Vec<_>>(),
            },
            "paper_comparison": matches,
            "explanations": f.explained.iter().map(causes::json).collect::<Vec<_>>(),
            "branches_file": "fig2_branches.points.json",
            "unstable_region_down": {
                "paper_hz": [paper::UNSTABLE_DOWN.0, paper::UNSTABLE_DOWN.1],
                "fullcar": unstable.map(band_json),
            },
        },
        "at_3_4_hz": {
            "class": f.at_3_4.class.to_string(),
            "lyapunov": e.map(|e| e.value),
            "lyapunov_se": e.map(|e| e.se),
            "exponent_sign": f.at_3_4.sign().name(),
            "periods": f.at_3_4.periods,
            "paper": "chaotic",
        },
        "bifurcation_d_n": {
            "runs": runs.iter().map(|(a, z, n, c)| json!({"from": a, "to": z, "values": n, "class": c.to_string()})).collect::<Vec<_>>(),
            "chaotic_extent": extent(&runs, Class::Chaotic).map(|(a, z)| [a, z]),
            "paper_chaotic": [paper::CHAOS_D_N.0, paper::CHAOS_D_N.1],
        },
        "stiffness_check": {
            "range_hz": [fullcar::analysis::paper::STIFFNESS_RANGE.0, fullcar::analysis::paper::STIFFNESS_RANGE.1],
            "runs": f.stiffness.iter().map(|r| json!({
                "scale": r.scale,
                "step_hz": r.step,
                "jumps": r.jumps.iter().map(jump_json).collect::<Vec<_>>(),
                "bands": r.bands.iter().map(band_json).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "jump_groups": f.stiffness_groups().iter().map(|g| json!({
                "direction": g.key.0.name(),
                "class_before": g.key.1.to_string(),
                "class_after": g.key.2.to_string(),
                "frequencies_hz_per_scale": g.per_scale,
            })).collect::<Vec<_>>(),
            "unstable_band_down_hz_per_scale": f.stiffness_bands().iter().map(|(_, b)| b.map(|(a, z)| [a, z])).collect::<Vec<_>>(),
            "largest_shift_hz": f.stiffness_largest_shift(),
        },
        "sensitivity_3_4_hz": {
            "unscaled": f.baseline.to_string(),
            "ranking": f.ranking.iter().map(|c| json!({
                "key": c.key,
                "scale": c.nearest.map(|n| n.0),
                "change_percent": c.percent(),
                "class": c.nearest.map(|n| n.1.to_string()),
            })).collect::<Vec<_>>(),
        },
        "timing_s": f.timing.iter().map(|(k, v)| (k.to_string(), json!(v))).collect::<serde_json::Map<String, Value>>(),
    })
}
