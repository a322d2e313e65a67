//! The scaled linear least-squares problem of one iteration, solved by QR and an
//! SVD of R (section 3.4): the singular values are those of D, and the normal
//! equations are never formed.

use nalgebra::{DMatrix, DVector};

use crate::simd::Lanes;

/// SVD of a tall matrix A (rows >= cols) with the right-hand side projected.
#[derive(Debug, Clone)]
pub struct LeastSquares {
    /// Singular values, largest first.
    pub singular_values: Vec<f64>,
    /// Right singular vectors as columns, in the order of `singular_values`.
    pub v: DMatrix<f64>,
    /// u_i^T b for each singular value (zero when no right-hand side was given).
    pub utb: Vec<f64>,
    /// Numerical rank: singular values above `tolerance`.
    pub rank: usize,
    pub tolerance: f64,
}

impl LeastSquares {
    /// Decomposes `a` (consumed). `b` is the right-hand side, if any.
    pub fn new(a: DMatrix<f64>, b: Option<&DVector<f64>>) -> LeastSquares {
        let (rows, cols) = a.shape();
        let (sv, v_t, utb) = if rows > cols && cols > 0 {
            let (r, qtb) = householder_r(a, b.map(|b| b.as_slice()));
            let svd = r.svd(qtb.is_some(), true);
            let utb = match (&svd.u, &qtb) {
                (Some(u), Some(c)) => Some(u.tr_mul(c)),
                _ => None,
            };
            (svd.singular_values, svd.v_t, utb)
        } else {
            let svd = a.svd(b.is_some(), true);
            let utb = match (&svd.u, b) {
                (Some(u), Some(b)) => Some(u.tr_mul(b)),
                _ => None,
            };
            (svd.singular_values, svd.v_t, utb)
        };
        let n = sv.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| sv[j].total_cmp(&sv[i]));
        let singular_values: Vec<f64> = order.iter().map(|&i| sv[i].max(0.0)).collect();
        let v_t = v_t.unwrap_or_else(|| DMatrix::identity(n, cols));
        let mut v = DMatrix::zeros(cols, n);
        for (k, &i) in order.iter().enumerate() {
            for r in 0..cols {
                v[(r, k)] = v_t[(i, r)];
            }
        }
        let utb = match utb {
            Some(x) => order.iter().map(|&i| x[i]).collect(),
            None => vec![0.0; n],
        };
        let s1 = singular_values.first().copied().unwrap_or(0.0);
        let tolerance = s1 * rows.max(cols) as f64 * f64::EPSILON;
        let rank = singular_values.iter().filter(|&&s| s > tolerance).count();
        // Fewer singular values than columns (short matrix): the rest are zero.
        let mut singular_values = singular_values;
        singular_values.resize(cols, 0.0);
        LeastSquares { singular_values, v, utb, rank, tolerance }
    }

    /// The spectrum of `a` (no right-hand side): from the normal equations
    /// when `a` is tall (at least `NORMAL_EQUATIONS_MIN_ROWS`) and
    /// well-conditioned, where one SIMD pass over it is several times
    /// cheaper than QR; by QR otherwise, so a rank-deficient D keeps its
    /// exact zeros. The two agree to about eps κ² (1e-8 at κ = 1e4).
    pub fn spectrum_of(a: DMatrix<f64>) -> LeastSquares {
        if a.nrows() >= NORMAL_EQUATIONS_MIN_ROWS {
            let (n, g) = normal_equations(&a, &DVector::zeros(a.nrows()));
            if let Some(ls) = LeastSquares::from_normal(n, &g, a.nrows()) {
                return ls;
            }
        }
        LeastSquares::new(a, None)
    }

    /// The same decomposition from the normal equations N = A^TA, g = A^Tb of
    /// an A with `rows` rows, by the eigenvalues of N (σ_i² and V). It forms
    /// no A: one pass over A builds N and g, where QR takes one per column.
    /// N's eigenvalues carry an error of about eps σ_1², so this is taken
    /// only while κ <= `NORMAL_EQUATIONS_MAX_KAPPA` (the step is then good to
    /// about eps κ²); `None` beyond, and the caller factorises A itself.
    pub fn from_normal(n: DMatrix<f64>, g: &DVector<f64>, rows: usize) -> Option<LeastSquares> {
        let cols = n.ncols();
        if cols == 0 || rows <= cols || !n.iter().chain(g.iter()).all(|x| x.is_finite()) {
            return None;
        }
        let eig = n.symmetric_eigen();
        let mut order: Vec<usize> = (0..cols).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
        let singular_values: Vec<f64> = order.iter().map(|&i| eig.eigenvalues[i].max(0.0).sqrt()).collect();
        let (s1, s_min) = (singular_values[0], singular_values[cols - 1]);
        if !(s_min > 0.0 && s1 / s_min <= NORMAL_EQUATIONS_MAX_KAPPA) {
            return None;
        }
        let v = DMatrix::from_fn(cols, cols, |r, k| eig.eigenvectors[(r, order[k])]);
        let utb = (0..cols).map(|k| v.column(k).dot(g) / singular_values[k]).collect();
        let tolerance = s1 * rows.max(cols) as f64 * f64::EPSILON;
        Some(LeastSquares { singular_values, v, utb, rank: cols, tolerance })
    }

    pub fn cols(&self) -> usize {
        self.v.nrows()
    }

    /// kappa = sigma_1 / sigma_r, or `None` when rank deficient.
    pub fn condition_number(&self) -> Option<f64> {
        condition_number(&self.singular_values, self.rank)
    }

    /// The minimum-norm least-squares step; with `damping` > 0 the
    /// Levenberg-Marquardt step sigma/(sigma^2 + lambda).
    pub fn solve(&self, damping: f64) -> DVector<f64> {
        let n = self.cols();
        let mut x = DVector::zeros(n);
        for k in 0..self.rank.min(self.v.ncols()) {
            let s = self.singular_values[k];
            let f = if damping > 0.0 { s / (s * s + damping) } else { 1.0 / s };
            x.axpy(f * self.utb[k], &self.v.column(k), 1.0);
        }
        x
    }

    /// (A^T A)^-1 = V S^-2 V^T. Only meaningful at full rank (the caller
    /// checks `rank`); a truncated pseudo-inverse would hide the deficiency.
    pub fn normal_inverse(&self) -> DMatrix<f64> {
        let n = self.cols();
        let mut out = DMatrix::zeros(n, n);
        for k in 0..self.rank.min(self.v.ncols()) {
            let s = self.singular_values[k];
            let vk = self.v.column(k);
            out.ger(1.0 / (s * s), &vk, &vk, 1.0);
        }
        out
    }
}

