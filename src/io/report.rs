//! The report JSON of `calibrate` and the output of `analyze` (DESIGN §4).
//! Every number is finite: a value that cannot be computed is `null`.

use serde::Serialize;

use crate::calibration::{
    Analysis, Calibration, FitQuality, IterationRecord, Loss, Observability, PoseCountPoint, PoseSet, ReductionRule,
    ReductionStep, Scaling, SetFit, VAF_UNDEFINED,
};
use crate::kinematics::Parameter;

/// A number as it may be reported: itself when finite, else `None` (`null`).
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// `finite`, noting in `warnings` what went missing and why.
fn checked(x: f64, what: &str, warnings: &mut Vec<String>) -> Option<f64> {
    let v = finite(x);
    if v.is_none() {
        warnings.push(format!("{what} is not a finite number and is reported as null"));
    }
    v
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterReport {
    pub value: Option<f64>,
    pub initial: Option<f64>,
    pub identified: bool,
    pub std_error: Option<f64>,
    pub unit: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HistoryEntry {
    pub iteration: usize,
    pub rms_mm: Option<f64>,
    pub vaf_percent: Option<f64>,
    pub step_norm: Option<f64>,
    pub relative_cost_change: Option<f64>,
    pub relative_step: Option<f64>,
    pub condition_number: Option<f64>,
    pub damping: Option<f64>,
    pub rejected: usize,
    pub test_rms_mm: Option<f64>,
    pub loss_scale_mm: Option<f64>,
}

/// RMS and VAF of another trial at the calibrated parameters (`--validate`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OtherTrial {
    pub file: String,
    pub poses: usize,
    pub rms_mm: Option<f64>,
    pub vaf_percent: Option<f64>,
}

/// Hold-out and cross-trial validation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Validation {
    /// The held-out fraction and its seed; `null` without `--holdout`.
    pub holdout_fraction: Option<f64>,
    /// `block` or `random`; `null` without a hold-out.
    pub holdout_by: Option<String>,
    pub seed: Option<u64>,
    /// 0-based indices into the trial.
    pub train_poses: Vec<usize>,
    pub test_poses: Vec<usize>,
    pub train_rms_mm: Option<f64>,
    pub test_rms_mm: Option<f64>,
    pub test_vaf_percent: Option<f64>,
    pub other: Vec<OtherTrial>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    pub best_solve_s: f64,
    pub median_solve_s: f64,
    pub runs: usize,
}

impl Timing {
    /// Best and median of `times` (seconds); `None` for no times.
    pub fn of(mut times: Vec<f64>) -> Option<Timing> {
        times.retain(|t| t.is_finite());
        times.sort_by(f64::total_cmp);
        Some(Timing { best_solve_s: *times.first()?, median_solve_s: times[times.len() / 2], runs: times.len() })
    }
}

/// The convergence test in force (see `Options`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerances {
    pub cost_tolerance: f64,
    pub parameter_tolerance: f64,
    pub max_iterations: usize,
}

/// What `fingercal calibrate --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Parameters by name; serialised in Table 1 order.
    #[serde(serialize_with = "ordered")]
    pub parameters: Vec<(String, ParameterReport)>,
    pub rms_mm: Option<f64>,
    pub vaf_percent: Option<f64>,
    pub initial_rms_mm: Option<f64>,
    pub initial_vaf_percent: Option<f64>,
    pub iterations: usize,
    pub converged: bool,
    pub stop_reason: Option<String>,
    /// `stop_reason` in words.
    pub stop_message: Option<String>,
    pub condition_number: Option<f64>,
    pub observability_index: Option<f64>,
    /// Of the scaled D; `null` if any is not finite.
    pub singular_values: Option<Vec<f64>>,
    pub scaling: Scaling,
    pub method: String,
    /// `ls` (least squares) or `eiv` (errors in variables).
    pub estimator: String,
    /// The noise model's σ per input, rad, by name; `null` without a noise model.
    pub input_noise_rad: Option<std::collections::BTreeMap<String, f64>>,
    pub position_noise_mm: Option<f64>,
    /// The weighted cost over its degrees of freedom under the noise model
    /// (about 1 when the noise model is right); `null` without one.
    pub chi2_per_dof: Option<f64>,
    /// The RMS against the floor the noise allows; `null` when not a number.
    pub fit_quality: Option<FitQuality>,
    /// `model` or `sandwich`.
    pub std_errors: String,
    pub tolerances: Tolerances,
    pub poses: usize,
    /// Poses fitted: not held out, not excluded.
    pub fit_poses: usize,
    /// Poses excluded by hand (the app), 0-based.
    pub excluded_poses: Vec<usize>,
    pub loss: Loss,
    /// The loss scale k at the solution, mm (robust losses only).
    pub loss_scale_mm: Option<f64>,
    /// Outliers by `outlier_rule`, 0-based.
    pub outliers: Vec<usize>,
    /// `median` (error norm above `outlier_threshold_mm`) or `noise_model`
    /// (Mahalanobis distance above `outlier_distance_threshold`, in σ).
    pub outlier_rule: String,
    pub outlier_threshold_mm: Option<f64>,
    pub outlier_distance_threshold: Option<f64>,
    pub outlier_factor: f64,
    /// RMS and VAF over the fitted poses that are not outliers.
    pub inlier_rms_mm: Option<f64>,
    pub inlier_vaf_percent: Option<f64>,
    /// `null` without `--holdout` or `--validate`.
    pub validation: Option<Validation>,
    pub history: Vec<HistoryEntry>,
    /// Correlation of the identified parameters' estimates; `null` when the
    /// standard errors are undefined (see `warnings`).
    pub correlation: Option<Correlation>,
    /// Every value reported as null, and why.
    pub warnings: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<Timing>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Correlation {
    pub parameters: Vec<String>,
    /// Row-major, parameters x parameters.
    pub matrix: Vec<Vec<f64>>,
}

