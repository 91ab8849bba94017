//! Frequency-response figure like the paper's Fig. 2: max |z_s|, |φ|, |θ|,
//! |z_ufl| against frequency, sweep up and sweep down. Settled periodic
//! stretches are lines; rows that are not periodic are dots, since their
//! maxima do not form a curve; jumps are thin dashed connectors. Where the
//! sweeps coincide, the down sweep's thin line runs inside the up sweep's
//! wide translucent one. Continued branches may lie beneath, in grey:
//! stable solid, unstable dashed, their bifurcation points marked.

use super::Style;
use super::{figure, legend, padded_range, panel, plot_err, COLOURS};
use crate::analysis::continuation::{Branch, Kind};
use crate::analysis::sweep::{detect_jumps, Direction, SweepRow};
use crate::analysis::verdict::Class;
use crate::model::state::{symbol, unit, DOF};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

fn ok(r: &SweepRow) -> bool {
    !matches!(r.class, Class::Failed(_))
}

/// Contiguous runs of periodic rows of one direction, as (f, value) lines,
/// broken at the sweep's jumps (a jump is no part of a curve; it is drawn
/// as a thin dashed connector).
fn segments(rows: &[SweepRow], direction: Direction, dof: usize) -> Vec<Vec<(f64, f64)>> {
    let jumps = detect_jumps(rows);
    let lands = |r: &SweepRow| {
        jumps
            .iter()
            .any(|j| j.direction == direction && j.f_after == r.frequency)
    };
    let mut out = Vec::new();
    let mut current = Vec::new();
    for r in rows.iter().filter(|r| r.direction == direction) {
        if lands(r) && !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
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

/// The continued branches' colours beneath a sweep: the first branch grey,
/// those born at its doublings darker.
const UNDER: [RGBColor; 2] = [RGBColor(150, 150, 150), RGBColor(90, 90, 90)];

/// The paper's four panels: z_s, φ, θ and z_ufl.
pub const PAPER_PANELS: [usize; 4] = [0, 1, 2, 3];

/// Draws the response curves of a single sweep (no `--vary`), one panel per
/// degree of freedom in `dofs` (two across), over the continued `branches`
/// (each with its period; none to draw the sweep alone).
pub fn plot_sweep(
    path: &Path,
    style: &Style,
    rows: &[SweepRow],
    title: &str,
    branches: &[(u32, &Branch)],
    dofs: &[usize],
) -> Result<()> {
    let dofs: Vec<usize> = dofs.iter().copied().filter(|d| *d < DOF).collect();
    let cols = if dofs.len() > 1 { 2 } else { 1 };
    let grid = (dofs.len().div_ceil(cols).max(1), cols);
    let size = (if cols == 1 { 900 } else { 1400 }, 50 + 475 * grid.0 as u32);
    let (root, body) = figure(path, size, title, style)?;
    for (area, &dof) in body.split_evenly(grid).iter().zip(&dofs) {
        sweep_panel(area, rows, branches, dof, dof == dofs[0])?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// One panel of a sweep figure: max |q| of `dof` against frequency, both
/// sweeps over the continued `branches`; `marks`: name the bifurcation
/// kinds in the legend.
pub(super) fn sweep_panel(
    area: &super::Area<'_>,
    rows: &[SweepRow],
    branches: &[(u32, &Branch)],
    dof: usize,
    marks: bool,
) -> Result<()> {
    let f = padded_range(rows.iter().map(|r| r.frequency));
    let (_, hi) = padded_range(rows.iter().filter(|r| ok(r)).map(|r| r.max_abs[dof]));
    let in_range =
        |p: &crate::analysis::continuation::BranchPoint| f.0 <= p.value && p.value <= f.1;
    let branch_hi = branches
        .iter()
        .flat_map(|(_, b)| b.points.iter().filter(|p| in_range(p)))
        .fold(0.0f64, |m, p| m.max(p.max_abs[dof]));
    let hi = hi.max(branch_hi * 1.05);
    let name = format!("max |{}|", symbol(dof));
    let mut chart = panel(
        area,
        &name,
        f,
        (0.0, hi.max(1e-12)),
        "frequency [Hz]",
        &format!("{name} [{}]", unit(dof)),
    )?;
    for (i, (period, branch)) in branches.iter().enumerate() {
        let grey = UNDER[usize::from(*period != branches[0].0)];
        super::branch::draw_one(&mut chart, branch, dof, grey, 3)?;
        if branches.iter().position(|(k, _)| k == period) == Some(i) {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(plot_err)?
                .label(format!(
                    "period-{period} orbit: stable solid, unstable dashed"
                ))
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 24, y)], grey.stroke_width(2))
                });
        }
    }
    if marks && !branches.is_empty() {
        for kind in [Kind::Fold, Kind::PeriodDoubling, Kind::NeimarkSacker] {
            if branches
                .iter()
                .any(|(_, b)| b.bifurcations.iter().any(|x| x.kind == kind))
            {
                let c = super::branch::marker(kind);
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                    .map_err(plot_err)?
                    .label(kind.name().to_string())
                    .legend(move |(x, y)| Circle::new((x + 12, y), 4, c.filled()));
            }
        }
    }
    // Where the two sweeps coincide the down sweep's thin line runs
    // inside the up sweep's wide translucent one, so both stay visible.
    for (direction, colour, width, alpha) in [
        (Direction::Up, COLOURS[0], 5, 0.45),
        (Direction::Down, COLOURS[3], 2, 1.0),
    ] {
        let mut first = true;
        let style = colour.mix(alpha).stroke_width(width);
        for seg in segments(rows, direction, dof) {
            let series = chart
                .draw_series(LineSeries::new(seg, style))
                .map_err(plot_err)?;
            if first {
                series
                    .label(format!("sweep {}", direction.name()))
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], style));
                first = false;
            }
        }
        for j in detect_jumps(rows)
            .iter()
            .filter(|j| j.direction == direction)
        {
            let at = |f: f64| {
                rows.iter()
                    .find(|r| r.direction == direction && r.frequency == f)
            };
            if let (Some(a), Some(b)) = (at(j.f_before), at(j.f_after)) {
                let connector = [(a.frequency, a.max_abs[dof]), (b.frequency, b.max_abs[dof])];
                chart
                    .draw_series(DashedLineSeries::new(
                        connector,
                        4,
                        4,
                        colour.stroke_width(1),
                    ))
                    .map_err(plot_err)?;
            }
        }
        let scattered = rows
            .iter()
            .filter(|r| r.direction == direction && ok(r) && !r.class.is_periodic())
            .map(|r| Circle::new((r.frequency, r.max_abs[dof]), 2, colour.filled()));
        chart.draw_series(scattered).map_err(plot_err)?;
    }
    legend(&mut chart)
}
