//! Measures of identifiability and fit (sections 3.4, 3.5, 4.2; DESIGN §3).

use nalgebra::Vector3;
use serde::Serialize;

/// The five common observability indices of a spectrum (DESIGN §3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Observability {
    /// (sigma_1 ... sigma_L)^(1/L) / sqrt(m)  (Borm and Menq; the paper's O).
    #[serde(rename = "O1")]
    pub o1: f64,
    /// sigma_L / sigma_1 (Driels and Pathre).
    #[serde(rename = "O2")]
    pub o2: f64,
    /// sigma_L (Nahvi).
    #[serde(rename = "O3")]
    pub o3: f64,
    /// sigma_L^2 / sigma_1 (noise amplification, Nahvi and Hollerbach).
    #[serde(rename = "O4")]
    pub o4: f64,
    /// 1 / sum(1 / sigma_i) (Sun and Hollerbach).
    #[serde(rename = "O5")]
    pub o5: f64,
}

/// O1 = (sigma_1 ... sigma_L)^(1/L) / sqrt(m), in logarithms so that it cannot
/// overflow; 0 when any singular value is zero.
pub fn observability_index(singular_values: &[f64], poses: usize) -> f64 {
    if singular_values.is_empty() || poses == 0 || singular_values.iter().any(|&s| s <= 0.0) {
        return 0.0;
    }
    let mean_log = singular_values.iter().map(|s| s.ln()).sum::<f64>() / singular_values.len() as f64;
    finite_or_zero(mean_log.exp() / (poses as f64).sqrt())
}

pub fn observability(singular_values: &[f64], poses: usize) -> Observability {
    let (Some(&s1), Some(&sl)) = (singular_values.first(), singular_values.last()) else {
        return Observability::default();
    };
    let o5 = if singular_values.iter().all(|&s| s > 0.0) {
        1.0 / singular_values.iter().map(|s| 1.0 / s).sum::<f64>()
    } else {
        0.0
    };
    Observability {
        o1: observability_index(singular_values, poses),
        o2: if s1 > 0.0 { finite_or_zero(sl / s1) } else { 0.0 },
        o3: finite_or_zero(sl),
        o4: if s1 > 0.0 { finite_or_zero(sl * sl / s1) } else { 0.0 },
        o5: finite_or_zero(o5),
    }
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// RMS error sqrt(mean_p ||e_p||^2), mm.
pub fn rms_error(errors: &[Vector3<f64>]) -> f64 {
    if errors.is_empty() {
        return 0.0;
    }
    (errors.iter().map(|e| e.norm_squared()).sum::<f64>() / errors.len() as f64).sqrt()
}

/// Variance accounted for, 100 (1 - sum_k var(e_k) / sum_k var(y_k)) over the
/// x, y, z components. 0 when the measurements have no variance.
pub fn vaf(errors: &[Vector3<f64>], measured: &[Vector3<f64>]) -> f64 {
    let var = |v: &[Vector3<f64>]| -> f64 {
        if v.is_empty() {
            return 0.0;
        }
        let n = v.len() as f64;
        let mean = v.iter().fold(Vector3::zeros(), |a, b| a + b) / n;
        v.iter().map(|x| (x - mean).norm_squared()).sum::<f64>() / n
    };
    let vy = var(measured);
    if vy <= 0.0 || !vy.is_finite() {
        return 0.0;
    }
    finite_or_zero(100.0 * (1.0 - var(errors) / vy))
}
