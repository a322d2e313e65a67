//! What a check finds (the truth and a sentence of its numbers), and the
//! small helpers every check shares: `checks.rs` and `worked.rs` use them.

use crate::calibration::Calibration;

/// What a check found: the right answer, or its judgement of the student's.
#[derive(Debug, Clone, PartialEq)]
pub enum Truth {
    Parameters(Vec<String>),
    Option(String),
    Number(f64),
    /// For poses and controls: whether the student's answer passes.
    Judged(bool),
}

/// A check's outcome, with one sentence of the numbers it used.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    pub truth: Truth,
    pub detail: String,
}

pub(super) fn found(truth: Truth, detail: String) -> Result<Found, String> {
    Ok(Found { truth, detail })
}

/// A clone of the calibration solved from its initial estimate.
pub(super) fn solved(cal: &Calibration) -> Calibration {
    let mut c = cal.clone();
    c.reset();
    c.solve();
    c
}

pub(super) fn round(x: f64, digits: i32) -> f64 {
    let f = 10f64.powi(digits);
    (x * f).round() / f
}
