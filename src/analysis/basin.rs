//! Basins of attraction: a grid of initial states in two state entries, every
//! member classified, attractors deduplicated, fractions counted.

use super::attractor::{classify, deduplicate, Attractor, Class, MemberView};
use super::chaos::exponent_stage;
use super::grid::Linspace;
use crate::ensemble::{member_steps, Backend, BackendError, EnsembleResult, Progress, Stage};
use crate::model::{Params, State};

/// A validated basin run.
#[derive(Debug, Clone)]
pub struct BasinRequest {
    pub params: Params,
    /// State indices and their ranges on the two axes.
    pub x: (usize, Linspace),
    pub y: (usize, Linspace),
    /// The other state entries.
    pub initial: State,
    pub transient: u32,
    pub points: u32,
    pub dt_max: f64,
    pub min_steps: u32,
    /// Only these cells (a shard); all when None.
    pub slice: Option<std::ops::Range<usize>>,
}

/// Row-major in y: cell (i, j) at `j * nx + i`.
#[derive(Debug, Clone)]
pub struct Basin {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Cell index of `labels[0]` (non-zero for a shard).
    pub first: usize,
    pub labels: Vec<usize>,
    pub classes: Vec<Class>,
    pub attractors: Vec<Attractor>,
}

impl BasinRequest {
    pub fn stage(&self) -> Stage {
        let (xs, ys) = (self.x.1.values(), self.y.1.values());
        let mut initial = Vec::with_capacity(xs.len() * ys.len());
        for &yv in &ys {
            for &xv in &xs {
                let mut s = self.initial;
                s[self.x.0] = xv;
                s[self.y.0] = yv;
                initial.push(s);
            }
        }
        if let Some(r) = &self.slice {
            initial = initial[r.clone()].to_vec();
        }
        let mut stage = exponent_stage(
            vec![self.params; initial.len()],
            initial,
            self.transient,
            self.points,
            self.dt_max,
            self.min_steps,
        );
        stage.record.poincare = true;
        stage
    }

    pub fn total_member_steps(&self) -> u64 {
        member_steps(&self.stage())
    }

    /// Runs the cells and classifies them; also returns the raw results.
    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
    ) -> Result<(Basin, EnsembleResult), BackendError> {
        let r = backend.run(&self.stage(), progress)?;
        let mut basin = Basin::classify(self.x.1.values(), self.y.1.values(), &r);
        basin.first = self.slice.as_ref().map_or(0, |s| s.start);
        Ok((basin, r))
    }
}

impl Basin {
    /// Classifies every member of `r` (cells row-major in y) and deduplicates
    /// the attractors in member order.
    pub fn classify(x: Vec<f64>, y: Vec<f64>, r: &EnsembleResult) -> Basin {
        let classes: Vec<Class> = (0..r.len())
            .map(|m| classify(r.status[m], r.points(m), r.lyapunov[m], r.lyapunov_se[m]))
            .collect();
        let views: Vec<MemberView> = (0..r.len())
            .map(|m| MemberView {
                class: classes[m],
                points: r.points(m),
                exponent: r.lyapunov[m],
                se: r.lyapunov_se[m],
                max_z_s: r.max_abs[m][0],
            })
            .collect();
        let (attractors, labels) = deduplicate(&views);
        Basin {
            x,
            y,
            first: 0,
            labels,
            classes,
            attractors,
        }
    }
}
