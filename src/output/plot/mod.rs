//! Figures in PNG, SVG or PDF (by the file's extension, `backend`) drawn
//! with plotters and a bundled open font, so they render on any machine
//! without system font libraries (`raster` writes the PNG, `vector` the
//! SVG and PDF, `glyphs` their text as the font's outlines). Shared pieces
//! live here; each figure kind has its own module.

mod backend;
mod basin;
mod bifurcation;
mod branch;
mod classes;
mod drawn;
mod glyphs;
mod heatmap;
mod overview;
mod poincare;
mod raster;
mod ride;
mod sweep;
mod trajectory;
mod two_parameter;
mod vector;

pub use backend::{AnyBackend, Format, BASE_DPI, DPI_RANGE, EXTENSIONS};
pub use basin::plot_basin;
pub use bifurcation::plot_bifurcation;
pub use branch::plot_branch;
pub use classes::{class_colour, plot_class_map, ClassMap};
pub use heatmap::{plot_heatmap, Heatmap};
pub use overview::{plot_overview, Overview};
pub use poincare::plot_poincare;
pub use ride::{plot_ride, RideCurve};
pub use sweep::{plot_sweep, PAPER_PANELS};
pub use trajectory::plot_trajectory;
pub use two_parameter::{plot_two_parameter, TwoParameterPoint};

use anyhow::{anyhow, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// DejaVu Sans (Bitstream Vera licence, see assets/DejaVuSans-LICENSE.txt).
static FONT: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");
/// The family name the bundled font is registered under.
pub const FONT_FAMILY: &str = "sans-serif";

/// Registers the bundled font with plotters once per process.
pub fn ensure_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("bundled font is valid"));
    });
}

/// Distinguishable colours (Tableau 10): lines by degree of freedom, basins by attractor.
pub const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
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
    let decimals = (1.0 - span.abs().log10().floor()).clamp(0.0, 12.0) as usize;
    format!("{v:.decimals$}")
}

pub(crate) fn plot_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing the figure failed: {e}")
}

/// A drawing area of a figure in any format.
pub type Area<'a> = DrawingArea<AnyBackend<'a>, Shift>;
/// A chart with f64 axes.
pub type Chart<'a, 'b> =
    ChartContext<'a, AnyBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Figures smaller or larger than these (pixels or points) are refused.
pub const SIZE_RANGE: (u32, u32) = (200, 20_000);

/// How figures are drawn: one size for all (else each its own) and the
/// resolution of PNGs. A value passed to every plot function, never a
/// process-wide setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Style {
    size: Option<(u32, u32)>,
    dpi: u32,
}

impl Default for Style {
    fn default() -> Style {
        Style {
            size: None,
            dpi: BASE_DPI,
        }
    }
}

impl Style {
    /// Every figure at `size` (None: each at its own), PNGs at `dpi` (the
    /// same figure with dpi/100 times the pixels, the resolution recorded in
    /// the file); refused outside [`SIZE_RANGE`] and [`DPI_RANGE`].
    pub fn new(size: Option<(u32, u32)>, dpi: u32) -> Result<Style, StyleError> {
        if let Some((w, h)) = size {
            let (lo, hi) = SIZE_RANGE;
            if !((lo..=hi).contains(&w) && (lo..=hi).contains(&h)) {
                return Err(StyleError::Size(w, h));
            }
        }
        if !(DPI_RANGE.0..=DPI_RANGE.1).contains(&dpi) {
            return Err(StyleError::Dpi(dpi));
        }
        Ok(Style { size, dpi })
    }
}

/// Why a figure style was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum StyleError {
    /// A size outside [`SIZE_RANGE`] on a side.
    #[error("a figure of {0}x{1} is outside {lo} to {hi} on each side", lo = SIZE_RANGE.0, hi = SIZE_RANGE.1)]
    Size(u32, u32),
    /// A resolution outside [`DPI_RANGE`].
    #[error("a resolution of {0} dpi is outside {lo} to {hi}", lo = DPI_RANGE.0, hi = DPI_RANGE.1)]
    Dpi(u32),
}

/// A white figure of `size` pixels (or `style`'s size) with a title, in the
/// format of `path`'s extension (PNG, SVG or PDF); returns the root and the
/// area below the title.
pub fn figure<'a>(
    path: &'a Path,
    size: (u32, u32),
    title: &str,
    style: &Style,
) -> Result<(Area<'a>, Area<'a>)> {
    ensure_font();
    let size = style.size.unwrap_or(size);
    let root = AnyBackend::with_dpi(path, size, style.dpi)?.into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let (head, body) = root.split_vertically(50);
    head.titled(title, (FONT_FAMILY, 26)).map_err(plot_err)?;
    Ok((root, body))
}

/// A panel with f64 axes, a caption, axis descriptions and a light mesh.
pub fn panel<'a, 'b>(
    area: &'a Area<'b>,
    caption: &str,
    x: (f64, f64),
    y: (f64, f64),
    x_desc: &str,
    y_desc: &str,
) -> Result<Chart<'a, 'b>> {
    chart_on(area, caption, x, y, (x_desc, y_desc), true)
}

/// The one chart builder: f64 axes, readable tick labels, optional mesh.
fn chart_on<'a, 'b>(
    area: &'a Area<'b>,
    caption: &str,
    x: (f64, f64),
    y: (f64, f64),
    axes: (&str, &str),
    mesh: bool,
) -> Result<Chart<'a, 'b>> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT_FAMILY, 18))
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(plot_err)?;
    let (xs, ys) = (x.1 - x.0, y.1 - y.0);
    let mut m = chart.configure_mesh();
    if !mesh {
        m.disable_mesh();
    }
    m.x_desc(axes.0)
        .y_desc(axes.1)
        .x_labels(7)
        .label_style((FONT_FAMILY, 14))
        .x_label_formatter(&|v| tick_label(*v, xs))
        .y_label_formatter(&|v| tick_label(*v, ys))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(plot_err)?;
    Ok(chart)
}

/// Draws the legend of a chart whose series carry labels.
pub fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> Result<()> {
    legend_at(chart, SeriesLabelPosition::UpperRight)
}

/// [`legend`] at `position`.
pub fn legend_at<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    position: SeriesLabelPosition,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT_FAMILY, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)
}

/// A chart for images on a grid of cells (heat maps, basins): f64 axes with
/// ticks and descriptions but no mesh lines over the cells.
pub fn grid_chart<'a, 'b>(
    area: &'a Area<'b>,
    caption: &str,
    x: (f64, f64),
    y: (f64, f64),
    axes: (&str, &str),
) -> Result<Chart<'a, 'b>> {
    chart_on(area, caption, x, y, axes, false)
}

/// Cell edges from sorted cell centres: midpoints, extended by half a cell outside.
pub fn edges(c: &[f64]) -> Vec<f64> {
    if c.len() == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = vec![c[0] - 0.5 * (c[1] - c[0])];
    e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    e.push(c[c.len() - 1] + 0.5 * (c[c.len() - 1] - c[c.len() - 2]));
    e
}
