//! Raw glove sensors (DESIGN §4.12): a glove gives counts or a normalised
//! 0–1 per sensor, and a lab calibrates each sensor's gain and offset, θ =
//! gain · r + offset. This is the paper's m and b (θ1 = m · base + b)
//! for every measured input: `gain_theta2`, `offset_theta2`, … The
//! built-in model has none, so the paper's setup is unchanged; a fit asks
//! for them (`--identify-sensors`, `--sensor-init`).

use super::model::{Joint, Link, Model, Parameter};
use crate::error::{Error, Result};

/// The gain parameter's name of an input.
pub fn gain_name(input: &str) -> String {
    format!("gain_{input}")
}

/// The offset parameter's name of an input.
pub fn offset_name(input: &str) -> String {
    format!("offset_{input}")
}

/// One input's sensor parameters: their indexes in the parameter vector.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SensorParameters {
    pub input: String,
    pub gain: usize,
    pub offset: usize,
    /// A coupled joint's second sensor: its input and its gain's index.
    pub cross: Option<(String, usize)>,
}

impl SensorParameters {
    /// Every parameter index of this sensor: gain, offset, and a cross gain.
    pub fn indexes(&self) -> Vec<usize> {
        let mut out = vec![self.gain, self.offset];
        out.extend(self.cross.as_ref().map(|c| c.1));
        out
    }
}

impl Model {
    /// The model with θ = gain · r + offset on every input read directly
    /// (`Joint::Measured`), the new parameters after the others at gain 1,
    /// offset 0, identified when `identify` (and, if the model already has
    /// them, only that flag changes). An input already read through a line
    /// (the base's m and b) keeps its own.
    pub fn with_sensor_parameters(&self, identify: bool) -> Result<Model> {
        let mut file = self.file.clone();
        for link in &mut file.links {
            let joint = match link {
                Link::Dh { joint, .. } | Link::Hayati { joint, .. } => joint,
            };
            if let Joint::Measured { input } = joint {
                let input = input.clone();
                let unit = file.inputs.iter().find(|i| i.name == input).map_or("rad".to_string(), |i| i.unit.clone());
                file.parameters.push(Parameter {
                    name: gain_name(&input),
                    unit: format!("{unit}/reading"),
                    nominal: 1.0,
                    identify,
                });
                file.parameters.push(Parameter { name: offset_name(&input), unit, nominal: 0.0, identify });
                // The rank analysis and the reduction start with them too.
                if let Some(planar) = file.planar.as_mut() {
                    planar.extend([gain_name(&input), offset_name(&input)]);
                }
                *joint = Joint::Linear { slope: gain_name(&input), offset: offset_name(&input), input };
            }
        }
        let existing: Vec<usize> = self.sensor_parameters().iter().flat_map(SensorParameters::indexes).collect();
        for j in existing {
            file.parameters[j].identify = identify;
        }
        Model::new(file)
    }

    /// The inputs read through a gain and an offset named `gain_INPUT` and
    /// `offset_INPUT` (not the base's m and b), and every coupled joint
    /// (named by its first input), in link order.
    pub fn sensor_parameters(&self) -> Vec<SensorParameters> {
        self.links()
            .iter()
            .filter_map(|link| match link {
                Link::Dh { joint, .. } | Link::Hayati { joint, .. } => match joint {
                    Joint::Linear { input, slope, offset }
                        if *slope == gain_name(input) && *offset == offset_name(input) =>
                    {
                        Some(SensorParameters {
                            input: input.clone(),
                            gain: self.parameter_index(slope)?,
                            offset: self.parameter_index(offset)?,
                            cross: None,
                        })
                    }
                    Joint::Coupled { inputs, gains, offset } => Some(SensorParameters {
                        input: inputs[0].clone(),
                        gain: self.parameter_index(&gains[0])?,
                        offset: self.parameter_index(offset)?,
                        cross: Some((inputs[1].clone(), self.parameter_index(&gains[1])?)),
                    }),
                    _ => None,
                },
            })
            .collect()
    }

