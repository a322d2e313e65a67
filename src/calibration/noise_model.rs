//! The noise model (section 3.6, DESIGN §5.3): one standard deviation for
//! each glove input and one for each tracker coordinate. The
//! errors-in-variables fit weighs with it, and the outlier test asks whether
//! a pose's error is larger than it allows.

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::kinematics::Model;

use crate::settings::{above, at_least, DefaultValue as D, Setting};

/// Measurement noise as one σ for every glove input and one for each
/// tracker coordinate: what a simulation adds, and the uniform noise model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// On each measured glove angle, rad (UDHM: 0.035).
    pub angle_rad: f64,
    /// On each tracker coordinate, mm (OPTOTRAK: 0.5).
    pub position_mm: f64,
}

impl Noise {
    /// The paper's noise (section 3.6): the UDHM glove's 0.035 rad, the OPTOTRAK's 0.5 mm.
    pub const PAPER: Noise = Noise { angle_rad: 0.035, position_mm: 0.5 };
    pub const NONE: Noise = Noise { angle_rad: 0.0, position_mm: 0.0 };
}

/// The paper's glove noise (UDHM, section 3.6), rad.
pub const PAPER_INPUT_NOISE_RAD: f64 = Noise::PAPER.angle_rad;
/// The paper's tracker noise (OPTOTRAK, section 3.6), mm.
pub const PAPER_POSITION_NOISE_MM: f64 = Noise::PAPER.position_mm;

/// The noise model's settings: a fit's `--input-noise` and `--position-noise`.
pub static NOISE_SETTINGS: [&Setting; 2] = [&INPUT_NOISE, &POSITION_NOISE];

pub static INPUT_NOISE: Setting = Setting {
    key: "input_noise",
    flag: "input-noise",
    default: D::Number(PAPER_INPUT_NOISE_RAD),
    range: at_least(0.0),
    unit: "rad",
    help: "Glove noise, rad: one σ for every glove input, or a list (theta2=0.035,theta3=0.02; inputs not named \
           are exact). With eiv and neither noise given: the paper's 0.035 on each glove input.",
};
pub static POSITION_NOISE: Setting = Setting {
    key: "position_noise",
    flag: "position-noise",
    default: D::Number(PAPER_POSITION_NOISE_MM),
    range: above(0.0),
    unit: "mm",
    help: "Tracker noise on each coordinate, mm. With eiv and neither noise given: the paper's 0.5.",
};
/// The family-wise false-alarm rate of the noise-model outlier test.
pub const OUTLIER_FALSE_ALARM: f64 = 0.001;

/// What a user gives as the glove's noise: one σ for every glove input,
/// or a σ for each named input.
#[derive(Debug, Clone, PartialEq)]
pub enum InputNoise {
    Every(f64),
    Named(Vec<(String, f64)>),
}

impl InputNoise {
    /// `0.035`, or `theta2=0.035,theta3=0.02`: each σ in `INPUT_NOISE`'s range.
    pub fn parse(spec: &str) -> std::result::Result<InputNoise, String> {
        if !spec.contains('=') {
            return INPUT_NOISE.parse(spec).map(InputNoise::Every);
        }
        let mut list = Vec::new();
        for item in spec.split(',') {
            let Some((name, value)) = item.split_once('=') else {
                return Err(format!("`input_noise`: `{item}` is not NAME=RAD (e.g. theta2=0.035)"));
            };
            let sigma = INPUT_NOISE.parse(value).map_err(|e| format!("the σ of {}: {e}", name.trim()))?;
            list.push((name.trim().to_string(), sigma));
        }
        Ok(InputNoise::Named(list))
    }
}

/// Standard deviations of the measurement noise.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseModel {
    /// One per model input, rad; 0 takes that input as exact.
    pub input_rad: Vec<f64>,
    /// On each tracker coordinate, mm; always > 0.
    pub position_mm: f64,
}

