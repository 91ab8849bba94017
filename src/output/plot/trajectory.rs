//! Trajectory figure: the seven displacements against time.

use super::Style;
use super::{figure, legend, padded_range, panel, plot_err, Area, COLOURS};
use crate::model::state::{symbol, unit, State};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// Draws the seven displacements against time: body heave, body angles and
/// wheels in three panels with units and legends.
pub fn plot_trajectory(
    path: &Path,
    style: &Style,
    t: &[f64],
    states: &[State],
    title: &str,
) -> Result<()> {
    let (root, body) = figure(path, (1400, 1100), title, style)?;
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
    area: &Area<'_>,
    t: &[f64],
    states: &[State],
    dofs: &[usize],
    name: &str,
) -> Result<()> {
    let (t0, t1) = (t[0], *t.last().unwrap());
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    let y = padded_range(states.iter().flat_map(|y| dofs.iter().map(move |&i| y[i])));
    let mut chart = panel(
        area,
        name,
        (t0, t1),
        y,
        "t [s]",
        &format!("displacement [{}]", unit(dofs[0])),
    )?;
    for &i in dofs {
        let colour = COLOURS[i];
        let line = t.iter().zip(states).map(|(ti, y)| (*ti, y[i]));
        chart
            .draw_series(LineSeries::new(line, colour.stroke_width(2)))
            .map_err(plot_err)?
            .label(format!("{} [{}]", symbol(i), unit(i)))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], colour.stroke_width(3)));
    }
    legend(&mut chart)
}
