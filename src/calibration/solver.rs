//! The steppable identification loop (section 3.1, DESIGN §3): Gauss-Newton, the
//! paper's method, or Levenberg-Marquardt with damping and step rejection.

use std::cell::OnceCell;

use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

use super::linalg::LeastSquares;
use super::measures::{observability_index, rms_error, vaf};
use super::scaling::{extremal_scaling_of, scale_columns, scale_factors, Scaling};
use crate::error::{Error, Result};
use crate::io::Trial;
use crate::kinematics::Model;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Method {
    /// Gauss-Newton, the paper's method.
    #[serde(rename = "gn")]
    GaussNewton,
    /// Levenberg-Marquardt: damped steps, a step that raises the RMS is rejected.
    #[default]
    #[serde(rename = "lm")]
    LevenbergMarquardt,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::GaussNewton => "gn",
            Method::LevenbergMarquardt => "lm",
        }
    }
    pub fn label(self) -> &'static str {
        match self {
            Method::GaussNewton => "Gauss-Newton",
            Method::LevenbergMarquardt => "Levenberg-Marquardt",
        }
    }
}

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The scaled step became tiny or the RMS stopped changing.
    Converged,
    /// `max_iterations` steps were taken.
    IterationCap,
    /// The scaled D lost rank: the parameters have no unique solution; reduce the model.
    RankDeficient,
    /// The RMS became huge or not finite; the last good parameters are kept.
    Diverged,
}

impl StopReason {
    pub fn describe(self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::IterationCap => "iteration cap reached",
            StopReason::RankDeficient => "rank deficient: reduce the model",
            StopReason::Diverged => "diverged",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Options {
    pub method: Method,
    pub scaling: Scaling,
    pub max_iterations: usize,
    /// Levenberg-Marquardt: initial lambda as a fraction of sigma_1^2.
    pub damping: f64,
    /// Stop when the scaled step norm falls below this.
    pub step_tolerance: f64,
    /// Stop when the RMS changes by less than this fraction.
    pub rms_tolerance: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            method: Method::default(),
            scaling: Scaling::default(),
            max_iterations: 50,
            damping: 1e-3,
            step_tolerance: 1e-9,
            rms_tolerance: 1e-12,
        }
    }
}

/// What one iteration did (a row of the convergence history).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationRecord {
    pub iteration: usize,
    /// All model parameters after the step.
    pub parameters: Vec<f64>,
    pub rms_mm: f64,
    pub vaf_percent: f64,
    /// Norm of the scaled step H^-1 dphi.
    pub step_norm: f64,
    /// Singular values of the scaled D at which the step was linearised.
    pub singular_values: Vec<f64>,
    pub condition_number: Option<f64>,
    /// Levenberg-Marquardt lambda of the accepted step.
    pub damping: Option<f64>,
    /// Levenberg-Marquardt steps rejected before this one was accepted.
    pub rejected: usize,
}

/// Errors and fit at one parameter vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// measured - predicted, per pose, mm.
    pub errors: Vec<Vector3<f64>>,
    pub predicted: Vec<Vector3<f64>>,
    pub rms_mm: f64,
    pub vaf_percent: f64,
}

impl Fit {
    pub fn new(model: &Model, params: &[f64], trial: &Trial) -> Fit {
        Fit::from_predicted(trial, model.endpoints(params, &trial.inputs))
    }

    /// The fit of endpoints already computed (e.g. alongside a Jacobian).
    pub fn from_predicted(trial: &Trial, predicted: Vec<Vector3<f64>>) -> Fit {
        let errors: Vec<Vector3<f64>> = trial.measured.iter().zip(&predicted).map(|(y, x)| y - x).collect();
        let rms_mm = rms_error(&errors);
        let vaf_percent = vaf(&errors, &trial.measured);
        Fit { errors, predicted, rms_mm, vaf_percent }
    }
    fn is_finite(&self) -> bool {
        self.rms_mm.is_finite() && self.errors.iter().all(|e| e.iter().all(|x| x.is_finite()))
    }
}

