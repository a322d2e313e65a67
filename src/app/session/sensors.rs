//! *Glove sensors as parameters* (DESIGN §4.12): the model's glove inputs
//! read as raw sensors, θ = gain · r + offset, identified, or as angles
//! again. The trial stays; the truth of a simulated one gains each sensor's
//! true gain 1 and offset 0, since its readings are angles.

use super::AppState;
use crate::calibration::Calibration;
use crate::kinematics::Model;

impl AppState {
    /// Whether the model reads its glove inputs through gains and offsets
    /// of their own (not the base's m and b, nor a coupled joint the model
    /// file declares).
    pub fn sensor_parameters_on(&self) -> bool {
        self.model().sensor_parameters().iter().any(|s| s.cross.is_none())
    }

    /// Turns the sensor parameters on (identified) or off. On error nothing changes.
    pub fn set_sensor_parameters(&mut self, on: bool) -> Result<(), String> {
        if on == self.sensor_parameters_on() {
            return Ok(());
        }
        let old = self.model().clone();
        let result = if on {
            old.with_sensor_parameters(true)
        } else {
            let inputs: Vec<String> =
                old.sensor_parameters().into_iter().filter(|s| s.cross.is_none()).map(|s| s.input).collect();
            old.reading_angles(&inputs.iter().map(String::as_str).collect::<Vec<_>>())
        }
        .and_then(|model| Calibration::new(model, self.trial().clone(), *self.cal.options()));
        let cal = self.keep_error(result)?;
        let by_name = |values: &[f64], new: &Model| -> Vec<f64> {
            let nominal = new.nominal();
            (0..new.n_parameters())
                .map(|j| old.parameter_index(new.parameter_name(j)).map_or(nominal[j], |i| values[i]))
                .collect()
        };
        let truth = self.truth().map(|t| by_name(t, cal.model()));
        let simulate_truth =
            (self.simulate.truth.len() == old.n_parameters()).then(|| by_name(&self.simulate.truth, cal.model()));
        let label = self.loaded.label.clone();
        self.install_model(cal, label, truth);
        if let Some(t) = simulate_truth {
            self.simulate.truth = t;
        }
        Ok(())
    }
}
