//! The steppable identification loop (section 3.1, DESIGN §3): Gauss-Newton, the
//! paper's method, or Levenberg-Marquardt with damping and step rejection.
//!
//! This file holds the calibration's state and its setters; each part of the
//! loop has its own file: `options` (method, options, stop reasons), `fit`
//! (errors at a parameter vector), `poses` (which poses are fitted), `irls`
//! (robust weights), `step` (the linearisation and the GN / LM tries),
//! `history` (the record of a step and the convergence test),
//! `statistics` (spectrum, standard errors, correlations) and `eiv` (the
//! errors-in-variables linearisation and tries).

use std::cell::OnceCell;

use nalgebra::DMatrix;

use super::jacobian::ScaledJacobian;
use super::noise_model::{outlier_threshold_squared, NoiseModel};
use super::pose_sets::{Holdout, PoseSet};
use super::residuals::{OutlierRule, OutlierTest, Residuals, SetFit};
use super::scaling::{extremal_scaling_of, scale_factors, Scaling};
use crate::error::{Error, Result};
use crate::kinematics::Model;
use crate::trial::Trial;

mod eiv;
#[cfg(test)]
mod eiv_tests;
mod fit;
mod history;
mod irls;
mod linearisation;
mod options;
mod poses;
mod statistics;
mod step;
#[cfg(test)]
mod tests;

pub use eiv::CHI2_PER_DOF_PLAUSIBLE;
pub use fit::Fit;
pub use history::IterationRecord;
pub use options::{
    Estimator, Method, Options, StdErrors, StopReason, COST_TOLERANCE, MAX_REJECTED_TRIES, PARAMETER_TOLERANCE,
};
pub use statistics::{Statistics, STD_ERRORS_NO_DOF, STD_ERRORS_RANK_DEFICIENT};

/// The solver's settings table and its settings (`options.rs`).
pub mod settings {
    pub use super::options::{
        COST_TOLERANCE_SETTING as COST_TOLERANCE, DAMPING, ESTIMATOR, LOSS, LOSS_SCALE, MAX_ITERATIONS, METHOD,
        PARAMETER_TOLERANCE_SETTING as PARAMETER_TOLERANCE, SCALING, SOLVER_SETTINGS, STD_ERRORS,
    };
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
    /// Unscaled D of the identified parameters at the current parameters,
    /// computed when first needed.
    jacobian: OnceCell<DMatrix<f64>>,
    /// The forward pass at the current parameters (the accepted try's, or the
    /// initial estimate's), from which that D is assembled.
    forward: Option<crate::kinematics::Forward>,
    /// Changes with every change of state (see `revision`).
    revision: u64,
    /// Changes with the trial, the initial estimate or the identified set.
    problem_revision: u64,
    /// Held-out poses (`holdout`) and poses excluded by hand.
    test: Vec<bool>,
    excluded: Vec<bool>,
    holdout: Option<Holdout>,
    /// The pose selection fitted (`set_selection`): the other poses are test poses.
    selection: Option<Vec<usize>>,
    /// Fitted poses: neither test nor excluded.
    in_fit: Vec<bool>,
    residuals: OnceCell<Residuals>,
    /// The noise model given (`set_noise_model`); `paper_noise` stands in
    /// for an errors-in-variables fit given none.
    noise: Option<NoiseModel>,
    paper_noise: NoiseModel,
    /// Errors in variables: the current estimate q^ of every pose's true
    /// inputs (row-major as `trial.inputs`); `None` for least squares.
    corrected: Option<Vec<f64>>,
    /// A forward pass's buffers for `reported_fit`, reused.
    scratch: std::cell::RefCell<crate::kinematics::Forward>,
}

/// Where `forward_at` takes its pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum PassAt {
    /// The inputs D is linearised at: q^ under errors in variables, else the measured ones.
    Linearisation,
    /// The measured inputs.
    Measured,
}

