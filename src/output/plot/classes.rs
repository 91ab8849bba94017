//! Class maps: one row per label (e.g. a parameter), one cell per value on a
//! logarithmic horizontal axis (e.g. a scale factor), each cell coloured by
//! the verdict's class, with a legend of the classes present.

use super::Style;
use super::{figure, plot_err, COLOURS, FONT_FAMILY};
use crate::analysis::verdict::Class;
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// The colour of a class: a hue per kind, periods beyond 2 sharing one.
pub fn class_colour(c: Class) -> RGBColor {
    match c {
        Class::Periodic(1) => COLOURS[0],
        Class::Periodic(2) => COLOURS[9],
        Class::Periodic(_) => COLOURS[2],
        Class::QuasiPeriodic => COLOURS[1],
        Class::Chaotic => COLOURS[3],
        Class::Unsettled => RGBColor(190, 190, 190),
        Class::Failed(_) => RGBColor(40, 40, 40),
    }
}

/// The legend name of a class's colour.
fn legend_name(c: Class) -> String {
    match c {
        Class::Periodic(k) if k > 2 => "period-k (k > 2)".into(),
        Class::Failed(_) => "failed".into(),
        _ => c.to_string(),
    }
}

/// A class map: `classes[r * values.len() + i]` is row `r` at `values[i]`
/// (positive, increasing); `marker` draws a vertical line (e.g. the scale 1).
pub struct ClassMap<'a> {
    /// The row labels (e.g. parameter keys).
    pub rows: &'a [String],
    /// The values along x, each row the same.
    pub values: &'a [f64],
    /// The class of each row and value, row-major.
    pub classes: &'a [Class],
    /// The x axis's caption.
    pub x_desc: &'a str,
    /// Where to draw a vertical line, if anywhere (e.g. the scale 1).
    pub marker: Option<f64>,
    /// Located edges within rows (row, value): a short black bar across the
    /// row at each (e.g. the bisected thresholds between chaos and a settled
    /// response).
    pub ticks: &'a [(usize, f64)],
}

/// Draws `map` to `path`.
pub fn plot_class_map(path: &Path, style: &Style, title: &str, map: &ClassMap) -> Result<()> {
    let height = (140 + 26 * map.rows.len() as u32).clamp(400, 2400);
    let (root, body) = figure(path, (1400, height), title, style)?;
    let lx: Vec<f64> = map.values.iter().map(|v| v.log2()).collect();
    let edges = super::edges(&lx);
    let (x0, x1) = (edges[0], edges[edges.len() - 1]);
    let n = map.rows.len();
    let mut chart = ChartBuilder::on(&body)
        .margin(10)
        .x_label_area_size(50)
        .y_label_area_size(110)
        .right_y_label_area_size(200)
        .build_cartesian_2d(x0..x1, 0.0..n as f64)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(map.x_desc)
        .x_labels(9)
        .y_labels(0)
        .label_style((FONT_FAMILY, 14))
        .x_label_formatter(&|v| format!("×{:.3}", 2f64.powf(*v)))
        .draw()
        .map_err(plot_err)?;
    // Rows top to bottom in the given order, each labelled at its middle.
    let y_of = |r: usize| (n - 1 - r) as f64;
    let nv = map.values.len();
    let cells = map.classes.iter().enumerate().map(|(k, c)| {
        let (r, i) = (k / nv, k % nv);
        Rectangle::new(
            [(edges[i], y_of(r)), (edges[i + 1], y_of(r) + 1.0)],
            class_colour(*c).filled(),
        )
    });
    chart.draw_series(cells).map_err(plot_err)?;
    let style = TextStyle::from((FONT_FAMILY, 15).into_font()).color(&BLACK);
    for (r, label) in map.rows.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(x0, y_of(r) + 0.5));
        root.draw(&Text::new(label.clone(), (px - 100, py - 8), style.clone()))
            .map_err(plot_err)?;
    }
    let bars = map.ticks.iter().map(|&(r, v)| {
        let x = v.log2();
        PathElement::new(
            [(x, y_of(r) + 0.1), (x, y_of(r) + 0.9)],
            BLACK.stroke_width(3),
        )
    });
    chart.draw_series(bars).map_err(plot_err)?;
    if let Some(m) = map.marker {
        let x = m.log2();
        chart
            .draw_series(std::iter::once(PathElement::new(
                [(x, 0.0), (x, n as f64)],
                BLACK.stroke_width(2),
            )))
            .map_err(plot_err)?;
    }
    // The legend in the right margin, clear of the cells.
    let mut seen: Vec<(String, RGBColor)> = Vec::new();
    for c in map.classes {
        let name = legend_name(*c);
        if !seen.iter().any(|s| s.0 == name) {
            seen.push((name, class_colour(*c)));
        }
    }
    let (right, top) = chart.backend_coord(&(x1, n as f64));
    for (i, (name, colour)) in seen.iter().enumerate() {
        let y = top + 10 + 24 * i as i32;
        root.draw(&Rectangle::new(
            [(right + 15, y), (right + 31, y + 16)],
            colour.filled(),
        ))
        .map_err(plot_err)?;
        root.draw(&Text::new(name.clone(), (right + 38, y), style.clone()))
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}