/// Rows from which `spectrum_of` tries the normal equations (2000 poses):
/// the sample trials and Monte Carlo's 500 poses keep QR's digits.
pub const NORMAL_EQUATIONS_MIN_ROWS: usize = 6000;

/// The largest κ at which `LeastSquares::from_normal` answers: its step is
/// then good to about eps κ² = 2e-8 of itself, far inside the convergence
/// tolerances. The scaled D of the finger has κ of 20-100; unscaled, or
/// near rank deficiency, the solver falls back to QR.
pub const NORMAL_EQUATIONS_MAX_KAPPA: f64 = 1e4;

/// kappa = sigma_1 / sigma_r for a full-rank spectrum; `None` otherwise.
pub fn condition_number(singular_values: &[f64], rank: usize) -> Option<f64> {
    if rank == 0 || rank < singular_values.len() {
        return None;
    }
    let k = singular_values[0] / singular_values[rank - 1];
    k.is_finite().then_some(k)
}

/// R of a Householder QR of the tall matrix `a` (rows > cols), and the first
/// `cols` entries of Q^T b. Q itself is never formed. Written out because it is
/// the inner loop of every iteration: contiguous columns, so the dot products
/// and updates vectorise.
/// On a CPU with AVX2 its lanes are one AVX register: the same operations in
/// the same order, so the same bits.
fn householder_r(a: DMatrix<f64>, b: Option<&[f64]>) -> (DMatrix<f64>, Option<DVector<f64>>) {
    crate::simd::with_lanes!(householder_r_in(a: DMatrix<f64>, b: Option<&[f64]>) -> (DMatrix<f64>, Option<DVector<f64>>))
}

#[inline(always)]
fn householder_r_in<L: Lanes>(a: DMatrix<f64>, b: Option<&[f64]>) -> (DMatrix<f64>, Option<DVector<f64>>) {
    let (m, n) = a.shape();
    let mut a: Vec<f64> = a.data.into();
    let mut rhs = b.map(|b| b.to_vec());
    let mut r = DMatrix::zeros(n, n);
    let mut v = vec![0.0; m];
    for k in 0..n {
        let (done, rest) = a.split_at_mut((k + 1) * m);
        for j in 0..k {
            r[(j, k)] = done[k * m + j];
        }
        let col = &mut done[k * m + k..k * m + m];
        let norm = dot::<L>(col, col).sqrt();
        if norm == 0.0 {
            continue;
        }
        let x0 = col[0];
        let alpha = if x0 >= 0.0 { -norm } else { norm };
        let len = m - k;
        v[..len].copy_from_slice(col);
        v[0] = x0 - alpha;
        let vnorm2 = 2.0 * norm * (norm + x0.abs());
        let beta = 2.0 / vnorm2;
        r[(k, k)] = alpha;
        let v = &v[..len];
        for j in 0..n - k - 1 {
            let cj = &mut rest[j * m + k..j * m + m];
            let f = beta * dot::<L>(cj, v);
            cj.iter_mut().zip(v).for_each(|(c, v)| *c -= f * v);
        }
        if let Some(b) = rhs.as_mut() {
            let bj = &mut b[k..];
            let f = beta * dot::<L>(bj, v);
            bj.iter_mut().zip(v).for_each(|(c, v)| *c -= f * v);
        }
    }
    (r, rhs.map(|b| DVector::from_column_slice(&b[..n])))
}

