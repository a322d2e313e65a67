//! The convergence history: what each accepted step did (a row of the
//! history) and the convergence test that ends the loop (MINPACK's
//! scale-free test, DESIGN §3).

use std::cell::OnceCell;

use serde::Serialize;

use super::linearisation::{Accepted, Linearisation};
use super::{next_revision, Calibration, StopReason};
use crate::kinematics::Forward;

/// What one iteration did (a row of the convergence history).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationRecord {
    pub iteration: usize,
    /// All model parameters after the step.
    pub parameters: Vec<f64>,
    /// RMS over the fitted poses.
    pub rms_mm: f64,
    pub vaf_percent: Option<f64>,
    /// RMS over the held-out poses, if any are held out.
    pub test_rms_mm: Option<f64>,
    /// The loss scale k this step was weighted with (robust losses only).
    pub loss_scale_mm: Option<f64>,
    /// Norm of the scaled step H^-1 dphi.
    pub step_norm: f64,
    /// |F_before - F_after| / F_before (the cost test).
    pub relative_cost_change: f64,
    /// ||W dphi|| / ||W phi|| (the parameter test).
    pub relative_step: f64,
    /// Singular values of the scaled D at which the step was linearised.
    pub singular_values: Vec<f64>,
    pub condition_number: Option<f64>,
    /// Levenberg-Marquardt lambda of the accepted step.
    pub damping: Option<f64>,
    /// Levenberg-Marquardt steps rejected before this one was accepted.
    pub rejected: usize,
}
/// The convergence test's measures of one step.
struct Progress {
    cost_after: f64,
    /// |F_before - F_after| / F_before.
    relative_cost_change: f64,
    /// ||W dphi|| and ||W phi||, W the column norms of the weighted unscaled D.
    w_step: f64,
    w_params: f64,
}

impl Progress {
    fn of(cal: &Calibration, lin: &Linearisation, accepted: &Accepted) -> Progress {
        let (t, w, x, next) = (&lin.t, &lin.w, &accepted.x, &accepted.next);
        let cost_before = lin.cost_before;
        let cost_after = cal.cost_at(&accepted.fit, lin.scale);
        let relative_cost_change = if cost_before > 0.0 { (cost_before - cost_after).abs() / cost_before } else { 0.0 };
        let w_step = (0..t.len()).map(|c| (w[c] * t[c] * x[c]).powi(2)).sum::<f64>().sqrt();
        let w_params = cal.identified.iter().enumerate().map(|(c, &j)| (w[c] * next[j]).powi(2)).sum::<f64>().sqrt();
        Progress { cost_after, relative_cost_change, w_step, w_params }
    }

    /// Converged: the step changes the cost F by at most `cost_tolerance` of
    /// F, or ||W dphi|| <= xtol (||W phi|| + xtol).
    fn converged(&self, cost_tolerance: f64, xtol: f64) -> bool {
        self.cost_after == 0.0
            || self.relative_cost_change <= cost_tolerance
            || self.w_step <= xtol * (self.w_params + xtol)
    }
}

impl Calibration {
    /// Moves to an accepted step's parameters (`pass` its forward pass),
    /// records it and applies the convergence test and the iteration cap.
    pub(super) fn take_step(&mut self, lin: Linearisation, accepted: Accepted, pass: Forward) -> &IterationRecord {
        let progress = Progress::of(self, &lin, &accepted);
        let Accepted { x, next, fit, damping, rejected, corrected } = accepted;
        let (w_step, w_params) = (progress.w_step, progress.w_params);
        let ls = lin.ls;
        let record = IterationRecord {
            iteration: self.history.len() + 1,
            parameters: next.clone(),
            rms_mm: fit.rms_mm,
            vaf_percent: fit.vaf_percent,
            test_rms_mm: self.test_rms_mm(&fit),
            loss_scale_mm: lin.scale,
            step_norm: x.norm(),
            relative_cost_change: progress.relative_cost_change,
            relative_step: if w_params > 0.0 { w_step / w_params } else { w_step },
            condition_number: ls.condition_number(),
            singular_values: ls.singular_values,
            damping,
            rejected,
        };
        self.params = next;
        self.fit = fit;
        if corrected.is_some() {
            self.corrected = corrected;
        }
        self.jacobian = OnceCell::new();
        self.forward = Some(pass);
        self.statistics = OnceCell::new();
        self.residuals = OnceCell::new();
        self.revision = next_revision();
        if progress.converged(self.options.cost_tolerance, self.options.parameter_tolerance) {
            self.stop = Some(StopReason::Converged);
        } else if self.history.len() + 1 >= self.options.max_iterations {
            self.stop = Some(StopReason::IterationCap);
        }
        self.history.push(record);
        &self.history[self.history.len() - 1]
    }
}
