//! Errors in variables in the app (DESIGN §5.3): the noise model the user
//! sets, and the other estimator's fit of the same problem for the
//! parameter table's side-by-side columns (computed once per problem).

use super::AppState;
use crate::calibration::{Calibration, Estimator, NoiseModel, Options};

/// The other estimator's converged fit of the current problem.
pub struct OtherEstimator {
    /// What it was computed for: problem revision, options (with the other
    /// estimator), fitted poses and the noise model.
    key: (u64, Options, Vec<bool>, Option<NoiseModel>),
    pub estimator: Estimator,
    pub parameters: Vec<f64>,
    pub std_errors: Vec<Option<f64>>,
    pub rms_mm: f64,
    pub chi2_per_dof: Option<f64>,
    pub converged: bool,
}

impl OtherEstimator {
    fn key_of(cal: &Calibration) -> (u64, Options, Vec<bool>, Option<NoiseModel>) {
        let mut options = *cal.options();
        options.estimator = other(options.estimator);
        (cal.problem_revision(), options, cal.in_fit().to_vec(), cal.given_noise_model().cloned())
    }

    fn of(cal: &Calibration) -> OtherEstimator {
        let key = Self::key_of(cal);
        let mut other = cal.clone();
        other.set_options(key.1);
        other.solve();
        OtherEstimator {
            estimator: key.1.estimator,
            parameters: other.parameters().to_vec(),
            std_errors: other.statistics().std_errors.clone(),
            rms_mm: other.fit().rms_mm,
            chi2_per_dof: other.statistics().chi2_per_dof,
            converged: other.converged(),
            key,
        }
    }
}

/// The estimator that is not `e`.
pub fn other(e: Estimator) -> Estimator {
    match e {
        Estimator::LeastSquares => Estimator::ErrorsInVariables,
        Estimator::ErrorsInVariables => Estimator::LeastSquares,
    }
}

impl AppState {
    /// Sets the noise model (`None`: the paper's for EIV, none for least
    /// squares) and starts over; an invalid one is shown and changes nothing.
    pub fn set_noise_model(&mut self, noise: Option<NoiseModel>) {
        if noise.as_ref() == self.cal.given_noise_model() {
            return;
        }
        self.running = false;
        let result = self.cal.set_noise_model(noise);
        let _ = self.keep_error(result);
    }

    /// The other estimator's converged fit of this problem (solved on the
    /// first call after the problem, options, poses or noise model change).
    pub fn other_estimator(&self) -> std::cell::Ref<'_, OtherEstimator> {
        let key = OtherEstimator::key_of(&self.cal);
        let stale = self.cache.other_estimator.borrow().as_ref().is_none_or(|o| o.key != key);
        if stale {
            *self.cache.other_estimator.borrow_mut() = Some(OtherEstimator::of(&self.cal));
        }
        std::cell::Ref::map(self.cache.other_estimator.borrow(), |o| o.as_ref().expect("computed just above"))
    }
}
