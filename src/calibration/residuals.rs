//! Per-pose residuals at the current parameters: error norms, IRLS weights,
//! outliers, and RMS / VAF over the training, test and inlier poses.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::measures::{rms_error, vaf};
use super::pose_sets::PoseSet;
use super::robust::{median, OUTLIER_FACTOR};
use crate::settings::{above, names, DefaultValue as D, Range, Setting};

/// The outlier settings: the median rule's factor and the rule.
pub static OUTLIER_SETTINGS: [&Setting; 2] = [&OUTLIER_FACTOR_SETTING, &OUTLIER_RULE];

pub static OUTLIER_FACTOR_SETTING: Setting = Setting {
    key: "outlier_factor",
    flag: "outlier-factor",
    default: D::Number(OUTLIER_FACTOR),
    range: above(0.0),
    unit: "",
    help: "Outliers: poses whose error norm exceeds this times the median pose error norm.",
};
pub static OUTLIER_RULE: Setting = Setting {
    key: "outlier_rule",
    flag: "outlier-rule",
    default: D::Unset,
    range: Range::Choice(names::<OutlierRule>),
    unit: "",
    help: "Outlier rule (default: noise-model when there is a noise model, else median).",
};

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

/// Which poses are outliers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OutlierRule {
    /// Error norm above `outlier_factor` times the median one.
    #[serde(rename = "median")]
    Median,
    /// Squared Mahalanobis distance under the pose's own covariance above the
    /// χ²₃ quantile at a 0.1 % family-wise false-alarm rate.
    #[serde(rename = "noise_model")]
    NoiseModel,
}

impl OutlierRule {
    pub const ALL: [OutlierRule; 2] = [OutlierRule::Median, OutlierRule::NoiseModel];
    pub fn name(self) -> &'static str {
        match self {
            OutlierRule::Median => "median",
            OutlierRule::NoiseModel => "noise_model",
        }
    }
    pub fn label(self) -> &'static str {
        match self {
            OutlierRule::Median => "x median",
            OutlierRule::NoiseModel => "noise model (0.1 % family-wise)",
        }
    }
}

crate::names::named!(OutlierRule, "outlier rule", label);

/// How `Residuals::new` finds outliers.
#[derive(Debug, Clone, PartialEq)]
pub enum OutlierTest {
    /// Error norm above `factor` times the median one of the fitted poses.
    Median { factor: f64 },
    /// Squared Mahalanobis distance of each pose (every pose) above a threshold.
    NoiseModel { distances_squared: Vec<f64>, threshold_squared: f64 },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Residuals {
    /// ||e_p||, mm, per pose.
    pub norms: Vec<f64>,
    /// The final IRLS weight of each pose (1 for every fitted pose under the
    /// linear loss; 0 for poses held out or excluded).
    pub weights: Vec<f64>,
    /// Above the outlier rule's threshold, for every pose (held-out and
    /// excluded ones too).
    pub outlier: Vec<bool>,
    pub rule: OutlierRule,
    /// The median rule's threshold: `outlier_factor` times the median error
    /// norm of the fitted poses (`None` under the noise-model rule).
    pub threshold_mm: Option<f64>,
    /// The noise-model rule: each pose's Mahalanobis distance sqrt(e^TC⁻¹e)
    /// under its own covariance, and the threshold (both in σ).
    pub distances: Option<Vec<f64>>,
    pub distance_threshold: Option<f64>,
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
    /// loss scale `scale`, the outliers by `test`.
    /// (`Residuals::of` takes them from a calibration.)
    pub fn new(
        errors: &[Vector3<f64>],
        measured: &[Vector3<f64>],
        sets: Vec<PoseSet>,
        weights: Vec<f64>,
        scale: Option<f64>,
        test: OutlierTest,
    ) -> Residuals {
        let norms: Vec<f64> = errors.iter().map(|e| e.norm()).collect();
        let in_fit: Vec<bool> = sets.iter().map(|&s| s == PoseSet::Train).collect();
        let (rule, threshold_mm, distances, distance_threshold, outlier) = match test {
            OutlierTest::Median { factor } => {
                let threshold = median((0..norms.len()).filter(|&p| in_fit[p]).map(|p| norms[p]))
                    .map(|m| factor * m)
                    .filter(|t| t.is_finite());
                let outlier: Vec<bool> = norms.iter().map(|&n| threshold.is_some_and(|t| n > t)).collect();
                (OutlierRule::Median, threshold, None, None, outlier)
            }
            OutlierTest::NoiseModel { distances_squared, threshold_squared } => {
                let outlier: Vec<bool> = distances_squared.iter().map(|&d| d > threshold_squared).collect();
                let d: Vec<f64> = distances_squared.iter().map(|d| d.sqrt()).collect();
                (OutlierRule::NoiseModel, None, Some(d), Some(threshold_squared.sqrt()), outlier)
            }
        };
        let train = SetFit::of(errors, measured, |p| in_fit[p]);
        let held = sets.contains(&PoseSet::Test).then(|| SetFit::of(errors, measured, |p| sets[p] == PoseSet::Test));
        let inliers = SetFit::of(errors, measured, |p| in_fit[p] && !outlier[p]);
        Residuals {
            norms,
            weights,
            outlier,
            rule,
            threshold_mm,
            distances,
            distance_threshold,
            loss_scale_mm: scale,
            sets,
            train,
            test: held,
            inliers,
        }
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
