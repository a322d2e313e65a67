//! Errors in variables (DESIGN §5.3): the true inputs q^_p of every pose are
//! unknowns beside the parameters, and the cost is
//! Σ_p ||y_p - f(q^_p, phi)||² / σ_t² + Σ_p Σ_i (q_pi - q^_pi)² / σ_i².
//!
//! Each pose's q^_p touches only that pose's rows, so the step eliminates
//! them pose by pose (a Schur complement of a k x k block). What is left is
//! a 3m x L least-squares problem like the paper's, its rows whitened by the
//! pose's covariance C_p = σ_t² I + J_p Σ J_p^T (Woodbury), so the same QR,
//! scaling, damping and statistics serve both estimators, and an iteration
//! costs O(m). With the step dphi known, each pose's q^ follows in closed form.

use nalgebra::{DMatrix, DVector, Vector3};

use super::{Calibration, Fit};
use crate::calibration::noise_model::NoiseModel;
use crate::kinematics::Forward;

/// G⁻¹ of a 3 x 3 SPD C = G G^T (Cholesky, G lower), written out: it runs
/// once per pose and iteration, where nalgebra's generic one cost a third
/// of an EIV solve.
struct Whitening {
    /// G⁻¹, lower triangular, row-major: [a, 0, 0; b, c, 0; d, f, h].
    inv: [f64; 6],
}

impl Whitening {
    fn of(m: &nalgebra::Matrix3<f64>) -> Option<Whitening> {
        let l00 = m[(0, 0)].sqrt();
        let l10 = m[(1, 0)] / l00;
        let l20 = m[(2, 0)] / l00;
        let l11 = (m[(1, 1)] - l10 * l10).sqrt();
        let l21 = (m[(2, 1)] - l20 * l10) / l11;
        let l22 = (m[(2, 2)] - l20 * l20 - l21 * l21).sqrt();
        if !(l00 > 0.0 && l11 > 0.0 && l22 > 0.0 && l22.is_finite() && l21.is_finite()) {
            return None;
        }
        // Forward substitution on the identity.
        let (a, c, h) = (1.0 / l00, 1.0 / l11, 1.0 / l22);
        let b = -l10 * a * c;
        let d = -(l20 * a + l21 * b) * h;
        let f = -l21 * c * h;
        Some(Whitening { inv: [a, b, c, d, f, h] })
    }
    /// G⁻¹ v.
    #[inline(always)]
    fn apply(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let [a, b, c, d, f, h] = self.inv;
        Vector3::new(a * v.x, b * v.x + c * v.y, d * v.x + f * v.y + h * v.z)
    }
    /// C⁻¹ v = G⁻^T G⁻¹ v.
    #[inline(always)]
    fn solve(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let [a, b, c, d, f, h] = self.inv;
        let w = self.apply(v);
        Vector3::new(a * w.x + b * w.y + d * w.z, c * w.y + f * w.z, h * w.z)
    }
}

/// What an iteration's tries need to move q^ with the step: for each pose,
/// q^'_p = anchor_p - B_p dphi (dphi unscaled).
pub(super) struct EivLinear {
    /// q_p + K_p ẽ_p, m x k.
    anchor: Vec<f64>,
    /// K_p D_p for the noisy inputs, m x noisy x L (row-major per pose),
    /// K_p = Σ J_p^T C_p⁻¹; an exact input's row is zero and not stored.
    gain_d: Vec<f64>,
    /// The inputs with σ > 0, ascending.
    noisy: Vec<usize>,
}

