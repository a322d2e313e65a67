//! Per-pose residuals at the current parameters: error norms, IRLS weights,
//! outliers, and RMS / VAF over the training, test and inlier poses.

use nalgebra::Vector3;
use serde::Serialize;

use super::measures::{rms_error, vaf};
use super::pose_sets::PoseSet;
use super::robust::median;

/// The errors and measurements of the poses that `keep` selects.
fn subset_pair(
    errors: &[Vector3<f64>],
    measured: &[Vector3<f64>],
    keep: impl Fn(usize) -> bool,
) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    (0..errors.len().min(measured.len())).filter(|&p| keep(p)).map(|p| (errors[p], measured[p])).unzip()
}

/// RMS and VAF over a set of poses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SetFit {
    pub poses: usize,
    /// `None` for no poses.
    pub rms_mm: Option<f64>,
    /// `None` for no poses or no variance in their measurements.
    pub vaf_percent: Option<f64>,
}

impl SetFit {
    pub fn of(errors: &[Vector3<f64>], measured: &[Vector3<f64>], keep: impl Fn(usize) -> bool) -> SetFit {
        let (e, y) = subset_pair(errors, measured, keep);
        SetFit { poses: e.len(), rms_mm: rms_error(&e), vaf_percent: vaf(&e, &y) }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Residuals {
    /// ||e_p||, mm, per pose.
    pub norms: Vec<f64>,
    /// The final IRLS weight of each pose (1 for every fitted pose under the
    /// linear loss; 0 for poses held out or excluded).
    pub weights: Vec<f64>,
    /// ||e_p|| > `threshold_mm`, for every pose (held-out and excluded ones too).
    pub outlier: Vec<bool>,
    /// `outlier_factor` times the median error norm of the fitted poses.
    pub threshold_mm: Option<f64>,
    /// The loss scale k at the current parameters (robust losses only).
    pub loss_scale_mm: Option<f64>,
    pub sets: Vec<PoseSet>,
    pub train: SetFit,
    /// `None` without held-out poses.
    pub test: Option<SetFit>,
    /// Fitted poses that are not outliers.
    pub inliers: SetFit,
}

impl Residuals {
    /// The residuals of the errors `errors` (of every pose; `measured` the
    /// measurements, `sets` each pose's role) at IRLS weights `weights` and
    /// loss scale `scale`, the outliers above `outlier_factor` times the
    /// median error norm of the fitted (`Train`) poses.
    /// (`Residuals::of` takes them from a calibration.)
    pub fn new(
        errors: &[Vector3<f64>],
        measured: &[Vector3<f64>],
        sets: Vec<PoseSet>,
        weights: Vec<f64>,
        scale: Option<f64>,
        outlier_factor: f64,
    ) -> Residuals {
        let norms: Vec<f64> = errors.iter().map(|e| e.norm()).collect();
        let in_fit: Vec<bool> = sets.iter().map(|&s| s == PoseSet::Train).collect();
        let threshold_mm = median((0..norms.len()).filter(|&p| in_fit[p]).map(|p| norms[p]))
            .map(|m| outlier_factor * m)
            .filter(|t| t.is_finite());
        let outlier: Vec<bool> = norms.iter().map(|&n| threshold_mm.is_some_and(|t| n > t)).collect();
        let train = SetFit::of(errors, measured, |p| in_fit[p]);
        let test = sets.contains(&PoseSet::Test).then(|| SetFit::of(errors, measured, |p| sets[p] == PoseSet::Test));
        let inliers = SetFit::of(errors, measured, |p| in_fit[p] && !outlier[p]);
        Residuals { norms, weights, outlier, threshold_mm, loss_scale_mm: scale, sets, train, test, inliers }
    }

    /// Indices of the outliers, ascending.
    pub fn outliers(&self) -> Vec<usize> {
        (0..self.outlier.len()).filter(|&p| self.outlier[p]).collect()
    }

    /// The `n` poses of largest error norm, worst first.
    pub fn worst(&self, n: usize) -> Vec<usize> {
        let mut idx: Vec<usize> = (0..self.norms.len()).collect();
        idx.sort_by(|&a, &b| self.norms[b].total_cmp(&self.norms[a]).then(a.cmp(&b)));
        idx.truncate(n);
        idx
    }
}
