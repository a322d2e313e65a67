//! Repeatability between trials (Table 4, trials 1 and 2): two calibrations
//! of one model, parameter by parameter, and each trial at the other's
//! parameters.

use serde::Serialize;

use super::solver::{Calibration, Fit};
use crate::error::{Error, Result};

/// A difference is flagged when it exceeds this many standard errors.
pub const SIGNIFICANT_SE: f64 = 2.0;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterComparison {
    pub name: String,
    pub unit: String,
    pub a: f64,
    pub b: f64,
    /// b - a.
    pub difference: f64,
    /// sqrt(sigma_a^2 + sigma_b^2); `None` when either standard error is undefined.
    pub std_error: Option<f64>,
    /// |difference| > 2 std_error; `None` without a standard error.
    pub significant: Option<bool>,
}

/// One trial's side of a comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompareSide {
    pub trial: String,
    pub poses: usize,
    pub rms_mm: Option<f64>,
    /// This trial's RMS at the other trial's parameters.
    pub rms_at_other_mm: Option<f64>,
    pub stop_reason: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The identified parameters, in Table 1 order.
    pub parameters: Vec<ParameterComparison>,
    pub a: CompareSide,
    pub b: CompareSide,
    /// How many identified parameters differ by more than 2 standard errors.
    pub significant: usize,
    /// Why the standard errors may not be trusted (least squares on a noisy glove).
    pub warnings: Vec<String>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Compares two calibrations (normally both solved) of one model with one
/// identified set. Different models are an error.
pub fn compare(a: &Calibration, b: &Calibration) -> Result<Comparison> {
    let (ma, mb) = (a.model(), b.model());
    if ma.all_parameter_names() != mb.all_parameter_names()
        || a.trial().input_names != b.trial().input_names
        || ma.links() != mb.links()
    {
        return Err(Error::new(format!(
            "compare needs both trials calibrated with one model: `{}` and `{}` were calibrated with different \
             models ({} and {})",
            a.trial().name,
            b.trial().name,
            ma.name(),
            mb.name()
        )));
    }
    if a.identified() != b.identified() {
        return Err(Error::new("compare needs the same parameters identified in both trials"));
    }
    let (sa, sb) = (a.statistics(), b.statistics());
    let parameters: Vec<ParameterComparison> = a
        .identified()
        .iter()
        .map(|&j| {
            let p = &ma.parameters()[j];
            let (va, vb) = (a.parameters()[j], b.parameters()[j]);
            let difference = vb - va;
            let std_error = sa.std_errors[j].zip(sb.std_errors[j]).map(|(x, y)| x.hypot(y)).and_then(finite);
            ParameterComparison {
                name: p.name.clone(),
                unit: p.unit.clone(),
                a: va,
                b: vb,
                difference,
                std_error,
                significant: std_error.map(|se| difference.abs() > SIGNIFICANT_SE * se),
            }
        })
        .collect();
    let side = |c: &Calibration, other: &Calibration| CompareSide {
        trial: c.trial().name.clone(),
        poses: c.trial().len(),
        rms_mm: finite(c.fit().rms_mm),
        rms_at_other_mm: finite(Fit::new(c.model(), other.parameters(), c.trial()).rms_mm),
        stop_reason: c.stop_reason().map(|r| r.name().to_string()),
    };
    let mut warnings: Vec<String> = Vec::new();
    for w in [a, b].iter().filter_map(|c| c.least_squares_glove_warning()) {
        if !warnings.contains(&w) {
            warnings.push(w);
        }
    }
    if !warnings.is_empty() {
        warnings.push("so a difference flagged as more than 2 se may be the estimator's, not the trials'".into());
    }
    Ok(Comparison {
        significant: parameters.iter().filter(|p| p.significant == Some(true)).count(),
        warnings,
        a: side(a, b),
        b: side(b, a),
        parameters,
    })
}