impl Calibration {
    /// Whitens D (of the identified parameters, at q^) in place, pose by
    /// pose, and returns the whitened reduced errors ẽ_p = y_p - f(q^_p) -
    /// J_p (q_p - q^_p), with what the tries need. `forward` is the pass at
    /// the current parameters and q^.
    pub(super) fn eiv_whiten(
        &self,
        noise: &NoiseModel,
        forward: &Forward,
        d: &mut DMatrix<f64>,
    ) -> (DVector<f64>, EivLinear) {
        let (k, l) = (self.model.n_inputs(), d.ncols());
        let m = self.trial.len();
        let rows = 3 * m;
        let q = &self.trial.inputs;
        let q_hat = self.linearisation_inputs();
        let jq = self.model.input_jacobian_from_forward(&self.params, forward);
        let ends = forward.endpoints();
        let mut e = DVector::zeros(rows);
        let noisy: Vec<usize> = (0..k).filter(|&i| noise.input_rad[i] > 0.0).collect();
        let mut anchor = q.to_vec();
        let mut gain_d = vec![0.0; m * noisy.len() * l];
        let data = d.as_mut_slice();
        let mut block = vec![Vector3::zeros(); l];
        for p in 0..m {
            let j = &jq[p * k * 3..(p + 1) * k * 3];
            let col = |i: usize| Vector3::new(j[3 * i], j[3 * i + 1], j[3 * i + 2]);
            let mut et = self.trial.measured[p] - ends[p];
            for i in 0..k {
                et -= col(i) * (q[p * k + i] - q_hat[p * k + i]);
            }
            // σ_t > 0 makes C SPD; only a non-finite J fails, and then the
            // pose's rows are left out (zero) rather than mixed in unwhitened.
            let Some(white) = Whitening::of(&noise.pose_covariance(j)) else {
                for c in 0..l {
                    data[c * rows + 3 * p..c * rows + 3 * p + 3].fill(0.0);
                }
                continue;
            };
            // The pose's 3 x L block of D, gathered once from its L columns.
            for (c, b) in block.iter_mut().enumerate() {
                *b = Vector3::from_column_slice(&data[c * rows + 3 * p..c * rows + 3 * p + 3]);
            }
            for (a, &i) in noisy.iter().enumerate() {
                // K_p's row i: σ_i² J_i^T C⁻¹.
                let gain = white.solve(&col(i)) * noise.input_rad[i].powi(2);
                anchor[p * k + i] += gain.dot(&et);
                let row = &mut gain_d[(p * noisy.len() + a) * l..(p * noisy.len() + a + 1) * l];
                for (g, b) in row.iter_mut().zip(block.iter()) {
                    *g = gain.dot(b);
                }
            }
            for (c, b) in block.iter().enumerate() {
                data[c * rows + 3 * p..c * rows + 3 * p + 3].copy_from_slice(white.apply(b).as_slice());
            }
            e.rows_mut(3 * p, 3).copy_from(&white.apply(&et));
        }
        (e, EivLinear { anchor, gain_d, noisy })
    }

    /// The q^ after an unscaled step `dphi`.
    pub(super) fn eiv_moved_inputs(&self, lin: &EivLinear, dphi: &[f64]) -> Vec<f64> {
        let (l, n) = (dphi.len().max(1), lin.noisy.len());
        let k = self.model.n_inputs();
        let mut q_hat = lin.anchor.clone();
        if n == 0 {
            return q_hat;
        }
        for (pose, rows) in q_hat.chunks_exact_mut(k).zip(lin.gain_d.chunks_exact(n * l)) {
            for (&i, row) in lin.noisy.iter().zip(rows.chunks_exact(l)) {
                pose[i] -= row.iter().zip(dphi).map(|(g, x)| g * x).sum::<f64>();
            }
        }
        q_hat
    }

