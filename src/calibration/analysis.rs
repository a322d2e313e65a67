//! Analysis of the identification before calibration (sections 3.4-3.5): SVD
//! of D, model reduction (Table 3), and conditioning against the number of
//! poses (Fig. 7).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::jacobian::{jacobian_of, ScaledJacobian};
use super::linalg::LeastSquares;
use super::measures::{observability, observability_index, Observability};
use super::scaling::{extremal_scaling_of, Scaling};
use crate::kinematics::Model;
use crate::trial::Trial;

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
        let ls = LeastSquares::spectrum_of(d);
        Spectrum {
            condition_number: ls.condition_number(),
            rank: ls.rank,
            singular_values: ls.singular_values,
            v: ls.v,
        }
    }
}

/// Which rule picks the parameter to remove while D is rank deficient.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ReductionRule {
    /// Of the k-sets of parameters the k-dimensional null space involves, the
    /// one whose removal restores full rank with the lowest condition number
    /// (the paper's "their removal results in the lowest condition number");
    /// its members go in the order the null vectors point at them.
    #[default]
    Subset,
    /// One at a time, the parameter that the singular vector of the smallest
    /// singular value points at most (the paper's "inspection of the last
    /// column of V").
    NullVector,
}

impl ReductionRule {
    pub const ALL: [ReductionRule; 2] = [ReductionRule::Subset, ReductionRule::NullVector];
    pub fn name(self) -> &'static str {
        match self {
            ReductionRule::Subset => "subset",
            ReductionRule::NullVector => "null_vector",
        }
    }
    pub fn describe(self) -> &'static str {
        match self {
            ReductionRule::Subset => "lowest condition number over the null space's parameter sets",
            ReductionRule::NullVector => "largest component of the last column of V, one at a time",
        }
    }
}

crate::names::named!(ReductionRule, "reduction rule");

/// One row of Table 3.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReductionStep {
    pub removed: String,
    pub parameters_left: usize,
    /// kappa of the unscaled D after the removal; `null` while rank deficient.
    pub condition_number: Option<f64>,
    pub rank: usize,
    /// One sentence, built from the numbers, saying why this parameter goes.
    pub why: String,
    /// Model index of the removed parameter.
    #[serde(skip)]
    pub removed_index: usize,
    /// The parameters before the removal, and the unscaled spectrum there.
    #[serde(skip)]
    pub before: Vec<usize>,
    #[serde(skip)]
    pub spectrum_before: Spectrum,
    #[serde(skip)]
    pub singular_values_after: Vec<f64>,
    /// Scaled (extremal) step: true once D is full rank and the removal lowers the scaled kappa.
    #[serde(skip)]
    pub scaled: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Reduction {
    pub rule: ReductionRule,
    /// The starting parameters, and their unscaled spectrum (Table 3's first row).
    pub start: Vec<usize>,
    pub start_spectrum: Spectrum,
    pub steps: Vec<ReductionStep>,
    /// The parameters left, in Table 1 order.
    pub remaining: Vec<usize>,
    /// kappa of the remaining parameters' D under extremal scaling (Table 3's
    /// "parameter scaling" row); `None` if still rank deficient.
    pub scaled_condition_number: Option<f64>,
    /// What the log must say besides its rows, e.g. that a search was capped.
    pub notes: Vec<String>,
}

/// Largest number of candidate sets tried when looking for the best removal.
pub const MAX_SUBSETS: usize = 20_000;

/// Row norms of the null-space basis: how much the singular vectors of the
/// (numerically) zero singular values point at each parameter.
pub fn null_participation(s: &Spectrum) -> Vec<f64> {
    let n = s.v.nrows();
    (0..n).map(|r| (s.rank..s.v.ncols()).map(|k| s.v[(r, k)].powi(2)).sum::<f64>().sqrt()).collect()
}

/// n choose k, saturating.
fn binomial(n: usize, k: usize) -> u128 {
    let k = k.min(n.saturating_sub(k));
    (0..k).fold(1u128, |acc, i| acc.saturating_mul((n - i) as u128) / (i as u128 + 1))
}