/// N = A^TA and g = A^Tb (`LeastSquares::from_normal`'s input): each entry a
/// SIMD dot product of two contiguous columns. nalgebra's `tr_mul` ran these
/// one f64 at a time.
pub fn normal_equations(a: &DMatrix<f64>, b: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>) {
    crate::simd::with_lanes!(normal_equations_in(a: &DMatrix<f64>, b: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>))
}

/// Rows per block of `normal_equations`: 9 columns of 2048 rows are 147 kB,
/// within L2, so that each column is read from memory once.
const GRAM_BLOCK: usize = 2048;

#[inline(always)]
fn normal_equations_in<L: Lanes>(a: &DMatrix<f64>, b: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let (rows, n) = a.shape();
    let data = a.as_slice();
    let mut normal = DMatrix::zeros(n, n);
    let mut g = DVector::zeros(n);
    // Block by block over the rows: with 100 000 poses D is 22 MB, and 45
    // dot products over whole columns read it 10 times from memory.
    for start in (0..rows).step_by(GRAM_BLOCK) {
        let end = (start + GRAM_BLOCK).min(rows);
        let col = |c: usize| &data[c * rows + start..c * rows + end];
        for r in 0..n {
            for c in r..n {
                normal[(r, c)] += dot::<L>(col(r), col(c));
            }
            g[r] += dot::<L>(col(r), &b.as_slice()[start..end]);
        }
    }
    for r in 0..n {
        for c in 0..r {
            normal[(r, c)] = normal[(c, r)];
        }
    }
    (normal, g)
}

