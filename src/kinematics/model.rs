//! The chain as data (DESIGN §1): links in the DH or Hayati convention whose
//! parameters have a name, a unit, a nominal value and an identify flag.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// One fixed kinematic parameter (a row of the paper's Table 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    pub name: String,
    pub unit: String,
    pub nominal: f64,
    pub identify: bool,
}

/// A measured input of a pose: a glove reading (a column of the trial).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Input {
    pub name: String,
    pub unit: String,
    /// The reachable range, used for random poses (extremal scaling, simulation).
    pub range: [f64; 2],
    /// Value used when a trial lacks the column; `None` makes the column required.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub default: Option<f64>,
}

/// How a link's joint angle theta is obtained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Joint {
    /// No joint: theta is itself a fixed parameter (theta0).
    Fixed { theta: String },
    /// theta is a measured input, used directly (theta2..theta4).
    Measured { input: String },
    /// theta = slope * input + offset (the base sensor: theta1 = m*base + b).
    Linear { input: String, slope: String, offset: String },
    /// theta = gains[0] * inputs[0] + gains[1] * inputs[1] + offset: one
    /// angle read by two sensors (DESIGN §4.12), as an abduction sensor
    /// that also reads flexion, or a thumb's base.
    Coupled { inputs: [String; 2], gains: [String; 2], offset: String },
}

/// One transform of the chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "convention", rename_all = "lowercase", deny_unknown_fields)]
pub enum Link {
    /// Rz(theta) Tz(s) Tx(a) Rx(alpha)
    Dh { joint: Joint, s: String, a: String, alpha: String },
    /// Rz(theta) Tx(d) Rx(alpha) Ry(beta)
    Hayati { joint: Joint, d: String, alpha: String, beta: String },
}

/// The model file (DESIGN §4 "Model JSON").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    pub name: String,
    pub inputs: Vec<Input>,
    pub parameters: Vec<Parameter>,
    pub links: Vec<Link>,
    /// The start set of model reduction (Table 3), by name; absent: every parameter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planar: Option<Vec<String>>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum JointIndex {
    Fixed(usize),
    Measured(usize),
    Linear { input: usize, slope: usize, offset: usize },
    Coupled { inputs: [usize; 2], gains: [usize; 2], offset: usize },
}

