//! What one iteration works with: its linear problem, fixed for all its
//! tries (`step.rs` builds it), and the try it accepted (`history.rs`
//! records it).

use nalgebra::DVector;

use super::eiv::EivLinear;
use super::Fit;
use crate::calibration::linalg::LeastSquares;

/// One iteration's linear problem, fixed for all its tries.
pub(super) struct Linearisation {
    /// The factorised weighted, scaled D H, with the weighted errors.
    pub ls: LeastSquares,
    /// H = diag(t): the scaling's factors, one per identified parameter.
    pub t: Vec<f64>,
    /// MINPACK's diag: the column norms of the weighted unscaled D.
    pub w: Vec<f64>,
    /// The loss scale k of this iteration (IRLS).
    pub scale: Option<f64>,
    /// The cost at the current parameters, at that scale.
    pub cost_before: f64,
    /// Errors in variables: how q^ moves with the step.
    pub eiv: Option<EivLinear>,
}

/// A try that the solver takes: the scaled step, the parameters and fit after
/// it, the damping it was solved with and how many tries were rejected first.
pub(super) struct Accepted {
    pub x: DVector<f64>,
    pub next: Vec<f64>,
    pub fit: Fit,
    pub damping: Option<f64>,
    pub rejected: usize,
    /// Errors in variables: q^ after the step.
    pub corrected: Option<Vec<f64>>,
}
