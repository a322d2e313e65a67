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
        let (sv, u, v_t, utb) = if rows > cols && cols > 0 {
            let qr = a.qr();
            let c = b.map(|b| {
                let mut qtb = b.clone();
                qr.q_tr_mul(&mut qtb);
                qtb.rows(0, cols).into_owned()
            });
            let r = qr.r();
            let svd = r.svd(c.is_some(), true);
            let utb = match (&svd.u, &c) {
                (Some(u), Some(c)) => Some(u.tr_mul(c)),
                _ => None,
            };
            (svd.singular_values, (), svd.v_t, utb)
        } else {
            let svd = a.svd(b.is_some(), true);
            let utb = match (&svd.u, b) {
                (Some(u), Some(b)) => Some(u.tr_mul(b)),
                _ => None,
            };
            (svd.singular_values, (), svd.v_t, utb)
        };
        let _ = u;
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