/// The state of a reduction in progress: the full D once, the parameters
/// left, and the log so far.
struct Reducer<'a> {
    model: &'a Model,
    full: DMatrix<f64>,
    extremal: std::sync::Arc<Vec<f64>>,
    current: Vec<usize>,
    steps: Vec<ReductionStep>,
    notes: Vec<String>,
}

impl Reducer<'_> {
    fn name(&self, j: usize) -> &str {
        self.model.parameter_name(j)
    }

    /// D restricted to the parameters `cols`.
    fn columns(&self, cols: &[usize]) -> DMatrix<f64> {
        DMatrix::from_fn(self.full.nrows(), cols.len(), |r, c| self.full[(r, cols[c])])
    }

    /// The unscaled spectrum of D restricted to `cols`.
    fn spectrum(&self, cols: &[usize]) -> Spectrum {
        Spectrum::of(self.columns(cols))
    }

    /// The same under extremal scaling.
    fn scaled(&self, cols: &[usize]) -> Spectrum {
        Spectrum::of(ScaledJacobian::of(self.columns(cols), Scaling::Extremal, cols, &self.extremal).dh)
    }

    /// The parameters left without `set`.
    fn without(&self, set: &[usize]) -> Vec<usize> {
        self.current.iter().copied().filter(|j| !set.contains(j)).collect()
    }

    fn remove(&mut self, j: usize, why: String, scaled: bool) {
        let before = self.current.clone();
        let spectrum_before = self.spectrum(&before);
        self.current.retain(|&c| c != j);
        let after = self.spectrum(&self.current);
        self.steps.push(ReductionStep {
            removed: self.name(j).to_string(),
            parameters_left: self.current.len(),
            condition_number: after.condition_number,
            rank: after.rank,
            why,
            removed_index: j,
            before,
            spectrum_before,
            singular_values_after: after.singular_values,
            scaled,
        });
    }

    /// The parameter the null vector v_k points at most, and |v|.
    fn pointed(&self, s: &Spectrum, k: usize) -> (usize, f64) {
        (0..self.current.len())
            .map(|i| (self.current[i], s.v[(i, k)].abs()))
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
            .unwrap_or((self.current[0], 0.0))
    }

    /// "Inspection of the last column of V": remove what it points at most.
    fn null_vector_step(&mut self, now: &Spectrum, zeros: &str, prefix: &str) {
        let n = self.current.len();
        let (j, v) = self.pointed(now, n - 1);
        let why = format!("{zeros}{prefix}: v{n} is {v:.2} on {}, so {} goes", self.name(j), self.name(j));
        self.remove(j, why, false);
    }

    /// Of the k-sets the k-dimensional null space involves, remove the one
    /// that restores full rank with the lowest kappa, in the order the null
    /// vectors point at its members.
    fn subset_step(&mut self, now: &Spectrum, zeros: &str) {
        use itertools::Itertools;
        let k = self.current.len() - now.rank;
        let part = null_participation(now);
        let involved: Vec<usize> =
            (0..self.current.len()).filter(|&i| part[i] > 1e-8).map(|i| self.current[i]).collect();
        let total = binomial(involved.len(), k);
        if total > MAX_SUBSETS as u128 {
            self.notes.push(format!(
                "subset search capped: {MAX_SUBSETS} of {total} candidate {k}-sets of {} parameters tried, so the removal may not give the lowest κ",
                involved.len()
            ));
        }
        let scored: Vec<(f64, Vec<usize>)> = involved
            .iter()
            .copied()
            .combinations(k)
            .take(MAX_SUBSETS)
            .filter_map(|set| self.spectrum(&self.without(&set)).condition_number.map(|kappa| (kappa, set)))
            .collect();
        let Some(best) = scored.iter().map(|s| s.0).min_by(f64::total_cmp) else {
            // No set of k removals restores the rank: fall back on the last null vector.
            self.null_vector_step(now, zeros, &format!(", and no {k} removals restore full rank"));
            return;
        };
        let mut set = scored.into_iter().filter(|s| s.0 <= best * 1.01).map(|s| s.1).min().unwrap_or_default();
        let set_names = set.iter().map(|&j| self.name(j)).collect::<Vec<_>>().join(", ");
        let mut first = true;
        while !set.is_empty() {
            let part = null_participation(&self.spectrum(&self.current));
            let weight = |j: usize| self.current.iter().position(|&c| c == j).map_or(0.0, |i| part[i]);
            let pick =
                set.iter().copied().max_by(|&a, &b| weight(a).total_cmp(&weight(b)).then(b.cmp(&a))).unwrap_or(set[0]);
            let why = if first {
                format!(
                    "{zeros}: of the {k}-sets the null space involves, removing {{{set_names}}} restores full rank with the lowest κ ({best:.3e}); the null vectors point most at {} ({:.2}), so it goes first",
                    self.name(pick),
                    weight(pick)
                )
            } else {
                format!(
                    "{} is next in {{{set_names}}}: the null vectors' weight on it is {:.2}",
                    self.name(pick),
                    weight(pick)
                )
            };
            first = false;
            set.retain(|&j| j != pick);
            self.remove(pick, why, false);
        }
    }

    /// Full rank but ill conditioned: remove the parameter whose removal gives
    /// the lowest scaled kappa. Returns false when nothing is left to do.
    fn scaled_step(&mut self, kappa_max: f64) -> bool {
        let kappa_now = self.scaled(&self.current).condition_number;
        if self.current.len() <= 1 || kappa_now.is_some_and(|k| k <= kappa_max) {
            return false;
        }
        let pick = self
            .current
            .iter()
            .map(|&j| (self.scaled(&self.without(&[j])).condition_number.unwrap_or(f64::INFINITY), j))
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let Some((kappa, j)) = pick else { return false };
        let why = format!(
            "the scaled κ is {} > {kappa_max}: removing {} gives the lowest scaled κ ({kappa:.3e})",
            kappa_now.map_or("infinite".to_string(), |k| format!("{k:.3e}")),
            self.name(j)
        );
        self.remove(j, why, true);
        true
    }
}

