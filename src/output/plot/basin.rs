//! Basin figure: each cell of the initial-state grid coloured by the attractor
//! it reached, with a legend of attractors.

use super::Style;
use super::{edges, figure, grid_chart, plot_err, COLOURS, FONT_FAMILY};
use crate::analysis::basin::Basin;
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// Draws `basin` to `path`, one colour per attractor; `axes` names the two
/// state entries.
pub fn plot_basin(
    path: &Path,
    style: &Style,
    basin: &Basin,
    axes: (&str, &str),
    title: &str,
) -> Result<()> {
    let (root, body) = figure(path, (1200, 950), title, style)?;
    let (ex, ey) = (edges(&basin.x), edges(&basin.y));
    let (x0, x1, y0, y1) = (ex[0], ex[ex.len() - 1], ey[0], ey[ey.len() - 1]);
    let mut chart = grid_chart(&body, "", (x0, x1), (y0, y1), axes)?;
    let nx = basin.x.len();
    let cells = basin.labels.iter().enumerate().map(|(k, id)| {
        let (i, j) = (k % nx, k / nx);
        Rectangle::new(
            [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
            COLOURS[id % COLOURS.len()].filled(),
        )
    });
    chart.draw_series(cells).map_err(plot_err)?;
    let total = basin.labels.len();
    for a in &basin.attractors {
        let colour = COLOURS[a.id % COLOURS.len()];
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
            .map_err(plot_err)?
            .label(format!(
                "{}: {}, max|z_s| {:.3} m, {:.0}%",
                a.id,
                a.class,
                a.max_z_s,
                100.0 * a.fraction(total)
            ))
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT_FAMILY, 15))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(())
}
