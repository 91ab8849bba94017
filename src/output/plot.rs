//! PNG figures drawn with plotters' bitmap backend and a bundled open font, so
//! they render on any machine without system font libraries.

use crate::model::state::{State, DOF_UNITS, STATE_NAMES};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// DejaVu Sans (Bitstream Vera licence, see assets/DejaVuSans-LICENSE.txt).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
pub const FONT_FAMILY: &str = "sans-serif";

/// Registers the bundled font with plotters once per process.
pub fn ensure_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("bundled font is valid"));
    });
}

/// Distinguishable line colours (Tableau 10).
pub const COLOURS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// A padded value range that is never empty.
pub fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = (hi - lo).max(1e-12 * lo.abs().max(hi.abs())).max(1e-15);
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// A tick label with as many decimals as the axis span needs, and an exact 0.
pub fn tick_label(v: f64, span: f64) -> String {
    if v.abs() < 1e-9 * span.abs() {
        return "0".into();
    }
    let decimals = (2.0 - span.abs().log10().floor()).clamp(0.0, 12.0) as usize;
    format!("{v:.decimals$}")
}

pub(crate) fn plot_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing the figure failed: {e:?}")
}

/// Draws the seven displacements against time: body heave, body angles and
/// wheels in three panels with units and legends.
pub fn plot_trajectory(path: &Path, t: &[f64], states: &[State], title: &str) -> Result<()> {
    ensure_font();
    let root = BitMapBackend::new(path, (1400, 1100)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let (head, body) = root.split_vertically(50);
    head.titled(title, (FONT_FAMILY, 26)).map_err(plot_err)?;
    let panels = body.split_evenly((3, 1));
    let groups: [(&[usize], &str); 3] = [
        (&[0], "body heave"),
        (&[1, 2], "body roll and pitch"),
        (&[3, 4, 5, 6], "wheels"),
    ];
    for (area, (dofs, name)) in panels.iter().zip(groups) {
        draw_time_panel(area, t, states, dofs, name)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

fn draw_time_panel(
    area: &DrawingArea<BitMapBackend, Shift>,
    t: &[f64],
    states: &[State],
    dofs: &[usize],
    name: &str,
) -> Result<()> {
    let (t0, t1) = (t[0], *t.last().unwrap());
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    let (y0, y1) = padded_range(states.iter().flat_map(|y| dofs.iter().map(move |&i| y[i])));
    let unit = DOF_UNITS[dofs[0]];
    let mut chart = ChartBuilder::on(area)
        .caption(name, (FONT_FAMILY, 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(format!("displacement [{unit}]"))
        .label_style((FONT_FAMILY, 15))
        .y_label_formatter(&|v| tick_label(*v, y1 - y0))
        .draw()
        .map_err(plot_err)?;
    for &i in dofs {
        let colour = COLOURS[i];
        let line = t.iter().zip(states).map(|(ti, y)| (*ti, y[i]));
        chart
            .draw_series(LineSeries::new(line, colour.stroke_width(2)))
            .map_err(plot_err)?
            .label(format!("{} [{}]", STATE_NAMES[i], DOF_UNITS[i]))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], colour.stroke_width(3)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT_FAMILY, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)?;
    Ok(())
}