impl JointIndex {
    /// The parameter whose column is the joint's screw z_{i-1} x (p - o_{i-1})
    /// (a fixed theta, or a sensor's offset), and the (gain, input) pairs
    /// whose columns are that screw times the input's reading.
    #[inline(always)]
    pub(crate) fn screw_parameters(self) -> (Option<usize>, [Option<(usize, usize)>; 2]) {
        match self {
            JointIndex::Fixed(j) => (Some(j), [None, None]),
            JointIndex::Measured(_) => (None, [None, None]),
            JointIndex::Linear { input, slope, offset } => (Some(offset), [Some((slope, input)), None]),
            JointIndex::Coupled { inputs, gains, offset } => {
                (Some(offset), [Some((gains[0], inputs[0])), Some((gains[1], inputs[1]))])
            }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Convention {
    Dh,
    Hayati,
}

/// A link with names resolved to indices into the parameter and input vectors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LinkIndex {
    pub convention: Convention,
    pub joint: JointIndex,
    /// DH: s, a, alpha. Hayati: d, alpha, beta.
    pub p: [usize; 3],
}

/// A validated chain. Parameters and inputs are addressed by index in their
/// file order (Table 1 order for the index finger).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ModelFile", into = "ModelFile")]
pub struct Model {
    pub file: ModelFile,
    pub(crate) links: Vec<LinkIndex>,
}

impl TryFrom<ModelFile> for Model {
    type Error = String;
    fn try_from(file: ModelFile) -> std::result::Result<Self, String> {
        Model::new(file).map_err(|e| e.message)
    }
}

impl From<Model> for ModelFile {
    fn from(m: Model) -> Self {
        m.file
    }
}

impl Model {
    /// Validates a model file and resolves its links' names to indices.
    pub fn new(file: ModelFile) -> Result<Model> {
        check_sizes(&file)?;
        check_parameters(&file.parameters)?;
        check_inputs(&file.inputs)?;
        check_planar(&file)?;
        let links = resolve_links(&file)?;
        Ok(Model { file, links })
    }

    pub fn from_json(text: &str) -> Result<Model> {
        serde_json::from_str(text).map_err(|e| Error::from_json(&e))
    }

    pub fn load(path: &std::path::Path) -> Result<Model> {
        let bytes = crate::error::read_file(path, crate::limits::MAX_MODEL_BYTES, "MAX_MODEL_BYTES")?;
        let text = std::str::from_utf8(&bytes)
            .map_err(|_| Error::new("model file is not UTF-8 text").in_file(path.display().to_string()))?;
        Model::from_json(text.trim_start_matches('\u{feff}')).map_err(|e| e.in_file(path.display().to_string()))
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.file).unwrap_or_default()
    }

    pub fn name(&self) -> &str {
        &self.file.name
    }
    pub fn parameters(&self) -> &[Parameter] {
        &self.file.parameters
    }
    pub fn inputs(&self) -> &[Input] {
        &self.file.inputs
    }
    pub fn links(&self) -> &[Link] {
        &self.file.links
    }
    pub fn n_parameters(&self) -> usize {
        self.file.parameters.len()
    }
    pub fn n_inputs(&self) -> usize {
        self.file.inputs.len()
    }
    pub fn nominal(&self) -> Vec<f64> {
        self.file.parameters.iter().map(|p| p.nominal).collect()
    }
    pub fn parameter_index(&self, name: &str) -> Option<usize> {
        self.file.parameters.iter().position(|p| p.name == name)
    }
    /// The name of parameter j (Table 1's symbol for the index finger).
    pub fn parameter_name(&self, j: usize) -> &str {
        &self.file.parameters[j].name
    }
    /// The names of the parameters `columns` (indices into the parameter
    /// vector, e.g. the identified set or D's columns), in that order.
    pub fn parameter_names(&self, columns: &[usize]) -> Vec<String> {
        columns.iter().map(|&j| self.parameter_name(j).to_string()).collect()
    }
    /// Every parameter's name, in file (Table 1) order.
    pub fn all_parameter_names(&self) -> Vec<String> {
        self.file.parameters.iter().map(|p| p.name.clone()).collect()
    }
    /// Indices of the parameters flagged for identification, in Table 1 order.
    pub fn identified(&self) -> Vec<usize> {
        (0..self.n_parameters()).filter(|&j| self.file.parameters[j].identify).collect()
    }
    pub fn set_identified(&mut self, identified: &[usize]) {
        for (j, p) in self.file.parameters.iter_mut().enumerate() {
            p.identify = identified.contains(&j);
        }
    }
    /// A copy whose nominal values are `values` (e.g. a calibrated model to save).
    pub fn with_nominal(&self, values: &[f64]) -> Model {
        let mut m = self.clone();
        for (p, &v) in m.file.parameters.iter_mut().zip(values) {
            p.nominal = v;
        }
        m
    }

    /// The built-in index finger of DESIGN §1 (Table 1, Table 4 initial estimates).
    pub fn index_finger() -> Model {
        let p = |name: &str, unit: &str, nominal: f64, identify: bool| Parameter {
            name: name.into(),
            unit: unit.into(),
            nominal,
            identify,
        };
        let parameters = vec![
            p("theta0", "rad", 1.57, true),
            p("alpha0", "rad", 1.57, false),
            p("alpha1", "rad", -1.57, true),
            p("s0", "mm", -2405.0, true),
            p("s1", "mm", -139.0, true),
            p("a0", "mm", 0.0, false),
            p("a1", "mm", 0.0, true),
            p("d2", "mm", 40.0, true),
            p("d3", "mm", 30.0, true),
            p("d4", "mm", 20.0, true),
            p("alpha2", "rad", 0.0, false),
            p("alpha3", "rad", 0.0, false),
            p("alpha4", "rad", 0.0, false),
            p("beta2", "rad", 0.0, false),
            p("beta3", "rad", 0.0, false),
            p("beta4", "rad", 0.0, false),
            p("m", "1", 1.0, false),
            p("b", "rad", 0.08, true),
        ];
        let input = |name: &str, lo: f64, hi: f64, default: Option<f64>| Input {
            name: name.into(),
            unit: "rad".into(),
            range: [lo, hi],
            default,
        };
        let inputs = vec![
            input("base", -0.35, 0.35, Some(0.0)),
            input("theta2", 0.0, 90f64.to_radians(), None),
            input("theta3", 0.0, 100f64.to_radians(), None),
            input("theta4", 0.0, 80f64.to_radians(), None),
        ];
        let s = |x: &str| x.to_string();
        let links = vec![
            Link::Dh { joint: Joint::Fixed { theta: s("theta0") }, s: s("s0"), a: s("a0"), alpha: s("alpha0") },
            Link::Dh {
                joint: Joint::Linear { input: s("base"), slope: s("m"), offset: s("b") },
                s: s("s1"),
                a: s("a1"),
                alpha: s("alpha1"),
            },
            Link::Hayati {
                joint: Joint::Measured { input: s("theta2") },
                d: s("d2"),
                alpha: s("alpha2"),
                beta: s("beta2"),
            },
            Link::Hayati {
                joint: Joint::Measured { input: s("theta3") },
                d: s("d3"),
                alpha: s("alpha3"),
                beta: s("beta3"),
            },
            Link::Hayati {
                joint: Joint::Measured { input: s("theta4") },
                d: s("d4"),
                alpha: s("alpha4"),
                beta: s("beta4"),
            },
        ];
        // Section 3.4: all but the six orientation-only / exoskeleton-fixed Hayati parameters.
        let planar = ["theta0", "alpha0", "alpha1", "s0", "s1", "a0", "a1", "d2", "d3", "d4", "m", "b"];
        let planar = Some(planar.iter().map(|s| s.to_string()).collect());
        let file = ModelFile { name: "index finger (DESIGN §1)".into(), inputs, parameters, links, planar };
        Model::new(file).expect("the built-in model is valid")
    }

    /// The realistic finger used for simulation: Table 4's calibrated values,
    /// the rest nominal.
    pub fn index_finger_truth() -> Vec<f64> {
        let m = Model::index_finger();
        let mut v = m.nominal();
        for (name, value) in crate::paper::TABLE_4 {
            if let Some(j) = m.parameter_index(name) {
                v[j] = value;
            }
        }
        v
    }

    /// The start set of model reduction (Table 3), in parameter order: the
    /// model's `planar` list (the index finger's 12 planar parameters of
    /// section 3.4), or every parameter when the model declares none.
    pub fn planar_parameters(&self) -> Vec<usize> {
        match &self.file.planar {
            Some(names) => {
                (0..self.n_parameters()).filter(|&j| names.contains(&self.file.parameters[j].name)).collect()
            }
            None => (0..self.n_parameters()).collect(),
        }
    }
}

/// A model needs links and inputs, and no more of anything than the limits allow.
fn check_sizes(file: &ModelFile) -> Result<()> {
    if file.links.is_empty() {
        return Err(Error::new("model has no links"));
    }
    if file.inputs.is_empty() {
        return Err(Error::new("model has no inputs: every pose would be the same"));
    }
    use crate::limits::{MAX_LINKS, MAX_PARAMETERS};
    if file.parameters.len() > MAX_PARAMETERS {
        return Err(Error::new(format!(
            "model has {} parameters; the limit is {MAX_PARAMETERS} (MAX_PARAMETERS)",
            file.parameters.len()
        )));
    }
    if file.links.len() > MAX_LINKS {
        return Err(Error::new(format!("model has {} links; the limit is {MAX_LINKS} (MAX_LINKS)", file.links.len())));
    }
    if file.inputs.len() > crate::limits::MAX_COLUMNS {
        return Err(Error::new(format!(
            "model has {} inputs; the limit is {} (MAX_COLUMNS)",
            file.inputs.len(),
            crate::limits::MAX_COLUMNS
        )));
    }
    Ok(())
}

/// Every parameter has a name of its own and a finite nominal value.
fn check_parameters(parameters: &[Parameter]) -> Result<()> {
    let mut seen = std::collections::HashSet::new();
    for p in parameters {
        if p.name.is_empty() {
            return Err(Error::new("a parameter has an empty name"));
        }
        if !seen.insert(p.name.as_str()) {
            return Err(Error::new(format!("parameter `{}` is defined twice", p.name)));
        }
        if !p.nominal.is_finite() {
            return Err(Error::new(format!("parameter `{}` has a non-finite nominal value", p.name)));
        }
    }
    Ok(())
}

/// Every input has a name of its own, not one of the trial's (x, y, z, t),
/// and a finite range.
fn check_inputs(inputs: &[Input]) -> Result<()> {
    let mut seen = std::collections::HashSet::new();
    for i in inputs {
        if !seen.insert(i.name.as_str()) {
            return Err(Error::new(format!("input `{}` is defined twice", i.name)));
        }
        if ["x", "y", "z", "t"].contains(&i.name.as_str()) {
            return Err(Error::new(format!("input name `{}` is reserved for the trial", i.name)));
        }
        if !(i.range[0].is_finite() && i.range[1].is_finite() && i.range[0] <= i.range[1]) {
            return Err(Error::new(format!("input `{}` has an invalid range", i.name)));
        }
    }
    Ok(())
}

/// The `planar` list names parameters of the model.
fn check_planar(file: &ModelFile) -> Result<()> {
    for name in file.planar.iter().flatten() {
        if !file.parameters.iter().any(|p| &p.name == name) {
            return Err(Error::new(format!("`planar` names unknown parameter `{name}`")));
        }
    }
    Ok(())
}

/// Each link with its parameter and input names resolved to indices.
fn resolve_links(file: &ModelFile) -> Result<Vec<LinkIndex>> {
    let param = |name: &str, link: usize| -> Result<usize> {
        file.parameters
            .iter()
            .position(|p| p.name == name)
            .ok_or_else(|| Error::new(format!("link {link} names unknown parameter `{name}`")))
    };
    let input = |name: &str, link: usize| -> Result<usize> {
        file.inputs
            .iter()
            .position(|p| p.name == name)
            .ok_or_else(|| Error::new(format!("link {link} names unknown input `{name}`")))
    };
    let mut links = Vec::with_capacity(file.links.len());
    for (k, link) in file.links.iter().enumerate() {
        let (convention, joint, names) = match link {
            Link::Dh { joint, s, a, alpha } => (Convention::Dh, joint, [s, a, alpha]),
            Link::Hayati { joint, d, alpha, beta } => (Convention::Hayati, joint, [d, alpha, beta]),
        };
        let joint = match joint {
            Joint::Fixed { theta } => JointIndex::Fixed(param(theta, k)?),
            Joint::Measured { input: i } => JointIndex::Measured(input(i, k)?),
            Joint::Linear { input: i, slope, offset } => {
                JointIndex::Linear { input: input(i, k)?, slope: param(slope, k)?, offset: param(offset, k)? }
            }
            Joint::Coupled { inputs, gains, offset } => {
                if inputs[0] == inputs[1] {
                    return Err(Error::new(format!("link {k}'s coupled joint reads `{}` twice", inputs[0])));
                }
                JointIndex::Coupled {
                    inputs: [input(&inputs[0], k)?, input(&inputs[1], k)?],
                    gains: [param(&gains[0], k)?, param(&gains[1], k)?],
                    offset: param(offset, k)?,
                }
            }
        };
        let p = [param(names[0], k)?, param(names[1], k)?, param(names[2], k)?];
        links.push(LinkIndex { convention, joint, p });
    }
    Ok(links)
}