/// The paper's model reduction (section 3.4, Table 3, DESIGN §3).
///
/// While the unscaled D of the parameters left is rank deficient, `rule`
/// picks what goes (see `ReductionRule`). Once full rank, parameters are
/// removed one at a time by lowest scaled (extremal) kappa until that kappa is
/// at most `kappa_max`. The condition numbers of rank-deficient steps are
/// infinite (`None`), not the round-off ratios that the paper prints.
pub fn model_reduction(
    model: &Model,
    params: &[f64],
    trial: &Trial,
    start: &[usize],
    kappa_max: f64,
    rule: ReductionRule,
) -> Reduction {
    let mut current: Vec<usize> = start.to_vec();
    current.sort_unstable();
    let mut r = Reducer {
        model,
        full: jacobian_of(model, params, trial, &(0..model.n_parameters()).collect::<Vec<_>>()),
        extremal: extremal_scaling_of(model),
        current,
        steps: Vec::new(),
        notes: Vec::new(),
    };
    let start_spectrum = r.spectrum(&r.current);
    loop {
        let now = r.spectrum(&r.current);
        let (n, rank) = (r.current.len(), now.rank);
        if rank == n || rank == 0 {
            break;
        }
        let zeros = if n - rank == 1 { format!("σ{n} ≈ 0") } else { format!("σ{}–σ{n} ≈ 0", rank + 1) };
        match rule {
            ReductionRule::NullVector => r.null_vector_step(&now, &zeros, ""),
            ReductionRule::Subset => r.subset_step(&now, &zeros),
        }
    }
    while r.scaled_step(kappa_max) {}
    let scaled_condition_number = r.scaled(&r.current).condition_number;
    Reduction {
        rule,
        start: start.to_vec(),
        start_spectrum,
        steps: r.steps,
        remaining: r.current,
        scaled_condition_number,
        notes: r.notes,
    }
}

