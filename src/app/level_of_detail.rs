//! How much of a big trial the 3D view draws: a trace through at most
//! `MAX_TRACE_POINTS` poses, and at most `MARKER_BUDGET` marked poses of
//! each kind, the legend saying how many there are.

use super::session::AppState;
use crate::calibration::PoseSet;

/// Most points of a drawn 3D trace: a longer trial is drawn through every
/// k-th pose (at 100 000 poses, 4000 points show the same curve).
pub const MAX_TRACE_POINTS: usize = 4000;
/// Most poses of each kind (outlier, excluded, held out) the 3D view marks:
/// hundreds of spheres would hide the trace they mark.
pub const MARKER_BUDGET: usize = 150;

/// The poses a trace of an n-pose trial is drawn through: all, or every
/// k-th and the last.
pub fn trace_poses(n: usize) -> Vec<usize> {
    let step = n.div_ceil(MAX_TRACE_POINTS).max(1);
    let mut poses: Vec<usize> = (0..n).step_by(step).collect();
    if n > 0 && poses.last() != Some(&(n - 1)) {
        poses.push(n - 1);
    }
    poses
}

/// The glove inputs of `poses`, one row after another.
pub fn inputs_at(state: &AppState, poses: &[usize]) -> Vec<f64> {
    poses.iter().flat_map(|&q| state.trial().pose(q).iter().copied()).collect()
}

/// The poses of one kind the 3D view marks: at most `MARKER_BUDGET`, evenly
/// spread over all of them, and how many there are.
pub struct Marked {
    pub poses: Vec<usize>,
    pub total: usize,
}

impl Marked {
    fn of(all: Vec<usize>) -> Marked {
        let total = all.len();
        let poses = if total <= MARKER_BUDGET {
            all
        } else {
            (0..MARKER_BUDGET).map(|k| all[k * total / MARKER_BUDGET]).collect()
        };
        Marked { poses, total }
    }
}

/// The outlying, excluded and held-out poses to mark, in that order.
pub fn marked_poses(state: &AppState) -> [Marked; 3] {
    let res = state.cal.residuals();
    let n = res.sets.len();
    let of = |keep: &dyn Fn(usize) -> bool| Marked::of((0..n).filter(|&q| keep(q)).collect());
    [
        of(&|q| res.outlier[q]),
        of(&|q| !res.outlier[q] && res.sets[q] == PoseSet::Excluded),
        of(&|q| !res.outlier[q] && res.sets[q] == PoseSet::Test),
    ]
}
