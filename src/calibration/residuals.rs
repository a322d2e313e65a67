//! Per-pose residuals at the current parameters: error norms, IRLS weights,
//! outliers, and RMS / VAF over the training, test and inlier poses.

use nalgebra::Vector3;
use serde::Serialize;

use super::measures::{rms_error, vaf};
use super::pose_sets::PoseSet;
use super::robust::median;
use super::solver::{subset_pair, Calibration};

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
    pub fn of(cal: &Calibration) -> Residuals {
        let fit = cal.fit();
        let measured = &cal.trial().measured;
        let norms: Vec<f64> = fit.errors.iter().map(|e| e.norm()).collect();
        let sets: Vec<PoseSet> = (0..norms.len()).map(|p| cal.pose_set(p)).collect();
        let in_fit = cal.in_fit();
        let scale = cal.loss_scale_at(fit);
        let weights = cal.weights_at(fit, scale);
        let threshold_mm = median((0..norms.len()).filter(|&p| in_fit[p]).map(|p| norms[p]))
            .map(|m| cal.options().outlier_factor * m)
            .filter(|t| t.is_finite());
        let outlier: Vec<bool> = norms.iter().map(|&n| threshold_mm.is_some_and(|t| n > t)).collect();
        let train = SetFit::of(&fit.errors, measured, |p| in_fit[p]);
        let test =
            sets.contains(&PoseSet::Test).then(|| SetFit::of(&fit.errors, measured, |p| sets[p] == PoseSet::Test));
        let inliers = SetFit::of(&fit.errors, measured, |p| in_fit[p] && !outlier[p]);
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
