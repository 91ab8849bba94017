//! `reproduce`'s summary rendered from one [`Findings`] value: as
//! `summary.txt` for a person ([`text`]) and as `summary.json` for a
//! program ([`json`], the value's own serialisation). Nothing is computed
//! here that the findings do not hold; the text only words them.

use crate::analysis::paper::findings::{
    BandFact, BranchFact, CitedFact, ExplanationFact, JumpFact, MatchFact,
};
use crate::analysis::paper::{Findings, D_N_RANGE, STIFFNESS_RANGE};
use crate::analysis::sensitivity::describe_change;
use crate::analysis::sensitivity::thresholds::{STRETCH_REL, THRESHOLD_REL};
use std::fmt::Write as _;

/// Bands shorter than this many rows (flickers next to a bifurcation) are
/// counted, not listed, in the text.
pub const SHORT_BAND: usize = 3;

/// The machine-readable summary: the findings' serialisation (keys sorted).
pub fn json(f: &Findings) -> serde_json::Result<serde_json::Value> {
    serde_json::to_value(f)
}

fn band_line(b: &BandFact) -> String {
    format!(
        "{:.3} -> {:.3} Hz  {} ({})",
        b.from_hz, b.to_hz, b.class, b.composition_text
    )
}

fn jump_line(j: &JumpFact) -> String {
    format!(
        "{:.4} Hz  settled max|z_s| {:.4} m ({}) -> {:.4} m ({})",
        j.at(),
        j.max_z_s_before_m,
        j.class_before,
        j.max_z_s_after_m,
        j.class_after
    )
}

fn cited(c: &CitedFact) -> String {
    format!(
        "the {} of the period-{} orbit at {} (stable {} it)",
        c.kind,
        c.period,
        hz(c.frequency_hz, c.frequency_error_hz),
        c.stable_side
    )
}

/// A bifurcation's frequency to the digits its step grid's error allows,
/// with that error ("3.83861 Hz ± 5e-6"); six decimals where no error was
/// measured.
pub fn hz(value: f64, error: Option<f64>) -> String {
    crate::analysis::continuation::quote(value, error, " Hz")
}

/// The sentences for one edge, each to be indented by the caller.
pub fn explanation_lines(e: &ExplanationFact) -> Vec<String> {
    let mut out = Vec::new();
    let (lo, hi) = (
        e.last_row_hz.min(e.first_row_hz),
        e.last_row_hz.max(e.first_row_hz),
    );
    let verb = match e.edge {
        "jump" => "caused by",
        "band start" => "begins at",
        _ => "ends at",
    };
    for c in &e.causes {
        out.push(format!("{verb} {}", cited(c)));
    }
    if e.causes.is_empty() {
        let what = if e.edge == "band end" {
            "regains stability"
        } else {
            "loses stability"
        };
        let mut s = format!(
            "no bifurcation of the continued branches explains it: no orbit the sweep was on {what} between {lo:.4} and {hi:.4} Hz"
        );
        if e.edge == "band end" {
            s.push_str(" (the aperiodic attractor ends without a bifurcation of these orbits, e.g. in a crisis, which continuation does not locate)");
        }
        if let Some(n) = &e.nearest {
            let _ = write!(
                s,
                "; nearest: {}, {:.4} Hz away",
                cited(&n.landmark),
                n.distance_hz
            );
        }
        out.push(s);
    }
    for r in &e.rejected {
        out.push(format!("not {}: {}", cited(&r.landmark), r.why));
    }
    if e.edge != "band start" {
        out.push(match &e.lands_on {
            Some(l) => format!(
                "lands on the stable period-{} orbit of branch {} (branch max|z_s| {:.4} m, sweep {:.4} m)",
                l.period, l.branch, l.branch_max_z_s_m, e.max_z_s_after_m
            ),
            None => "lands on no stable orbit of the continued branches (another attractor)".into(),
        });
    }
    out
}

/// The continued branches' bifurcations where stability changes, as lines.
pub fn branch_lines(branches: &[BranchFact], skipped: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    for (i, b) in branches.iter().enumerate() {
        let born = b.born_at.map_or(String::new(), |v| {
            format!(", born at the doubling at {}", hz(v, b.born_error))
        });
        out.push(format!(
            "branch {i}: period-{} over {:.4}-{:.4} Hz{born}, {} points",
            b.period, b.span.0, b.span.1, b.points
        ));
        for x in &b.bifurcations {
            out.push(format!(
                "  {:<15} {}  ({})",
                x.kind,
                hz(x.value, x.error),
                x.side
            ));
        }
        if b.hidden > 0 {
            out.push(format!(
                "  and {} between unstable stretches (fig2_branches.points.json)",
                b.hidden
            ));
        }
    }
    out.extend(skipped.iter().cloned());
    out
}