fn ordered<S: serde::Serializer>(v: &[(String, ParameterReport)], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut map = s.serialize_map(Some(v.len()))?;
    for (k, p) in v {
        map.serialize_entry(k, p)?;
    }
    map.end()
}

impl Report {
    pub fn new(cal: &Calibration) -> Report {
        let stats = cal.statistics();
        let mut warnings = Vec::new();
        let parameters = parameter_reports(cal, &mut warnings);
        warnings.extend(statistics_warnings(cal));
        let singular_values =
            stats.singular_values.iter().all(|s| s.is_finite()).then(|| stats.singular_values.clone());
        if singular_values.is_none() {
            warnings.push("singular_values are null: the Jacobian is not finite".into());
        }
        let rms_mm = checked(cal.fit().rms_mm, "rms_mm", &mut warnings);
        let initial_rms_mm = checked(cal.initial_fit().rms_mm, "initial_rms_mm", &mut warnings);
        let options = cal.options();
        let res = cal.residuals();
        let fit_quality = cal.fit_quality();
        warnings.extend(fit_quality.as_ref().and_then(FitQuality::warning));
        warnings.extend(cal.least_squares_glove_warning());
        if res.rule == crate::calibration::OutlierRule::Median && !res.outliers().is_empty() {
            warnings.push(format!(
                "the outliers are by the median rule ({}x the median error norm), which is rough: a pose far from \
                 the knuckle under glove noise exceeds it without being wrong; give the noise (--input-noise, \
                 --position-noise, or a `# noise:` line in the trial) for the noise model's test",
                options.outlier_factor
            ));
        }
        Report {
            parameters,
            rms_mm,
            vaf_percent: cal.fit().vaf_percent.and_then(finite),
            initial_rms_mm,
            initial_vaf_percent: cal.initial_fit().vaf_percent.and_then(finite),
            iterations: cal.iterations(),
            converged: cal.converged(),
            stop_reason: cal.stop_reason().map(|r| r.name().to_string()),
            stop_message: cal.stop_reason().map(|r| r.describe().to_string()),
            condition_number: stats.condition_number.and_then(finite),
            observability_index: stats.observability_index.and_then(finite),
            singular_values,
            scaling: options.scaling,
            method: options.method.name().into(),
            estimator: options.estimator.name().into(),
            input_noise_rad: cal
                .noise_model()
                .map(|n| cal.trial().input_names.iter().cloned().zip(n.input_rad.iter().copied()).collect()),
            position_noise_mm: cal.noise_model().map(|n| n.position_mm),
            chi2_per_dof: stats.chi2_per_dof.and_then(finite),
            fit_quality,
            std_errors: stats.std_errors_kind.name().into(),
            tolerances: Tolerances {
                cost_tolerance: options.cost_tolerance,
                parameter_tolerance: options.parameter_tolerance,
                max_iterations: options.max_iterations,
            },
            poses: cal.trial().len(),
            fit_poses: cal.fit_poses(),
            excluded_poses: cal.poses_in(PoseSet::Excluded),
            loss: options.loss,
            loss_scale_mm: res.loss_scale_mm.and_then(finite),
            outliers: res.outliers(),
            outlier_rule: res.rule.name().into(),
            outlier_threshold_mm: res.threshold_mm.and_then(finite),
            outlier_distance_threshold: res.distance_threshold.and_then(finite),
            outlier_factor: options.outlier_factor,
            inlier_rms_mm: res.inliers.rms_mm.and_then(finite),
            inlier_vaf_percent: res.inliers.vaf_percent.and_then(finite),
            validation: Validation::of_split(cal),
            history: cal.history().iter().map(HistoryEntry::of).collect(),
            correlation: Correlation::of(cal),
            warnings,
            timing: None,
        }
    }