/// Conditioning of a sub-sample of the trial (a point of Fig. 7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseCountPoint {
    pub poses: usize,
    /// kappa of the scaled D; `null` when rank deficient.
    pub condition_number: Option<f64>,
    pub observability_index: Option<f64>,
}

/// Evenly spaced indices of `n` poses out of `m`.
pub fn even_subsample(m: usize, n: usize) -> Vec<usize> {
    let n = n.min(m);
    (0..n).map(|i| i * m / n).collect()
}

/// The pose counts of Fig. 7 for a trial of `m` poses and `columns` parameters.
pub fn pose_counts(m: usize, columns: usize) -> Vec<usize> {
    let mut counts: Vec<usize> =
        [5, 10, 15, 20, 30, 40, 50, 75, 100, 150, 200, 250, 300, 400, 500, 750, 1000, 1500, 2000]
            .into_iter()
            .filter(|&n| 3 * n > columns && n < m)
            .collect();
    counts.push(m);
    counts
}

/// kappa and O1 of the scaled D against the number of poses (Fig. 7), from
/// evenly sub-sampled poses of the unscaled D (3 rows a pose). `scaling` is
/// applied to each sub-sample as the solver would: column norms of that D,
/// or the `extremal` factors of its columns.
pub fn conditioning_by_pose_count(d: &DMatrix<f64>, scaling: Scaling, extremal: &[f64]) -> Vec<PoseCountPoint> {
    pose_counts(d.nrows() / 3, d.ncols()).into_iter().map(|n| pose_count_point(d, n, scaling, extremal)).collect()
}

/// One point of Fig. 7: kappa and O1 of the scaled D of `n` evenly spread
/// poses of the unscaled D (3 rows a pose), scaled as `conditioning_by_pose_count` does.
pub fn pose_count_point(d: &DMatrix<f64>, n: usize, scaling: Scaling, extremal: &[f64]) -> PoseCountPoint {
    let n_cols = d.ncols();
    let columns: Vec<usize> = (0..n_cols).collect();
    let idx = even_subsample(d.nrows() / 3, n);
    let sub = DMatrix::from_fn(3 * idx.len(), n_cols, |r, c| d[(3 * idx[r / 3] + r % 3, c)]);
    let s = Spectrum::of(ScaledJacobian::of(sub, scaling, &columns, extremal).dh);
    PoseCountPoint {
        poses: idx.len(),
        condition_number: s.condition_number,
        observability_index: observability_index(&s.singular_values, idx.len()),
    }
}

/// The unscaled spectrum of the model's planar parameters (Table 2's left
/// column for the finger) at `params`.
pub fn planar_spectrum(model: &Model, params: &[f64], trial: &Trial) -> Spectrum {
    Spectrum::of(jacobian_of(model, params, trial, &model.planar_parameters()))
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
/// 12 planar parameters and reducing by `rule`. Everything after the reduction
/// uses extremal scaling, as Table 3 and Fig. 7 do.
pub fn analyze(model: &Model, params: &[f64], trial: &Trial, rule: ReductionRule) -> Analysis {
    let start = model.planar_parameters();
    let full = planar_spectrum(model, params, trial);
    let reduction = model_reduction(model, params, trial, &start, WELL_CONDITIONED, rule);
    let cols = &reduction.remaining;
    let extremal = extremal_scaling_of(model);
    let d = jacobian_of(model, params, trial, cols);
    let ScaledJacobian { dh, t } = ScaledJacobian::of(d.clone(), Scaling::Extremal, cols, &extremal);
    let by_pose_count = conditioning_by_pose_count(&d, Scaling::Extremal, &t);
    let reduced_unscaled = Spectrum::of(d);
    let reduced_scaled = Spectrum::of(dh);
    let observability = observability(&reduced_scaled.singular_values, trial.len());
    Analysis { full_parameters: start, full, reduction, reduced_unscaled, reduced_scaled, observability, by_pose_count }
}
