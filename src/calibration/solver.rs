//! The steppable identification loop (section 3.1, DESIGN §3): Gauss-Newton, the
//! paper's method, or Levenberg-Marquardt with damping and step rejection.

use std::cell::OnceCell;

use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

use super::linalg::LeastSquares;
use super::measures::{observability_index, rms_error, vaf};
use super::pose_sets::{Holdout, PoseSet};
use super::residuals::Residuals;
use super::robust::{loss_scale, Loss, OUTLIER_FACTOR};
use super::scaling::{extremal_scaling_of, scale_columns, scale_factors, Scaling};
use crate::error::{Error, Result};
use crate::kinematics::Model;
use crate::trial::Trial;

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
    pub const ALL: [Method; 2] = [Method::GaussNewton, Method::LevenbergMarquardt];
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

crate::names::named!(Method, "method");

/// Default `max_rejected_tries`: Levenberg-Marquardt tries (lambda x10 each)
/// before a step stalls.
pub const MAX_REJECTED_TRIES: usize = 20;

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The relative change of the cost or of the parameters fell below its tolerance.
    Converged,
    /// Levenberg-Marquardt: no damped step lowered the cost in `max_rejected_tries`
    /// tries. The parameters are the best found, but the convergence test was not met.
    Stalled,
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
            StopReason::Stalled => "stalled: no damped step lowered the cost (best parameters kept)",
            StopReason::IterationCap => "iteration cap reached",
            StopReason::RankDeficient => "rank deficient: reduce the model",
            StopReason::Diverged => "diverged",
        }
    }
    /// The name used in reports (`stop_reason`).
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::Stalled => "stalled",
            StopReason::IterationCap => "iteration_cap",
            StopReason::RankDeficient => "rank_deficient",
            StopReason::Diverged => "diverged",
        }
    }
}

/// Default `cost_tolerance`: Ceres' function_tolerance. At the paper's noise a
/// step that changes the cost by 1e-6 of itself changes the RMS in the 7th
/// digit and the parameters far inside their standard errors.
pub const COST_TOLERANCE: f64 = 1e-6;
/// Default `parameter_tolerance` (MINPACK's xtol is sqrt(eps) = 1.5e-8).
pub const PARAMETER_TOLERANCE: f64 = 1e-8;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Options {
    pub method: Method,
    pub scaling: Scaling,
    pub max_iterations: usize,
    /// Levenberg-Marquardt: initial lambda as a fraction of sigma_1^2.
    pub damping: f64,
    /// Converged when a step changes the cost F = 1/2 ||e||^2 by at most this
    /// fraction of F: |F_k - F_k+1| <= tol F_k.
    pub cost_tolerance: f64,
    /// Converged when the step is small against the parameters:
    /// ||W dphi|| <= tol (||W phi|| + tol), with W the column norms of the
    /// unscaled D. W makes the test free of units (rad or mm), of the number
    /// of poses and of the chosen scaling, as MINPACK's `diag` does.
    pub parameter_tolerance: f64,
    /// Levenberg-Marquardt: rejected tries in one step before it stops as `Stalled`.
    pub max_rejected_tries: usize,
    /// The loss on each pose's error norm (IRLS; see `robust`).
    pub loss: Loss,
    /// The loss scale k, mm; `None`: re-estimated at each iteration as
    /// `AUTO_SCALE_FACTOR` times the median pose error norm.
    pub loss_scale: Option<f64>,
    /// Outliers: poses whose error norm exceeds this times the median one.
    pub outlier_factor: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            method: Method::default(),
            scaling: Scaling::default(),
            max_iterations: 50,
            damping: 1e-3,
            cost_tolerance: COST_TOLERANCE,
            parameter_tolerance: PARAMETER_TOLERANCE,
            max_rejected_tries: MAX_REJECTED_TRIES,
            loss: Loss::Linear,
            loss_scale: None,
            outlier_factor: OUTLIER_FACTOR,
        }
    }
}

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
                let (e, y) = subset_pair(&errors, &trial.measured, |p| mask[p]);
                (rms_error(&e).unwrap_or(f64::NAN), vaf(&e, &y))
            }
        };
        Fit { errors, predicted, rms_mm, vaf_percent }
    }

    /// The least-squares cost F = 1/2 sum ||e_p||^2.
    pub fn cost(&self) -> f64 {
        0.5 * self.errors.iter().map(|e| e.norm_squared()).sum::<f64>()
    }

    pub fn is_finite(&self) -> bool {
        self.rms_mm.is_finite() && self.errors.iter().all(|e| e.iter().all(|x| x.is_finite()))
    }
}

