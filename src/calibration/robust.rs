//! Robust loss on each pose's 3-D error norm, applied by iteratively
//! reweighted least squares inside the Gauss-Newton / Levenberg-Marquardt
//! steps, and the outlier rule of the report.
//!
//! With loss rho and scale k, pose p of error norm r_p weighs
//! w_p = rho'(r_p) / r_p; each iteration solves the least-squares problem
//! with pose p's three rows of D and e multiplied by sqrt(w_p). The linear
//! loss (the paper's) has w_p = 1.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Loss {
    /// rho(r) = r^2 / 2: ordinary least squares (the paper's).
    #[default]
    Linear,
    /// rho(r) = r^2 / 2 up to k, then k (r - k/2): errors beyond k pull
    /// with a constant force.
    Huber,
    /// rho(r) = k^2/2 ln(1 + (r/k)^2): the pull of a far pose fades away.
    Cauchy,
}

crate::names::named!(Loss, "loss", label);

/// Without `--loss-scale`, the scale k is this many times the median pose error
/// norm over the fitted poses, re-estimated at every iteration. For Gaussian
/// tracker noise of sigma per axis the median norm is about 1.54 sigma, so
/// k is about 3.1 sigma: some 97 % of clean poses stay in the quadratic zone.
pub const AUTO_SCALE_FACTOR: f64 = 2.0;

/// A pose is an outlier when its error norm exceeds this many times the
/// median pose error norm of the fitted poses (`--outlier-factor`).
pub const OUTLIER_FACTOR: f64 = 4.0;

impl Loss {
    pub const ALL: [Loss; 3] = [Loss::Linear, Loss::Huber, Loss::Cauchy];

    pub fn name(self) -> &'static str {
        match self {
            Loss::Linear => "linear",
            Loss::Huber => "huber",
            Loss::Cauchy => "cauchy",
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Loss::Linear => "Linear (least squares)",
            Loss::Huber => "Huber",
            Loss::Cauchy => "Cauchy",
        }
    }

    /// rho(r) at scale `k`; without a scale every loss is the linear one.
    pub fn rho(self, r: f64, k: Option<f64>) -> f64 {
        match (self, k) {
            (Loss::Huber, Some(k)) if r > k => k * (r - 0.5 * k),
            (Loss::Cauchy, Some(k)) => 0.5 * k * k * (r / k).powi(2).ln_1p(),
            _ => 0.5 * r * r,
        }
    }

    /// The IRLS weight rho'(r) / r, in (0, 1].
    pub fn weight(self, r: f64, k: Option<f64>) -> f64 {
        match (self, k) {
            (Loss::Huber, Some(k)) if r > k => k / r,
            (Loss::Cauchy, Some(k)) => 1.0 / (1.0 + (r / k).powi(2)),
            _ => 1.0,
        }
    }

    /// `rho` of r from r^2 (a residual's squared norm): the linear loss, the
    /// solver's default, needs no square root.
    pub fn rho_of_squared(self, r2: f64, k: Option<f64>) -> f64 {
        match self {
            Loss::Linear => 0.5 * r2,
            _ => self.rho(r2.sqrt(), k),
        }
    }

    /// `weight` of r from r^2, as `rho_of_squared`.
    pub fn weight_of_squared(self, r2: f64, k: Option<f64>) -> f64 {
        match self {
            Loss::Linear => 1.0,
            _ => self.weight(r2.sqrt(), k),
        }
    }
}

/// The median of finite values; `None` for none.
pub fn median(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    let upper = *m;
    if v.len() % 2 == 1 {
        return Some(upper);
    }
    let lower = v[..mid].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some(0.5 * (lower + upper))
}

/// The loss scale of one iteration: the given one, else `AUTO_SCALE_FACTOR`
/// times the median of `norms`. `None` (the loss acts as linear) for the
/// linear loss or when the median is 0 (a perfect fit has no outliers).
pub fn loss_scale(loss: Loss, given: Option<f64>, norms: impl IntoIterator<Item = f64>) -> Option<f64> {
    if loss == Loss::Linear {
        return None;
    }
    let k = match given {
        Some(k) => k,
        None => AUTO_SCALE_FACTOR * median(norms)?,
    };
    (k > 0.0 && k.is_finite()).then_some(k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_the_derivative_of_rho_over_r() {
        for loss in Loss::ALL {
            for r in [0.1, 0.9, 1.5, 7.0, 40.0] {
                let k = Some(2.0);
                let h = 1e-6;
                let derivative = (loss.rho(r + h, k) - loss.rho(r - h, k)) / (2.0 * h);
                assert!((derivative / r - loss.weight(r, k)).abs() < 1e-6, "{loss:?} at {r}");
                assert!(loss.weight(r, k) > 0.0 && loss.weight(r, k) <= 1.0);
            }
        }
        // Inside the scale Huber is least squares; far out Cauchy fades faster.
        assert_eq!(Loss::Huber.weight(1.0, Some(2.0)), 1.0);
        assert_eq!(Loss::Huber.weight(8.0, Some(2.0)), 0.25);
        assert!((Loss::Cauchy.weight(8.0, Some(2.0)) - 1.0 / 17.0).abs() < 1e-15);
        assert_eq!(Loss::Huber.rho(3.0, None), 4.5);
    }

    #[test]
    fn the_squared_forms_agree_with_rho_and_weight() {
        for loss in Loss::ALL {
            for k in [None, Some(2.0)] {
                for r in [0.0, 0.1, 1.5, 7.0, 40.0] {
                    let (rho, w) = (loss.rho_of_squared(r * r, k), loss.weight_of_squared(r * r, k));
                    assert!((rho - loss.rho(r, k)).abs() <= 1e-12 * rho.max(1.0), "{loss:?} rho at {r}, {k:?}");
                    assert!((w - loss.weight(r, k)).abs() <= 1e-12, "{loss:?} weight at {r}, {k:?}");
                }
            }
        }
    }

    #[test]
    fn median_and_the_automatic_scale() {
        assert_eq!(median([3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median([4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median([f64::NAN]), None);
        assert_eq!(loss_scale(Loss::Huber, None, [1.0, 2.0, 30.0]), Some(4.0));
        assert_eq!(loss_scale(Loss::Huber, Some(1.5), [1.0, 2.0, 30.0]), Some(1.5));
        assert_eq!(loss_scale(Loss::Linear, Some(1.5), [1.0]), None);
        assert_eq!(loss_scale(Loss::Cauchy, None, [0.0, 0.0, 1.0]), None, "a median of 0 has no scale");
    }
}