impl NoiseModel {
    /// The noise model a fit uses, decided here only: the one given (an
    /// input σ or a tracker σ, the other half the paper's), or the paper's
    /// for errors in variables given neither; none for least squares given
    /// neither.
    pub fn for_fit(
        model: &Model,
        errors_in_variables: bool,
        input: Option<InputNoise>,
        position_mm: Option<f64>,
    ) -> Result<Option<NoiseModel>> {
        if input.is_none() && position_mm.is_none() && !errors_in_variables {
            return Ok(None);
        }
        let position = position_mm.unwrap_or(PAPER_POSITION_NOISE_MM);
        let noise = match input {
            None => NoiseModel::uniform(model, PAPER_INPUT_NOISE_RAD, position),
            Some(InputNoise::Every(rad)) => NoiseModel::uniform(model, rad, position),
            Some(InputNoise::Named(list)) => NoiseModel::named(model, &list, position)?,
        };
        noise.check(model)?;
        Ok(Some(noise))
    }

    /// The paper's noise: 0.035 rad and 0.5 mm.
    pub fn paper(model: &Model) -> NoiseModel {
        NoiseModel::uniform(model, PAPER_INPUT_NOISE_RAD, PAPER_POSITION_NOISE_MM)
    }

    /// `input_rad` on every glove input, none on the inputs with a default
    /// (the base sensor, constant in a planar trial), as `simulate` adds it.
    pub fn uniform(model: &Model, input_rad: f64, position_mm: f64) -> NoiseModel {
        let input_rad = model.inputs().iter().map(|i| if i.default.is_none() { input_rad } else { 0.0 }).collect();
        NoiseModel { input_rad, position_mm }
    }

    /// A noise model with a σ for each named input (the others exact).
    pub fn named(model: &Model, inputs: &[(String, f64)], position_mm: f64) -> Result<NoiseModel> {
        let mut input_rad = vec![0.0; model.n_inputs()];
        for (name, sigma) in inputs {
            let Some(i) = model.inputs().iter().position(|x| &x.name == name) else {
                let names: Vec<&str> = model.inputs().iter().map(|x| x.name.as_str()).collect();
                return Err(Error::new(format!(
                    "input noise: the model has no input `{name}` (its inputs: {})",
                    names.join(", ")
                )));
            };
            input_rad[i] = *sigma;
        }
        let noise = NoiseModel { input_rad, position_mm };
        noise.check(model)?;
        Ok(noise)
    }

    /// Every σ finite and >= 0, the tracker's > 0, one per model input.
    pub fn check(&self, model: &Model) -> Result<()> {
        if self.input_rad.len() != model.n_inputs() {
            return Err(Error::new(format!(
                "the noise model has {} input σ, the model {} inputs",
                self.input_rad.len(),
                model.n_inputs()
            )));
        }
        for (sigma, input) in self.input_rad.iter().zip(model.inputs()) {
            if !(sigma.is_finite() && *sigma >= 0.0) {
                return Err(Error::new(format!(
                    "input noise of `{}` must be a finite number >= 0 rad, got {sigma}",
                    input.name
                )));
            }
        }
        if !(self.position_mm.is_finite() && self.position_mm > 0.0) {
            return Err(Error::new(format!("position noise must be a finite number > 0 mm, got {}", self.position_mm)));
        }
        Ok(())
    }

    /// Whether any input is taken as noisy.
    pub fn has_input_noise(&self) -> bool {
        self.input_rad.iter().any(|&s| s > 0.0)
    }

    /// The covariance of a pose's error y - f(q, phi) at the measured inputs:
    /// σ_t² I + J_q Σ_q J_q^T, `jq` the pose's k input columns (`k x 3`, input-major).
    pub fn pose_covariance(&self, jq: &[f64]) -> Matrix3<f64> {
        let mut c = Matrix3::identity() * self.position_mm.powi(2);
        for (i, &s) in self.input_rad.iter().enumerate() {
            if s > 0.0 {
                let j = Vector3::new(jq[3 * i], jq[3 * i + 1], jq[3 * i + 2]);
                c += j * j.transpose() * (s * s);
            }
        }
        c
    }

