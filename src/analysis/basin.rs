//! Basins of attraction: a grid of initial states in two state entries, every
//! member classified, attractors deduplicated, fractions counted.

use super::attractor::{classify, deduplicate, Attractor, Class, MemberView};
use super::chaos::exponent_stage;
use super::grid::Linspace;
use crate::ensemble::{member_steps, Backend, BackendError, Progress, Stage};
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
}

/// Row-major in y: cell (i, j) at `j * nx + i`.
#[derive(Debug, Clone)]
pub struct Basin {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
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

    pub fn run(
        &self,
        backend: &mut dyn Backend,
        progress: &dyn Progress,
    ) -> Result<Basin, BackendError> {
        let r = backend.run(&self.stage(), progress)?;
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
        Ok(Basin {
            x: self.x.1.values(),
            y: self.y.1.values(),
            labels,
            classes,
            attractors,
        })
    }
}