/// A revision number unique in the process, so that two calibrations never
/// share one and a cache keyed by it cannot confuse them.
fn next_revision() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(1);
    NEXT.fetch_add(1, Ordering::Relaxed)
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
        let paper_noise = NoiseModel::paper(&model);
        let m = trial.len();
        let trig = model.input_trig(&trial.inputs);
        // The pass is kept: the first try reuses its buffers.
        let forward = model.forward_trig(&initial, &trial.inputs, Some(&trig));
        let d = model.jacobian_from_forward(&initial, &trial.inputs, &forward, &identified);
        let fit = Fit::from_predicted(&trial, forward.endpoints());
        if !fit.is_finite() {
            return Err(Error::new(
                "the errors at the initial estimate are not finite: are the trial's coordinates in mm and its angles in rad?",
            )
            .in_file(trial.name.clone()));
        }
        Ok(Calibration {
            trig,
            jacobian: OnceCell::from(d),
            forward: Some(forward),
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
            revision: next_revision(),
            problem_revision: next_revision(),
            test: vec![false; m],
            excluded: vec![false; m],
            holdout: None,
            selection: None,
            in_fit: vec![true; m],
            residuals: OnceCell::new(),
            noise: None,
            paper_noise,
            corrected: None,
            scratch: Default::default(),
        })
        .map(|mut cal| {
            cal.start_errors_in_variables();
            cal
        })
    }

    /// A number that changes whenever the parameters, options, history or
    /// problem change: what derived views key their caches on.
    pub fn revision(&self) -> u64 {
        self.revision
    }
    /// A number that changes whenever the trial, the initial estimate or the
    /// identified set change (not with steps).
    pub fn problem_revision(&self) -> u64 {
        self.problem_revision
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
        self.start_errors_in_variables();
        self.history.clear();
        self.stop = None;
        self.lambda = None;
        self.statistics = OnceCell::new();
        self.residuals = OnceCell::new();
        self.jacobian = OnceCell::new();
        self.forward = None;
        self.revision = next_revision();
    }

    /// Errors in variables starts from q^ = q, where each pose's cost is the
    /// tracker term alone; least squares has no q^.
    fn start_errors_in_variables(&mut self) {
        self.corrected = None;
        if let Some(noise) = self.eiv_noise() {
            let s2 = noise.position_mm.powi(2);
            self.fit.pose_cost = self.fit.errors.iter().map(|e| e.norm_squared() / s2).collect();
            self.corrected = Some(self.trial.inputs.clone());
        }
    }

    /// Per-pose residuals, weights, outliers and the train / test / inlier
    /// measures at the current parameters (computed once per state).
    pub fn residuals(&self) -> &Residuals {
        self.residuals.get_or_init(|| Residuals::of(self))
    }

    /// RMS and VAF of another trial at the current parameters (cross-trial validation).
    pub fn validate_on(&self, other: &Trial) -> Result<SetFit> {
        if other.input_names != self.trial.input_names {
            return Err(Error::new(format!(
                "its inputs ({}) are not the calibrated model's ({})",
                other.input_names.join(", "),
                self.trial.input_names.join(", ")
            ))
            .in_file(other.name.clone()));
        }
        let fit = Fit::new(&self.model, &self.params, other);
        Ok(SetFit::of(&fit.errors, &other.measured, |_| true))
    }

    /// Changes the options and starts over.
    pub fn set_options(&mut self, options: Options) {
        self.options = options;
        self.reset();
    }

    /// The noise model the fit weighs with or tests outliers by: the one
    /// given, else the paper's for an errors-in-variables fit, else none.
    pub fn noise_model(&self) -> Option<&NoiseModel> {
        match (&self.noise, self.options.estimator) {
            (Some(n), _) => Some(n),
            (None, Estimator::ErrorsInVariables) => Some(&self.paper_noise),
            (None, Estimator::LeastSquares) => None,
        }
    }
    /// The noise model given by `set_noise_model`, if any.
    pub fn given_noise_model(&self) -> Option<&NoiseModel> {
        self.noise.as_ref()
    }
    /// The noise model an errors-in-variables fit weighs with; `None` for least squares.
    pub(super) fn eiv_noise(&self) -> Option<&NoiseModel> {
        (self.options.estimator == Estimator::ErrorsInVariables).then(|| self.noise_model()).flatten()
    }

    /// Sets the noise model (`None`: the paper's for EIV, none for least
    /// squares) and starts over. On error nothing changes.
    pub fn set_noise_model(&mut self, noise: Option<NoiseModel>) -> Result<()> {
        if let Some(n) = &noise {
            n.check(&self.model)?;
        }
        self.noise = noise;
        self.reset();
        Ok(())
    }

    /// Errors in variables: the estimated true inputs q^ of every pose
    /// (row-major as the trial's inputs); `None` for least squares.
    pub fn corrected_inputs(&self) -> Option<&[f64]> {
        self.corrected.as_deref()
    }

    /// The outlier rule in force: the one chosen, else the noise model's
    /// when there is a noise model, else the median rule.
    pub fn outlier_rule(&self) -> OutlierRule {
        match self.options.outlier_rule {
            Some(r) => r,
            None if self.noise_model().is_some() => OutlierRule::NoiseModel,
            None => OutlierRule::Median,
        }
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
        let n_fit = self.fit_poses();
        if 3 * n_fit <= identified.len() {
            return Err(Error::new(format!(
                "too few fitted poses: {n_fit} (the rest held out or excluded); identifying {} parameters needs at least {}",
                identified.len(),
                identified.len() / 3 + 1
            )));
        }
        let fit =
            Fit::from_predicted_in(&self.trial, self.model.endpoints(&initial, &self.trial.inputs), self.fit_mask());
        if !fit.is_finite() {
            return Err(Error::new("the initial estimate gives non-finite endpoints"));
        }
        self.model.set_identified(&identified);
        self.identified = identified;
        self.initial = initial;
        self.initial_fit = fit;
        self.problem_revision = next_revision();
        self.reset();
        Ok(())
    }

    /// The unscaled D of the identified parameters at the current parameters
    /// (computed once per state).
    /// Errors in variables linearises at the corrected inputs q^.
    pub fn jacobian(&self) -> &DMatrix<f64> {
        self.jacobian.get_or_init(|| {
            let inputs = self.linearisation_inputs();
            match &self.forward {
                Some(f) => self.model.jacobian_from_forward(&self.params, inputs, f, &self.identified),
                None => {
                    let trig = self.corrected.is_none().then_some(&self.trig[..]);
                    self.model.identification_jacobian_trig(&self.params, inputs, trig, &self.identified).0
                }
            }
        })
    }

    /// The inputs the model is linearised at: the measured ones, or q^.
    pub(super) fn linearisation_inputs(&self) -> &[f64] {
        self.corrected.as_deref().unwrap_or(&self.trial.inputs)
    }

    /// The forward pass at the current parameters, at the linearisation
    /// point (q^ under errors in variables) or at the measured inputs: the
    /// kept pass where it was taken there, else a new one. The one place
    /// the step, the statistics and the noise distances get their pass.
    pub(super) fn forward_at(&self, at: PassAt) -> std::borrow::Cow<'_, crate::kinematics::Forward> {
        let kept_here = match at {
            PassAt::Linearisation => true,
            PassAt::Measured => self.corrected.is_none(),
        };
        match &self.forward {
            Some(f) if kept_here => std::borrow::Cow::Borrowed(f),
            _ => {
                let (inputs, trig) = match (at, &self.corrected) {
                    (PassAt::Linearisation, Some(q_hat)) => (&q_hat[..], None),
                    _ => (&self.trial.inputs[..], Some(&self.trig[..])),
                };
                std::borrow::Cow::Owned(self.model.forward_trig(&self.params, inputs, trig))
            }
        }
    }

    /// The factors of the selected scaling for the current D (one per identified parameter).
    pub fn scale_factors(&self) -> Vec<f64> {
        scale_factors(self.options.scaling, self.jacobian(), &self.identified, &self.extremal)
    }

    /// D H: the current unscaled D (`jacobian`, every pose at weight 1)
    /// under `scaling` (section 3.3), with its factors.
    pub fn scaled_jacobian(&self, scaling: Scaling) -> ScaledJacobian {
        ScaledJacobian::of(self.jacobian().clone(), scaling, &self.identified, &self.extremal)
    }
}

impl Residuals {
    /// The residuals of a calibration at its current parameters.
    pub fn of(cal: &Calibration) -> Residuals {
        let fit = cal.fit();
        let sets: Vec<PoseSet> = (0..fit.errors.len()).map(|p| cal.pose_set(p)).collect();
        let scale = cal.loss_scale_at(fit);
        let weights = cal.weights_at(fit, scale);
        let test = match (cal.outlier_rule(), cal.noise_distances_squared()) {
            (OutlierRule::NoiseModel, Some(distances_squared)) => OutlierTest::NoiseModel {
                distances_squared,
                threshold_squared: outlier_threshold_squared(cal.trial().len()),
            },
            _ => OutlierTest::Median { factor: cal.options().outlier_factor },
        };
        Residuals::new(&fit.errors, &cal.trial().measured, sets, weights, scale, test)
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