    /// Adds another trial's RMS and VAF at the calibrated parameters
    /// (`--validate`), creating the validation section if needed.
    pub fn add_other_trial(&mut self, cal: &Calibration, file: &str, fit: SetFit) {
        let v = self.validation.get_or_insert_with(|| Validation::of(cal));
        v.other.push(OtherTrial {
            file: file.to_string(),
            poses: fit.poses,
            rms_mm: fit.rms_mm.and_then(finite),
            vaf_percent: fit.vaf_percent.and_then(finite),
        });
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|_| "{}".into())
    }
}

/// Each parameter's value, initial value, flag, standard error and unit, in
/// Table 1 order; a value that is not finite is null, with a warning.
fn parameter_reports(cal: &Calibration, warnings: &mut Vec<String>) -> Vec<(String, ParameterReport)> {
    let stats = cal.statistics();
    let params = cal.model().parameters();
    let report = |(j, p): (usize, &Parameter)| {
        let report = ParameterReport {
            value: checked(cal.parameters()[j], &format!("{}'s value", p.name), warnings),
            initial: checked(cal.initial_parameters()[j], &format!("{}'s initial value", p.name), warnings),
            identified: cal.identified().contains(&j),
            std_error: stats.std_errors[j].and_then(finite),
            unit: p.unit.clone(),
        };
        (p.name.clone(), report)
    };
    params.iter().enumerate().map(report).collect()
}

/// Why the standard errors, the VAF or the condition number are null, if they are.
fn statistics_warnings(cal: &Calibration) -> Vec<String> {
    let stats = cal.statistics();
    let mut warnings = Vec::new();
    if let Some(note) = stats.std_error_note {
        warnings.push(note.to_string());
    }
    if cal.fit().vaf_percent.is_none() {
        warnings.push(VAF_UNDEFINED.to_string());
    }
    if stats.condition_number.is_none() {
        warnings.push("condition_number is null: the scaled D is rank deficient".into());
    }
    if let Some(w) = cal.noise_model_warning() {
        warnings.push(w);
    }
    if cal.noise_model().is_some_and(|n| !n.has_input_noise()) && cal.corrected_inputs().is_some() {
        warnings.push("no input has noise in the noise model: errors in variables is least squares here".into());
    }
    warnings
}

impl HistoryEntry {
    /// One iteration's record, every number finite or null.
    fn of(h: &IterationRecord) -> HistoryEntry {
        HistoryEntry {
            iteration: h.iteration,
            rms_mm: finite(h.rms_mm),
            vaf_percent: h.vaf_percent.and_then(finite),
            step_norm: finite(h.step_norm),
            relative_cost_change: finite(h.relative_cost_change),
            relative_step: finite(h.relative_step),
            condition_number: h.condition_number.and_then(finite),
            damping: h.damping.and_then(finite),
            rejected: h.rejected,
            test_rms_mm: h.test_rms_mm.and_then(finite),
            loss_scale_mm: h.loss_scale_mm.and_then(finite),
        }
    }
}

impl Correlation {
    /// The identified parameters' correlations; `None` when the standard
    /// errors are undefined.
    fn of(cal: &Calibration) -> Option<Correlation> {
        cal.statistics().correlation.as_ref().map(|c| Correlation {
            parameters: cal.model().parameter_names(cal.identified()),
            matrix: (0..c.nrows()).map(|r| (0..c.ncols()).map(|k| c[(r, k)]).collect()).collect(),
        })
    }
}

impl Validation {
    /// The validation section: with a hold-out or a pose selection, the
    /// train / test split (and the hold-out's fraction and seed); else none.
    fn of_split(cal: &Calibration) -> Option<Validation> {
        match (cal.holdout(), cal.selection()) {
            (Some(h), _) => Some(Validation {
                holdout_fraction: Some(h.fraction),
                holdout_by: Some(h.by.name().into()),
                seed: Some(h.seed),
                ..Validation::of(cal)
            }),
            (None, Some(_)) => Some(Validation::of(cal)),
            (None, None) => None,
        }
    }

    /// The train / test split of a calibration (no hold-out: every fitted pose trains).
    fn of(cal: &Calibration) -> Validation {
        let res = cal.residuals();
        let test = res.test.unwrap_or(SetFit { poses: 0, rms_mm: None, vaf_percent: None });
        Validation {
            holdout_fraction: None,
            holdout_by: None,
            seed: None,
            train_poses: cal.poses_in(PoseSet::Train),
            test_poses: cal.poses_in(PoseSet::Test),
            train_rms_mm: res.train.rms_mm.and_then(finite),
            test_rms_mm: test.rms_mm.and_then(finite),
            test_vaf_percent: test.vaf_percent.and_then(finite),
            other: Vec::new(),
        }
    }
}

