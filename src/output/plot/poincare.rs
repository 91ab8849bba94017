//! Poincaré map figure like the paper's Fig. 3: one (q, q̇) panel per degree
//! of freedom.

use super::Style;
use super::{figure, padded_range, panel, plot_err, COLOURS};
use crate::model::state::{symbol, unit, State, DOF};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// Draws the Poincaré `points` to `path`: one panel per degree of freedom,
/// its displacement against its rate.
pub fn plot_poincare(path: &Path, style: &Style, points: &[State], title: &str) -> Result<()> {
    let (root, body) = figure(path, (1600, 900), title, style)?;
    let areas = body.split_evenly((2, 4));
    for (dof, area) in areas.iter().enumerate().take(DOF) {
        let x = padded_range(points.iter().map(|p| p[dof]));
        let y = padded_range(points.iter().map(|p| p[DOF + dof]));
        let mut chart = panel(
            area,
            &symbol(dof),
            x,
            y,
            &format!("{} [{}]", symbol(dof), unit(dof)),
            &format!("{} [{}]", symbol(DOF + dof), unit(DOF + dof)),
        )?;
        let colour = COLOURS[dof].mix(0.6);
        chart
            .draw_series(
                points
                    .iter()
                    .map(|p| Circle::new((p[dof], p[DOF + dof]), 2, colour.filled())),
            )
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}
