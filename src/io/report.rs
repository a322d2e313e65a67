//! The report JSON of `calibrate` and the output of `analyze` (DESIGN §4).
//! Every number is finite: a value that cannot be computed is `null`.

use serde::Serialize;

use crate::calibration::{Analysis, Calibration, Observability, PoseCountPoint, ReductionStep, Scaling};

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Finite or zero, for fields whose schema is a plain number.
fn num(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterReport {
    pub value: f64,
    pub initial: f64,
    pub identified: bool,
    pub std_error: Option<f64>,
    pub unit: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HistoryEntry {
    pub iteration: usize,
    pub rms_mm: f64,
    pub vaf_percent: f64,
    pub step_norm: f64,
    pub condition_number: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    pub best_solve_s: f64,
    pub median_solve_s: f64,
}

/// What `fingercal calibrate --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Parameters by name; serialised in Table 1 order.
    #[serde(serialize_with = "ordered")]
    pub parameters: Vec<(String, ParameterReport)>,
    pub rms_mm: f64,
    pub vaf_percent: f64,
    pub initial_rms_mm: f64,
    pub initial_vaf_percent: f64,
    pub iterations: usize,
    pub converged: bool,
    pub stop_reason: Option<String>,
    pub condition_number: Option<f64>,
    pub observability_index: f64,
    pub singular_values: Vec<f64>,
    pub scaling: Scaling,
    pub method: String,
    pub poses: usize,
    pub history: Vec<HistoryEntry>,
    /// Correlation of the identified parameters' estimates.
    pub correlation: Correlation,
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
        let model = cal.model();
        let parameters = model
            .parameters()
            .iter()
            .enumerate()
            .map(|(j, p)| {
                (
                    p.name.clone(),
                    ParameterReport {
                        value: num(cal.parameters()[j]),
                        initial: num(cal.initial_parameters()[j]),
                        identified: cal.identified().contains(&j),
                        std_error: stats.std_errors[j].and_then(finite),
                        unit: p.unit.clone(),
                    },
                )
            })
            .collect();
        Report {
            parameters,
            rms_mm: num(cal.fit().rms_mm),
            vaf_percent: num(cal.fit().vaf_percent),
            initial_rms_mm: num(cal.initial_fit().rms_mm),
            initial_vaf_percent: num(cal.initial_fit().vaf_percent),
            iterations: cal.iterations(),
            converged: cal.converged(),
            stop_reason: cal
                .stop_reason()
                .map(|r| serde_json::to_value(r).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()),
            condition_number: stats.condition_number.and_then(finite),
            observability_index: num(stats.observability_index),
            singular_values: stats.singular_values.iter().map(|&s| num(s)).collect(),
            scaling: cal.options().scaling,
            method: cal.options().method.name().into(),
            poses: cal.trial().len(),
            history: cal
                .history()
                .iter()
                .map(|h| HistoryEntry {
                    iteration: h.iteration,
                    rms_mm: num(h.rms_mm),
                    vaf_percent: num(h.vaf_percent),
                    step_norm: num(h.step_norm),
                    condition_number: h.condition_number.and_then(finite),
                })
                .collect(),
            correlation: Correlation {
                parameters: cal.identified().iter().map(|&j| model.parameters()[j].name.clone()).collect(),
                matrix: (0..stats.correlation.nrows())
                    .map(|r| (0..stats.correlation.ncols()).map(|c| num(stats.correlation[(r, c)])).collect())
                    .collect(),
            },
            timing: None,
        }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|_| "{}".into())
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FullSection {
    pub parameters: Vec<String>,
    pub singular_values: Vec<f64>,
    pub rank: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReducedSection {
    pub parameters: Vec<String>,
    pub singular_values_unscaled: Vec<f64>,
    pub singular_values_scaled: Vec<f64>,
    pub condition_number_unscaled: Option<f64>,
    pub condition_number_scaled: Option<f64>,
    pub observability: Observability,
}

/// What `fingercal analyze --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnalyzeReport {
    pub full: FullSection,
    pub reduction: Vec<ReductionStep>,
    pub reduced: ReducedSection,
    pub by_pose_count: Vec<PoseCountPoint>,
}

impl AnalyzeReport {
    pub fn new(a: &Analysis, names: &[String]) -> AnalyzeReport {
        let pick = |idx: &[usize]| idx.iter().map(|&j| names[j].clone()).collect::<Vec<_>>();
        let clean = |v: &[f64]| v.iter().map(|&s| num(s)).collect::<Vec<_>>();
        AnalyzeReport {
            full: FullSection {
                parameters: pick(&a.full_parameters),
                singular_values: clean(&a.full.singular_values),
                rank: a.full.rank,
            },
            reduction: a
                .reduction
                .steps
                .iter()
                .map(|s| ReductionStep { condition_number: s.condition_number.and_then(finite), ..s.clone() })
                .collect(),
            reduced: ReducedSection {
                parameters: pick(&a.reduction.remaining),
                singular_values_unscaled: clean(&a.reduced_unscaled.singular_values),
                singular_values_scaled: clean(&a.reduced_scaled.singular_values),
                condition_number_unscaled: a.reduced_unscaled.condition_number.and_then(finite),
                condition_number_scaled: a.reduced_scaled.condition_number.and_then(finite),
                observability: a.observability,
            },
            by_pose_count: a
                .by_pose_count
                .iter()
                .map(|p| PoseCountPoint {
                    condition_number: p.condition_number.and_then(finite),
                    observability_index: num(p.observability_index),
                    ..*p
                })
                .collect(),
        }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|_| "{}".into())
    }
}