    /// e^T C⁻¹ e: the squared Mahalanobis distance of a pose's error under
    /// its own covariance (`pose_covariance`).
    pub fn mahalanobis_squared(&self, e: &Vector3<f64>, jq: &[f64]) -> f64 {
        match self.pose_covariance(jq).cholesky() {
            Some(ch) => e.dot(&ch.solve(e)),
            None => f64::INFINITY,
        }
    }
}

/// P(χ²₃ > x): the chance that a pose's squared Mahalanobis distance exceeds
/// x when the noise model is right.
pub fn chi2_3_survival(x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    libm::erfc((x / 2.0).sqrt()) + (2.0 * x / std::f64::consts::PI).sqrt() * (-x / 2.0).exp()
}

/// The χ²₃ value exceeded with chance `alpha` (bisection on the survival
/// function, which falls monotonically).
pub fn chi2_3_quantile_upper(alpha: f64) -> f64 {
    let alpha = alpha.clamp(1e-300, 1.0);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while chi2_3_survival(hi) > alpha && hi < 1e4 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_3_survival(mid) > alpha {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The squared-distance threshold of the noise-model outlier test over `n`
/// poses: a family-wise false-alarm rate of `OUTLIER_FALSE_ALARM` (Šidák:
/// each pose at 1 - (1 - a)^(1/n)).
pub fn outlier_threshold_squared(n: usize) -> f64 {
    let n = n.max(1) as f64;
    let per_pose = -(-OUTLIER_FALSE_ALARM).ln_1p() / n;
    // 1 - (1-a)^(1/n) = -expm1(ln(1-a)/n), accurate for large n.
    let per_pose = -(-per_pose).exp_m1();
    chi2_3_quantile_upper(per_pose)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi_square_quantiles_match_the_tables() {
        // Tabulated χ²₃: 0.95 -> 7.8147, 0.99 -> 11.3449, 0.999 -> 16.2662.
        for (alpha, x) in [(0.05, 7.8147), (0.01, 11.3449), (0.001, 16.2662)] {
            let q = chi2_3_quantile_upper(alpha);
            assert!((q - x).abs() < 2e-4, "alpha {alpha}: {q} vs {x}");
        }
        assert!((chi2_3_survival(11.3449) - 0.01).abs() < 1e-6);
        // Family-wise: one pose is the plain 0.1 % quantile; more poses raise it.
        assert!((outlier_threshold_squared(1) - 16.2662).abs() < 2e-4);
        let (t500, t100k) = (outlier_threshold_squared(500), outlier_threshold_squared(100_000));
        assert!(t500 > 16.27 && t100k > t500 && t100k < 60.0, "{t500} {t100k}");
    }

    #[test]
    fn bad_noise_is_refused_with_its_name() {
        let model = Model::index_finger();
        let e = NoiseModel::named(&model, &[("theta9".into(), 0.01)], 0.5).unwrap_err().to_string();
        assert!(e.contains("theta9") && e.contains("theta2"), "{e}");
        let e = NoiseModel::named(&model, &[("theta2".into(), -0.01)], 0.5).unwrap_err().to_string();
        assert!(e.contains("theta2") && e.contains(">= 0"), "{e}");
        let e = NoiseModel::named(&model, &[("theta2".into(), f64::NAN)], 0.5).unwrap_err().to_string();
        assert!(e.contains("NaN"), "{e}");
        let e = NoiseModel::named(&model, &[], 0.0).unwrap_err().to_string();
        assert!(e.contains("position noise"), "{e}");
        let paper = NoiseModel::paper(&model);
        assert_eq!(paper.input_rad, vec![0.0, 0.035, 0.035, 0.035], "the base sensor is exact");
    }
}
