//! *Reduce model* as a walk through Table 3 (section 3.4): one row per click,
//! Back undoes a row, and the walk is dropped when the problem changes.

use super::AppState;
use crate::calibration::{model_reduction, Options, Reduction, Scaling, WELL_CONDITIONED};

/// The Table 3 walk of the last *Reduce model*, valid for one problem.
pub(super) struct ReductionWalk {
    reduction: Reduction,
    /// The problem (trial, initial values, identified set) it was made for.
    problem_revision: u64,
    /// Walkthrough: how many of Table 3's rows are applied (the eliminations,
    /// then the scaling row).
    shown: usize,
    /// The scaling in force before the walk: Back from the scaling row restores it.
    scaling_before: Scaling,
}

impl AppState {
    /// The Table 3 log, while it still describes the current problem.
    pub fn reduction(&self) -> Option<&Reduction> {
        self.reduction.walk.as_ref().filter(|r| r.problem_revision == self.cal.problem_revision()).map(|r| &r.reduction)
    }

    /// Table 3 in one go: reduce from the planar start set, identify what is
    /// left and select extremal scaling (the walkthrough's last row).
    pub fn reduce_model(&mut self) {
        let scaling = self.take_reduction().map_or(self.cal.options().scaling, |l| l.scaling_before);
        let r = self.compute_reduction();
        let all = r.steps.len() + 1;
        self.apply_reduction(r, all, scaling);
    }

    /// The walkthrough's next row: one more parameter removed (and identified
    /// no more), or at the end the extremal scaling. A first click, or one
    /// after the problem changed, starts from the planar start set.
    pub fn reduction_forward(&mut self) {
        let (r, shown, scaling) = match self.take_reduction() {
            Some(log) => (log.reduction, log.shown + 1, log.scaling_before),
            None => (self.compute_reduction(), 1, self.cal.options().scaling),
        };
        let shown = shown.min(r.steps.len() + 1);
        self.apply_reduction(r, shown, scaling);
    }

    /// Undoes the walkthrough's last row (the scaling row too).
    pub fn reduction_back(&mut self) {
        if let Some(log) = self.take_reduction() {
            let shown = log.shown.saturating_sub(1);
            self.apply_reduction(log.reduction, shown, log.scaling_before);
        }
    }

    /// The walkthrough: the reduction and how many rows are applied, while it
    /// still describes the current problem.
    pub fn reduction_walk(&self) -> Option<(&Reduction, usize)> {
        self.reduction
            .walk
            .as_ref()
            .filter(|r| r.problem_revision == self.cal.problem_revision())
            .map(|r| (&r.reduction, r.shown))
    }

    fn take_reduction(&mut self) -> Option<ReductionWalk> {
        self.reduction.walk.take().filter(|r| r.problem_revision == self.cal.problem_revision())
    }

    /// Table 3's walk for the current trial and rule, from the planar set.
    pub fn compute_reduction(&self) -> crate::calibration::Reduction {
        let model = self.model();
        model_reduction(
            model,
            self.cal.initial_parameters(),
            self.trial(),
            &model.planar_parameters(),
            WELL_CONDITIONED,
            self.reduction.rule,
        )
    }

    /// Identifies the start set less the first `shown` eliminations; past the
    /// last one, extremal scaling is selected too (Table 3's last row), and
    /// before it the scaling of before the walk. A row that cannot be
    /// applied (its set is refused) is not logged.
    fn apply_reduction(&mut self, r: Reduction, shown: usize, scaling_before: Scaling) {
        let removed: Vec<usize> = r.steps.iter().take(shown).map(|s| s.removed_index).collect();
        let identified: Vec<usize> = r.start.iter().copied().filter(|j| !removed.contains(j)).collect();
        let initial = self.cal.initial_parameters().to_vec();
        let before = self.cal.problem_revision();
        self.set_problem(initial, identified.clone());
        if self.cal.problem_revision() == before && self.cal.identified() != identified {
            return;
        }
        let scaling = if shown > r.steps.len() { Scaling::Extremal } else { scaling_before };
        self.set_options(Options { scaling, ..*self.cal.options() });
        self.reduction.walk =
            Some(ReductionWalk { reduction: r, problem_revision: self.cal.problem_revision(), shown, scaling_before });
    }
}
