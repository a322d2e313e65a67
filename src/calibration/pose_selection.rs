//! Pose-set selection (experiment design, section 3.6 and Fig. 7): which K
//! poses of a trial make the scaled D best conditioned.
//!
//! O1 (D-optimality) is maximised by a DETMAX-style exchange on the
//! information matrix M = sum_p D_p^T D_p of the selected poses (D_p: pose
//! p's three rows): a greedy start adds the pose of largest
//! det(I + D_p M^-1 D_p^T), then a pose is swapped out for one outside while
//! a swap raises det M. Each candidate costs a rank-3 update of M^-1
//! (Woodbury), never an SVD. O2-O5 start from the O1 selection and swap on
//! their own index (an eigen-decomposition of the L x L matrix per candidate).

use nalgebra::{DMatrix, Matrix3, SymmetricEigen};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::measures::observability;
use crate::error::{Error, Result};

/// Random K-subsets whose median index is reported beside the selection.
pub const RANDOM_SUBSETS: usize = 100;
/// Exchange sweeps for O2-O5 (each tries every swap once).
const MAX_SWEEPS: usize = 50;
/// A swap must raise the criterion by this factor to count (round-off).
const IMPROVEMENT: f64 = 1.0 + 1e-10;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Criterion {
    /// (sigma_1 ... sigma_L)^(1/L) / sqrt(m): D-optimality.
    #[default]
    O1,
    /// sigma_L / sigma_1, the inverse condition number.
    O2,
    /// sigma_L, the smallest singular value.
    O3,
    /// sigma_L^2 / sigma_1, noise amplification.
    O4,
    /// 1 / sum(1 / sigma_i).
    O5,
}

impl Criterion {
    pub const ALL: [Criterion; 5] = [Criterion::O1, Criterion::O2, Criterion::O3, Criterion::O4, Criterion::O5];

    pub fn name(self) -> &'static str {
        match self {
            Criterion::O1 => "o1",
            Criterion::O2 => "o2",
            Criterion::O3 => "o3",
            Criterion::O4 => "o4",
            Criterion::O5 => "o5",
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Criterion::O1 => "O1 (D-optimal)",
            Criterion::O2 => "O2 (1/κ)",
            Criterion::O3 => "O3 (σ_L)",
            Criterion::O4 => "O4 (σ_L²/σ_1)",
            Criterion::O5 => "O5",
        }
    }

    /// The index of a spectrum of `poses` poses; `None` where undefined.
    pub fn of_spectrum(self, singular_values: &[f64], poses: usize) -> Option<f64> {
        let o = observability(singular_values, poses);
        match self {
            Criterion::O1 => o.o1,
            Criterion::O2 => o.o2,
            Criterion::O3 => o.o3,
            Criterion::O4 => o.o4,
            Criterion::O5 => o.o5,
        }
    }
}

crate::names::named!(Criterion, "criterion", label);

/// What `select` finds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Selection {
    pub criterion: Criterion,
    pub k: usize,
    /// 0-based indices into the trial, ascending.
    pub poses: Vec<usize>,
    /// The criterion of the selection.
    pub value: Option<f64>,
    /// The criterion of all the trial's poses.
    pub value_all_poses: Option<f64>,
    /// The median criterion of `RANDOM_SUBSETS` seeded random K-subsets.
    pub random_median: Option<f64>,
    /// Swaps the exchange made after the greedy start.
    pub swaps: usize,
}

/// The fewest poses that can identify `l` parameters: 3K >= L.
pub fn min_poses(l: usize) -> usize {
    l.div_ceil(3).max(1)
}

/// Pose p's 3 x L block of D.
fn block(d: &DMatrix<f64>, p: usize) -> DMatrix<f64> {
    d.rows(3 * p, 3).into_owned()
}

/// M = sum over `poses` of D_p^T D_p.
fn information(d: &DMatrix<f64>, poses: &[usize]) -> DMatrix<f64> {
    let l = d.ncols();
    let mut m = DMatrix::zeros(l, l);
    for &p in poses {
        let b = d.rows(3 * p, 3);
        m += b.tr_mul(&b);
    }
    m
}

/// The criterion of the poses `poses` of D.
pub fn criterion_of(d: &DMatrix<f64>, poses: &[usize], criterion: Criterion) -> Option<f64> {
    spectrum_value(&information(d, poses), poses.len(), criterion)
}

/// The criterion from M's eigenvalues (the squared singular values of D).
fn spectrum_value(m: &DMatrix<f64>, poses: usize, criterion: Criterion) -> Option<f64> {
    let eig = SymmetricEigen::new(m.clone());
    let mut sv: Vec<f64> = eig.eigenvalues.iter().map(|e| e.max(0.0).sqrt()).collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    // Below round-off a singular value is zero (a rank-deficient selection).
    let tol = sv.first().copied().unwrap_or(0.0) * 1e-12;
    for s in &mut sv {
        if *s <= tol {
            *s = 0.0;
        }
    }
    criterion.of_spectrum(&sv, poses)
}