/// Appends `lines`, each indented by `indent`.
fn lines(s: &mut String, indent: &str, lines: impl IntoIterator<Item = String>) {
    for line in lines {
        let _ = writeln!(s, "{indent}{line}");
    }
}

fn explained(s: &mut String, f: &Findings, at: Option<usize>) {
    if let Some(e) = at.and_then(|i| f.sweep.explanations.get(i)) {
        lines(s, "      ", explanation_lines(e));
    }
}

fn matches_line(m: &MatchFact) -> String {
    match (m.fullcar_hz, m.fullcar_kind) {
        (Some(hz), Some(kind)) => format!(
            "    paper {:.2} Hz  <->  fullcar {kind} at {hz:.4} Hz  ({:+.3} Hz)",
            m.paper_hz,
            hz - m.paper_hz
        ),
        _ => format!("    paper {:.2} Hz  <->  no counterpart", m.paper_hz),
    }
}

fn fig2(s: &mut String, f: &Findings) {
    let sw = &f.sweep;
    let _ = writeln!(
        s,
        "Fig. 2, frequency response 0.01-15 Hz, step {} Hz, up and down:",
        f.settings.sweep_step_hz
    );
    if let Some(w) = &sw.windows {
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
    lines(s, "    ", branch_lines(&sw.branches, &sw.skipped));
    for d in ["up", "down"] {
        let _ = writeln!(s, "  jumps {d}:");
        let mine: Vec<&JumpFact> = sw.jumps.iter().filter(|j| j.direction == d).collect();
        if mine.is_empty() {
            let _ = writeln!(s, "    none");
        }
        for j in mine {
            let _ = writeln!(s, "    {}", jump_line(j));
            explained(s, f, j.explanation);
        }
        let ms = sw.paper_comparison.iter().filter(|m| m.what.ends_with(d));
        lines(s, "", ms.map(matches_line));
    }
    down_bands(s, f);
    beats(s, f);
}

fn down_bands(s: &mut String, f: &Findings) {
    let sw = &f.sweep;
    let down: Vec<&BandFact> = sw.bands.iter().filter(|b| b.direction == "down").collect();
    let _ = writeln!(
        s,
        "  bands of the downward sweep (frequencies in sweep order):"
    );
    let short = down.iter().filter(|b| b.rows < SHORT_BAND).count();
    for b in down.iter().filter(|b| b.rows >= SHORT_BAND) {
        let _ = writeln!(s, "    {}", band_line(b));
        explained(s, f, b.start);
        explained(s, f, b.end);
    }
    if short > 0 {
        let _ = writeln!(
            s,
            "    and {short} bands of fewer than {SHORT_BAND} rows next to bifurcations (fig2_sweep.bands.csv)"
        );
    }
    let region = &sw.unstable_region_down;
    let [plo, phi] = region.paper_hz;
    match &region.fullcar {
        Some(b) => {
            let (lo, hi) = b.span();
            let _ = writeln!(
                s,
                "    paper: unstable region {plo}-{phi} Hz  <->  fullcar {} band {lo:.3}-{hi:.3} Hz ({:+.3} / {:+.3} Hz)",
                b.class,
                lo - plo,
                hi - phi
            );
        }
        None => {
            let _ = writeln!(
                s,
                "    paper: unstable region 3.30-3.85 Hz  <->  fullcar: no aperiodic band"
            );
        }
    }
}

fn beats(s: &mut String, f: &Findings) {
    let b = &f.sweep.beats;
    let _ = writeln!(
        s,
        "  beats (quasi-periodic bands) anywhere in 0.01-15 Hz: {}",
        if b.exist { "yes" } else { "none" }
    );
    for band in &b.bands {
        let _ = writeln!(s, "    {}: {}", band.direction, band_line(band));
    }
    let _ = writeln!(
        s,
        "    paper: beats {}-{} Hz up, {}-{} Hz down",
        b.paper_up_hz[0], b.paper_up_hz[1], b.paper_down_hz[1], b.paper_down_hz[0]
    );
    if let Some(r) = &b.rows_in_paper_range {
        let _ = writeln!(
            s,
            "    in the paper's beat ranges fullcar's {} rows are {} periodic, {} quasi-periodic, {} chaotic, {} unsettled",
            r.rows, r.periodic, r.quasi_periodic, r.chaotic, r.unsettled,
        );
    }
    for c in &b.exponents_in_paper_range {
        let freq = c.frequency.unwrap_or(f64::NAN);
        let _ = write!(s, "    {freq} Hz from rest: {}", c.class);
        if let (Some(value), Some(se)) = (c.lyapunov, c.lyapunov_se) {
            let _ = write!(
                s,
                ", exponent {value:.4} ± {se:.4} 1/s ({})",
                c.exponent_sign
            );
            if value < 0.0 && value > -0.1 {
                let _ = write!(
                    s,
                    ": a weakly damped response, its beats decaying with an e-folding time of {:.0} s ({:.0} periods)",
                    -1.0 / value,
                    -freq / value
                );
            }
        }
        s.push('\n');
    }
}

fn fig3_and_4(s: &mut String, f: &Findings) {
    let c = &f.at_3_4_hz;
    let _ = write!(s, "\nFig. 3, Poincare map at 3.4 Hz: {}", c.class);
    if let (Some(value), Some(se)) = (c.lyapunov, c.lyapunov_se) {
        let _ = write!(
            s,
            ", largest Lyapunov exponent {value:.3} ± {se:.3} 1/s ({}), after {} periods",
            c.exponent_sign, c.periods
        );
    }
    let _ = writeln!(s, "  (paper: chaotic)\n");
    let b = &f.bifurcation_d_n;
    let _ = writeln!(
        s,
        "Fig. 4, bifurcation over D_N {}-{} at 3.4 Hz, {} values:",
        D_N_RANGE.0, D_N_RANGE.1, b.values
    );
    for r in &b.runs {
        let _ = writeln!(
            s,
            "  D_N {:.4}..{:.4} ({} values): {}",
            r.from, r.to, r.values, r.class
        );
    }
    let [plo, phi] = b.paper_chaotic;
    match b.chaotic_extent {
        Some([lo, hi]) => {
            let _ = writeln!(
                s,
                "  chaotic values lie in D_N {lo:.4}..{hi:.4} (with windows of other classes); paper: chaos for {plo} <= D_N <= {phi} ({:+.3} / {:+.3})",
                lo - plo,
                hi - phi
            );
        }
        None => {
            let _ = writeln!(s, "  no chaotic value; paper: chaos for 0.5 <= D_N <= 1.6");
        }
    }
}

/// "jump up" → "up".
fn side(what: &str) -> &str {
    what.trim_start_matches("jump ")
}

fn why(s: &mut String, f: &Findings) {
    let st = &f.stiffness_check;
    let _ = writeln!(s, "\nWhy fullcar and the paper differ:");
    let _ = writeln!(
        s,
        "  the paper's Table I came damaged and its parameters are reconstructed (docs/MODEL.md). Measured here: sweeps of {}-{} Hz at a {} Hz step with both suspension springs (k_sf, k_sr) scaled:",
        STIFFNESS_RANGE.0,
        STIFFNESS_RANGE.1,
        st.runs.first().map_or(0.0, |r| r.step_hz)
    );
    let scales: Vec<String> = st.runs.iter().map(|r| format!("x{}", r.scale)).collect();
    for g in &st.jump_groups {
        let cells: Vec<String> = g
            .frequencies_hz_per_scale
            .iter()
            .zip(&scales)
            .map(|(fs, sc)| {
                let list: Vec<String> = fs.iter().map(|x| format!("{x:.3}")).collect();
                let list = if list.is_empty() {
                    "none".into()
                } else {
                    list.join(", ")
                };
                format!("{sc} {list}")
            })
            .collect();
        let _ = writeln!(
            s,
            "    jumps {} ({} -> {}): {} Hz",
            g.direction,
            g.class_before,
            g.class_after,
            cells.join("; ")
        );
    }
    let bands: Vec<String> = st
        .runs
        .iter()
        .zip(&st.unstable_band_down_hz_per_scale)
        .map(|(r, b)| match b {
            Some([lo, hi]) => format!("x{} {lo:.3}-{hi:.3}", r.scale),
            None => format!("x{} none", r.scale),
        })
        .collect();
    let _ = writeln!(
        s,
        "    aperiodic band of the downward sweep: {} Hz",
        bands.join("; ")
    );
    let differ = f.sweep.largest_difference_hz.map_or(
        "a paper jump has no counterpart in fullcar's sweep".to_string(),
        |d| format!("fullcar's differ from the paper's by up to {d:.3} Hz"),
    );
    let _ = writeln!(
        s,
        "  a 10 % change of the springs moves the jumps and band edges by up to {:.3} Hz; {differ}.",
        st.largest_shift_hz
    );
    if let Some(best) = &st.best_scaling {
        let each: Vec<String> = best
            .paper_comparison
            .iter()
            .map(|m| match m.difference_hz {
                Some(d) => format!("{} {:.2} Hz {d:+.3}", side(m.what), m.paper_hz),
                None => format!("{} {:.2} Hz none", side(m.what), m.paper_hz),
            })
            .collect();
        let largest = best
            .largest_difference_hz
            .map_or("a figure without counterpart".into(), |l| {
                format!("{l:.3} Hz")
            });
        let _ = writeln!(
            s,
            "  the nearest of the measured scalings is x{}, from whose transitions the paper's jumps remain: {} Hz (largest {largest}).",
            best.scale,
            each.join(", ")
        );
    }
}

fn fig5(s: &mut String, f: &Findings) {
    let se = &f.sensitivity_3_4_hz;
    let _ = writeln!(
        s,
        "\nBeyond the paper, Fig. 5: which single parameter change makes 3.4 Hz non-chaotic (all unscaled: {}):",
        se.unscaled
    );
    let _ = writeln!(
        s,
        "  (the change nearest x1 past which the response stays settled for at least x{:.2}, its threshold bisected to {:.1} %)",
        1.0 + STRETCH_REL,
        100.0 * THRESHOLD_REL
    );
    for (i, ch) in se.ranking.iter().take(10).enumerate() {
        match (ch.scale, ch.change_percent, &ch.class, ch.settled_to) {
            (Some(scale), Some(percent), Some(class), Some(to)) => {
                let d = describe_change(
                    scale,
                    percent,
                    ch.change_error_percent,
                    class,
                    to,
                    ch.narrower_windows,
                );
                let _ = writeln!(s, "  {:>2}. {:<10} {d}", i + 1, ch.key);
            }
            _ => {
                let _ = writeln!(s, "  {:>2}. {:<10} none within x0.5..x2", i + 1, ch.key);
            }
        }
    }
    let _ = writeln!(s, "  (the full ranking: fig5_sensitivity.ranking.csv)");
}

/// The human summary.
pub fn text(f: &Findings) -> String {
    let p = &f.settings;
    let mut s = format!(
        "fullcar reproduce: A = {} m, alpha = {} deg, beta = {} deg, dt_max = {} s, min_steps = {}\n\
         Every frequency and D_N value ran until its verdict was decided (docs/VERDICTS.md).\n\n",
        p.amplitude_m, p.alpha_deg, p.beta_deg, p.dt_max_s, p.min_steps
    );
    fig2(&mut s, f);
    fig3_and_4(&mut s, f);
    why(&mut s, f);
    fig5(&mut s, f);
    let _ = write!(s, "\nRun time:");
    for (what, secs) in &f.timing_s {
        let _ = write!(s, " {what} {secs:.1} s;");
    }
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::bifurcation::Classes;
    use crate::analysis::branches::Family;
    use crate::analysis::chaos::Cell;
    use crate::analysis::continuation::Kind;
    use crate::analysis::explain::{Cited, Edge, Explanation, Landing};
    use crate::analysis::paper::{Evidence, StiffnessSweep};
    use crate::analysis::sensitivity::thresholds::{Edge as ThresholdEdge, Leaving};
    use crate::analysis::sensitivity::Change;
    use crate::analysis::settle::member::Start;
    use crate::analysis::sweep::{Band, Direction, Jump, SweepRow};
    use crate::analysis::verdict::Class;
    use crate::integrate::lyapunov::Estimate;
    use crate::model::Params;

    const P1: Class = Class::Periodic(1);
    const P2: Class = Class::Periodic(2);

    use crate::analysis::paper::fixtures::{band, jump};

    fn estimate(value: f64, se: f64) -> Estimate {
        Estimate {
            value,
            se,
            intervals: 400,
            drift: 0.0,
            drift_se: se,
            recent: value,
            recent_se: se,
        }
    }

    fn row(direction: Direction, frequency: f64, class: Class) -> SweepRow {
        SweepRow {
            direction,
            vary: None,
            frequency,
            class,
            periods: 40,
            max_abs: [0.01; crate::model::DOF],
            exponent: None,
            start: Start::Continued,
        }
    }

    struct Made {
        rows: Vec<SweepRow>,
        jumps: Vec<Jump>,
        bands: Vec<Band>,
        family: Family,
        explained: Vec<Explanation>,
        classes: Classes,
        stiffness: Vec<StiffnessSweep>,
    }

    fn made() -> Made {
        let fold = Cited {
            kind: Kind::Fold,
            value: 4.9371234,
            period: 1,
            branch: 0,
            stable_below: false,
            amplitude: Some(0.0411),
            error: Some(3.2e-5),
        };
        let stiff = |scale: f64, up: f64, down: f64| StiffnessSweep {
            scale,
            step: 0.005,
            jumps: vec![
                jump(Direction::Up, up, P1, P2),
                jump(Direction::Down, down, P1, P2),
            ],
            bands: vec![band(Direction::Down, 3.6, 3.2, vec![(Class::Chaotic, 80)])],
        };
        let jumps = vec![
            jump(Direction::Up, 4.02, P1, P1),
            jump(Direction::Down, 4.937, P1, P2),
        ];
        let (last, first) = (jumps[1].f_before, jumps[1].f_after);
        Made {
            rows: vec![
                row(Direction::Up, 7.6, Class::QuasiPeriodic),
                row(Direction::Up, 7.7, P1),
                row(Direction::Down, 2.0, P1),
            ],
            jumps,
            bands: vec![
                band(
                    Direction::Down,
                    3.579,
                    3.143,
                    vec![(Class::Chaotic, 300), (Class::Periodic(9), 40)],
                ),
                band(Direction::Down, 3.1, 3.099, vec![(P2, 2)]),
                band(Direction::Up, 7.6, 7.9, vec![(Class::QuasiPeriodic, 30)]),
            ],
            family: Family::default(),
            explained: vec![
                Explanation {
                    direction: Direction::Down,
                    edge: Edge::Jump,
                    band: None,
                    last,
                    first,
                    before: 0.0412,
                    after: 0.0663,
                    causes: vec![fold],
                    rejected: vec![],
                    nearest: None,
                    lands_on: Some(Landing {
                        period: 2,
                        branch: 1,
                        amplitude: 0.0661,
                    }),
                },
                Explanation {
                    direction: Direction::Down,
                    edge: Edge::BandStart,
                    band: Some("chaotic".into()),
                    last: 3.58,
                    first: 3.579,
                    before: 0.05,
                    after: 0.07,
                    causes: vec![],
                    rejected: vec![],
                    nearest: Some((fold, 1.3571)),
                    lands_on: None,
                },
            ],
            classes: Classes {
                values: vec![0.5, 0.6, 0.7],
                classes: vec![Class::Chaotic, Class::Chaotic, P1],
            },
            stiffness: vec![
                stiff(0.9, 3.95, 4.8),
                stiff(1.0, 4.02, 4.937),
                stiff(1.1, 4.1, 5.05),
            ],
        }
    }

    fn findings(m: &Made) -> Findings {
        Findings::new(&Evidence {
            base: Params::default(),
            dt_max: 1e-3,
            min_steps: 64,
            step: 0.001,
            rows: &m.rows,
            jumps: &m.jumps,
            bands: &m.bands,
            windows: None,
            family: &m.family,
            explained: &m.explained,
            at_3_4: Cell {
                class: Class::Chaotic,
                exponent: Some(estimate(0.812, 0.004)),
                periods: 4096,
            },
            beats: vec![(
                7.7,
                Cell {
                    class: P1,
                    exponent: Some(estimate(-0.02, 0.001)),
                    periods: 800,
                },
            )],
            classes: &m.classes,
            stiffness: &m.stiffness,
            ranking: vec![
                Change {
                    key: "d_n",
                    nearest: Some(Leaving {
                        edge: ThresholdEdge::Between {
                            scale: 1.26,
                            error: 4e-4,
                        },
                        class: P1,
                        until: ThresholdEdge::Range(2.0),
                        narrower: 1,
                        needs: (1.2605, 1.323),
                    }),
                },
                Change {
                    key: "k_sf",
                    nearest: None,
                },
            ],
            baseline: Class::Chaotic,
            timing: vec![("fig2_sweep", 12.25), ("total", 20.0)],
        })
    }

    /// The text and the JSON state the same facts: each jump, the paper's
    /// figures and their differences, the explanations beside their
    /// jumps and bands, Fig. 4's extent, the stiffness check, the ranking.
    #[test]
    fn text_and_json_state_the_same_facts() {
        let m = made();
        let f = findings(&m);
        let text = text(&f);
        let json = json(&f).unwrap();
        let sw = &json["sweep"];
        assert_eq!(sw["jumps"].as_array().unwrap().len(), 2);
        for j in sw["jumps"].as_array().unwrap() {
            let at = 0.5
                * (j["frequency_before_hz"].as_f64().unwrap()
                    + j["frequency_after_hz"].as_f64().unwrap());
            assert!(
                text.contains(&format!("    {at:.4} Hz  settled max|z_s|")),
                "{at}\n{text}"
            );
        }
        // The down jump's cause, on the line after it.
        let cause =
            "      caused by the fold of the period-1 orbit at 4.93712 Hz ± 3e-5 (stable above it)";
        let after_jump = text.split("    4.9370 Hz  settled").nth(1).unwrap();
        assert_eq!(after_jump.lines().nth(1), Some(cause), "{text}");
        assert!(text.contains("      lands on the stable period-2 orbit of branch 1 (branch max|z_s| 0.0661 m, sweep 0.0663 m)"));
        assert_eq!(sw["explanations"][0]["causes"][0]["type"], "fold");
        assert_eq!(sw["explanations"][0]["causes"][0]["stable_side"], "above");
        // The value in full, its step grid's error beside it.
        assert_eq!(
            sw["explanations"][0]["causes"][0]["frequency_hz"],
            4.9371234
        );
        assert_eq!(
            sw["explanations"][0]["causes"][0]["frequency_error_hz"],
            3.2e-5
        );
        // The chaotic band's start, without a cause, names the nearest.
        assert!(text.contains("; nearest: the fold of the period-1 orbit at 4.93712 Hz ± 3e-5 (stable above it), 1.3571 Hz away"));
        assert_eq!(sw["explanations"][1]["nearest"]["distance_hz"], 1.3571);
        // The two-row band is counted, not listed.
        assert!(text.contains("and 1 bands of fewer than 3 rows"), "{text}");
        assert!(!text.contains("3.100 -> 3.099"));
        // Each paper figure with the difference the JSON gives.
        for mf in sw["paper_comparison"].as_array().unwrap() {
            let paper = mf["paper_hz"].as_f64().unwrap();
            match mf["fullcar_hz"].as_f64() {
                Some(hz) => {
                    let d = mf["difference_hz"].as_f64().unwrap();
                    assert!((hz - paper - d).abs() < 1e-12);
                    assert!(text.contains(&format!("paper {paper:.2} Hz  <->  fullcar")));
                    assert!(
                        text.contains(&format!("at {hz:.4} Hz  ({d:+.3} Hz)")),
                        "{text}"
                    );
                }
                None => {
                    assert!(text.contains(&format!("paper {paper:.2} Hz  <->  no counterpart")))
                }
            }
        }
        let unstable = &sw["unstable_region_down"]["fullcar"];
        assert_eq!(unstable["from_hz"], 3.579);
        assert!(
            text.contains("fullcar chaotic band 3.143-3.579 Hz (-0.157 / -0.271 Hz)"),
            "{text}"
        );
        // Beats: the band, the rows inside the paper's ranges, the exponent.
        assert_eq!(sw["beats"]["exist"], true);
        assert!(
            text.contains("    up: 7.600 -> 7.900 Hz  quasi-periodic (quasi-periodic 30)"),
            "{text}"
        );
        assert!(text
            .contains("fullcar's 2 rows are 1 periodic, 1 quasi-periodic, 0 chaotic, 0 unsettled"));
        assert!(text.contains("7.7 Hz from rest: period-1, exponent -0.0200 ± 0.0010 1/s"));
        assert!(
            text.contains("e-folding time of 50 s (385 periods)"),
            "{text}"
        );
        // Fig. 3 and Fig. 4.
        assert_eq!(json["at_3_4_hz"]["lyapunov"], 0.812);
        assert_eq!(json["at_3_4_hz"]["paper"], "chaotic");
        assert!(json["at_3_4_hz"].get("frequency_hz").is_none());
        assert!(
            text.contains(
                "largest Lyapunov exponent 0.812 ± 0.004 1/s (positive), after 4096 periods"
            ),
            "{text}"
        );
        assert_eq!(
            json["bifurcation_d_n"]["chaotic_extent"],
            serde_json::json!([0.5, 0.6])
        );
        assert!(text.contains("3 values:"));
        assert!(
            text.contains("chaotic values lie in D_N 0.5000..0.6000"),
            "{text}"
        );
        // The stiffness check: each scale's jump, the bands, the largest shift.
        let st = &json["stiffness_check"];
        assert_eq!(st["jump_groups"][1]["frequencies_hz_per_scale"][2][0], 5.05);
        assert_eq!(st["jump_groups"][0]["direction"], "up");
        assert!(
            text.contains("jumps down (period-1 -> period-2): x0.9 4.800; x1 4.937; x1.1 5.050 Hz"),
            "{text}"
        );
        assert!(
            text.contains("x0.9 3.200-3.600; x1 3.200-3.600; x1.1 3.200-3.600 Hz"),
            "{text}"
        );
        let shift = st["largest_shift_hz"].as_f64().unwrap();
        assert!((shift - 0.137).abs() < 1e-9, "{shift}");
        assert!(text.contains(&format!(
            "by up to {shift:.3} Hz; fullcar's differ from the paper's by up to"
        )));
        // The nearest scaling: the one whose largest difference is least.
        let best = &st["best_scaling"];
        let largest = best["largest_difference_hz"].as_f64().unwrap();
        for other in &m.stiffness {
            let d = crate::analysis::paper::largest_difference(
                &crate::analysis::paper::paper_matches(&other.jumps, &other.bands, other.step),
            );
            assert!(d >= largest, "x{} is nearer: {d} < {largest}", other.scale);
        }
        let line = format!(
            "the nearest of the measured scalings is x{}, from whose transitions the paper's jumps remain: up 4.00 Hz",
            best["scale"]
        );
        assert!(text.contains(&line), "{line}\n{text}");
        assert!(
            text.contains(&format!("(largest {largest:.3} Hz)")),
            "{text}"
        );
        // Fig. 5 and the clock.
        assert_eq!(
            json["sensitivity_3_4_hz"]["ranking"][1]["scale"],
            serde_json::Value::Null
        );
        assert!(
            text.contains("   1. d_n        x1.2600 (+26.00 % ± 5e-2): period-1, settled to x2.000; 1 narrower settled window nearer x1, where the chaos returned"),
            "{text}"
        );
        assert!(text.contains("   2. k_sf       none within x0.5..x2"));
        assert_eq!(json["timing_s"]["fig2_sweep"], 12.25);
        assert!(
            text.ends_with("Run time: fig2_sweep 12.2 s; total 20.0 s;\n"),
            "{text}"
        );
    }

    /// `summary.json`'s shape: the keys a reader finds at the top and in
    /// the sweep, and no key the text alone needs.
    #[test]
    fn the_json_keeps_its_keys() {
        let m = made();
        let json = json(&findings(&m)).unwrap();
        let keys = |v: &serde_json::Value| -> Vec<String> {
            v.as_object().unwrap().keys().cloned().collect()
        };
        assert_eq!(
            keys(&json),
            [
                "at_3_4_hz",
                "bifurcation_d_n",
                "sensitivity_3_4_hz",
                "settings",
                "stiffness_check",
                "sweep",
                "timing_s"
            ]
        );
        assert_eq!(
            keys(&json["sweep"]),
            [
                "bands",
                "beats",
                "branches_file",
                "explanations",
                "jumps",
                "paper_comparison",
                "unstable_region_down",
                "windows"
            ]
        );
        assert_eq!(
            keys(&json["sweep"]["bands"][0]),
            [
                "class",
                "composition",
                "direction",
                "from_hz",
                "rows",
                "to_hz"
            ]
        );
        assert_eq!(
            keys(&json["sweep"]["jumps"][0]),
            [
                "class_after",
                "class_before",
                "direction",
                "frequency_after_hz",
                "frequency_before_hz",
                "max_z_s_after_m",
                "max_z_s_before_m"
            ]
        );
    }
}