/// Dot product with eight accumulators in two SIMD vectors: two chains of
/// additions, so that neither waits on the other (with one, the loop ran at
/// the latency of an add).
#[inline(always)]
fn dot<L: Lanes>(a: &[f64], b: &[f64]) -> f64 {
    let load = |x: &[f64]| L::from_array([x[0], x[1], x[2], x[3]]);
    let (mut acc0, mut acc1) = (L::splat(0.0), L::splat(0.0));
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc0 = acc0 + load(&x[..4]) * load(&y[..4]);
        acc1 = acc1 + load(&x[4..]) * load(&y[4..]);
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    let acc = (acc0 + acc1).to_wide().to_array();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random(rows: usize, cols: usize, seed: u64) -> DMatrix<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0))
    }

    /// Singular values largest first, as nalgebra computes them on A itself.
    fn reference_singular_values(a: &DMatrix<f64>) -> Vec<f64> {
        let mut s: Vec<f64> = a.clone().svd(false, false).singular_values.iter().copied().collect();
        s.sort_by(|x, y| y.total_cmp(x));
        s
    }

    #[test]
    fn the_normal_equations_give_the_qr_decomposition() {
        let a = random(1500, 9, 11);
        let b = DVector::from_iterator(1500, random(1500, 1, 12).iter().copied());
        let (n, g) = normal_equations(&a, &b);
        assert!((&n - a.tr_mul(&a)).amax() < 1e-10 && (&g - a.tr_mul(&b)).amax() < 1e-10);
        let qr = LeastSquares::new(a.clone(), Some(&b));
        let ne = LeastSquares::from_normal(n, &g, 1500).expect("well conditioned");
        for (x, y) in qr.singular_values.iter().zip(&ne.singular_values) {
            assert!((x - y).abs() < 1e-10 * x, "{x} vs {y}");
        }
        for damping in [0.0, 1.0, 100.0] {
            assert!((qr.solve(damping) - ne.solve(damping)).amax() < 1e-10);
        }
        // Ill conditioned: left to QR.
        let mut bad = a;
        let c0 = bad.column(0).clone_owned();
        let c1 = &c0 + bad.column(1) * 1e-6;
        bad.column_mut(1).copy_from(&c1);
        let (n, g) = normal_equations(&bad, &b);
        assert!(LeastSquares::from_normal(n, &g, 1500).is_none());
    }

    #[test]
    fn singular_values_match_nalgebra_on_random_and_tall_matrices() {
        for (rows, cols, seed) in [(12, 12, 1), (30, 5, 2), (1500, 9, 3), (7, 3, 4), (200, 18, 5)] {
            let a = random(rows, cols, seed);
            let ls = LeastSquares::new(a.clone(), None);
            let want = reference_singular_values(&a);
            assert_eq!(ls.rank, cols, "{rows}x{cols}");
            for (k, (s, w)) in ls.singular_values.iter().zip(&want).enumerate() {
                assert!((s - w).abs() <= 1e-12 * want[0], "{rows}x{cols} sigma_{}: {s} vs {w}", k + 1);
            }
        }
    }

    #[test]
    fn least_squares_step_matches_the_svd_pseudo_inverse() {
        for (rows, cols, seed) in [(40, 6, 11), (1500, 9, 12), (9, 9, 13)] {
            let a = random(rows, cols, seed);
            let b = DVector::from_iterator(rows, random(rows, 1, seed + 100).iter().copied());
            let x = LeastSquares::new(a.clone(), Some(&b)).solve(0.0);
            let want = a.clone().svd(true, true).solve(&b, 1e-14).unwrap();
            assert!((&x - &want).norm() <= 1e-10 * want.norm().max(1.0), "{rows}x{cols}");
            // The residual is orthogonal to the columns (normal equations hold).
            let r = &b - &a * &x;
            assert!((a.transpose() * r).norm() <= 1e-9 * b.norm());
        }
    }

    /// The AVX2 copy of the QR (on a CPU with AVX2) and the SSE2 one do the
    /// same operations in the same order: the same bits.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_and_sse2_copies_of_the_qr_agree_to_the_bit() {
        for (rows, cols, seed) in [(1500, 9, 41), (37, 5, 42), (200, 18, 43)] {
            let a = random(rows, cols, seed);
            let b: Vec<f64> = random(rows, 1, seed + 1).iter().copied().collect();
            let fast = householder_r(a.clone(), Some(&b));
            let portable = crate::simd::portable(|| householder_r(a.clone(), Some(&b)));
            assert_eq!(fast.0, portable.0, "{rows}x{cols}: R");
            assert_eq!(fast.1, portable.1, "{rows}x{cols}: Q^T b");
        }
    }

    #[test]
    fn rank_deficient_matrix_reports_its_rank_and_the_minimum_norm_step() {
        // Column 3 = column 0 + column 1; column 4 is zero: rank 3 of 5.
        let mut a = random(50, 5, 21);
        let c = a.column(0) + a.column(1);
        a.set_column(3, &c);
        a.column_mut(4).fill(0.0);
        let b = DVector::from_iterator(50, random(50, 1, 22).iter().copied());
        let ls = LeastSquares::new(a.clone(), Some(&b));
        assert_eq!(ls.rank, 3);
        assert_eq!(ls.condition_number(), None);
        let want = reference_singular_values(&a);
        for k in 0..3 {
            assert!((ls.singular_values[k] - want[k]).abs() <= 1e-12 * want[0]);
        }
        assert!(ls.singular_values[3] <= ls.tolerance && ls.singular_values[4] <= ls.tolerance);
        // Minimum norm: the step has no component along the null space.
        let x = ls.solve(0.0);
        let pinv = a.clone().pseudo_inverse(1e-10).unwrap() * &b;
        assert!((&x - &pinv).norm() <= 1e-9 * pinv.norm());
        assert!(x[4].abs() < 1e-12);
    }

    #[test]
    fn damped_step_is_the_levenberg_marquardt_formula() {
        let a = random(60, 4, 31);
        let b = DVector::from_iterator(60, random(60, 1, 32).iter().copied());
        let lambda = 0.7;
        let x = LeastSquares::new(a.clone(), Some(&b)).solve(lambda);
        // (A^T A + lambda I) x = A^T b
        let lhs = a.transpose() * &a + DMatrix::identity(4, 4) * lambda;
        let want = lhs.lu().solve(&(a.transpose() * &b)).unwrap();
        assert!((&x - &want).norm() <= 1e-12 * want.norm());
    }

    #[test]
    fn condition_number_is_sigma1_over_sigma_r() {
        assert_eq!(condition_number(&[10.0, 2.0, 0.5], 3), Some(20.0));
        assert_eq!(condition_number(&[10.0, 2.0, 0.0], 2), None, "rank deficient");
        assert_eq!(condition_number(&[], 0), None);
        let a = DMatrix::from_diagonal(&DVector::from_vec(vec![4.0, 1.0, 0.25]));
        let ls = LeastSquares::new(a, None);
        assert!((ls.condition_number().unwrap() - 16.0).abs() < 1e-12);
        let n = ls.normal_inverse();
        // (A^T A)^-1 = diag(1/16, 1, 16).
        assert!((n[(0, 0)] - 1.0 / 16.0).abs() < 1e-12 && (n[(2, 2)] - 16.0).abs() < 1e-9 && n[(0, 2)].abs() < 1e-12);
    }
}
