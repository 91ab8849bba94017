//! Basin figure: each cell of the initial-state grid coloured by the attractor
//! it reached, with a legend of attractors.

use super::{figure, plot_err, tick_label, COLOURS, FONT_FAMILY};
use crate::analysis::basin::Basin;
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

fn half_step(v: &[f64]) -> f64 {
    if v.len() > 1 {
        0.5 * (v[1] - v[0])
    } else {
        0.5
    }
}

pub fn plot_basin(path: &Path, basin: &Basin, axes: (&str, &str), title: &str) -> Result<()> {
    let (root, body) = figure(path, (1200, 950), title)?;
    let (hx, hy) = (half_step(&basin.x), half_step(&basin.y));
    let (x0, x1) = (basin.x[0] - hx, basin.x[basin.x.len() - 1] + hx);
    let (y0, y1) = (basin.y[0] - hy, basin.y[basin.y.len() - 1] + hy);
    let mut chart = ChartBuilder::on(&body)
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(axes.0)
        .y_desc(axes.1)
        .label_style((FONT_FAMILY, 14))
        .x_label_formatter(&|v| tick_label(*v, x1 - x0))
        .y_label_formatter(&|v| tick_label(*v, y1 - y0))
        .draw()
        .map_err(plot_err)?;
    let nx = basin.x.len();
    let cells = basin.labels.iter().enumerate().map(|(k, id)| {
        let (x, y) = (basin.x[k % nx], basin.y[k / nx]);
        Rectangle::new(
            [(x - hx, y - hy), (x + hx, y + hy)],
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