    /// (sin, cos) of q^ from the measured inputs' (`trig`) and the small
    /// corrections d = q^ - q: sin(q + d) = sin q cos d + cos q sin d, with
    /// the series of d to d^9 (an error below 3e-19 for |d| <= 0.1 rad; larger
    /// corrections take `sin_cos`). A try's pass would otherwise spend a
    /// tenth of an EIV solve in `sin_cos`.
    pub(super) fn shifted_trig(&self, q_hat: &[f64]) -> Vec<(f64, f64)> {
        let q = &self.trial.inputs;
        self.trig
            .iter()
            .zip(q.iter().zip(q_hat))
            .map(|(&(s, c), (&a, &b))| {
                let d = b - a;
                if d == 0.0 {
                    return (s, c);
                }
                if d.abs() > 0.1 {
                    return b.sin_cos();
                }
                let d2 = d * d;
                let sin_d = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0 * (1.0 - d2 / 72.0))));
                let cos_d =
                    1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0 * (1.0 - d2 / 90.0))));
                (s * cos_d + c * sin_d, c * cos_d - s * sin_d)
            })
            .collect()
    }

    /// The fit at parameters `params` and inputs `q_hat`, whose endpoints are
    /// `pass`'s: errors at q^ and the EIV pose cost (see `Fit::pose_cost`).
    /// A try needs only the cost: `rms_mm` is that of these errors, and the
    /// VAF is left out (the accepted try's fit is `reported_fit`).
    pub(super) fn eiv_fit(&self, noise: &NoiseModel, q_hat: &[f64], pass: &Forward) -> Fit {
        let predicted = pass.endpoints();
        let errors: Vec<nalgebra::Vector3<f64>> =
            self.trial.measured.iter().zip(&predicted).map(|(y, f)| y - f).collect();
        let k = self.model.n_inputs();
        let st2 = noise.position_mm.powi(2);
        let q = &self.trial.inputs;
        let inv_s2: Vec<f64> = noise.input_rad.iter().map(|s| if *s > 0.0 { 1.0 / (s * s) } else { 0.0 }).collect();
        let pose_cost: Vec<f64> = errors
            .iter()
            .enumerate()
            .map(|(p, e)| {
                let input_term: f64 = (0..k).map(|i| (q[p * k + i] - q_hat[p * k + i]).powi(2) * inv_s2[i]).sum();
                e.norm_squared() / st2 + input_term
            })
            .collect();
        let sum: f64 = self.in_fit.iter().zip(&errors).filter(|(&f, _)| f).map(|(_, e)| e.norm_squared()).sum();
        let rms_mm = (sum / self.fit_poses().max(1) as f64).sqrt();
        Fit { errors, predicted, rms_mm, vaf_percent: None, pose_cost }
    }

    /// The fit reported for parameters `params`: errors, RMS and VAF at the
    /// measured inputs (what the calibrated model predicts from the glove),
    /// with the estimator's own `pose_cost`.
    pub(super) fn reported_fit(&self, params: &[f64], pose_cost: Vec<f64>) -> Fit {
        // A kept buffer: a fresh 300 kB pass each iteration cost page faults.
        let mut pass = self.scratch.borrow_mut();
        self.model.forward_into(params, &self.trial.inputs, Some(&self.trig), &mut pass);
        let mut fit = Fit::from_predicted_in(&self.trial, pass.endpoints(), self.fit_mask());
        fit.pose_cost = pose_cost;
        fit
    }

    /// Each pose's input corrections q^ - q (row-major as the trial's
    /// inputs), errors in variables only.
    pub fn input_corrections(&self) -> Option<Vec<f64>> {
        let q_hat = self.corrected.as_ref()?;
        Some(q_hat.iter().zip(&self.trial.inputs).map(|(a, b)| a - b).collect())
    }

    /// The squared Mahalanobis distance of every pose's error at the measured
    /// inputs under its own covariance σ_t² I + J_q Σ J_q^T (J_q at the
    /// measured inputs); `None` without a noise model.
    pub fn noise_distances_squared(&self) -> Option<Vec<f64>> {
        let noise = self.noise_model()?;
        let k = self.model.n_inputs();
        let pass = self.forward_at(super::PassAt::Measured);
        let jq = self.model.input_jacobian_from_forward(&self.params, &pass);
        let errors = &self.fit.errors;
        Some(
            (0..errors.len()).map(|p| noise.mahalanobis_squared(&errors[p], &jq[p * k * 3..(p + 1) * k * 3])).collect(),
        )
    }

    /// χ²/dof: the weighted cost over the fitted poses' 3m - L degrees of
    /// freedom; about 1 when the noise model is right. Errors in variables:
    /// the minimised cost; least squares given a noise model: the squared
    /// Mahalanobis distances. `None` without a noise model or a degree left.
    pub fn chi2_per_dof(&self) -> Option<f64> {
        let dof = (3 * self.fit_poses()).checked_sub(self.identified.len()).filter(|&d| d > 0)? as f64;
        let sum: f64 = if self.corrected.is_some() {
            self.fit.pose_cost.iter().zip(&self.in_fit).filter(|(_, &f)| f).map(|(c, _)| c).sum()
        } else {
            let d2 = self.noise_distances_squared()?;
            d2.iter().zip(&self.in_fit).filter(|(_, &f)| f).map(|(c, _)| c).sum()
        };
        let chi2 = sum / dof;
        chi2.is_finite().then_some(chi2)
    }
}

/// χ²/dof outside this range says the noise model is wrong: for hundreds of
/// degrees of freedom a right one lies within a few percent of 1.
pub const CHI2_PER_DOF_PLAUSIBLE: (f64, f64) = (0.5, 2.0);

impl Calibration {
    /// A warning when χ²/dof is far from 1 (`CHI2_PER_DOF_PLAUSIBLE`): the
    /// noise model is wrong, and so are the EIV weights and standard errors.
    pub fn noise_model_warning(&self) -> Option<String> {
        // From the statistics, cached per state: the app asks every frame.
        let chi2 = self.statistics().chi2_per_dof?;
        let (lo, hi) = CHI2_PER_DOF_PLAUSIBLE;
        let which = if chi2 > hi {
            "too small: the errors are larger than it allows (or the model misses something)"
        } else if chi2 < lo {
            "too large: the errors are smaller than it says (are the angles noise-free?)"
        } else {
            return None;
        };
        Some(format!("χ²/dof = {chi2:.3}, far from 1: the noise model looks {which}"))
    }
}
