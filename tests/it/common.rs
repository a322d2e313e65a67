//! Shared helpers for the integration tests.

use fingercal::kinematics::Model;
use fingercal::sim::{simulate, CurlOptions, Noise};
use fingercal::Trial;

/// A simulated 500-pose curl trial of the Table 4 finger.
pub fn curl_trial(noise: Noise, seed: u64) -> Trial {
    let model = Model::index_finger();
    let inputs = fingercal::sim::curl_inputs(&model, &CurlOptions::default());
    simulate(&model, &Model::index_finger_truth(), &inputs, 25.0, noise, seed)
}

pub fn names(model: &Model, idx: &[usize]) -> Vec<String> {
    model.parameter_names(idx)
}
