//! One iteration of the identification loop (section 3.1, DESIGN §3): the
//! linearisation e = (D H)(H^-1 dphi) at the current parameters, then
//! Gauss-Newton's step or the first Levenberg-Marquardt try that does not
//! raise the cost.
//!
//! The D here is not `scaled_jacobian`'s: it is assembled from the kept
//! stacked forward pass (`Calibration::jacobian`), taken out of its cache
//! rather than copied, and its rows weighed (IRLS) before it is scaled.

use nalgebra::{DMatrix, DVector};

use super::linearisation::{Accepted, Linearisation};
use super::{Calibration, Fit, IterationRecord, Method, StopReason};
use crate::calibration::linalg::{normal_equations, LeastSquares};
use crate::calibration::scaling::{scale_columns, scale_factors_of_norms};
use crate::kinematics::Forward;

impl Calibration {
    /// The linear problem at the current parameters: D of the identified
    /// parameters and e, their rows weighed by sqrt(w_p), then D scaled.
    /// Takes D out of its cache: the step replaces the state it belongs to.
    /// Errors in variables: D at q^, whitened, and the reduced errors (see `eiv`).
    fn linearise(&mut self) -> Linearisation {
        if self.corrected.is_some() && self.forward.is_none() {
            self.forward = Some(self.forward_at(super::PassAt::Linearisation).into_owned());
        }
        self.jacobian();
        let mut d = self.jacobian.take().unwrap_or_else(|| DMatrix::zeros(0, 0));
        let (mut e, eiv) = match (self.eiv_noise(), &self.forward) {
            (Some(noise), Some(forward)) => {
                let (e, lin) = self.eiv_whiten(noise, forward, &mut d);
                (e, Some(lin))
            }
            _ => {
                let errors = &self.fit.errors;
                (DVector::from_iterator(3 * errors.len(), errors.iter().flat_map(|e| [e.x, e.y, e.z])), None)
            }
        };
        // IRLS: the weights and the loss scale of this iteration, fixed for its tries.
        let scale = self.loss_scale_at(&self.fit);
        Self::weigh_rows(&mut d, Some(&mut e), &self.weights_at(&self.fit, scale));
        // N = D^TD and g = D^Te in one pass; the scaled problem is H N H, H g.
        let (normal, g) = normal_equations(&d, &e);
        // MINPACK's diag: the column norms of the (weighted) unscaled D.
        let w: Vec<f64> = (0..normal.ncols()).map(|c| normal[(c, c)].max(0.0).sqrt()).collect();
        let t = scale_factors_of_norms(self.options.scaling, &w, &self.identified, &self.extremal);
        let scaled = DMatrix::from_fn(t.len(), t.len(), |r, c| normal[(r, c)] * t[r] * t[c]);
        let gs = DVector::from_iterator(t.len(), g.iter().zip(&t).map(|(g, t)| g * t));
        let ls = match LeastSquares::from_normal(scaled, &gs, d.nrows()) {
            Some(ls) => ls,
            // Ill-conditioned: QR of D H itself.
            None => LeastSquares::new(scale_columns(d, &t), Some(&e)),
        };
        let cost_before = self.cost_at(&self.fit, scale);
        Linearisation { ls, t, w, scale, cost_before, eiv }
    }

    /// The fit at the parameters after a scaled step `x`, from the forward
    /// pass alone (no Jacobian): what a try costs. The pass is left in `pass`
    /// so that an accepted try's D needs no second one.
    /// Errors in variables moves q^ with the step, runs the pass at q^ and
    /// returns q^ too.
    fn try_params(
        &self,
        lin: &Linearisation,
        x: &DVector<f64>,
        pass: &mut Forward,
    ) -> (Vec<f64>, Fit, Option<Vec<f64>>) {
        let mut next = self.params.clone();
        let dphi: Vec<f64> = (0..self.identified.len()).map(|c| lin.t[c] * x[c]).collect();
        for (c, &j) in self.identified.iter().enumerate() {
            next[j] += dphi[c];
        }
        if let (Some(eiv), Some(noise)) = (&lin.eiv, self.eiv_noise()) {
            let q_hat = self.eiv_moved_inputs(eiv, &dphi);
            let trig = self.shifted_trig(&q_hat);
            self.model.forward_into(&next, &q_hat, Some(&trig), pass);
            let fit = self.eiv_fit(noise, &q_hat, pass);
            return (next, fit, Some(q_hat));
        }
        self.model.forward_into(&next, &self.trial.inputs, Some(&self.trig), pass);
        let fit = Fit::from_predicted_in(&self.trial, pass.endpoints(), self.fit_mask());
        (next, fit, None)
    }

