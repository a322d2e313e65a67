//! The scaled linear least-squares problem of one iteration, solved by QR and an
//! SVD of R (section 3.4): the singular values are those of D, and the normal
//! equations are never formed.

use nalgebra::{DMatrix, DVector};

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

    /// (A^T A)^+ by the truncated SVD.
    pub fn normal_pseudo_inverse(&self) -> DMatrix<f64> {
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
fn householder_r(a: DMatrix<f64>, b: Option<&[f64]>) -> (DMatrix<f64>, Option<DVector<f64>>) {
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
        let norm = dot(col, col).sqrt();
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
            let f = beta * dot(cj, v);
            cj.iter_mut().zip(v).for_each(|(c, v)| *c -= f * v);
        }
        if let Some(b) = rhs.as_mut() {
            let bj = &mut b[k..];
            let f = beta * dot(bj, v);
            bj.iter_mut().zip(v).for_each(|(c, v)| *c -= f * v);
        }
    }
    (r, rhs.map(|b| DVector::from_column_slice(&b[..n])))
}

/// Dot product with four accumulators, so that it vectorises.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..4 {
            acc[i] += x[i] * y[i];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}
