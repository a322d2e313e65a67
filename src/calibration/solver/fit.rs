//! The fit at one parameter vector: each pose's error e_p = y_p - f(q_p, phi)
//! (section 3.1) and the RMS and VAF of the fitted poses (section 4.2).

use nalgebra::Vector3;

use crate::calibration::measures::{rms_error, vaf};
use crate::calibration::residuals::SetFit;
use crate::kinematics::Model;
use crate::trial::Trial;

/// Errors and fit at one parameter vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// measured - predicted, per pose (every pose of the trial), mm.
    pub errors: Vec<Vector3<f64>>,
    pub predicted: Vec<Vector3<f64>>,
    /// RMS error over the fitted poses, mm; not finite only when the
    /// endpoints are not (never reported).
    pub rms_mm: f64,
    /// Over the fitted poses; `None` when their measurements have no variance.
    pub vaf_percent: Option<f64>,
    /// What the estimator minimises, per pose (every pose): ||e_p||^2, mm^2,
    /// for least squares; for errors in variables the whitened squared
    /// residual of both variables, ||y_p - f(q^_p)||^2 / σ_t^2 +
    /// Σ_i (q_pi - q^_pi)^2 / σ_i^2 (DESIGN §5.3), while `errors` stay those
    /// at the measured inputs.
    pub pose_cost: Vec<f64>,
}

impl Fit {
    pub fn new(model: &Model, params: &[f64], trial: &Trial) -> Fit {
        Fit::from_predicted(trial, model.endpoints(params, &trial.inputs))
    }

    /// The fit of endpoints already computed (e.g. alongside a Jacobian).
    pub fn from_predicted(trial: &Trial, predicted: Vec<Vector3<f64>>) -> Fit {
        Fit::from_predicted_in(trial, predicted, None)
    }

    /// As `from_predicted`, with RMS and VAF over the poses where `in_fit` is
    /// true (all poses for `None`).
    pub fn from_predicted_in(trial: &Trial, predicted: Vec<Vector3<f64>>, in_fit: Option<&[bool]>) -> Fit {
        let errors: Vec<Vector3<f64>> = trial.measured.iter().zip(&predicted).map(|(y, x)| y - x).collect();
        let (rms_mm, vaf_percent) = match in_fit {
            None => (rms_error(&errors).unwrap_or(f64::NAN), vaf(&errors, &trial.measured)),
            Some(mask) => {
                let fitted = SetFit::of(&errors, &trial.measured, |p| mask[p]);
                (fitted.rms_mm.unwrap_or(f64::NAN), fitted.vaf_percent)
            }
        };
        let pose_cost = errors.iter().map(|e| e.norm_squared()).collect();
        Fit { errors, predicted, rms_mm, vaf_percent, pose_cost }
    }

    /// The estimator's cost F = 1/2 sum of `pose_cost` (least squares:
    /// 1/2 sum ||e_p||^2).
    pub fn cost(&self) -> f64 {
        0.5 * self.pose_cost.iter().sum::<f64>()
    }

    pub fn is_finite(&self) -> bool {
        self.rms_mm.is_finite()
            && self.errors.iter().all(|e| e.iter().all(|x| x.is_finite()))
            && self.pose_cost.iter().all(|c| c.is_finite())
    }
}
