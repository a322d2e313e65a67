//! Identifiability and uncertainty at the current parameters: the spectrum
//! of the scaled D (sections 3.4-3.5), the standard errors and correlations
//! of the identified parameters (section 4.2, Table 4).

use nalgebra::DMatrix;

use super::{Calibration, StdErrors};
use crate::calibration::jacobian::ScaledJacobian;
use crate::calibration::linalg::LeastSquares;
use crate::calibration::measures::observability_index;

/// Identifiability and uncertainty at the current parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Statistics {
    /// Singular values of the scaled D.
    pub singular_values: Vec<f64>,
    /// Its right singular vectors (columns), in the order of `singular_values`.
    pub v: DMatrix<f64>,
    pub rank: usize,
    pub condition_number: Option<f64>,
    pub observability_index: Option<f64>,
    /// One per model parameter; `None` for parameters not identified, when D
    /// is rank deficient (no truncated pseudo-inverse is ever reported) or when
    /// there are no degrees of freedom left.
    pub std_errors: Vec<Option<f64>>,
    /// Correlation of the identified parameters (identified x identified);
    /// `None` exactly when the standard errors are.
    pub correlation: Option<DMatrix<f64>>,
    /// Why the standard errors are missing, if they are.
    pub std_error_note: Option<&'static str>,
    /// How the standard errors were computed.
    pub std_errors_kind: StdErrors,
    /// χ²/dof under the noise model (`Calibration::chi2_per_dof`).
    pub chi2_per_dof: Option<f64>,
}

/// Why standard errors are missing.
pub const STD_ERRORS_RANK_DEFICIENT: &str =
    "standard errors and correlations are undefined: D is rank deficient (reduce the model)";
pub const STD_ERRORS_NO_DOF: &str = "standard errors are undefined: no degrees of freedom left (3m <= L)";

/// The standard errors (one per model parameter) and the correlations of the
/// identified parameters, or why there are none.
struct Uncertainty {
    std_errors: Vec<Option<f64>>,
    correlation: Option<DMatrix<f64>>,
    note: Option<&'static str>,
}

impl Calibration {
    /// Singular values, conditioning, standard errors and correlations at the
    /// current parameters (computed once per state).
    pub fn statistics(&self) -> &Statistics {
        self.statistics.get_or_init(|| self.compute_statistics())
    }

    fn compute_statistics(&self) -> Statistics {
        // The D of the last step: fitted poses only, weighted as IRLS weighs
        // them; errors in variables whitens it first (see `eiv`).
        let scale = self.loss_scale_at(&self.fit);
        let weights = self.weights_at(&self.fit, scale);
        let mut d = self.jacobian().clone();
        let mut e = self.errors_vector();
        if let Some(noise) = self.eiv_noise() {
            let pass = self.forward_at(super::PassAt::Linearisation);
            e = self.eiv_whiten(noise, &pass, &mut d).0;
        }
        Self::weigh_rows(&mut d, Some(&mut e), &weights);
        let ScaledJacobian { dh, t } = ScaledJacobian::of(d, self.options.scaling, &self.identified, &self.extremal);
        let scores = (self.options.std_errors == StdErrors::Sandwich).then(|| pose_scores(&dh, &e));
        let ls = LeastSquares::spectrum_of(dh);
        let m = self.fit_poses();
        let Uncertainty { std_errors, correlation, note } = self.uncertainty(&ls, &t, &weights, m, scores);
        Statistics {
            observability_index: observability_index(&ls.singular_values, m),
            condition_number: ls.condition_number(),
            rank: ls.rank,
            singular_values: ls.singular_values,
            v: ls.v,
            std_errors,
            correlation,
            std_error_note: note,
            std_errors_kind: self.options.std_errors,
            chi2_per_dof: self.chi2_per_dof(),
        }
    }

    /// e stacked (3m), at the measured inputs.
    fn errors_vector(&self) -> nalgebra::DVector<f64> {
        let errors = &self.fit.errors;
        nalgebra::DVector::from_iterator(3 * errors.len(), errors.iter().flat_map(|e| [e.x, e.y, e.z]))
    }

    /// cov = sigma^2 H (A^T A)^-1 H with A = D H the weighted scaled D of the
    /// `m` fitted poses and sigma^2 the weighted SSR over the 3m - L degrees
    /// of freedom (1 for errors in variables, whose rows are whitened by the
    /// known noise); none while A is rank deficient or no degree is left.
    /// With `scores` (sandwich): H (A^TA)⁻¹ (Σ_p g_p g_p^T) (A^TA)⁻¹ H, g_p =
    /// A_p^T e_p, times the small-sample factor G/(G-1) (N-1)/(N-L) of
    /// clustered errors (G poses, N = 3G rows).
    fn uncertainty(
        &self,
        ls: &LeastSquares,
        t: &[f64],
        weights: &[f64],
        m: usize,
        scores: Option<Vec<nalgebra::DVector<f64>>>,
    ) -> Uncertainty {
        let n = self.identified.len();
        let dof = (3 * m).saturating_sub(n);
        let mut std_errors = vec![None; self.model.n_parameters()];
        if ls.rank < n {
            return Uncertainty { std_errors, correlation: None, note: Some(STD_ERRORS_RANK_DEFICIENT) };
        }
        if dof == 0 {
            return Uncertainty { std_errors, correlation: None, note: Some(STD_ERRORS_NO_DOF) };
        }
        let weighted_ssr: f64 = self.fit.errors.iter().zip(weights).map(|(e, w)| w * e.norm_squared()).sum();
        let mut sigma2 = if self.eiv_noise().is_some() { 1.0 } else { weighted_ssr / dof as f64 };
        // Back in parameter units; A has full rank here. The correlations do
        // not depend on sigma^2.
        let mut c0 = ls.normal_inverse();
        if let Some(scores) = scores {
            let mut meat = DMatrix::zeros(n, n);
            for g in scores.iter().zip(weights).filter(|(_, &w)| w > 0.0).map(|(g, _)| g) {
                meat += g * g.transpose();
            }
            let (g, rows) = (m as f64, 3.0 * m as f64);
            let small_sample = if m > 1 { g / (g - 1.0) * (rows - 1.0) / (rows - n as f64) } else { 1.0 };
            c0 = &c0 * meat * &c0 * small_sample;
            sigma2 = 1.0;
        }
        for r in 0..n {
            for c in 0..n {
                c0[(r, c)] *= t[r] * t[c];
            }
        }
        for (c, &j) in self.identified.iter().enumerate() {
            let v = (sigma2 * c0[(c, c)]).max(0.0).sqrt();
            std_errors[j] = v.is_finite().then_some(v);
        }
        let correlation =
            DMatrix::from_fn(n, n, |r, c| (c0[(r, c)] / (c0[(r, r)] * c0[(c, c)]).sqrt()).clamp(-1.0, 1.0));
        Uncertainty { std_errors, correlation: Some(correlation), note: None }
    }
}

/// g_p = A_p^T e_p for each pose: the pose's score, of which the sandwich's
/// meat is built.
fn pose_scores(a: &DMatrix<f64>, e: &nalgebra::DVector<f64>) -> Vec<nalgebra::DVector<f64>> {
    let m = a.nrows() / 3;
    (0..m).map(|p| a.rows(3 * p, 3).tr_mul(&e.rows(3 * p, 3))).collect()
}
