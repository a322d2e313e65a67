//! *Select poses*: a pose selection on the scaled D at the initial estimate,
//! the Fig. 7 curve of its criterion against K, and a fit on the selection.

use super::AppState;
use crate::calibration::{min_poses, pose_counts, select_for_trial, Criterion, Scaling, Selection};

/// A pose selection and the Fig. 7 curve of its criterion against K, valid for one problem.
pub struct PoseSelection {
    pub selection: Selection,
    /// (K, criterion of the selected K poses) for Fig. 7.
    pub by_k: Vec<(usize, Option<f64>)>,
    /// The seed of the random subsets it was compared with.
    pub seed: u64,
    problem_revision: u64,
    scaling: Scaling,
}

/// The most poses the Fig. 7 curve of selected sets goes up to (each K is one selection).
const SELECTION_CURVE_MAX_K: usize = 120;
/// The seed of the random K-subsets a selection is compared with (`select --seed`'s default).
pub const SELECTION_SEED: u64 = 1;

impl AppState {
    /// Selects `select_k` poses by `select_criterion` on the scaled D at the
    /// initial estimate, and the Fig. 7 curve of the criterion against K.
    pub fn select_poses(&mut self) {
        let cal = &self.cal;
        let scaling = cal.options().scaling;
        let select = |k: usize| self.selection_of(k, self.select.criterion);
        let result = select(self.select.k).map(|selection| {
            let m = cal.trial().len();
            let k_min = min_poses(cal.identified().len());
            let ks = pose_counts(m, cal.identified().len());
            let by_k = std::iter::once(k_min)
                .chain(ks.into_iter().filter(|&k| k > k_min && k <= SELECTION_CURVE_MAX_K.min(m)))
                .map(|k| (k, select(k).ok().and_then(|s| s.value)))
                .collect();
            PoseSelection { selection, by_k, seed: SELECTION_SEED, problem_revision: cal.problem_revision(), scaling }
        });
        if let Ok(selection) = self.keep_error(result) {
            self.select.last = Some(selection);
        }
    }

    /// K poses of the loaded trial selected by `criterion` on the scaled D at
    /// the initial estimate, against random sets of the app's seed.
    pub fn selection_of(&self, k: usize, criterion: Criterion) -> crate::Result<Selection> {
        let cal = &self.cal;
        let (model, initial, scaling) = (cal.model(), cal.initial_parameters(), cal.options().scaling);
        select_for_trial(model, initial, cal.trial(), cal.identified(), scaling, k, criterion, SELECTION_SEED)
    }

    /// The last pose selection, while it still describes the current problem and scaling.
    pub fn pose_selection(&self) -> Option<&Selection> {
        self.pose_selection_state().map(|s| &s.selection)
    }

    pub fn pose_selection_state(&self) -> Option<&PoseSelection> {
        self.select
            .last
            .as_ref()
            .filter(|s| s.problem_revision == self.cal.problem_revision() && s.scaling == self.cal.options().scaling)
    }

    /// Fits the selected poses only (the rest become test poses) and runs to convergence.
    pub fn calibrate_on_selection(&mut self) {
        let Some(poses) = self.pose_selection().map(|s| s.poses.clone()) else { return };
        self.running = false;
        let result = self.cal.set_selection(Some(&poses));
        if self.keep_error(result).is_ok() {
            self.cal.solve();
        }
    }
}
