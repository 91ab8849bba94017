//! The stability verdicts of a branch's points — each the orbit's stated
//! test ([`super::orbit::judge`]: Newton on the dt/2 grid, the multipliers'
//! difference from the dt grid as their error) — run beside the
//! continuation. The next point of a branch depends on the corrected point
//! and its tangent, never on its verdict, so on maps that may run from
//! several threads at once (the f64 reference) each verdict is a task of
//! its own while the branch goes on, and the verdicts are written into the
//! branch when it ends: the same verdicts, computed side by side. Where the
//! maps batch their callers' jobs in rounds (`continue --vary`), verdicts
//! are judged in place, as before.

use super::maps::PeriodMaps;
use super::orbit::{judge, Stability};
use super::steps::Steps;
use crate::model::jacobian::Jacobian;
use crate::model::{Params, State};
use std::sync::Mutex;

/// Which point of a branch a verdict belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Slot {
    /// The branch's point of this index.
    Point(usize),
    /// The point of the bifurcation of this index.
    Bifurcation(usize),
}

/// What a verdict needs: the orbit's fixed point on the dt grid and the
/// monodromy there.
pub(crate) struct Case {
    pub params: Params,
    pub steps: Steps,
    pub period: u32,
    pub state: State,
    pub monodromy: Jacobian,
}

impl Case {
    fn run(&self, maps: &dyn PeriodMaps) -> Stability {
        judge(
            maps,
            &self.params,
            &self.steps,
            self.period,
            &self.state,
            &self.monodromy,
        )
        .map_or(Stability::Undecided, |j| j.stability)
    }
}

/// Where a branch's verdicts are asked for.
pub(crate) trait Judges {
    /// Judges `case` for `slot`, now or as a task.
    fn ask(&self, slot: Slot, case: Case);
}

type Done = Mutex<Vec<(Slot, Stability)>>;

fn record(done: &Done, slot: Slot, stability: Stability) {
    done.lock()
        .unwrap_or_else(|e| e.into_inner())
        .push((slot, stability));
}

/// Judges each case as it is asked for.
struct InPlace<'a> {
    maps: &'a dyn PeriodMaps,
    done: &'a Done,
}

impl Judges for InPlace<'_> {
    fn ask(&self, slot: Slot, case: Case) {
        record(self.done, slot, case.run(self.maps));
    }
}

/// Judges each case as a task of a rayon scope.
struct Tasks<'b, 's> {
    maps: &'s dyn PeriodMaps,
    scope: &'b rayon::Scope<'s>,
    done: &'s Done,
}

impl Judges for Tasks<'_, '_> {
    fn ask(&self, slot: Slot, case: Case) {
        let (maps, done) = (self.maps, self.done);
        self.scope
            .spawn(move |_| record(done, slot, case.run(maps)));
    }
}

/// Runs `trace` with judges for its verdicts (as tasks beside it where
/// `maps` allows, see the module's header); returns what it returned and
/// every verdict asked for, once all are judged.
pub(crate) fn with_judges<T: Send>(
    maps: &dyn PeriodMaps,
    trace: impl FnOnce(&dyn Judges) -> T + Send,
) -> (T, Vec<(Slot, Stability)>) {
    let done = Mutex::new(Vec::new());
    let out = if maps.concurrent() {
        let done = &done;
        rayon::scope(|scope| trace(&Tasks { maps, scope, done }))
    } else {
        trace(&InPlace { maps, done: &done })
    };
    (out, done.into_inner().unwrap_or_else(|e| e.into_inner()))
}
