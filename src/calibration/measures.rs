//! Measures of identifiability and fit (sections 3.4, 3.5, 4.2; DESIGN §3).
//! A measure that does not exist for its input is `None`, never a made-up 0.

use nalgebra::Vector3;
use serde::Serialize;

/// The five common observability indices of a spectrum (DESIGN §3). Each is
/// `None` where it is undefined (no singular values, or sigma_1 = 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Observability {
    /// (sigma_1 ... sigma_L)^(1/L) / sqrt(m)  (Borm and Menq; the paper's O).
    #[serde(rename = "O1")]
    pub o1: Option<f64>,
    /// sigma_L / sigma_1 (Driels and Pathre).
    #[serde(rename = "O2")]
    pub o2: Option<f64>,
    /// sigma_L (Nahvi).
    #[serde(rename = "O3")]
    pub o3: Option<f64>,
    /// sigma_L^2 / sigma_1 (noise amplification, Nahvi and Hollerbach).
    #[serde(rename = "O4")]
    pub o4: Option<f64>,
    /// 1 / sum(1 / sigma_i) (Sun and Hollerbach).
    #[serde(rename = "O5")]
    pub o5: Option<f64>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// O1 = (sigma_1 ... sigma_L)^(1/L) / sqrt(m), in logarithms so that it cannot
/// overflow. A zero singular value makes the product, and O1, exactly 0 (a
/// rank-deficient D). `None` without singular values or poses.
pub fn observability_index(singular_values: &[f64], poses: usize) -> Option<f64> {
    if singular_values.is_empty() || poses == 0 || singular_values.iter().any(|s| !s.is_finite() || *s < 0.0) {
        return None;
    }
    if singular_values.contains(&0.0) {
        return Some(0.0);
    }
    let mean_log = singular_values.iter().map(|s| s.ln()).sum::<f64>() / singular_values.len() as f64;
    finite(mean_log.exp() / (poses as f64).sqrt())
}

/// O1-O5 of a spectrum sorted largest first.
pub fn observability(singular_values: &[f64], poses: usize) -> Observability {
    let (Some(&s1), Some(&sl)) = (singular_values.first(), singular_values.last()) else {
        return Observability::default();
    };
    if !(s1 > 0.0 && s1.is_finite()) {
        return Observability { o1: observability_index(singular_values, poses), ..Observability::default() };
    }
    // A zero sigma_i makes sum(1/sigma_i) infinite: O5's limit is 0.
    let o5 = if singular_values.iter().all(|&s| s > 0.0) {
        finite(1.0 / singular_values.iter().map(|s| 1.0 / s).sum::<f64>())
    } else {
        Some(0.0)
    };
    Observability {
        o1: observability_index(singular_values, poses),
        o2: finite(sl / s1),
        o3: finite(sl),
        o4: finite(sl * sl / s1),
        o5,
    }
}

/// RMS error sqrt(mean_p ||e_p||^2), mm; `None` for no poses.
pub fn rms_error(errors: &[Vector3<f64>]) -> Option<f64> {
    if errors.is_empty() {
        return None;
    }
    finite((errors.iter().map(|e| e.norm_squared()).sum::<f64>() / errors.len() as f64).sqrt())
}

/// Variance accounted for, 100 (1 - sum_k var(e_k) / sum_k var(y_k)) over the
/// x, y, z components. `None` when the measurements have no variance (every
/// pose at one point): the ratio does not exist.
pub fn vaf(errors: &[Vector3<f64>], measured: &[Vector3<f64>]) -> Option<f64> {
    let var = |v: &[Vector3<f64>]| -> f64 {
        let n = v.len() as f64;
        let mean = v.iter().fold(Vector3::zeros(), |a, b| a + b) / n;
        v.iter().map(|x| (x - mean).norm_squared()).sum::<f64>() / n
    };
    if measured.is_empty() || errors.len() != measured.len() {
        return None;
    }
    let vy = var(measured);
    if !(vy > 0.0 && vy.is_finite()) {
        return None;
    }
    finite(100.0 * (1.0 - var(errors) / vy))
}

/// The RMS spread of the measured endpoints about their mean, mm: the
/// denominator of `vaf` under a square root. `None` without data.
pub fn endpoint_spread_mm(measured: &[Vector3<f64>]) -> Option<f64> {
    let n = measured.len() as f64;
    let mean = measured.iter().fold(Vector3::zeros(), |a, b| a + b) / n;
    finite((measured.iter().map(|x| (x - mean).norm_squared()).sum::<f64>() / n).sqrt()).filter(|_| n > 0.0)
}

