//! A calibration trial: m poses of glove readings and tracker measurements.
//! The data type of the engine; reading and writing files is `io`'s job.

use nalgebra::Vector3;

/// Sample rate assumed for the time axis when a trial has no `t` column.
pub const DEFAULT_RATE_HZ: f64 = 25.0;

#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    pub name: String,
    /// Input names, in the model's input order.
    pub input_names: Vec<String>,
    /// Row-major m x k glove readings, in the model's input order.
    pub inputs: Vec<f64>,
    /// Measured endpoint (tracker, frame -1), mm.
    pub measured: Vec<Vector3<f64>>,
    /// Time of each pose, s.
    pub time: Vec<f64>,
}

impl Trial {
    pub fn len(&self) -> usize {
        self.measured.len()
    }
    pub fn is_empty(&self) -> bool {
        self.measured.is_empty()
    }
    pub fn n_inputs(&self) -> usize {
        self.input_names.len()
    }
    /// Glove readings of pose p.
    pub fn pose(&self, p: usize) -> &[f64] {
        let k = self.n_inputs();
        &self.inputs[p * k..(p + 1) * k]
    }
    /// The poses at the given indices (e.g. an even sub-sample).
    pub fn subset(&self, indices: &[usize]) -> Trial {
        let mut inputs = Vec::with_capacity(indices.len() * self.n_inputs());
        for &p in indices {
            inputs.extend_from_slice(self.pose(p));
        }
        Trial {
            name: self.name.clone(),
            input_names: self.input_names.clone(),
            inputs,
            measured: indices.iter().map(|&p| self.measured[p]).collect(),
            time: indices.iter().map(|&p| self.time[p]).collect(),
        }
    }
}
