//! Iteratively reweighted least squares inside the steps (DESIGN §3, see
//! `robust`): the loss scale, each fitted pose's weight, the robust cost,
//! and the weighing of D's and e's rows.

use nalgebra::{DMatrix, DVector, Vector3};

use super::{Calibration, Fit};
use crate::calibration::robust::loss_scale;

impl Calibration {
    /// The loss scale k at a fit (see `robust::loss_scale`).
    pub fn loss_scale_at(&self, fit: &Fit) -> Option<f64> {
        let norms = fit.errors.iter().zip(&self.in_fit).filter(|(_, &f)| f).map(|(e, _)| e.norm());
        loss_scale(self.options.loss, self.options.loss_scale, norms)
    }

    /// The IRLS weight of each pose at a fit: 0 for poses not fitted.
    pub fn weights_at(&self, fit: &Fit, scale: Option<f64>) -> Vec<f64> {
        let loss = self.options.loss;
        let weight = |e: &Vector3<f64>| loss.weight_of_squared(e.norm_squared(), scale);
        fit.errors.iter().zip(&self.in_fit).map(|(e, &f)| if f { weight(e) } else { 0.0 }).collect()
    }

    /// The cost sum_p rho(||e_p||) over the fitted poses at scale k (F = 1/2
    /// sum ||e_p||^2 for the linear loss).
    pub(super) fn cost_at(&self, fit: &Fit, scale: Option<f64>) -> f64 {
        let loss = self.options.loss;
        let fitted = fit.errors.iter().zip(&self.in_fit).filter(|(_, &f)| f);
        fitted.map(|(e, _)| loss.rho_of_squared(e.norm_squared(), scale)).sum()
    }

    /// Rows 3p..3p+3 of `d` and `e` times sqrt(w_p); nothing when every weight is 1.
    pub(super) fn weigh_rows(d: &mut DMatrix<f64>, e: Option<&mut DVector<f64>>, weights: &[f64]) {
        if weights.iter().all(|&w| w == 1.0) {
            return;
        }
        let roots: Vec<f64> = weights.iter().map(|w| w.sqrt()).collect();
        for mut col in d.column_iter_mut() {
            for (p, r) in roots.iter().enumerate() {
                for k in 0..3 {
                    col[3 * p + k] *= r;
                }
            }
        }
        if let Some(e) = e {
            for (p, r) in roots.iter().enumerate() {
                for k in 0..3 {
                    e[3 * p + k] *= r;
                }
            }
        }
    }
}
