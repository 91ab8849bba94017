//! Ride comfort against speed: for each curve (a value of the varied
//! parameter) the mean over realizations as a line with markers and the
//! realizations' range as a translucent band; ISO 2631-1 Annex C's comfort
//! bands shaded behind, named at the right edge.

use super::Style;
use super::{figure, legend_at, panel, plot_err, COLOURS, FONT_FAMILY};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// One curve: its legend label and, per speed, (speed, mean, low, high).
#[derive(Debug, Clone)]
pub struct RideCurve {
    /// Legend text, e.g. "D_N = 1".
    pub label: String,
    /// (speed, mean, lowest, highest) per speed.
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// Draws `curves` of a weighted acceleration against speed with the
/// comfort bands (`bands`: lower edge and name) behind.
pub fn plot_ride(
    path: &Path,
    style: &Style,
    title: &str,
    curves: &[RideCurve],
    y_desc: &str,
    bands: &[(f64, &str)],
) -> Result<()> {
    let (root, body) = figure(path, (1400, 900), title, style)?;
    let all = curves.iter().flat_map(|c| c.points.iter());
    let (mut x0, mut x1, mut top) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for &(v, _, _, hi) in all {
        (x0, x1, top) = (x0.min(v), x1.max(v), top.max(hi));
    }
    if !x0.is_finite() {
        (x0, x1) = (0.0, 1.0);
    }
    if x1 <= x0 {
        (x0, x1) = (x0 - 1.0, x1 + 1.0);
    }
    let pad = 0.03 * (x1 - x0);
    let (x0, x1) = (x0 - pad, x1 + pad);
    let top = if top > 0.0 { top * 1.1 } else { 1.0 };
    let mut chart = panel(&body, "", (x0, x1), (0.0, top), "speed [m/s]", y_desc)?;
    for (k, &(lo, name)) in bands.iter().enumerate() {
        if lo >= top {
            break;
        }
        let hi = bands.get(k + 1).map_or(top, |b| b.0.min(top));
        let shade = if k % 2 == 0 {
            RGBColor(245, 245, 245)
        } else {
            RGBColor(232, 232, 232)
        };
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(x0, lo), (x1, hi)],
                shade.filled(),
            )))
            .map_err(plot_err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                name.to_string(),
                (x1 - 0.01 * (x1 - x0), 0.5 * (lo + hi)),
                (FONT_FAMILY, 14)
                    .into_font()
                    .color(&RGBColor(110, 110, 110))
                    .pos(plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Right,
                        plotters::style::text_anchor::VPos::Center,
                    )),
            )))
            .map_err(plot_err)?;
    }
    for (i, c) in curves.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let mut band: Vec<(f64, f64)> = c.points.iter().map(|p| (p.0, p.3)).collect();
        band.extend(c.points.iter().rev().map(|p| (p.0, p.2)));
        chart
            .draw_series(std::iter::once(Polygon::new(
                band,
                colour.mix(0.18).filled(),
            )))
            .map_err(plot_err)?;
        let line: Vec<(f64, f64)> = c.points.iter().map(|p| (p.0, p.1)).collect();
        chart
            .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
            .map_err(plot_err)?
            .label(c.label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], colour.stroke_width(3)));
        chart
            .draw_series(line.into_iter().map(|p| Circle::new(p, 3, colour.filled())))
            .map_err(plot_err)?;
    }
    if curves.len() > 1 || !curves.iter().all(|c| c.label.is_empty()) {
        legend_at(&mut chart, SeriesLabelPosition::UpperLeft)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}
