//! A continued branch: max |q| of each degree of freedom over the orbit
//! against the parameter, stable stretches solid and unstable ones dashed,
//! fold, period-doubling and Neimark–Sacker points marked and named in a
//! legend.

use super::Style;
use super::{figure, padded_range, panel, plot_err, FONT_FAMILY};
use crate::analysis::continuation::{Branch, Kind};
use crate::analysis::orbit::Stability;
use crate::model::state::{symbol, unit, DOF};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// One colour per branch (the first is the branch asked for, the others
/// those followed from its doublings).
const LINES: [RGBColor; 4] = [
    RGBColor(20, 40, 120),
    RGBColor(230, 120, 20),
    RGBColor(20, 150, 170),
    RGBColor(120, 120, 120),
];

/// The colour of a bifurcation point of `kind`.
pub(super) fn marker(kind: Kind) -> RGBColor {
    match kind {
        Kind::Fold => RGBColor(200, 30, 30),
        Kind::PeriodDoubling => RGBColor(20, 140, 60),
        Kind::NeimarkSacker => RGBColor(140, 40, 160),
    }
}

/// Draws `branches` (each with its period) over parameter `key` to `path`.
pub fn plot_branch(
    path: &Path,
    style: &Style,
    key: &str,
    branches: &[(u32, &Branch)],
    title: &str,
) -> Result<()> {
    let (root, body) = figure(path, (1600, 1100), title, style)?;
    let all = || branches.iter().flat_map(|(_, b)| b.points.iter());
    let x = padded_range(all().map(|p| p.value));
    for (dof, area) in body.split_evenly((4, 2)).iter().enumerate().take(DOF) {
        let y = padded_range(all().map(|p| p.max_abs[dof]));
        let (name, unit) = (symbol(dof), unit(dof));
        let mut chart = panel(area, &name, x, y, key, &format!("max |{name}| [{unit}]"))?;
        for (i, (_, branch)) in branches.iter().enumerate() {
            draw_one(&mut chart, branch, dof, LINES[i % LINES.len()], 6)?;
        }
        if dof == 0 {
            legend(&mut chart, branches)?;
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// One branch's degree of freedom `dof`: stable stretches solid, the rest
/// dashed, in `line`; its bifurcation points as discs of radius `marker`.
pub(super) fn draw_one<'a, 'b: 'a>(
    chart: &mut super::Chart<'a, 'b>,
    branch: &Branch,
    dof: usize,
    line: RGBColor,
    marker_size: i32,
) -> Result<()> {
    {
        for pair in branch.points.windows(2) {
            let seg = [
                (pair[0].value, pair[0].max_abs[dof]),
                (pair[1].value, pair[1].max_abs[dof]),
            ];
            let stable = pair.iter().all(|p| p.stability == Stability::Stable);
            if stable {
                chart
                    .draw_series(LineSeries::new(seg, line.stroke_width(2)))
                    .map_err(plot_err)?;
            } else {
                chart
                    .draw_series(DashedLineSeries::new(seg, 6, 4, line.stroke_width(2)))
                    .map_err(plot_err)?;
            }
        }
        for b in &branch.bifurcations {
            let c = marker(b.kind);
            chart
                .draw_series(std::iter::once(Circle::new(
                    (b.value, b.point.max_abs[dof]),
                    marker_size,
                    c.filled(),
                )))
                .map_err(plot_err)?;
        }
    }
    Ok(())
}

fn legend<'a, 'b: 'a>(chart: &mut super::Chart<'a, 'b>, branches: &[(u32, &Branch)]) -> Result<()> {
    for (i, (period, _)) in branches.iter().enumerate() {
        let line = LINES[i % LINES.len()];
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(plot_err)?
            .label(format!(
                "period-{period}: stable solid, unstable or undecided dashed"
            ))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], line.stroke_width(2)));
    }
    for b in branches.iter().flat_map(|(_, b)| b.bifurcations.iter()) {
        let c = marker(b.kind);
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(plot_err)?
            .label(match b.grid {
                // To the digits its step grid's error allows.
                Some(g) => format!("{} at {:.*}", b.kind.name(), g.decimals(), b.value),
                None => format!("{} at {:.5}", b.kind.name(), b.value),
            })
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT_FAMILY, 14))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)?;
    Ok(())
}
