//! Is the fit as good as the noise allows? (DESIGN §5.3): the RMS a fit
//! would reach if its only errors were the noise model's, the tracker's σ
//! and the glove's σ pushed through the input Jacobian, against the RMS it
//! reached. A fit far above that floor converged to the wrong thing, and
//! the report says so with the likely causes.

use serde::Serialize;

use super::noise_model::NoiseModel;
use super::solver::Calibration;

/// Most poses the floor's mean is taken over.
const FLOOR_POSES: usize = 5000;

/// An RMS more than this many times the floor is a fit that is wrong.
pub const FIT_FLOOR_RATIO: f64 = 3.0;
/// An RMS more than this many times the floor is rougher than the noise
/// allows: the noise model is too small, or the model lacks a term (a
/// coupled sensor leaves a fit 1.6x its floor, `tests/it/coupled_sensors.rs`).
pub const ROUGH_FIT_RATIO: f64 = 1.5;

/// The floor, and where the fit stands against it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitQuality {
    /// The RMS the noise model allows at the solution, mm.
    pub floor_mm: f64,
    /// The fit's RMS over the floor.
    pub ratio: f64,
    /// `given` (the fit's noise model) or `paper` (none given: 0.035 rad, 0.5 mm).
    pub noise: &'static str,
    /// `ratio` above `FIT_FLOOR_RATIO`.
    pub too_large: bool,
    /// `ratio` above `ROUGH_FIT_RATIO` (and not `too_large`).
    pub rough: bool,
    /// The glove's share of the floor's variance (J_q Σ_q J_q^T against σ_t² I).
    pub glove_share: f64,
    /// What to check when it is.
    pub causes: Vec<String>,
}

/// The likely causes of a fit far above its floor, in the order to check them.
const CAUSES: [&str; 5] = [
    "the hand moved during the recording: give --hand-markers so the fingertip is fitted in the hand's frame",
    "a wrong clock offset between the glove and the tracker: check the import's confidence, or give --offset",
    "a wrong --map: a glove column on the wrong input",
    "the wrong marker: --marker names another finger's tip, or a marker that is not the fingertip",
    "a glove sensor that also reads another joint (crosstalk): declare a coupled joint in the model (DESIGN §4.12)",
];

/// What leaves a fit a little above its floor.
const ROUGH_CAUSES: [&str; 3] = [
    "the noise is larger than the noise model says: give the glove's and the tracker's σ (--input-noise, \
     --position-noise, or the trial's # noise: line)",
    "a glove sensor that also reads another joint (crosstalk): declare a coupled joint in the model (DESIGN §4.12)",
    "a parameter the model holds fixed (an axis tilt, a sensor's gain) that this finger does not share",
];

/// √(mean over poses of trace C_p · (3m − L)/3m): the expected RMS of a
/// least-squares fit whose errors are the noise model's, C_p the pose's
/// covariance σ_t² I + J_q Σ_q J_q^T at the measured inputs.
pub fn noise_floor_mm(cal: &Calibration, noise: &NoiseModel) -> Option<f64> {
    floor_and_glove_share(cal, noise).map(|f| f.0)
}

/// The floor, and the glove's share of its variance.
fn floor_and_glove_share(cal: &Calibration, noise: &NoiseModel) -> Option<(f64, f64)> {
    let model = cal.model();
    let trial = cal.trial();
    let k = model.n_inputs();
    let m = trial.len();
    if m == 0 || noise.input_rad.len() != k {
        return None;
    }
    // A mean over poses: an even sub-sample of at most FLOOR_POSES gives it
    // to well under a percent, and keeps a 100 000-pose trial's check to
    // milliseconds (the app makes it when the solver stops).
    let step = m.div_ceil(FLOOR_POSES).max(1);
    let inputs: Vec<f64> =
        (0..m).step_by(step).flat_map(|p| trial.inputs[p * k..(p + 1) * k].iter().copied()).collect();
    let n = inputs.len() / k.max(1);
    let forward = model.forward_trig(cal.parameters(), &inputs, None);
    let jq = model.input_jacobian_from_forward(cal.parameters(), &forward);
    let mean_trace =
        (0..n).map(|p| noise.pose_covariance(&jq[p * k * 3..(p + 1) * k * 3]).trace()).sum::<f64>() / n as f64;
    let dof = (3 * m).saturating_sub(cal.identified().len()) as f64 / (3 * m) as f64;
    let floor = (mean_trace * dof).sqrt();
    let tracker = 3.0 * noise.position_mm.powi(2);
    let share = ((mean_trace - tracker) / mean_trace).clamp(0.0, 1.0);
    (floor.is_finite() && floor > 0.0).then_some((floor, share))
}

/// A glove share above this makes least squares' standard errors untrustworthy.
pub const NOISY_GLOVE_SHARE: f64 = 0.5;

impl Calibration {
    /// The fit against its noise floor, under the fit's noise model or, with
    /// none, the paper's; `None` when either RMS is not a number.
    pub fn fit_quality(&self) -> Option<FitQuality> {
        let (noise, source) = match self.noise_model() {
            Some(n) => (n.clone(), "given"),
            None => (NoiseModel::paper(self.model()), "paper"),
        };
        let (floor_mm, glove_share) = floor_and_glove_share(self, &noise)?;
        // A robust loss is chosen for trials with outliers: the inliers' RMS
        // is the one the noise speaks for.
        let rms = match self.options().loss {
            super::Loss::Linear => self.fit().rms_mm,
            _ => self.residuals().inliers.rms_mm.unwrap_or(self.fit().rms_mm),
        };
        let ratio = rms / floor_mm;
        if !ratio.is_finite() {
            return None;
        }
        let too_large = ratio > FIT_FLOOR_RATIO;
        let rough = !too_large && ratio > ROUGH_FIT_RATIO;
        let causes: &[&str] = if too_large {
            &CAUSES
        } else if rough {
            &ROUGH_CAUSES
        } else {
            &[]
        };
        let causes = causes.iter().map(|c| c.to_string()).collect();
        Some(FitQuality { floor_mm, ratio, noise: source, too_large, rough, glove_share, causes })
    }

    /// Least squares on a trial whose noise model (given, or declared in
    /// its header) says the glove is noisy: its standard errors leave out
    /// the bias that noisy angles put in its estimates (DESIGN §5).
    pub fn least_squares_glove_warning(&self) -> Option<String> {
        if self.options().estimator != super::Estimator::LeastSquares {
            return None;
        }
        let noise = self.noise_model()?;
        let (_, share) = floor_and_glove_share(self, noise)?;
        let sigma = noise.input_rad.iter().copied().fold(0.0, f64::max);
        (share > NOISY_GLOVE_SHARE).then(|| {
            format!(
                "the noise model says the glove is noisy (up to {sigma} rad, {:.0} % of the error's variance): least \
                 squares takes the glove's angles as exact, so its estimates are biased by more than its standard \
                 errors say; use --estimator eiv",
                100.0 * share
            )
        })
    }
}

impl FitQuality {
    /// The warning a fit far above its floor gets (report, CLI, app).
    pub fn warning(&self) -> Option<String> {
        let noise = if self.noise == "given" { "the given noise" } else { "the paper's noise (0.035 rad, 0.5 mm)" };
        let verdict = match (self.too_large, self.rough) {
            (true, _) => "the fit is wrong",
            (false, true) => "the fit is rougher than the noise allows",
            _ => return None,
        };
        Some(format!(
            "{verdict}: its RMS is {:.1}x the {:.2} mm that {noise} allows; likely causes: {}",
            self.ratio,
            self.floor_mm,
            self.causes.join("; ")
        ))
    }
}
