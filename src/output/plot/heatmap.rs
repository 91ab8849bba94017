//! Heat maps over two axes with a colour bar: sweeps over (frequency, KEY) and,
//! with a diverging map centred on zero, Lyapunov chaos maps.

use super::Style;
use super::{edges, figure, grid_chart, plot_err, tick_label, Area, FONT_FAMILY};
use anyhow::Result;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::Path;

/// One panel's data: values on a grid of cell centres, row-major in y.
#[derive(Debug, Clone)]
pub struct Heatmap {
    /// The panel's title.
    pub caption: String,
    /// Cell centres along x.
    pub x: Vec<f64>,
    /// Cell centres along y.
    pub y: Vec<f64>,
    /// `values[j * x.len() + i]` at (`x[i]`, `y[j]`); None for failed members.
    pub values: Vec<Option<f64>>,
}

/// Blue–white–red for values centred on zero.
fn diverging(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64, s: f64| (a + (b - a) * s).round() as u8;
    let (blue, white, red) = (
        (33.0, 102.0, 172.0),
        (247.0, 247.0, 247.0),
        (178.0, 24.0, 43.0),
    );
    let (from, to, s) = if t < 0.5 {
        (blue, white, t * 2.0)
    } else {
        (white, red, t * 2.0 - 1.0)
    };
    RGBColor(
        lerp(from.0, to.0, s),
        lerp(from.1, to.1, s),
        lerp(from.2, to.2, s),
    )
}

/// Colour scale: sequential (viridis) or diverging around zero.
#[derive(Debug, Clone, Copy)]
struct Scale {
    lo: f64,
    hi: f64,
    diverging: bool,
}

impl Scale {
    fn colour(&self, v: f64) -> RGBColor {
        let t = (v - self.lo) / (self.hi - self.lo);
        if self.diverging {
            diverging(t)
        } else {
            ViridisRGB.get_color(t.clamp(0.0, 1.0) as f32)
        }
    }
}

/// Draws panels side by side with one shared colour scale and a colour bar.
pub fn plot_heatmap(
    path: &Path,
    style: &Style,
    title: &str,
    panels: &[Heatmap],
    axes: (&str, &str),
    value_desc: &str,
    diverging: bool,
) -> Result<()> {
    let width = 200 + 700 * panels.len() as u32;
    let (root, body) = figure(path, (width, 800), title, style)?;
    let finite = panels
        .iter()
        .flat_map(|p| p.values.iter().flatten().copied());
    let (mut lo, mut hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if diverging {
        let m = lo.abs().max(hi.abs()).max(1e-12);
        (lo, hi) = (-m, m);
    } else if hi <= lo {
        hi = lo + 1.0;
    }
    let scale = Scale { lo, hi, diverging };
    let (maps, bar) = body.split_horizontally(width - 170);
    for (area, p) in maps.split_evenly((1, panels.len())).iter().zip(panels) {
        draw_panel(area, p, axes, scale)?;
    }
    draw_colour_bar(&bar, scale, value_desc)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

fn draw_panel(area: &Area<'_>, p: &Heatmap, axes: (&str, &str), scale: Scale) -> Result<()> {
    let (ex, ey) = (edges(&p.x), edges(&p.y));
    let (x0, x1, y0, y1) = (ex[0], ex[ex.len() - 1], ey[0], ey[ey.len() - 1]);
    let mut chart = grid_chart(area, &p.caption, (x0, x1), (y0, y1), axes)?;
    let nx = p.x.len();
    let cells = p.values.iter().enumerate().map(|(k, v)| {
        let (i, j) = (k % nx, k / nx);
        let colour = v.map_or(RGBColor(150, 150, 150), |v| scale.colour(v));
        Rectangle::new([(ex[i], ey[j]), (ex[i + 1], ey[j + 1])], colour.filled())
    });
    chart.draw_series(cells).map_err(plot_err)?;
    Ok(())
}

fn draw_colour_bar(area: &Area<'_>, scale: Scale, value_desc: &str) -> Result<()> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(55)
        .margin_right(10)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..1.0, scale.lo..scale.hi)
        .map_err(plot_err)?;
    let span = scale.hi - scale.lo;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(value_desc)
        .label_style((FONT_FAMILY, 14))
        .y_label_formatter(&|v| tick_label(*v, span))
        .draw()
        .map_err(plot_err)?;
    let steps = 200;
    let strips = (0..steps).map(|k| {
        let a = scale.lo + span * k as f64 / steps as f64;
        let b = scale.lo + span * (k + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], scale.colour(0.5 * (a + b)).filled())
    });
    chart.draw_series(strips).map_err(plot_err)?;
    Ok(())
}