/// The errors and measurements of the poses that `keep` selects.
pub(crate) fn subset_pair(
    errors: &[Vector3<f64>],
    measured: &[Vector3<f64>],
    keep: impl Fn(usize) -> bool,
) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    (0..errors.len().min(measured.len())).filter(|&p| keep(p)).map(|p| (errors[p], measured[p])).unzip()
}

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
}

/// Why standard errors are missing.
pub const STD_ERRORS_RANK_DEFICIENT: &str =
    "standard errors and correlations are undefined: D is rank deficient (reduce the model)";
pub const STD_ERRORS_NO_DOF: &str = "standard errors are undefined: no degrees of freedom left (3m <= L)";

/// A try that the solver takes: the scaled step, the parameters and fit after
/// it, the damping it was solved with and how many tries were rejected first.
struct Accepted {
    x: DVector<f64>,
    next: Vec<f64>,
    fit: Fit,
    damping: Option<f64>,
    rejected: usize,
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
        self.history.clear();
        self.stop = None;
        self.lambda = None;
        self.statistics = OnceCell::new();
        self.residuals = OnceCell::new();
        self.jacobian = OnceCell::new();
        self.forward = None;
        self.revision = next_revision();
    }

    /// The role of pose p.
    pub fn pose_set(&self, p: usize) -> PoseSet {
        if self.excluded.get(p).copied().unwrap_or(false) {
            PoseSet::Excluded
        } else if self.test.get(p).copied().unwrap_or(false) {
            PoseSet::Test
        } else {
            PoseSet::Train
        }
    }
    /// Which poses are fitted (neither held out nor excluded).
    pub fn in_fit(&self) -> &[bool] {
        &self.in_fit
    }
    /// The number of fitted poses.
    pub fn fit_poses(&self) -> usize {
        self.in_fit.iter().filter(|&&f| f).count()
    }
    pub fn holdout(&self) -> Option<Holdout> {
        self.holdout
    }
    /// Indices of the poses with the given role, ascending.
    pub fn poses_in(&self, set: PoseSet) -> Vec<usize> {
        (0..self.trial.len()).filter(|&p| self.pose_set(p) == set).collect()
    }
    pub fn is_excluded(&self, p: usize) -> bool {
        self.excluded.get(p).copied().unwrap_or(false)
    }

    /// Holds out a seeded random fraction of the poses (`None`: fit them all)
    /// and starts over. On error nothing changes.
    pub fn set_holdout(&mut self, holdout: Option<Holdout>) -> Result<()> {
        let m = self.trial.len();
        let mut test = vec![false; m];
        if let Some(h) = holdout {
            for p in h.test_poses(m) {
                test[p] = true;
            }
        }
        self.set_pose_sets(test, self.excluded.clone())?;
        self.holdout = holdout;
        self.selection = None;
        Ok(())
    }

    /// Fits only `poses` (a pose selection); the other poses are held out as
    /// test poses. `None` fits every pose again. On error nothing changes.
    pub fn set_selection(&mut self, poses: Option<&[usize]>) -> Result<()> {
        let m = self.trial.len();
        let mut test = vec![false; m];
        if let Some(poses) = poses {
            test = vec![true; m];
            for &p in poses {
                if p >= m {
                    return Err(Error::new(format!("the selection names pose {p}, but the trial has {m} poses")));
                }
                test[p] = false;
            }
        }
        self.set_pose_sets(test, self.excluded.clone())?;
        self.holdout = None;
        self.selection = poses.map(<[usize]>::to_vec);
        Ok(())
    }
    /// The selected poses being fitted (`set_selection`), if any.
    pub fn selection(&self) -> Option<&[usize]> {
        self.selection.as_deref()
    }

    /// Excludes pose p from the fit by hand (or brings it back) and starts
    /// over. On error nothing changes.
    pub fn set_excluded(&mut self, p: usize, excluded: bool) -> Result<()> {
        if p >= self.trial.len() {
            return Err(Error::new(format!("there is no pose {p}: the trial has {} poses", self.trial.len())));
        }
        let mut e = self.excluded.clone();
        e[p] = excluded;
        self.set_pose_sets(self.test.clone(), e)
    }

    /// Brings every excluded pose back and starts over.
    pub fn clear_excluded(&mut self) {
        let m = self.trial.len();
        // All poses back in can only add poses to the fit: it cannot fail.
        let _ = self.set_pose_sets(self.test.clone(), vec![false; m]);
    }

    fn set_pose_sets(&mut self, test: Vec<bool>, excluded: Vec<bool>) -> Result<()> {
        let in_fit: Vec<bool> = test.iter().zip(&excluded).map(|(t, e)| !t && !e).collect();
        let n_fit = in_fit.iter().filter(|&&f| f).count();
        let l = self.identified.len();
        if 3 * n_fit <= l {
            return Err(Error::new(format!(
                "too few poses left to fit: {n_fit} of {} (the rest held out or excluded); identifying {l} \
                 parameters needs 3m > {l}, i.e. at least {} fitted poses",
                self.trial.len(),
                l / 3 + 1
            ))
            .in_file(self.trial.name.clone()));
        }
        let predicted = std::mem::take(&mut self.initial_fit.predicted);
        self.initial_fit = Fit::from_predicted_in(&self.trial, predicted, Some(&in_fit));
        self.test = test;
        self.excluded = excluded;
        self.in_fit = in_fit;
        self.reset();
        Ok(())
    }

    /// The mask passed to `Fit::from_predicted_in`: `None` while every pose is fitted.
    fn fit_mask(&self) -> Option<&[bool]> {
        (!self.in_fit.iter().all(|&f| f)).then_some(&self.in_fit[..])
    }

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
    fn cost_at(&self, fit: &Fit, scale: Option<f64>) -> f64 {
        let loss = self.options.loss;
        let fitted = fit.errors.iter().zip(&self.in_fit).filter(|(_, &f)| f);
        fitted.map(|(e, _)| loss.rho_of_squared(e.norm_squared(), scale)).sum()
    }

    /// Rows 3p..3p+3 of `d` and `e` times sqrt(w_p); nothing when every weight is 1.
    fn weigh_rows(d: &mut DMatrix<f64>, e: Option<&mut DVector<f64>>, weights: &[f64]) {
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

    /// The RMS over the held-out poses at a fit (e.g. `initial_fit()`); `None` without any.
    pub fn test_rms_mm(&self, fit: &Fit) -> Option<f64> {
        let e: Vec<Vector3<f64>> =
            (0..fit.errors.len()).filter(|&p| self.pose_set(p) == PoseSet::Test).map(|p| fit.errors[p]).collect();
        rms_error(&e)
    }

    /// Per-pose residuals, weights, outliers and the train / test / inlier
    /// measures at the current parameters (computed once per state).
    pub fn residuals(&self) -> &Residuals {
        self.residuals.get_or_init(|| Residuals::of(self))
    }

    /// RMS and VAF of another trial at the current parameters (cross-trial validation).
    pub fn validate_on(&self, other: &Trial) -> Result<super::residuals::SetFit> {
        if other.input_names != self.trial.input_names {
            return Err(Error::new(format!(
                "its inputs ({}) are not the calibrated model's ({})",
                other.input_names.join(", "),
                self.trial.input_names.join(", ")
            ))
            .in_file(other.name.clone()));
        }
        let fit = Fit::new(&self.model, &self.params, other);
        Ok(super::residuals::SetFit::of(&fit.errors, &other.measured, |_| true))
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
    pub fn jacobian(&self) -> &DMatrix<f64> {
        self.jacobian.get_or_init(|| match &self.forward {
            Some(f) => self.model.jacobian_from_forward(&self.params, &self.trial.inputs, f, &self.identified),
            None => {
                let (inputs, trig) = (&self.trial.inputs, Some(&self.trig[..]));
                self.model.identification_jacobian_trig(&self.params, inputs, trig, &self.identified).0
            }
        })
    }

    /// The factors of the selected scaling for the current D (one per identified parameter).
    pub fn scale_factors(&self) -> Vec<f64> {
        scale_factors(self.options.scaling, self.jacobian(), &self.identified, &self.extremal)
    }

    /// The fit at the parameters after a scaled step `x`, from the forward
    /// pass alone (no Jacobian): what a try costs. The pass is left in `pass`
    /// so that an accepted try's D needs no second one.
    fn try_params(&self, t: &[f64], x: &DVector<f64>, pass: &mut crate::kinematics::Forward) -> (Vec<f64>, Fit) {
        let mut next = self.params.clone();
        for (c, &j) in self.identified.iter().enumerate() {
            next[j] += t[c] * x[c];
        }
        self.model.forward_into(&next, &self.trial.inputs, Some(&self.trig), pass);
        let fit = Fit::from_predicted_in(&self.trial, pass.endpoints(), self.fit_mask());
        (next, fit)
    }

    /// The step of this iteration: Gauss-Newton's, or the first
    /// Levenberg-Marquardt try that does not raise the cost (lambda x10 after
    /// each rejection). `None` when `max_rejected_tries` tries were rejected.
    fn accepted_try(
        &mut self,
        ls: &LeastSquares,
        t: &[f64],
        (cost_before, scale): (f64, Option<f64>),
        pass: &mut crate::kinematics::Forward,
    ) -> Option<Accepted> {
        let s1 = ls.singular_values[0];
        if self.options.method == Method::GaussNewton {
            let x = ls.solve(0.0);
            let (next, fit) = self.try_params(t, &x, pass);
            return Some(Accepted { x, next, fit, damping: None, rejected: 0 });
        }
        let mut lambda = self.lambda.unwrap_or(self.options.damping.max(0.0) * s1 * s1);
        for rejected in 0..self.options.max_rejected_tries.max(1) {
            let x = ls.solve(lambda);
            let (next, fit) = self.try_params(t, &x, pass);
            if fit.is_finite() && self.cost_at(&fit, scale) <= cost_before {
                self.lambda = Some((lambda / 10.0).max(s1 * s1 * 1e-16));
                return Some(Accepted { x, next, fit, damping: Some(lambda), rejected });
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
        self.jacobian();
        let mut d = self.jacobian.take().unwrap_or_else(|| DMatrix::zeros(0, 0));
        let mut e =
            DVector::from_iterator(3 * self.fit.errors.len(), self.fit.errors.iter().flat_map(|e| [e.x, e.y, e.z]));
        // IRLS: the weights and the loss scale of this iteration, fixed for its tries.
        let scale = self.loss_scale_at(&self.fit);
        Self::weigh_rows(&mut d, Some(&mut e), &self.weights_at(&self.fit, scale));
        // MINPACK's diag: the column norms of the (weighted) unscaled D.
        let w: Vec<f64> = d.column_iter().map(|c| c.norm()).collect();
        let t = scale_factors(self.options.scaling, &d, &self.identified, &self.extremal);
        let ls = LeastSquares::new(scale_columns(d, &t), Some(&e));
        if ls.rank < self.identified.len() {
            self.stop = Some(StopReason::RankDeficient);
            return None;
        }
        let cost_before = self.cost_at(&self.fit, scale);
        // D is built, so the forward pass it came from is free for the tries.
        let mut pass = self.forward.take().unwrap_or_default();
        let Some(Accepted { x, next, fit, damping, rejected }) =
            self.accepted_try(&ls, &t, (cost_before, scale), &mut pass)
        else {
            self.stop = Some(StopReason::Stalled);
            return None;
        };
        let diverged_at = 1e4 * self.initial_fit.rms_mm.max(1.0);
        if !fit.is_finite() || fit.rms_mm > diverged_at || next.iter().any(|v| !v.is_finite()) {
            self.stop = Some(StopReason::Diverged);
            return None;
        }
        let cost_after = self.cost_at(&fit, scale);
        let relative_cost_change = if cost_before > 0.0 { (cost_before - cost_after).abs() / cost_before } else { 0.0 };
        let w_step = (0..t.len()).map(|c| (w[c] * t[c] * x[c]).powi(2)).sum::<f64>().sqrt();
        let w_params = self.identified.iter().enumerate().map(|(c, &j)| (w[c] * next[j]).powi(2)).sum::<f64>().sqrt();
        let xtol = self.options.parameter_tolerance;
        let record = IterationRecord {
            iteration: self.history.len() + 1,
            parameters: next.clone(),
            rms_mm: fit.rms_mm,
            vaf_percent: fit.vaf_percent,
            test_rms_mm: self.test_rms_mm(&fit),
            loss_scale_mm: scale,
            step_norm: x.norm(),
            relative_cost_change,
            relative_step: if w_params > 0.0 { w_step / w_params } else { w_step },
            condition_number: ls.condition_number(),
            singular_values: ls.singular_values,
            damping,
            rejected,
        };
        self.params = next;
        self.fit = fit;
        self.jacobian = OnceCell::new();
        self.forward = Some(pass);
        self.statistics = OnceCell::new();
        self.residuals = OnceCell::new();
        self.revision = next_revision();
        if cost_after == 0.0
            || relative_cost_change <= self.options.cost_tolerance
            || w_step <= xtol * (w_params + xtol)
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
        // The D of the last step: fitted poses only, weighted as IRLS weighs them.
        let scale = self.loss_scale_at(&self.fit);
        let weights = self.weights_at(&self.fit, scale);
        let mut d = self.jacobian().clone();
        Self::weigh_rows(&mut d, None, &weights);
        let t = scale_factors(self.options.scaling, &d, &self.identified, &self.extremal);
        let ls = LeastSquares::new(scale_columns(d, &t), None);
        let n = self.identified.len();
        let m = self.fit_poses();
        let dof = (3 * m).saturating_sub(n);
        let mut std_errors = vec![None; self.model.n_parameters()];
        let (correlation, std_error_note) = if ls.rank < n {
            (None, Some(STD_ERRORS_RANK_DEFICIENT))
        } else if dof == 0 {
            (None, Some(STD_ERRORS_NO_DOF))
        } else {
            let weighted_ssr: f64 = self.fit.errors.iter().zip(&weights).map(|(e, w)| w * e.norm_squared()).sum();
            let sigma2 = weighted_ssr / dof as f64;
            // cov = sigma^2 H (A^T A)^-1 H, back in parameter units; A has full
            // rank here. The correlations do not depend on sigma^2.
            let mut c0 = ls.normal_inverse();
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
            (Some(correlation), None)
        };
        Statistics {
            observability_index: observability_index(&ls.singular_values, m),
            condition_number: ls.condition_number(),
            rank: ls.rank,
            singular_values: ls.singular_values,
            v: ls.v,
            std_errors,
            correlation,
            std_error_note,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Input, Joint, Link, ModelFile, Parameter};
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// A chain whose endpoint is linear in its two identified parameters:
    /// Rz(0) Tz(s0) Tx(a0) Rx(0), then a measured joint with no length, so
    /// the endpoint is (a0, 0, s0) and each pose's C is [[0, 1], [0, 0], [1, 0]].
    fn linear_model() -> Model {
        let p = |name: &str, nominal: f64, identify: bool| Parameter {
            name: name.into(),
            unit: "mm".into(),
            nominal,
            identify,
        };
        let file = ModelFile {
            name: "linear".into(),
            inputs: vec![Input { name: "q".into(), unit: "rad".into(), range: [0.0, 1.0], default: None }],
            parameters: vec![
                p("theta0", 0.0, false),
                p("s0", 10.0, true),
                p("a0", 20.0, true),
                p("alpha0", 0.0, false),
                p("d1", 0.0, false),
                p("alpha1", 0.0, false),
                p("beta1", 0.0, false),
            ],
            links: vec![
                Link::Dh {
                    joint: Joint::Fixed { theta: "theta0".into() },
                    s: "s0".into(),
                    a: "a0".into(),
                    alpha: "alpha0".into(),
                },
                Link::Hayati {
                    joint: Joint::Measured { input: "q".into() },
                    d: "d1".into(),
                    alpha: "alpha1".into(),
                    beta: "beta1".into(),
                },
            ],
            planar: None,
        };
        Model::new(file).unwrap()
    }

    fn noisy_linear_trial(m: usize, sigma: f64, seed: u64) -> Trial {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let n = Normal::new(0.0, sigma).unwrap();
        let (s_true, a_true) = (12.0, 18.5);
        let measured = (0..m)
            .map(|_| Vector3::new(a_true + n.sample(&mut rng), n.sample(&mut rng), s_true + n.sample(&mut rng)))
            .collect();
        Trial {
            name: "linear".into(),
            input_names: vec!["q".into()],
            inputs: (0..m).map(|p| p as f64 / m as f64).collect(),
            measured,
            time: (0..m).map(|p| p as f64).collect(),
        }
    }

    #[test]
    fn standard_errors_match_the_closed_form_linear_case() {
        let m = 40;
        let trial = noisy_linear_trial(m, 0.3, 5);
        let options = Options { method: Method::GaussNewton, scaling: Scaling::None, ..Options::default() };
        let mut cal = Calibration::new(linear_model(), trial.clone(), options).unwrap();
        assert_eq!(cal.solve(), StopReason::Converged);
        // OLS: s0 = mean(z), a0 = mean(x); D^T D = m I; sigma^2 = SSR / (3m - 2).
        let mean = |k: usize| trial.measured.iter().map(|y| y[k]).sum::<f64>() / m as f64;
        let (s_hat, a_hat) = (mean(2), mean(0));
        assert!((cal.parameters()[1] - s_hat).abs() < 1e-10 && (cal.parameters()[2] - a_hat).abs() < 1e-10);
        let ssr: f64 = trial.measured.iter().map(|y| (y.x - a_hat).powi(2) + y.y.powi(2) + (y.z - s_hat).powi(2)).sum();
        let se = (ssr / (3 * m - 2) as f64 / m as f64).sqrt();
        let stats = cal.statistics();
        for j in [1, 2] {
            let got = stats.std_errors[j].unwrap();
            assert!((got - se).abs() <= 1e-9 * se, "parameter {j}: {got} vs {se}");
        }
        // s0 and a0 act on orthogonal axes: uncorrelated.
        assert!(stats.correlation.as_ref().unwrap()[(0, 1)].abs() < 1e-12);
        // The standard errors do not depend on the scaling.
        for scaling in [Scaling::Column, Scaling::Extremal] {
            let mut c = Calibration::new(linear_model(), trial.clone(), Options { scaling, ..options }).unwrap();
            c.solve();
            assert!((c.statistics().std_errors[1].unwrap() - se).abs() <= 1e-9 * se, "{scaling:?}");
        }
    }

    fn index_finger_from(init_error: f64, seed: u64, options: Options) -> Calibration {
        let model = Model::index_finger();
        let truth = Model::index_finger_truth();
        let curl = crate::sim::CurlOptions { poses: 200, ..Default::default() };
        let inputs = crate::sim::curl_inputs(&model, &curl);
        let trial = crate::sim::simulate(&model, &truth, &inputs, 25.0, crate::sim::Noise::PAPER, seed);
        let initial = crate::sim::perturb(&truth, &model.identified(), init_error, seed);
        Calibration::with_initial(model, trial, options, initial).unwrap()
    }

    /// A CPU with AVX2 runs the QR's AVX2 copy; the fit is the same to the bit
    /// as on one without (see `crate::simd`).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn a_solve_gives_the_same_bits_with_and_without_avx2() {
        // On a CPU with AVX2 (CI's has it) the two solves take different copies.
        assert_eq!(crate::simd::avx2(), std::arch::is_x86_feature_detected!("avx2"));
        assert!(!crate::simd::portable(crate::simd::avx2));
        let mut fast = index_finger_from(0.1, 7, Options::default());
        let mut portable = fast.clone();
        fast.solve();
        crate::simd::portable(|| portable.solve());
        assert_eq!(fast.iterations(), portable.iterations());
        assert_eq!(fast.parameters(), portable.parameters());
        assert_eq!(
            fast.history().last().map(|r| &r.singular_values),
            portable.history().last().map(|r| &r.singular_values)
        );
    }

    #[test]
    fn levenberg_marquardt_rejects_a_step_that_raises_the_cost_then_converges() {
        // Almost no damping from a poor start: the Gauss-Newton-like first try overshoots.
        let options = Options { damping: 1e-12, ..Options::default() };
        let mut found = None;
        for seed in 1..40 {
            let mut cal = index_finger_from(0.8, seed, options);
            let reason = cal.solve();
            if cal.history().iter().any(|h| h.rejected > 0) {
                found = Some((seed, reason, cal));
                break;
            }
        }
        let (seed, reason, cal) = found.expect("some 80 % start needs a rejected try");
        assert_eq!(reason, StopReason::Converged, "seed {seed}");
        // The cost never rose over an accepted step.
        let mut rms = cal.initial_fit().rms_mm;
        for h in cal.history() {
            assert!(h.rms_mm <= rms * (1.0 + 1e-12), "seed {seed}, iteration {}", h.iteration);
            rms = h.rms_mm;
            if h.rejected > 0 {
                assert!(h.damping.unwrap() > 0.0);
            }
        }
    }

    #[test]
    fn a_step_without_any_acceptable_try_stalls_and_is_not_converged() {
        let options = Options { damping: 1e-12, max_rejected_tries: 1, ..Options::default() };
        let mut stalled = None;
        for seed in 1..40 {
            let mut cal = index_finger_from(0.8, seed, options);
            if cal.solve() == StopReason::Stalled {
                stalled = Some(cal);
                break;
            }
        }
        let cal = stalled.expect("one rejected try allowed: some start stalls");
        assert!(!cal.converged());
        assert!(cal.fit().is_finite());
        assert!(StopReason::Stalled.describe().contains("stalled"));
    }

    #[test]
    fn gauss_newton_that_blows_up_reports_diverged_and_keeps_the_last_good_parameters() {
        let model = Model::index_finger();
        let truth = Model::index_finger_truth();
        let inputs = crate::sim::curl_inputs(&model, &crate::sim::CurlOptions { poses: 100, ..Default::default() });
        let trial = crate::sim::simulate(&model, &truth, &inputs, 25.0, crate::sim::Noise::NONE, 1);
        let mut diverged = false;
        // Wild starts for the joint offset: GN's linearisation is useless there.
        for (k, b) in [3.0, 2.5, 2.0, -2.0, 4.0].into_iter().enumerate() {
            let mut init = truth.clone();
            init[model.parameter_index("b").unwrap()] = b;
            init[model.parameter_index("alpha1").unwrap()] = 1.2 + k as f64;
            let options = Options { method: Method::GaussNewton, ..Options::default() };
            let mut cal = Calibration::with_initial(model.clone(), trial.clone(), options, init).unwrap();
            if cal.solve() == StopReason::Diverged {
                let last = cal.history().last().map_or(cal.initial_parameters().to_vec(), |h| h.parameters.clone());
                assert_eq!(cal.parameters(), &last[..], "the last good parameters are kept");
                assert!(cal.fit().is_finite());
                diverged = true;
                break;
            }
        }
        assert!(diverged, "one of the wild starts must diverge");
    }

    #[test]
    fn convergence_test_is_free_of_units_and_poses() {
        // Rescaling a length parameter's unit changes nothing: the same
        // iteration count under scaling none for 200 and 400 poses.
        let its = |poses: usize| {
            let model = Model::index_finger();
            let truth = Model::index_finger_truth();
            let inputs = crate::sim::curl_inputs(&model, &crate::sim::CurlOptions { poses, ..Default::default() });
            let trial = crate::sim::simulate(&model, &truth, &inputs, 25.0, crate::sim::Noise::PAPER, 3);
            let options = Options { scaling: Scaling::None, ..Options::default() };
            let mut cal = Calibration::new(model, trial, options).unwrap();
            assert_eq!(cal.solve(), StopReason::Converged);
            cal.iterations()
        };
        let (a, b) = (its(200), its(400));
        assert!(a.abs_diff(b) <= 1, "{a} vs {b} iterations");
    }
}