/// Identifiability and uncertainty at the current parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Statistics {
    /// Singular values of the scaled D.
    pub singular_values: Vec<f64>,
    pub rank: usize,
    pub condition_number: Option<f64>,
    pub observability_index: f64,
    /// One per model parameter; `None` for parameters not identified or when
    /// there are no degrees of freedom left.
    pub std_errors: Vec<Option<f64>>,
    /// Correlation of the identified parameters (identified x identified).
    pub correlation: DMatrix<f64>,
}

/// A calibration that the app owns and steps.
#[derive(Debug, Clone)]
pub struct Calibration {
    model: Model,
    trial: Trial,
    identified: Vec<usize>,
    options: Options,
    extremal: std::sync::Arc<Vec<f64>>,
    initial: Vec<f64>,
    params: Vec<f64>,
    initial_fit: Fit,
    fit: Fit,
    history: Vec<IterationRecord>,
    stop: Option<StopReason>,
    lambda: Option<f64>,
    statistics: OnceCell<Statistics>,
    /// (sin, cos) of the trial's inputs, computed once.
    trig: Vec<(f64, f64)>,
    /// Unscaled D at the current parameters, when already computed.
    jacobian: Option<DMatrix<f64>>,
}

impl Calibration {
    /// Starts from the model's nominal values (the initial estimate).
    pub fn new(model: Model, trial: Trial, options: Options) -> Result<Calibration> {
        let initial = model.nominal();
        Calibration::with_initial(model, trial, options, initial)
    }

    pub fn with_initial(model: Model, trial: Trial, options: Options, initial: Vec<f64>) -> Result<Calibration> {
        let identified = model.identified();
        check_problem(&model, &trial, &identified)?;
        if initial.len() != model.n_parameters() || initial.iter().any(|v| !v.is_finite()) {
            return Err(Error::new("initial estimate must give a finite value for every parameter"));
        }
        let extremal = extremal_scaling_of(&model);
        let trig = crate::kinematics::input_trig(&trial.inputs);
        let (d, predicted) = model.identification_jacobian_trig(&initial, &trial.inputs, Some(&trig), &identified);
        let fit = Fit::from_predicted(&trial, predicted);
        if !fit.is_finite() {
            return Err(Error::new(
                "the errors at the initial estimate are not finite: are the trial's coordinates in mm and its angles in rad?",
            )
            .in_file(trial.name.clone()));
        }
        Ok(Calibration {
            trig,
            jacobian: Some(d),
            model,
            trial,
            identified,
            options,
            extremal,
            params: initial.clone(),
            initial,
            initial_fit: fit.clone(),
            fit,
            history: Vec::new(),
            stop: None,
            lambda: None,
            statistics: OnceCell::new(),
        })
    }

