//! Analysis of the identification before calibration (sections 3.4-3.5): SVD
//! of D, model reduction (Table 3), and conditioning against the number of
//! poses (Fig. 7).

use nalgebra::DMatrix;
use serde::Serialize;

use super::linalg::LeastSquares;
use super::measures::{observability, observability_index, Observability};
use super::scaling::{extremal_scaling_of, scale_columns};
use crate::io::Trial;
use crate::kinematics::Model;

/// Largest scaled condition number accepted as well conditioned ([10] in the paper).
pub const WELL_CONDITIONED: f64 = 100.0;

/// SVD summary of one D matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    pub singular_values: Vec<f64>,
    /// Right singular vectors (columns), in the order of `singular_values`.
    pub v: DMatrix<f64>,
    pub rank: usize,
    pub condition_number: Option<f64>,
}

impl Spectrum {
    pub fn of(d: DMatrix<f64>) -> Spectrum {
        let ls = LeastSquares::new(d, None);
        Spectrum {
            condition_number: ls.condition_number(),
            rank: ls.rank,
            singular_values: ls.singular_values,
            v: ls.v,
        }
    }
}

/// The unscaled D of a trial for the parameters `columns`.
pub fn jacobian_of(model: &Model, params: &[f64], trial: &Trial, columns: &[usize]) -> DMatrix<f64> {
    model.identification_jacobian(params, &trial.inputs, columns).0
}

/// One row of Table 3.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReductionStep {
    pub removed: String,
    pub parameters_left: usize,
    /// kappa of the unscaled D after the removal; `null` while rank deficient.
    pub condition_number: Option<f64>,
    pub rank: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Reduction {
    pub steps: Vec<ReductionStep>,
    /// The parameters left, in Table 1 order.
    pub remaining: Vec<usize>,
}

/// Largest number of candidate sets tried when looking for the best removal.
const MAX_SUBSETS: usize = 20_000;

/// Row norms of the null-space basis: how much the singular vectors of the
/// (numerically) zero singular values point at each parameter.
fn null_participation(s: &Spectrum) -> Vec<f64> {
    let n = s.v.nrows();
    (0..n).map(|r| (s.rank..s.v.ncols()).map(|k| s.v[(r, k)].powi(2)).sum::<f64>().sqrt()).collect()
}

/// All k-subsets of `items`, in lexicographic order.
fn subsets(items: &[usize], k: usize, out: &mut Vec<Vec<usize>>) {
    fn rec(items: &[usize], k: usize, start: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if out.len() >= MAX_SUBSETS {
            return;
        }
        if cur.len() == k {
            out.push(cur.clone());
            return;
        }
        for i in start..items.len() {
            cur.push(items[i]);
            rec(items, k, i + 1, cur, out);
            cur.pop();
        }
    }
    rec(items, k, 0, &mut Vec::with_capacity(k), out);
}