    /// The step of this iteration: Gauss-Newton's, or the first
    /// Levenberg-Marquardt try that does not raise the cost (lambda x10 after
    /// each rejection). `None` when `max_rejected_tries` tries were rejected.
    fn accepted_try(&mut self, lin: &Linearisation, pass: &mut Forward) -> Option<Accepted> {
        let ls = &lin.ls;
        let s1 = ls.singular_values[0];
        if self.options.method == Method::GaussNewton {
            let x = ls.solve(0.0);
            let (next, fit, corrected) = self.try_params(lin, &x, pass);
            return Some(Accepted { x, next, fit, damping: None, rejected: 0, corrected });
        }
        let mut lambda = self.lambda.unwrap_or(self.options.damping.max(0.0) * s1 * s1);
        for rejected in 0..self.options.max_rejected_tries.max(1) {
            let x = ls.solve(lambda);
            let (next, fit, corrected) = self.try_params(lin, &x, pass);
            if fit.is_finite() && self.cost_at(&fit, lin.scale) <= lin.cost_before {
                self.lambda = Some((lambda / 10.0).max(s1 * s1 * 1e-16));
                return Some(Accepted { x, next, fit, damping: Some(lambda), rejected, corrected });
            }
            lambda = if lambda > 0.0 { lambda * 10.0 } else { s1 * s1 * 1e-6 };
        }
        None
    }

    /// One iteration. Returns its record, or `None` once the solver has stopped
    /// (see `stop_reason`).
    pub fn step(&mut self) -> Option<&IterationRecord> {
        if self.stop.is_some() {
            return None;
        }
        if self.history.len() >= self.options.max_iterations {
            self.stop = Some(StopReason::IterationCap);
            return None;
        }
        let lin = self.linearise();
        if lin.ls.rank < self.identified.len() {
            self.stop = Some(StopReason::RankDeficient);
            return None;
        }
        // D is built, so the forward pass it came from is free for the tries.
        let mut pass = self.forward.take().unwrap_or_default();
        let Some(mut accepted) = self.accepted_try(&lin, &mut pass) else {
            self.stop = Some(StopReason::Stalled);
            return None;
        };
        if accepted.corrected.is_some() {
            // Reported at the measured inputs; the cost stays the estimator's.
            let pose_cost = std::mem::take(&mut accepted.fit.pose_cost);
            accepted.fit = self.reported_fit(&accepted.next, pose_cost);
        }
        let diverged_at = 1e4 * self.initial_fit.rms_mm.max(1.0);
        let fit = &accepted.fit;
        if !fit.is_finite() || fit.rms_mm > diverged_at || accepted.next.iter().any(|v| !v.is_finite()) {
            self.stop = Some(StopReason::Diverged);
            return None;
        }
        Some(self.take_step(lin, accepted, pass))
    }

    /// Steps until the solver stops or `max` more iterations were taken.
    pub fn run(&mut self, max: usize) -> Option<StopReason> {
        for _ in 0..max {
            if self.step().is_none() {
                break;
            }
        }
        self.stop
    }

    /// Runs to convergence (or the iteration cap).
    pub fn solve(&mut self) -> StopReason {
        self.run(usize::MAX);
        self.stop.unwrap_or(StopReason::IterationCap)
    }
}