/// 3 x 3 determinant of I + B Minv B^T, the factor by which adding B's pose multiplies det M.
#[cfg(test)]
fn gain(b: &DMatrix<f64>, minv: &DMatrix<f64>) -> f64 {
    let bm = b * minv;
    let s = &bm * b.transpose();
    let mut g = Matrix3::identity();
    for r in 0..3 {
        for c in 0..3 {
            g[(r, c)] += s[(r, c)];
        }
    }
    g.determinant()
}

/// det(I + B_p Minv B_p^T) for every pose p at once: X = D Minv is one
/// product, then each pose's 3 x 3 block of X D^T costs 9 L flops.
fn gains(d: &DMatrix<f64>, minv: &DMatrix<f64>) -> Vec<f64> {
    let x = d * minv;
    let l = d.ncols();
    (0..d.nrows() / 3)
        .map(|p| {
            let mut g = Matrix3::identity();
            for r in 0..3 {
                for c in 0..3 {
                    let mut acc = 0.0;
                    for k in 0..l {
                        acc += x[(3 * p + r, k)] * d[(3 * p + c, k)];
                    }
                    g[(r, c)] += acc;
                }
            }
            g.determinant()
        })
        .collect()
}

/// Minv after adding (sign +1) or removing (-1) the pose of block B (Woodbury).
fn update_inverse(minv: &DMatrix<f64>, b: &DMatrix<f64>, sign: f64) -> Option<DMatrix<f64>> {
    let mb = minv * b.transpose(); // L x 3
    let mut s = b * &mb * sign; // 3 x 3
    for k in 0..3 {
        s[(k, k)] += 1.0;
    }
    let s_inv = s.try_inverse()?;
    Some(minv - &mb * s_inv * mb.transpose() * sign)
}

/// M^-1 from scratch (Cholesky), for a full-rank M.
fn inverse(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    m.clone().cholesky().map(|c| c.inverse())
}

/// Greedy D-optimal start: from a tiny ridge, add the pose that multiplies det M most.
fn greedy(d: &DMatrix<f64>, k: usize) -> Vec<usize> {
    let m = d.nrows() / 3;
    let l = d.ncols();
    let scale = (0..l).map(|c| d.column(c).norm_squared()).sum::<f64>() / (l as f64 * m as f64);
    let ridge = (scale * 1e-8).max(f64::MIN_POSITIVE);
    let mut minv = DMatrix::identity(l, l) / ridge;
    let mut chosen = vec![false; m];
    let mut out = Vec::with_capacity(k);
    for _ in 0..k {
        let g = gains(d, &minv);
        let best = (0..m).filter(|&p| !chosen[p]).max_by(|&a, &b| g[a].total_cmp(&g[b]).then(b.cmp(&a)));
        let Some(p) = best else { break };
        chosen[p] = true;
        out.push(p);
        if let Some(next) = update_inverse(&minv, &block(d, p), 1.0) {
            minv = next;
        }
    }
    out
}

/// DETMAX exchange on det M: for each selected pose in turn, swap it for the
/// outside pose that raises det M most, if any does; sweep until a whole
/// sweep swaps nothing (then no single swap improves). Returns the swaps made.
fn exchange_o1(d: &DMatrix<f64>, selected: &mut [usize]) -> usize {
    let m = d.nrows() / 3;
    let mut swaps = 0;
    // Every swap raises det M, so this ends; the bound guards against round-off cycles.
    for _ in 0..MAX_SWEEPS * 4 {
        let mut swapped = false;
        for slot in 0..selected.len() {
            let Some(minv) = inverse(&information(d, selected)) else { return swaps };
            let i = selected[slot];
            // M without pose i; the ratio det(M_-i + Bj'Bj) / det M = gain_j / gain_i.
            let Some(minv_i) = update_inverse(&minv, &block(d, i), -1.0) else { continue };
            let g = gains(d, &minv_i);
            let mut inside = vec![false; m];
            for &p in selected.iter() {
                inside[p] = true;
            }
            let best = (0..m).filter(|&j| !inside[j]).max_by(|&a, &b| g[a].total_cmp(&g[b]).then(b.cmp(&a)));
            if let Some(j) = best.filter(|&j| g[j] > g[i] * IMPROVEMENT) {
                selected[slot] = j;
                swaps += 1;
                swapped = true;
            }
        }
        if !swapped {
            break;
        }
    }
    swaps
}

