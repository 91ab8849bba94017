//! `reproduce`'s overview: the paper's three figures side by side, one
//! quantity each — (a) max |z_s| against frequency, both sweeps over the
//! continued branches (Fig. 2), (b) the Poincaré map of z_s (Fig. 3), (c)
//! the bifurcation diagram of z_s (Fig. 4).

use super::sweep::sweep_panel;
use super::Style;
use super::{figure, padded_range, panel, plot_err, COLOURS};
use crate::analysis::continuation::Branch;
use crate::analysis::sweep::SweepRow;
use crate::model::state::{symbol, unit, State, DOF};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// What the overview draws.
pub struct Overview<'a> {
    /// The sweeps' rows.
    pub rows: &'a [SweepRow],
    /// The continued branches under them, each with its period.
    pub branches: &'a [(u32, &'a Branch)],
    /// The Poincaré points, and the panel's caption.
    pub poincare: (&'a [State], String),
    /// The bifurcation points (value, displacements), the parameter's axis
    /// label, and the panel's caption.
    pub bifurcation: (&'a [(f64, [f64; DOF])], String, String),
}

/// Draws the overview to `path`.
pub fn plot_overview(path: &Path, style: &Style, o: &Overview, title: &str) -> Result<()> {
    let (root, body) = figure(path, (2100, 650), title, style)?;
    let areas = body.split_evenly((1, 3));
    sweep_panel(&areas[0], o.rows, o.branches, 0, true)?;
    let (points, caption) = &o.poincare;
    let mut chart = panel(
        &areas[1],
        caption,
        padded_range(points.iter().map(|p| p[0])),
        padded_range(points.iter().map(|p| p[DOF])),
        &format!("{} [{}]", symbol(0), unit(0)),
        &format!("{} [{}]", symbol(DOF), unit(DOF)),
    )?;
    chart
        .draw_series(
            points
                .iter()
                .map(|p| Circle::new((p[0], p[DOF]), 2, COLOURS[0].mix(0.6).filled())),
        )
        .map_err(plot_err)?;
    let (points, axis, caption) = &o.bifurcation;
    let alpha = (2000.0 / points.len().max(1) as f64).clamp(0.08, 0.8);
    let mut chart = panel(
        &areas[2],
        caption,
        padded_range(points.iter().map(|p| p.0)),
        padded_range(points.iter().map(|p| p.1[0])),
        axis,
        &format!("{} [{}]", symbol(0), unit(0)),
    )?;
    chart
        .draw_series(
            points
                .iter()
                .map(|p| Circle::new((p.0, p.1[0]), 1, RGBColor(20, 40, 120).mix(alpha).filled())),
        )
        .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(())
}
