//! Frequency-response figure like the paper's Fig. 2: max |z_s|, |φ|, |θ|,
//! |z_ufl| against frequency, sweep up and sweep down. Settled periodic
//! stretches are lines; rows that are not periodic are dots, since their
//! maxima do not form a curve.

use super::{figure, legend, padded_range, panel, plot_err, COLOURS};
use crate::analysis::sweep::{Direction, SweepRow};
use crate::analysis::verdict::Class;
use crate::model::state::{DOF_UNITS, STATE_NAMES};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

fn ok(r: &SweepRow) -> bool {
    !matches!(r.class, Class::Failed(_))
}

/// Contiguous runs of periodic rows of one direction, as (f, value) lines.
fn segments(rows: &[SweepRow], direction: Direction, dof: usize) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut current = Vec::new();
    for r in rows.iter().filter(|r| r.direction == direction) {
        if r.class.is_periodic() {
            current.push((r.frequency, r.max_abs[dof]));
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    for s in &mut out {
        s.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// Draws the four response curves of a single sweep (no `--vary`).
pub fn plot_sweep(path: &Path, rows: &[SweepRow], title: &str) -> Result<()> {
    let (root, body) = figure(path, (1400, 1000), title)?;
    let f = padded_range(rows.iter().map(|r| r.frequency));
    for (area, dof) in body.split_evenly((2, 2)).iter().zip([0usize, 1, 2, 3]) {
        let (_, hi) = padded_range(rows.iter().filter(|r| ok(r)).map(|r| r.max_abs[dof]));
        let name = format!("max |{}|", STATE_NAMES[dof]);
        let unit = DOF_UNITS[dof];
        let mut chart = panel(
            area,
            &name,
            f,
            (0.0, hi.max(1e-12)),
            "frequency [Hz]",
            &format!("{name} [{unit}]"),
        )?;
        for (direction, colour) in [(Direction::Up, COLOURS[0]), (Direction::Down, COLOURS[3])] {
            let mut first = true;
            for seg in segments(rows, direction, dof) {
                let series = chart
                    .draw_series(LineSeries::new(seg, colour.stroke_width(2)))
                    .map_err(plot_err)?;
                if first {
                    series
                        .label(format!("sweep {}", direction.name()))
                        .legend(move |(x, y)| {
                            PathElement::new([(x, y), (x + 24, y)], colour.stroke_width(3))
                        });
                    first = false;
                }
            }
            let scattered = rows
                .iter()
                .filter(|r| r.direction == direction && ok(r) && !r.class.is_periodic())
                .map(|r| Circle::new((r.frequency, r.max_abs[dof]), 1, colour.filled()));
            chart.draw_series(scattered).map_err(plot_err)?;
        }
        legend(&mut chart)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}