    pub fn model(&self) -> &Model {
        &self.model
    }
    pub fn trial(&self) -> &Trial {
        &self.trial
    }
    pub fn options(&self) -> &Options {
        &self.options
    }
    pub fn identified(&self) -> &[usize] {
        &self.identified
    }
    pub fn parameters(&self) -> &[f64] {
        &self.params
    }
    pub fn initial_parameters(&self) -> &[f64] {
        &self.initial
    }
    pub fn extremal_factors(&self) -> &[f64] {
        &self.extremal
    }
    pub fn fit(&self) -> &Fit {
        &self.fit
    }
    pub fn initial_fit(&self) -> &Fit {
        &self.initial_fit
    }
    pub fn history(&self) -> &[IterationRecord] {
        &self.history
    }
    pub fn iterations(&self) -> usize {
        self.history.len()
    }
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.stop
    }
    pub fn converged(&self) -> bool {
        self.stop == Some(StopReason::Converged)
    }

    /// Starts over from the initial estimate; the extremal factors are kept.
    pub fn reset(&mut self) {
        self.params = self.initial.clone();
        self.fit = self.initial_fit.clone();
        self.history.clear();
        self.stop = None;
        self.lambda = None;
        self.statistics = OnceCell::new();
        self.jacobian = None;
    }

    /// Changes the options and starts over.
    pub fn set_options(&mut self, options: Options) {
        self.options = options;
        self.reset();
    }

    /// Changes the initial estimate and which parameters are identified, then
    /// starts over. On error nothing changes.
    pub fn set_problem(&mut self, initial: Vec<f64>, identified: Vec<usize>) -> Result<()> {
        if initial.len() != self.model.n_parameters() || initial.iter().any(|v| !v.is_finite()) {
            return Err(Error::new("initial estimate must give a finite value for every parameter"));
        }
        let mut identified = identified;
        identified.sort_unstable();
        identified.dedup();
        check_problem(&self.model, &self.trial, &identified)?;
        let fit = Fit::new(&self.model, &initial, &self.trial);
        if !fit.is_finite() {
            return Err(Error::new("the initial estimate gives non-finite endpoints"));
        }
        self.model.set_identified(&identified);
        self.identified = identified;
        self.initial = initial;
        self.initial_fit = fit;
        self.reset();
        Ok(())
    }

    /// D and the predicted endpoints at `params`.
    fn jacobian_at(&self, params: &[f64]) -> (DMatrix<f64>, Vec<Vector3<f64>>) {
        self.model.identification_jacobian_trig(params, &self.trial.inputs, Some(&self.trig), &self.identified)
    }

    /// The unscaled D of the identified parameters at the current parameters
    /// (cached after each step, so this is usually a copy).
    pub fn jacobian(&self) -> DMatrix<f64> {
        match &self.jacobian {
            Some(d) => d.clone(),
            None => self.jacobian_at(&self.params).0,
        }
    }

    /// The scaled D at the current parameters, its factors and e = measured - predicted.
    fn linearise(&mut self) -> (DMatrix<f64>, Vec<f64>, DVector<f64>) {
        let d = self.jacobian.take().unwrap_or_else(|| self.jacobian_at(&self.params).0);
        let t = scale_factors(self.options.scaling, &d, &self.identified, &self.extremal);
        let e = DVector::from_iterator(3 * self.fit.errors.len(), self.fit.errors.iter().flat_map(|e| [e.x, e.y, e.z]));
        (scale_columns(d, &t), t, e)
    }

    /// The parameters after a scaled step `x`, with their Jacobian and fit.
    fn candidate(&self, t: &[f64], x: &DVector<f64>) -> (Vec<f64>, DMatrix<f64>, Fit) {
        let mut next = self.params.clone();
        for (c, &j) in self.identified.iter().enumerate() {
            next[j] += t[c] * x[c];
        }
        let (d, predicted) = self.jacobian_at(&next);
        (next, d, Fit::from_predicted(&self.trial, predicted))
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
        let (a, t, e) = self.linearise();
        let ls = LeastSquares::new(a, Some(&e));
        if ls.rank < self.identified.len() {
            self.stop = Some(StopReason::RankDeficient);
            return None;
        }
        let s1 = ls.singular_values[0];
        let rms_before = self.fit.rms_mm;
        let (x, next, d_next, fit, damping, rejected) = match self.options.method {
            Method::GaussNewton => {
                let x = ls.solve(0.0);
                let (next, d, fit) = self.candidate(&t, &x);
                (x, next, d, fit, None, 0)
            }
            Method::LevenbergMarquardt => {
                let mut lambda = self.lambda.unwrap_or(self.options.damping.max(0.0) * s1 * s1);
                let mut rejected = 0;
                loop {
                    let x = ls.solve(lambda);
                    let (next, d, fit) = self.candidate(&t, &x);
                    if fit.is_finite() && fit.rms_mm <= rms_before {
                        self.lambda = Some((lambda / 10.0).max(s1 * s1 * 1e-16));
                        break (x, next, d, fit, Some(lambda), rejected);
                    }
                    rejected += 1;
                    lambda = if lambda > 0.0 { lambda * 10.0 } else { s1 * s1 * 1e-6 };
                    if rejected > 20 {
                        // No damped step lowers the RMS: we are at a minimum.
                        self.stop = Some(StopReason::Converged);
                        return None;
                    }
                }
            }
        };
        let diverged_at = 1e4 * self.initial_fit.rms_mm.max(1.0);
        if !fit.is_finite() || fit.rms_mm > diverged_at || next.iter().any(|v| !v.is_finite()) {
            self.stop = Some(StopReason::Diverged);
            return None;
        }
        let step_norm = x.norm();
        let record = IterationRecord {
            iteration: self.history.len() + 1,
            parameters: next.clone(),
            rms_mm: fit.rms_mm,
            vaf_percent: fit.vaf_percent,
            step_norm,
            condition_number: ls.condition_number(),
            singular_values: ls.singular_values,
            damping,
            rejected,
        };
        let rms_change = (rms_before - fit.rms_mm).abs();
        self.params = next;
        self.fit = fit;
        self.jacobian = Some(d_next);
        self.statistics = OnceCell::new();
        if step_norm < self.options.step_tolerance
            || rms_change <= self.options.rms_tolerance * rms_before.max(f64::MIN_POSITIVE)
        {
            self.stop = Some(StopReason::Converged);
        } else if self.history.len() + 1 >= self.options.max_iterations {
            self.stop = Some(StopReason::IterationCap);
        }
        self.history.push(record);
        self.history.last()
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

    /// Singular values, conditioning, standard errors and correlations at the
    /// current parameters (computed once per state).
    pub fn statistics(&self) -> &Statistics {
        self.statistics.get_or_init(|| self.compute_statistics())
    }

    fn compute_statistics(&self) -> Statistics {
        let d = self.jacobian();
        let t = scale_factors(self.options.scaling, &d, &self.identified, &self.extremal);
        let a = scale_columns(d, &t);
        let ls = LeastSquares::new(a, None);
        let n = self.identified.len();
        let m = self.trial.len();
        let dof = (3 * m).saturating_sub(n);
        let ssr: f64 = self.fit.errors.iter().map(|e| e.norm_squared()).sum();
        let mut std_errors = vec![None; self.model.n_parameters()];
        let mut correlation = DMatrix::zeros(n, n);
        if dof > 0 {
            let sigma2 = ssr / dof as f64;
            // cov = sigma^2 H (A^T A)^+ H, back in parameter units.
            let mut cov = ls.normal_pseudo_inverse();
            for r in 0..n {
                for c in 0..n {
                    cov[(r, c)] *= sigma2 * t[r] * t[c];
                }
            }
            for (c, &j) in self.identified.iter().enumerate() {
                let v = cov[(c, c)].max(0.0).sqrt();
                std_errors[j] = v.is_finite().then_some(v);
            }
            for r in 0..n {
                for c in 0..n {
                    let den = (cov[(r, r)] * cov[(c, c)]).sqrt();
                    let v = if den > 0.0 { cov[(r, c)] / den } else { 0.0 };
                    correlation[(r, c)] = if v.is_finite() { v.clamp(-1.0, 1.0) } else { 0.0 };
                }
            }
        }
        Statistics {
            observability_index: observability_index(&ls.singular_values, m),
            condition_number: ls.condition_number(),
            rank: ls.rank,
            singular_values: ls.singular_values,
            std_errors,
            correlation,
        }
    }
}

/// The checks every identification needs before it can start.
pub fn check_problem(model: &Model, trial: &Trial, identified: &[usize]) -> Result<()> {
    if identified.is_empty() {
        return Err(Error::new("no parameter is flagged for identification"));
    }
    if trial.input_names.len() != model.n_inputs()
        || trial.input_names.iter().zip(model.inputs()).any(|(a, b)| a != &b.name)
    {
        return Err(Error::new("the trial's inputs do not match the model's inputs"));
    }
    if trial.len() < identified.len() {
        return Err(Error::new(format!(
            "too few poses: the trial has {} pose{}, identifying {} parameters needs at least {}",
            trial.len(),
            if trial.len() == 1 { "" } else { "s" },
            identified.len(),
            identified.len()
        ))
        .in_file(trial.name.clone()));
    }
    Ok(())
}
