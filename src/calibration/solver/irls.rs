//! Iteratively reweighted least squares inside the steps (DESIGN §3, see
//! `robust`): the loss scale, each fitted pose's weight, the robust cost,
//! and the weighing of D's and e's rows.

use nalgebra::{DMatrix, DVector};

use super::{Calibration, Fit};
use crate::calibration::robust::loss_scale;

impl Calibration {
    /// The loss scale k at a fit (see `robust::loss_scale`): mm for least
    /// squares, in σ for errors in variables (it acts on whitened residuals).
    pub fn loss_scale_at(&self, fit: &Fit) -> Option<f64> {
        let norms = fit.pose_cost.iter().zip(&self.in_fit).filter(|(_, &f)| f).map(|(c, _)| c.sqrt());
        // A given k in mm is, for whitened residuals, k / σ_t.
        let given = match self.eiv_noise() {
            Some(noise) => self.options.loss_scale.map(|k| k / noise.position_mm),
            None => self.options.loss_scale,
        };
        loss_scale(self.options.loss, given, norms)
    }

    /// The IRLS weight of each pose at a fit: 0 for poses not fitted.
    pub fn weights_at(&self, fit: &Fit, scale: Option<f64>) -> Vec<f64> {
        let loss = self.options.loss;
        let weight = |c: f64| loss.weight_of_squared(c, scale);
        fit.pose_cost.iter().zip(&self.in_fit).map(|(&c, &f)| if f { weight(c) } else { 0.0 }).collect()
    }

    /// The cost sum_p rho(||e_p||) over the fitted poses at scale k (F = 1/2
    /// sum ||e_p||^2 for the linear loss).
    pub(super) fn cost_at(&self, fit: &Fit, scale: Option<f64>) -> f64 {
        let loss = self.options.loss;
        let fitted = fit.pose_cost.iter().zip(&self.in_fit).filter(|(_, &f)| f);
        fitted.map(|(&c, _)| loss.rho_of_squared(c, scale)).sum()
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
