//! Bifurcation figure like the paper's Fig. 4: one panel per displacement,
//! Poincaré points against the parameter as small translucent dots, readable
//! at thousands of values × hundreds of points.

use super::Style;
use super::{figure, padded_range, panel, plot_err};
use crate::model::state::{symbol, unit, DOF};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// `points[k] = (parameter value, displacements)`.
pub fn plot_bifurcation(
    path: &Path,
    style: &Style,
    key: &str,
    points: &[(f64, [f64; DOF])],
    title: &str,
) -> Result<()> {
    let (root, body) = figure(path, (1600, 1100), title, style)?;
    let x = padded_range(points.iter().map(|p| p.0));
    // Point size and opacity from the density: thousands of values ×
    // hundreds of points stay readable as a cloud, a few hundred as dots.
    let alpha = (2000.0 / points.len().max(1) as f64).clamp(0.08, 0.8);
    let radius = if points.len() > 20_000 { 1 } else { 2 };
    for (dof, area) in body.split_evenly((4, 2)).iter().enumerate().take(DOF) {
        let y = padded_range(points.iter().map(|p| p.1[dof]));
        let mut chart = panel(
            area,
            &symbol(dof),
            x,
            y,
            key,
            &format!("{} [{}]", symbol(dof), unit(dof)),
        )?;
        let colour = RGBColor(20, 40, 120).mix(alpha);
        chart
            .draw_series(
                points
                    .iter()
                    .map(|p| Circle::new((p.0, p.1[dof]), radius, colour.filled())),
            )
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}
