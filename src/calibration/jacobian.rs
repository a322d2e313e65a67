//! The identification Jacobian of a trial: the unscaled D of section 3.1 and
//! the scaled D H of section 3.3, e = (D H)(H^-1 dphi), H = diag(t_j).
//!
//! Every engine place that scales a D goes through `ScaledJacobian::of`, and
//! every place that builds one from a trial through `scaled_jacobian`. The
//! solver assembles its D from its kept forward pass and weighs the rows
//! (IRLS) before scaling, so it builds D itself and scales it here.

use nalgebra::DMatrix;

use super::scaling::{extremal_scaling_of, scale_columns, scale_factors, Scaling};
use crate::kinematics::Model;
use crate::trial::Trial;

/// The unscaled D of a trial for the parameters `columns` (section 3.1).
pub fn jacobian_of(model: &Model, params: &[f64], trial: &Trial, columns: &[usize]) -> DMatrix<f64> {
    model.identification_jacobian(params, &trial.inputs, columns).0
}

/// A scaled identification Jacobian (section 3.3): D H and the factors t_j
/// of H = diag(t_j), one per column.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaledJacobian {
    /// D H: column c of D times `t[c]`.
    pub dh: DMatrix<f64>,
    /// The scale factors t_j, one per column of D.
    pub t: Vec<f64>,
}

impl ScaledJacobian {
    /// D H of a D already built whose columns are the parameters `columns`:
    /// the factors of `scaling` (see `scale_factors`; `extremal` holds the
    /// model's extremal factors, indexed like `columns`' entries), each column
    /// times its own.
    pub fn of(d: DMatrix<f64>, scaling: Scaling, columns: &[usize], extremal: &[f64]) -> ScaledJacobian {
        let t = scale_factors(scaling, &d, columns, extremal);
        ScaledJacobian { dh: scale_columns(d, &t), t }
    }
}

/// The scaled identification Jacobian D H of a trial at `params` for the
/// parameters `columns` (section 3.3), under `scaling` with the model's own
/// extremal factors (`extremal_scaling_of`).
pub fn scaled_jacobian(
    model: &Model,
    params: &[f64],
    trial: &Trial,
    columns: &[usize],
    scaling: Scaling,
) -> ScaledJacobian {
    let d = jacobian_of(model, params, trial, columns);
    ScaledJacobian::of(d, scaling, columns, &extremal_scaling_of(model))
}
