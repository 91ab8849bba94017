//! The two-parameter bifurcation diagram of `continue --vary`: every fold,
//! period-doubling and Neimark–Sacker point of every value's branches, the
//! continued key across and the varied key up, filled where the branch is
//! stable on one side (where a sweep meets it), hollow where it is
//! unstable on both; points of one kind at neighbouring values trace that
//! kind's curve.

use super::branch::marker;
use super::Style;
use super::{figure, legend, padded_range, panel, plot_err};
use crate::analysis::continuation::Kind;
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// One bifurcation point of the diagram.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoParameterPoint {
    /// The continued key's value.
    pub x: f64,
    /// The varied key's value.
    pub y: f64,
    /// What bifurcates.
    pub kind: Kind,
    /// Whether the branch is stable on one side of it.
    pub seen: bool,
}

/// Draws `points` over the keys `axes` (continued, varied) to `path`.
pub fn plot_two_parameter(
    path: &Path,
    style: &Style,
    axes: (&str, &str),
    points: &[TwoParameterPoint],
    title: &str,
) -> Result<()> {
    let (root, body) = figure(path, (1400, 900), title, style)?;
    let x = padded_range(points.iter().map(|p| p.x));
    let y = padded_range(points.iter().map(|p| p.y));
    let mut chart = panel(&body, "", x, y, axes.0, axes.1)?;
    for kind in [Kind::Fold, Kind::PeriodDoubling, Kind::NeimarkSacker] {
        let c = marker(kind);
        for seen in [true, false] {
            let mine: Vec<_> = points
                .iter()
                .filter(|p| p.kind == kind && p.seen == seen)
                .collect();
            if mine.is_empty() {
                continue;
            }
            let style = if seen { c.filled() } else { c.stroke_width(1) };
            let text = if seen {
                "stable on one side"
            } else {
                "unstable on both sides"
            };
            chart
                .draw_series(mine.iter().map(|p| Circle::new((p.x, p.y), 5, style)))
                .map_err(plot_err)?
                .label(format!("{} ({text})", kind.name()))
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, style));
        }
    }
    legend(&mut chart)?;
    root.present().map_err(plot_err)?;
    Ok(())
}