/// Exchange on any criterion by direct evaluation (O2-O5).
fn exchange_direct(d: &DMatrix<f64>, selected: &mut [usize], criterion: Criterion) -> usize {
    let m = d.nrows() / 3;
    let k = selected.len();
    let mut swaps = 0;
    let mut current = criterion_of(d, selected, criterion).unwrap_or(f64::NEG_INFINITY);
    for _ in 0..MAX_SWEEPS {
        let mut improved = false;
        for slot in 0..k {
            let mut inside = vec![false; m];
            for &p in selected.iter() {
                inside[p] = true;
            }
            let base = information(d, selected) - {
                let b = d.rows(3 * selected[slot], 3);
                b.tr_mul(&b)
            };
            let mut best: Option<(usize, f64)> = None;
            for j in (0..m).filter(|&j| !inside[j]) {
                let b = d.rows(3 * j, 3);
                let v = spectrum_value(&(&base + b.tr_mul(&b)), k, criterion).unwrap_or(f64::NEG_INFINITY);
                if v > best.map_or(current.max(0.0) * IMPROVEMENT, |b| b.1) && v > current {
                    best = Some((j, v));
                }
            }
            if let Some((j, v)) = best {
                selected[slot] = j;
                current = v;
                swaps += 1;
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    swaps
}

/// Selects K poses of a scaled D (3m x L) that maximise `criterion`.
/// `seed` draws the random subsets of the comparison.
pub fn select_poses(d: &DMatrix<f64>, k: usize, criterion: Criterion, seed: u64) -> Result<Selection> {
    let m = d.nrows() / 3;
    let l = d.ncols();
    if d.nrows() != 3 * m || l == 0 {
        return Err(Error::new("selection needs a D of 3 rows per pose and at least one parameter"));
    }
    let k_min = min_poses(l);
    if k < k_min || k > m {
        return Err(Error::new(format!(
            "cannot select {k} poses: identifying {l} parameters needs K >= {k_min} (3K >= L), and the trial has {m}"
        )));
    }
    if !d.iter().all(|x| x.is_finite()) {
        return Err(Error::new("D is not finite at the initial parameters: check the model and the trial's units"));
    }
    let mut poses = greedy(d, k);
    let mut swaps = exchange_o1(d, &mut poses);
    if criterion != Criterion::O1 {
        swaps += exchange_direct(d, &mut poses, criterion);
    }
    poses.sort_unstable();
    let random = random_criteria(d, k, criterion, seed);
    let all: Vec<usize> = (0..m).collect();
    Ok(Selection {
        criterion,
        k,
        value: criterion_of(d, &poses, criterion),
        value_all_poses: criterion_of(d, &all, criterion),
        random_median: super::robust::median(random),
        poses,
        swaps,
    })
}

/// The criterion of each of `RANDOM_SUBSETS` seeded random K-subsets of
/// D's poses (those whose criterion is defined): the chance baseline.
pub fn random_criteria(d: &DMatrix<f64>, k: usize, criterion: Criterion, seed: u64) -> Vec<f64> {
    let m = d.nrows() / 3;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..RANDOM_SUBSETS)
        .map(|_| rand::seq::index::sample(&mut rng, m, k.min(m)).into_vec())
        .filter_map(|s| criterion_of(d, &s, criterion))
        .collect()
}

/// Selects K poses of a trial for the identified set of `model`, on its
/// scaled D at `params` (normally the initial estimate: selection comes
/// before any calibration).
#[allow(clippy::too_many_arguments)]
pub fn select_for_trial(
    model: &crate::kinematics::Model,
    params: &[f64],
    trial: &crate::trial::Trial,
    identified: &[usize],
    scaling: super::Scaling,
    k: usize,
    criterion: Criterion,
    seed: u64,
) -> Result<Selection> {
    let d = super::scaled_jacobian(model, params, trial, identified, scaling).dh;
    select_poses(&d, k, criterion, seed).map_err(|e| e.in_file(trial.name.clone()))
}

/// Whether some single swap of a selected pose for an unselected one raises
/// the criterion (by more than round-off): a check of the exchange, by brute force.
pub fn improving_swap(d: &DMatrix<f64>, poses: &[usize], criterion: Criterion) -> Option<(usize, usize, f64)> {
    let m = d.nrows() / 3;
    let now = criterion_of(d, poses, criterion)?;
    for (slot, &i) in poses.iter().enumerate() {
        for j in (0..m).filter(|j| !poses.contains(j)) {
            let mut s = poses.to_vec();
            s[slot] = j;
            if let Some(v) = criterion_of(d, &s, criterion) {
                if v > now * (1.0 + 1e-9) {
                    return Some((i, j, v));
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn woodbury_updates_match_a_fresh_inverse() {
        let d = DMatrix::from_fn(30, 4, |r, c| ((r * 7 + c * 3) % 11) as f64 - 5.0 + 0.1 * c as f64);
        let poses = [0, 2, 3, 5, 7];
        let minv = inverse(&information(&d, &poses)).unwrap();
        let b = block(&d, 8);
        let added = update_inverse(&minv, &b, 1.0).unwrap();
        let direct = inverse(&information(&d, &[0, 2, 3, 5, 7, 8])).unwrap();
        assert!((added - &direct).norm() < 1e-9 * direct.norm());
        let back = update_inverse(&direct, &b, -1.0).unwrap();
        assert!((back - &minv).norm() < 1e-9 * minv.norm());
        // The gain is the det ratio, one pose at a time or all at once.
        let ratio = information(&d, &[0, 2, 3, 5, 7, 8]).determinant() / information(&d, &poses).determinant();
        assert!((gain(&b, &minv) / ratio - 1.0).abs() < 1e-9);
        assert!((gains(&d, &minv)[8] / ratio - 1.0).abs() < 1e-9);
    }
}
