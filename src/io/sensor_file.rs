//! A glove's sensor calibration (DESIGN §4.12): each sensor's gain and
//! offset with their standard errors and the trial they came from, as
//! `calibrate --write-sensors` writes it and `import --sensors` applies it
//! to a later recording, as a lab's glove calibration file is used.
//!
//! ```json
//! {"trial": "session1.tsv", "model": "index finger",
//!  "sensors": {"theta2": {"gain": 0.0012, "offset": -0.30, "gain_se": 2e-6, "offset_se": 0.001},
//!              "base": {"gain": 1.0, "offset": 0.0,
//!                       "cross": {"input": "theta2", "gain": 0.08, "gain_se": 0.001}}}}
//! ```
//!
//! A coupled joint (θ = g₁ r₁ + g₂ r₂ + o) is keyed by its first input, and
//! `cross` gives the second sensor's gain.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::calibration::Calibration;
use crate::error::{Error, Result};
use crate::kinematics::{check_gain, Model};

/// One sensor: θ = gain · reading + offset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensor {
    pub gain: f64,
    pub offset: f64,
    #[serde(default)]
    pub gain_se: Option<f64>,
    #[serde(default)]
    pub offset_se: Option<f64>,
    /// A coupled joint's second sensor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cross: Option<Cross>,
}

/// The second sensor of a coupled joint: θ = gain · r + cross.gain · r₂ + offset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cross {
    pub input: String,
    pub gain: f64,
    #[serde(default)]
    pub gain_se: Option<f64>,
}

/// A glove's calibration, by model input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorFile {
    #[serde(default)]
    pub trial: String,
    #[serde(default)]
    pub model: String,
    pub sensors: BTreeMap<String, Sensor>,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl SensorFile {
    /// The sensors of a calibrated model (gain and offset parameters).
    pub fn of(cal: &Calibration) -> Result<SensorFile> {
        let sensors = cal.model().sensor_parameters();
        if sensors.is_empty() {
            return Err(Error::new(
                "--write-sensors: the model has no sensor gains or offsets; give --identify-sensors or --sensor-init",
            ));
        }
        let se = &cal.statistics().std_errors;
        let p = cal.parameters();
        let sensors = sensors
            .iter()
            .map(|s| {
                let sensor = Sensor {
                    gain: p[s.gain],
                    offset: p[s.offset],
                    gain_se: se[s.gain].and_then(finite),
                    offset_se: se[s.offset].and_then(finite),
                    cross: s.cross.as_ref().map(|(input, j)| Cross {
                        input: input.clone(),
                        gain: p[*j],
                        gain_se: se[*j].and_then(finite),
                    }),
                };
                (s.input.clone(), sensor)
            })
            .collect();
        Ok(SensorFile { trial: cal.trial().name.clone(), model: cal.model().name().to_string(), sensors })
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parses and checks a sensor file against `model`: every sensor is a
    /// model input, every gain finite and not 0; errors name the file.
    pub fn parse(text: &str, name: &str, model: &Model) -> Result<SensorFile> {
        let file: SensorFile = serde_json::from_str(text).map_err(|e| Error::from_json(&e).in_file(name))?;
        if file.sensors.is_empty() {
            return Err(Error::new("the sensor file has no sensors").in_file(name));
        }
        for (input, s) in &file.sensors {
            if !model.inputs().iter().any(|i| i.name == *input) {
                let names: Vec<&str> = model.inputs().iter().map(|i| i.name.as_str()).collect();
                return Err(Error::new(format!(
                    "the sensor file is for input `{input}`, which the model `{}` does not have (its inputs: {})",
                    model.name(),
                    names.join(", ")
                ))
                .in_file(name));
            }
            check_gain(s.gain, s.offset, input).map_err(|e| e.in_file(name))?;
            if let Some(c) = &s.cross {
                let known = model.inputs().iter().any(|i| i.name == c.input);
                let msg = if c.input == *input {
                    format!("the sensor `{input}` is coupled to itself")
                } else if !known {
                    format!("the sensor `{input}` is coupled to `{}`, which the model does not have", c.input)
                } else if !c.gain.is_finite() {
                    format!("the cross gain of `{input}` (from `{}`) is {}", c.input, c.gain)
                } else {
                    continue;
                };
                return Err(Error::new(msg).in_file(name));
            }
        }
        Ok(file)
    }

    pub fn load(path: &std::path::Path, model: &Model) -> Result<SensorFile> {
        let bytes = crate::error::read_file(path, crate::limits::MAX_MODEL_BYTES, "MAX_MODEL_BYTES")?;
        let name = path.display().to_string();
        let text = std::str::from_utf8(&bytes).map_err(|_| Error::new("not UTF-8 text").in_file(&name))?;
        SensorFile::parse(text.trim_start_matches('\u{feff}'), &name, model)
    }

    /// Readings made angles, θ = gain · r + offset (+ a cross gain times
    /// the second reading), in place: `values` is row-major with the
    /// model's inputs as columns. Every angle comes from the row's readings.
    pub fn apply(&self, model: &Model, values: &mut [f64]) {
        let k = model.n_inputs().max(1);
        let column = |name: &str| model.inputs().iter().position(|i| i.name == name);
        let plan: Vec<(usize, &Sensor, Option<usize>)> = self
            .sensors
            .iter()
            .filter_map(|(input, s)| Some((column(input)?, s, s.cross.as_ref().and_then(|c| column(&c.input)))))
            .collect();
        let mut readings = vec![0.0; k];
        for row in values.chunks_exact_mut(k) {
            readings.copy_from_slice(row);
            for &(c, s, second) in &plan {
                let cross = match (second, &s.cross) {
                    (Some(j), Some(x)) => x.gain * readings[j],
                    _ => 0.0,
                };
                row[c] = s.gain * readings[c] + cross + s.offset;
            }
        }
    }

    /// The model that reads this file's inputs as angles (`Model::reading_angles`).
    pub fn model_for(&self, model: &Model) -> Result<Model> {
        let inputs: Vec<&str> = self.sensors.keys().map(String::as_str).collect();
        model.reading_angles(&inputs)
    }
}
