//! Parameter scaling (section 3.3): e = (D H)(H^-1 dphi), H = diag(t_j).

use std::sync::{Arc, Mutex};

use nalgebra::{DMatrix, Vector3};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::kinematics::{Model, ModelFile};

/// Poses in the unconstrained random set of the model-based scaling.
pub const EXTREMAL_POSES: usize = 500;
/// Fixed seed: the extremal factors are a property of the model, not of a run.
const EXTREMAL_SEED: u64 = 0x5ca1e;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Scaling {
    /// H = I.
    None,
    /// t_j = 1 / ||column_j(D)||, recomputed from each Jacobian.
    Column,
    /// The paper's model-based scaling, computed once per model.
    #[default]
    Extremal,
}

impl Scaling {
    pub const ALL: [Scaling; 3] = [Scaling::None, Scaling::Column, Scaling::Extremal];
    pub fn name(self) -> &'static str {
        match self {
            Scaling::None => "none",
            Scaling::Column => "column",
            Scaling::Extremal => "extremal",
        }
    }
}

crate::names::named!(Scaling, "scaling");

/// The extremal scaling values `t_j = min_p 1 mm / ||column_j(C_p)||` over
/// `EXTREMAL_POSES` random poses drawn uniformly over the inputs' ranges, at
/// `params`. One value per model parameter; a parameter with no effect on the
/// endpoint in any pose gets 1.
pub fn extremal_scaling(model: &Model, params: &[f64]) -> Vec<f64> {
    let max_norm = largest_tip_motion(model, params);
    max_norm.iter().map(|&n| if n > 0.0 && n.is_finite() { 1.0 / n } else { 1.0 }).collect()
}

/// `max_p ||column_j(C_p)||` over the `EXTREMAL_POSES` random poses of
/// `extremal_scaling`, at `params`: the most a unit change of each parameter
/// moves the endpoint (0 for a parameter that never moves it).
pub fn largest_tip_motion(model: &Model, params: &[f64]) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(EXTREMAL_SEED);
    let mut max_norm = vec![0.0f64; model.n_parameters()];
    let mut c = vec![Vector3::zeros(); model.n_parameters()];
    let mut q = vec![0.0; model.n_inputs()];
    for _ in 0..EXTREMAL_POSES {
        for (qi, input) in q.iter_mut().zip(model.inputs()) {
            let [lo, hi] = input.range;
            *qi = if hi > lo { rng.random_range(lo..=hi) } else { lo };
        }
        model.pose_jacobian(params, &q, &mut c);
        for (m, col) in max_norm.iter_mut().zip(&c) {
            *m = m.max(col.norm());
        }
    }
    max_norm
}

/// `extremal_scaling` at the model's nominal values, computed once per model
/// and kept (a few models at most) for every later calibration of it.
pub fn extremal_scaling_of(model: &Model) -> Arc<Vec<f64>> {
    static CACHE: Mutex<Vec<(ModelFile, Arc<Vec<f64>>)>> = Mutex::new(Vec::new());
    let mut cache = CACHE.lock().unwrap_or_else(|p| p.into_inner());
    // The factors do not depend on which parameters are identified.
    let same = |m: &ModelFile| {
        m.links == model.file.links
            && m.inputs == model.file.inputs
            && m.parameters.len() == model.file.parameters.len()
            && m.parameters.iter().zip(&model.file.parameters).all(|(a, b)| a.name == b.name && a.nominal == b.nominal)
    };
    if let Some((_, t)) = cache.iter().find(|(m, _)| same(m)) {
        return t.clone();
    }
    let t = Arc::new(extremal_scaling(model, &model.nominal()));
    if cache.len() >= 8 {
        cache.remove(0);
    }
    cache.push((model.file.clone(), t.clone()));
    t
}

/// Scale factors for the identified columns of `d`.
pub fn scale_factors(kind: Scaling, d: &DMatrix<f64>, columns: &[usize], extremal: &[f64]) -> Vec<f64> {
    let norms: Vec<f64> = match kind {
        Scaling::Column => d.column_iter().map(|c| c.norm()).collect(),
        _ => Vec::new(),
    };
    scale_factors_of_norms(kind, &norms, columns, extremal)
}

/// `scale_factors` from D's column norms (what column scaling needs of D;
/// the solver has them from D^TD's diagonal).
pub fn scale_factors_of_norms(kind: Scaling, norms: &[f64], columns: &[usize], extremal: &[f64]) -> Vec<f64> {
    match kind {
        Scaling::None => vec![1.0; columns.len()],
        Scaling::Column => (0..columns.len())
            .map(|c| match norms.get(c) {
                Some(&n) if n > 0.0 => 1.0 / n,
                _ => 1.0,
            })
            .collect(),
        Scaling::Extremal => columns.iter().map(|&j| extremal[j]).collect(),
    }
}

/// D H: each column multiplied by its factor.
pub fn scale_columns(mut d: DMatrix<f64>, t: &[f64]) -> DMatrix<f64> {
    for (c, &tc) in t.iter().enumerate() {
        d.column_mut(c).scale_mut(tc);
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extremal_factors_are_one_for_the_unit_vector_columns() {
        // d_i moves the endpoint along x' and s_i along z_{i-1}: unit vectors in
        // every pose, so 1 mm / ||column|| = 1 (to the last bit or two).
        let model = Model::index_finger();
        let t = extremal_scaling(&model, &model.nominal());
        for name in ["s0", "s1", "d2", "d3", "d4", "a0", "a1"] {
            let j = model.parameter_index(name).unwrap();
            assert!((t[j] - 1.0).abs() <= 4.0 * f64::EPSILON, "{name}: t = {}", t[j]);
        }
        // Angles move the endpoint by their lever arm: the factor is 1 mm over
        // the longest arm, well below 1 for theta0 (the endpoint lies some
        // 230 mm off the tracker's z axis, so t is about 1/230).
        let theta0 = model.parameter_index("theta0").unwrap();
        assert!(t[theta0] > 1e-3 && t[theta0] < 1e-2, "theta0: {}", t[theta0]);
        // A parameter with no effect on the endpoint (alpha4, beta4) gets 1.
        for name in ["alpha4", "beta4"] {
            assert_eq!(t[model.parameter_index(name).unwrap()], 1.0, "{name}");
        }
    }

    #[test]
    fn column_factors_normalise_every_column() {
        let d = DMatrix::from_row_slice(3, 2, &[3.0, 0.0, 4.0, 2.0, 0.0, 0.0]);
        let t = scale_factors(Scaling::Column, &d, &[0, 1], &[]);
        assert_eq!(t, vec![0.2, 0.5]);
        let scaled = scale_columns(d, &t);
        for c in 0..2 {
            assert!((scaled.column(c).norm() - 1.0).abs() < 1e-15);
        }
        // A zero column keeps factor 1 rather than dividing by zero.
        let z = DMatrix::zeros(3, 1);
        assert_eq!(scale_factors(Scaling::Column, &z, &[0], &[]), vec![1.0]);
    }
}
