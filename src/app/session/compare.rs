//! *Compare with…*: a second trial calibrated like the loaded one.

use super::AppState;
use crate::calibration::{compare, Calibration, Comparison};
use crate::samples::SAMPLES;
use crate::trial::Trial;

/// A second trial, calibrated with the first one's model and options (*Compare with…*).
pub struct CompareTrial {
    pub label: String,
    pub cal: Calibration,
    /// Whether the comparison window is open.
    pub open: bool,
}

impl AppState {
    /// Calibrates a second trial with this one's model, identified set,
    /// initial estimate and options, to compare. On error the current
    /// comparison stays and the message is kept.
    pub fn compare_with(&mut self, bytes: &[u8], name: &str, label: &str) -> Result<(), String> {
        let trial = Trial::from_bytes(bytes, name, self.model());
        let trial = self.keep_error(trial)?;
        self.compare_with_trial(trial, label)
    }

    /// Compares with this session's simulation (its settings) at another
    /// seed: a second trial of the same finger (class mode's trial B).
    pub fn compare_with_simulated(&mut self, seed: u64) -> Result<(), String> {
        let settings = crate::app::session::SimulateSettings { seed, ..self.simulate.clone() };
        let (trial, _) = self.simulated_trial(&settings)?;
        self.compare_with_trial(trial, &format!("Simulated: {} poses, seed {seed}", settings.poses))
    }

    /// Calibrates `trial` like the loaded one, to compare.
    pub fn compare_with_trial(&mut self, trial: Trial, label: &str) -> Result<(), String> {
        let result = Ok(trial).and_then(|trial| {
            let mut model = self.model().clone();
            model.set_identified(self.cal.identified());
            let mut cal =
                Calibration::with_initial(model, trial, *self.cal.options(), self.cal.initial_parameters().to_vec())?;
            cal.solve();
            compare(&self.cal, &cal)?;
            Ok(cal)
        });
        let cal = self.keep_error(result)?;
        self.compare = Some(CompareTrial { label: label.to_string(), cal, open: true });
        Ok(())
    }

    pub fn compare_with_sample(&mut self, index: usize) -> Result<(), String> {
        let s = SAMPLES.get(index).ok_or_else(|| format!("there is no sample {index}"))?;
        self.compare_with(s.text.as_bytes(), s.file, s.name)
    }

    /// Keeps the compared trial calibrated like the loaded one: when the
    /// options or the identified set change, it is solved again.
    pub fn refresh_compare(&mut self) {
        let (options, identified, initial) =
            (*self.cal.options(), self.cal.identified().to_vec(), self.cal.initial_parameters().to_vec());
        let Some(c) = self.compare.as_mut() else { return };
        let stale = *c.cal.options() != options || c.cal.identified() != identified.as_slice();
        if stale {
            c.cal.set_options(options);
            if c.cal.set_problem(initial, identified).is_err() {
                self.compare = None;
                return;
            }
            c.cal.solve();
        } else if c.cal.stop_reason().is_none() {
            c.cal.solve();
        }
    }

    /// The comparison of the loaded trial (A, as it stands now) with the compared one (B).
    pub fn comparison(&self) -> Option<Comparison> {
        self.compare.as_ref().and_then(|c| compare(&self.cal, &c.cal).ok())
    }
}