/// The per-pose residuals file (`calibrate --residuals`, the app's export):
/// `pose,t,ex,ey,ez,norm,weight,outlier,set`, one row per pose; `set` is
/// train, test or excluded; `outlier` is 1 or 0. Errors are measured minus
/// predicted at the measured inputs, mm. Errors in variables adds one column
/// `dq_<input>` per input: the correction q^ - q of the pose's reading, rad.
pub fn residuals_csv(cal: &Calibration) -> String {
    use std::fmt::Write;
    let res = cal.residuals();
    let errors = &cal.fit().errors;
    let corrections = cal.input_corrections();
    let names = &cal.trial().input_names;
    let k = names.len();
    let mut out = String::with_capacity(80 * (errors.len() + 1));
    out.push_str("pose,t,ex,ey,ez,norm,weight,outlier,set");
    if corrections.is_some() {
        for n in names {
            let _ = write!(out, ",dq_{n}");
        }
    }
    out.push('\n');
    let num = |x: f64| if x.is_finite() { format!("{x}") } else { String::new() };
    for (p, e) in errors.iter().enumerate() {
        let _ = write!(
            out,
            "{p},{},{},{},{},{},{},{},{}",
            num(cal.trial().time[p]),
            num(e.x),
            num(e.y),
            num(e.z),
            num(res.norms[p]),
            num(res.weights[p]),
            u8::from(res.outlier[p]),
            res.sets[p].name()
        );
        if let Some(c) = &corrections {
            for v in &c[p * k..(p + 1) * k] {
                let _ = write!(out, ",{}", num(*v));
            }
        }
        out.push('\n');
    }
    out
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FullSection {
    pub parameters: Vec<String>,
    pub singular_values: Vec<f64>,
    /// Entry k is v_k, the right singular vector of sigma_k, in the order of
    /// `parameters` (unit norm, any sign).
    pub right_singular_vectors: Vec<Vec<f64>>,
    pub rank: usize,
    pub condition_number: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReducedSection {
    pub parameters: Vec<String>,
    pub singular_values_unscaled: Vec<f64>,
    pub singular_values_scaled: Vec<f64>,
    pub condition_number_unscaled: Option<f64>,
    pub condition_number_scaled: Option<f64>,
    /// Of the scaled D.
    pub observability: Observability,
}

/// What `fingercal analyze --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnalyzeReport {
    pub full: FullSection,
    pub reduction_rule: ReductionRule,
    pub reduction: Vec<ReductionStep>,
    /// What the reduction log must say besides its rows (e.g. a capped search).
    pub reduction_notes: Vec<String>,
    pub reduced: ReducedSection,
    /// Extremal scaling.
    pub by_pose_count: Vec<PoseCountPoint>,
}

impl AnalyzeReport {
    pub fn new(a: &Analysis, names: &[String]) -> AnalyzeReport {
        let pick = |idx: &[usize]| idx.iter().map(|&j| names[j].clone()).collect::<Vec<_>>();
        let v = &a.full.v;
        AnalyzeReport {
            full: FullSection {
                parameters: pick(&a.full_parameters),
                singular_values: a.full.singular_values.clone(),
                right_singular_vectors: (0..v.ncols()).map(|k| v.column(k).iter().copied().collect()).collect(),
                rank: a.full.rank,
                condition_number: a.full.condition_number.and_then(finite),
            },
            reduction_rule: a.reduction.rule,
            reduction: a
                .reduction
                .steps
                .iter()
                .map(|s| ReductionStep { condition_number: s.condition_number.and_then(finite), ..s.clone() })
                .collect(),
            reduction_notes: a.reduction.notes.clone(),
            reduced: ReducedSection {
                parameters: pick(&a.reduction.remaining),
                singular_values_unscaled: a.reduced_unscaled.singular_values.clone(),
                singular_values_scaled: a.reduced_scaled.singular_values.clone(),
                condition_number_unscaled: a.reduced_unscaled.condition_number.and_then(finite),
                condition_number_scaled: a.reduced_scaled.condition_number.and_then(finite),
                observability: a.observability,
            },
            by_pose_count: a
                .by_pose_count
                .iter()
                .map(|p| PoseCountPoint {
                    condition_number: p.condition_number.and_then(finite),
                    observability_index: p.observability_index.and_then(finite),
                    ..*p
                })
                .collect(),
        }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|_| "{}".into())
    }
}