/// The endpoint spread that an RMS error and a VAF imply, when the errors
/// average zero (then var(e) = RMS^2 and VAF = 100 (1 - RMS^2 / spread^2)):
/// RMS / sqrt(1 - VAF/100). `None` for a VAF of 100 % or more.
pub fn spread_from_vaf(rms_mm: f64, vaf_percent: f64) -> Option<f64> {
    let share = 1.0 - vaf_percent / 100.0;
    (share > 0.0).then(|| rms_mm / share.sqrt()).and_then(finite)
}

/// The VAF that an RMS error leaves on data of this spread, errors
/// averaging zero: the inverse of `spread_from_vaf`.
pub fn vaf_from_spread(rms_mm: f64, spread_mm: f64) -> Option<f64> {
    (spread_mm > 0.0).then(|| 100.0 * (1.0 - (rms_mm / spread_mm).powi(2))).and_then(finite)
}

/// Why a VAF is missing, for reports and the app.
pub const VAF_UNDEFINED: &str = "VAF is undefined: the measured endpoints have no variance";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn observability_indices_of_a_hand_computed_spectrum() {
        // sigma = (4, 2, 1), m = 4 poses: geometric mean 2, O1 = 2 / 2 = 1.
        let o = observability(&[4.0, 2.0, 1.0], 4);
        assert!((o.o1.unwrap() - 1.0).abs() < 1e-15);
        assert_eq!(o.o2, Some(0.25));
        assert_eq!(o.o3, Some(1.0));
        assert_eq!(o.o4, Some(0.25));
        // 1 / (1/4 + 1/2 + 1) = 4/7.
        assert!((o.o5.unwrap() - 4.0 / 7.0).abs() < 1e-15);
    }

    #[test]
    fn observability_of_rank_deficient_and_empty_spectra() {
        let o = observability(&[3.0, 1.0, 0.0], 10);
        assert_eq!(o.o1, Some(0.0), "a zero singular value makes the product zero");
        assert_eq!(o.o2, Some(0.0));
        assert_eq!(o.o5, Some(0.0));
        let none = observability(&[], 10);
        assert_eq!(none, Observability::default());
        let zero = observability(&[0.0, 0.0], 10);
        assert_eq!(zero.o2, None, "0/0 is not a number");
        assert_eq!(observability_index(&[2.0], 0), None);
        // Huge values do not overflow: the product is taken in logarithms.
        let big = observability_index(&[1e200, 1e200, 1e200], 1).unwrap();
        assert!((big / 1e200 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rms_and_vaf_on_hand_computed_data() {
        let e = [Vector3::new(3.0, 4.0, 0.0), Vector3::new(0.0, 0.0, 0.0)];
        // sqrt((25 + 0) / 2)
        assert!((rms_error(&e).unwrap() - 12.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(rms_error(&[]), None);
        // Measured x = -1, +1: var 1. Errors x = -0.5, +0.5: var 0.25. VAF = 75 %.
        let y = [Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
        let err = [Vector3::new(-0.5, 0.0, 0.0), Vector3::new(0.5, 0.0, 0.0)];
        assert!((vaf(&err, &y).unwrap() - 75.0).abs() < 1e-12);
        // A constant error (an offset) has no variance: VAF 100 %.
        let offset = [Vector3::new(2.0, 2.0, 2.0), Vector3::new(2.0, 2.0, 2.0)];
        assert!((vaf(&offset, &y).unwrap() - 100.0).abs() < 1e-12);
    }

    #[test]
    fn table_4_implies_one_spread_before_and_after() {
        // 9.70 mm at 52.9 % and 1.42 mm at 99.0 % imply spreads of about 14 mm.
        let before = spread_from_vaf(9.70, 52.9).unwrap();
        let after = spread_from_vaf(1.42, 99.0).unwrap();
        assert!((before - 14.134).abs() < 1e-3 && (after - 14.2).abs() < 1e-9, "{before} {after}");
        assert!((vaf_from_spread(1.42, before).unwrap() - 98.99).abs() < 0.01);
        assert_eq!(spread_from_vaf(1.0, 100.0), None);
        let y = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(-1.0, 0.0, 0.0)];
        assert_eq!(endpoint_spread_mm(&y), Some(1.0));
        assert_eq!(endpoint_spread_mm(&[]), None);
    }

    #[test]
    fn vaf_without_data_variance_is_none() {
        let y = [Vector3::new(1.0, 2.0, 3.0); 4];
        let e = [Vector3::new(0.1, 0.0, 0.0); 4];
        assert_eq!(vaf(&e, &y), None);
        assert_eq!(vaf(&[], &[]), None);
    }
}