/// The paper's model reduction (section 3.4, Table 3, DESIGN §3).
///
/// While the unscaled D of the parameters left is rank deficient with a
/// null space of dimension k, the k parameters to remove are the set whose
/// removal makes D full rank with the lowest condition number (near-ties within
/// 1 % go to the set earliest in Table 1 order). Its members are removed, and
/// logged, in the order the null-space singular vectors point at them most
/// ("inspection of the last column of V": a parameter with no effect, such as
/// `m` in a planar trial, comes first). Once full rank, parameters are removed
/// one at a time by lowest scaled kappa until the scaled kappa is at most
/// `kappa_max`. The condition numbers of rank-deficient steps are infinite
/// (`None`), not the round-off ratios that the paper prints.
pub fn model_reduction(model: &Model, params: &[f64], trial: &Trial, start: &[usize], kappa_max: f64) -> Reduction {
    let extremal = extremal_scaling_of(model);
    let full = jacobian_of(model, params, trial, &(0..model.n_parameters()).collect::<Vec<_>>());
    let sub = |cols: &[usize]| DMatrix::from_fn(full.nrows(), cols.len(), |r, c| full[(r, cols[c])]);
    let scaled = |cols: &[usize]| {
        let t: Vec<f64> = cols.iter().map(|&j| extremal[j]).collect();
        Spectrum::of(scale_columns(sub(cols), &t))
    };
    let mut current: Vec<usize> = start.to_vec();
    current.sort_unstable();
    let mut steps = Vec::new();
    let log = |current: &mut Vec<usize>, j: usize, steps: &mut Vec<ReductionStep>| {
        current.retain(|&c| c != j);
        let s = Spectrum::of(sub(current));
        steps.push(ReductionStep {
            removed: model.parameters()[j].name.clone(),
            parameters_left: current.len(),
            condition_number: s.condition_number,
            rank: s.rank,
        });
    };
    loop {
        let now = Spectrum::of(sub(&current));
        let k = current.len() - now.rank;
        if k == 0 || now.rank == 0 {
            break;
        }
        // Only parameters that the null space involves can restore the rank.
        let part = null_participation(&now);
        let involved: Vec<usize> = (0..current.len()).filter(|&i| part[i] > 1e-8).map(|i| current[i]).collect();
        let mut sets = Vec::new();
        subsets(&involved, k, &mut sets);
        let scored: Vec<(f64, Vec<usize>)> = sets
            .into_iter()
            .filter_map(|set| {
                let cols: Vec<usize> = current.iter().copied().filter(|j| !set.contains(j)).collect();
                let s = Spectrum::of(sub(&cols));
                s.condition_number.map(|kappa| (kappa, set))
            })
            .collect();
        let Some(best) = scored.iter().map(|s| s.0).min_by(f64::total_cmp) else {
            // No set of k removals restores the rank: remove the parameter the
            // null space points at most, and look again.
            let i = (0..current.len()).max_by(|&a, &b| part[a].total_cmp(&part[b])).unwrap_or(0);
            let j = current[i];
            log(&mut current, j, &mut steps);
            continue;
        };
        let mut set = scored.into_iter().filter(|s| s.0 <= best * 1.01).map(|s| s.1).min().unwrap_or_default();
        while !set.is_empty() {
            let s = Spectrum::of(sub(&current));
            let part = null_participation(&s);
            let weight = |j: usize| current.iter().position(|&c| c == j).map_or(0.0, |i| part[i]);
            let pick =
                set.iter().copied().max_by(|&a, &b| weight(a).total_cmp(&weight(b)).then(b.cmp(&a))).unwrap_or(set[0]);
            set.retain(|&j| j != pick);
            log(&mut current, pick, &mut steps);
        }
    }
    // Full rank: remove more only while the scaled D is still ill conditioned.
    while current.len() > 1 && scaled(&current).condition_number.is_none_or(|k| k > kappa_max) {
        let pick = current
            .iter()
            .copied()
            .map(|j| {
                let cols: Vec<usize> = current.iter().copied().filter(|&c| c != j).collect();
                (scaled(&cols).condition_number.unwrap_or(f64::INFINITY), j)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let Some((_, j)) = pick else { break };
        log(&mut current, j, &mut steps);
    }
    Reduction { steps, remaining: current }
}

/// Conditioning of a sub-sample of the trial (a point of Fig. 7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseCountPoint {
    pub poses: usize,
    /// kappa of the scaled D; `null` when rank deficient.
    pub condition_number: Option<f64>,
    pub observability_index: f64,
}

/// Evenly spaced indices of `n` poses out of `m`.
pub fn even_subsample(m: usize, n: usize) -> Vec<usize> {
    let n = n.min(m);
    (0..n).map(|i| i * m / n).collect()
}

/// kappa and O1 of the scaled D against the number of poses (Fig. 7), from
/// evenly sub-sampled poses of the unscaled D (3 rows a pose) and the scale
/// factors of its columns.
pub fn conditioning_by_pose_count(d: &DMatrix<f64>, scale: &[f64]) -> Vec<PoseCountPoint> {
    let m = d.nrows() / 3;
    let n_cols = d.ncols();
    let mut counts: Vec<usize> =
        [5, 10, 15, 20, 30, 40, 50, 75, 100, 150, 200, 250, 300, 400, 500, 750, 1000, 1500, 2000]
            .into_iter()
            .filter(|&n| n >= n_cols.max(1) && n < m)
            .collect();
    counts.push(m);
    counts
        .into_iter()
        .map(|n| {
            let idx = even_subsample(m, n);
            let sub = DMatrix::from_fn(3 * n, n_cols, |r, c| d[(3 * idx[r / 3] + r % 3, c)] * scale[c]);
            let s = Spectrum::of(sub);
            PoseCountPoint {
                poses: n,
                condition_number: s.condition_number,
                observability_index: observability_index(&s.singular_values, n),
            }
        })
        .collect()
}

/// Everything `fingercal analyze` reports (DESIGN §4).
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// The starting (planar) parameter set and its unscaled spectrum.
    pub full_parameters: Vec<usize>,
    pub full: Spectrum,
    pub reduction: Reduction,
    pub reduced_unscaled: Spectrum,
    pub reduced_scaled: Spectrum,
    pub observability: Observability,
    pub by_pose_count: Vec<PoseCountPoint>,
}

/// Analyses a trial at `params` (usually the nominal model), starting from the
/// 12 planar parameters.
pub fn analyze(model: &Model, params: &[f64], trial: &Trial) -> Analysis {
    let start = model.planar_parameters();
    let full = Spectrum::of(jacobian_of(model, params, trial, &start));
    let reduction = model_reduction(model, params, trial, &start, WELL_CONDITIONED);
    let cols = &reduction.remaining;
    let extremal = extremal_scaling_of(model);
    let t: Vec<f64> = cols.iter().map(|&j| extremal[j]).collect();
    let d = jacobian_of(model, params, trial, cols);
    let by_pose_count = conditioning_by_pose_count(&d, &t);
    let reduced_unscaled = Spectrum::of(d.clone());
    let reduced_scaled = Spectrum::of(scale_columns(d, &t));
    let observability = observability(&reduced_scaled.singular_values, trial.len());
    Analysis { full_parameters: start, full, reduction, reduced_unscaled, reduced_scaled, observability, by_pose_count }
}