    /// Sets sensors' initial (nominal) gain and offset: `theta2=G:O,...`;
    /// a coupled joint's cross gain as a third value, `base=G:O:C`.
    pub fn with_sensor_init(&self, spec: &str) -> Result<Model> {
        let mut nominal = self.nominal();
        let sensors = self.sensor_parameters();
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let bad = || {
                Error::new(format!(
                    "--sensor-init: `{item}` is not INPUT=GAIN:OFFSET (theta2=1.2:-0.1), or INPUT=GAIN:OFFSET:CROSS \
                     for a coupled joint"
                ))
            };
            let (input, values) = item.split_once('=').ok_or_else(bad)?;
            let values: Vec<f64> = values
                .split(':')
                .map(|v| v.trim().parse())
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| bad())?;
            let s = sensors.iter().find(|s| s.input.eq_ignore_ascii_case(input.trim())).ok_or_else(|| {
                let names: Vec<&str> = sensors.iter().map(|s| s.input.as_str()).collect();
                Error::new(format!("--sensor-init: no sensor `{}`; the sensors are {}", input.trim(), names.join(", ")))
            })?;
            let (g, o) = match (values.as_slice(), &s.cross) {
                ([g, o], _) => (*g, *o),
                ([g, o, c], Some((second, j))) => {
                    if !c.is_finite() {
                        return Err(Error::new(format!(
                            "--sensor-init: the cross gain of `{}` (from `{second}`) is {c}",
                            s.input
                        )));
                    }
                    nominal[*j] = *c;
                    (*g, *o)
                }
                ([_, _, _], None) => {
                    return Err(Error::new(format!(
                        "--sensor-init: `{item}` gives a cross gain, but `{}` is read by one sensor",
                        s.input
                    )))
                }
                _ => return Err(bad()),
            };
            check_gain(g, o, &s.input)?;
            nominal[s.gain] = g;
            nominal[s.offset] = o;
        }
        let mut model = self.with_nominal(&nominal);
        // The input's range (what extremal scaling and the simulations
        // span) in readings: r = (θ − offset) / gain over the angle's range.
        for s in &sensors {
            let (g, o) = (nominal[s.gain], nominal[s.offset]);
            if let Some(input) = model.file.inputs.iter_mut().find(|i| i.name == s.input) {
                let [lo, hi] = self.inputs().iter().find(|i| i.name == s.input).map_or(input.range, |i| i.range);
                let (a, b) = ((lo - o) / g, (hi - o) / g);
                input.range = [a.min(b), a.max(b)];
                input.unit = "reading".into();
            }
        }
        Model::new(model.file)
    }
}

impl Model {
    /// The model with `inputs` read as angles: a glove calibration file has
    /// made their readings angles, so each sensor joint of theirs (a gain
    /// and offset, or a coupled joint named by its first input) becomes a
    /// measured joint, and the parameters no link reads any more leave the
    /// model.
    pub fn reading_angles(&self, inputs: &[&str]) -> Result<Model> {
        let mut file = self.file.clone();
        let sensors: Vec<String> = self.sensor_parameters().into_iter().map(|s| s.input).collect();
        for link in &mut file.links {
            let (Link::Dh { joint, .. } | Link::Hayati { joint, .. }) = link;
            let input = match joint {
                Joint::Linear { input, .. } => input.clone(),
                Joint::Coupled { inputs, .. } => inputs[0].clone(),
                _ => continue,
            };
            if inputs.contains(&input.as_str()) && sensors.contains(&input) {
                *joint = Joint::Measured { input };
            }
        }
        let read: Vec<String> = file.links.iter().flat_map(link_parameters).collect();
        file.parameters.retain(|p| read.contains(&p.name));
        if let Some(planar) = file.planar.as_mut() {
            planar.retain(|p| read.contains(p));
        }
        Model::new(file)
    }
}

/// Every parameter name a link reads.
fn link_parameters(link: &Link) -> Vec<String> {
    let (joint, mut out) = match link {
        Link::Dh { joint, s, a, alpha } => (joint, vec![s.clone(), a.clone(), alpha.clone()]),
        Link::Hayati { joint, d, alpha, beta } => (joint, vec![d.clone(), alpha.clone(), beta.clone()]),
    };
    match joint {
        Joint::Fixed { theta } => out.push(theta.clone()),
        Joint::Measured { .. } => {}
        Joint::Linear { slope, offset, .. } => out.extend([slope.clone(), offset.clone()]),
        Joint::Coupled { gains, offset, .. } => out.extend([gains[0].clone(), gains[1].clone(), offset.clone()]),
    }
    out
}

/// A gain must be a finite number other than 0, an offset finite.
pub fn check_gain(gain: f64, offset: f64, input: &str) -> Result<()> {
    if !gain.is_finite() || gain == 0.0 {
        return Err(Error::new(format!(
            "the gain of `{input}` is {gain}: a sensor's gain must be a finite number, not 0"
        )));
    }
    if !offset.is_finite() {
        return Err(Error::new(format!("the offset of `{input}` is {offset}: it must be a finite number")));
    }
    Ok(())
}
