//! Trial files (DESIGN §4): what a tracker plus glove export looks like.
//!
//! CSV: a header row, then one row a pose; columns in any order; `#` comments;
//! a UTF-8 BOM, CRLF line endings and extra columns are accepted. JSON:
//! `{"name": "...", "poses": [{"theta2": .., "x": .., ...}, ...]}`.

use nalgebra::Vector3;
use serde_json::Value;

use crate::error::{Error, Result};
use crate::kinematics::Model;

/// Largest trial file accepted (a 25 Hz trial of an hour is ~10 MB).
pub const MAX_TRIAL_BYTES: u64 = 256 << 20;

/// Sample rate assumed for the time axis when a trial has no `t` column.
pub const DEFAULT_RATE_HZ: f64 = 25.0;

/// A calibration trial: m poses of glove readings and tracker measurements.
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

    /// Loads a `.csv` or `.json` trial (chosen by content: JSON starts with `{`).
    pub fn load(path: &std::path::Path, model: &Model) -> Result<Trial> {
        let bytes = crate::error::read_file(path, MAX_TRIAL_BYTES)?;
        let name = path.display().to_string();
        Trial::from_bytes(&bytes, &name, model)
    }

    /// Parses trial text handed over without a path (the app, the JS API).
    pub fn from_bytes(bytes: &[u8], name: &str, model: &Model) -> Result<Trial> {
        let text = text_of(bytes).map_err(|e| e.in_file(name))?;
        let result = if text.trim_start().starts_with('{') { from_json(text, model) } else { from_csv(text, model) };
        result
            .map(|mut t| {
                t.name = short_name(name);
                t
            })
            .map_err(|e| e.in_file(name))
    }

    /// Writes the trial as CSV with a `t` column; `comment` lines go first.
    pub fn to_csv(&self, comment: &str) -> String {
        let mut out = String::new();
        for line in comment.lines() {
            out.push_str("# ");
            out.push_str(line);
            out.push('\n');
        }
        out.push('t');
        for n in &self.input_names {
            out.push(',');
            out.push_str(n);
        }
        out.push_str(",x,y,z\n");
        for p in 0..self.len() {
            out.push_str(&format!("{}", self.time[p]));
            for v in self.pose(p) {
                out.push_str(&format!(",{v}"));
            }
            let y = self.measured[p];
            out.push_str(&format!(",{},{},{}\n", y.x, y.y, y.z));
        }
        out
    }
}

fn short_name(name: &str) -> String {
    std::path::Path::new(name).file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| name.to_string())
}

/// Checks that the bytes are text: no NUL bytes, valid UTF-8; strips a BOM.
fn text_of(bytes: &[u8]) -> Result<&str> {
    if bytes.is_empty() {
        return Err(Error::new("empty file: expected a header row"));
    }
    if let Some(i) = bytes.iter().take(1 << 16).position(|&b| b == 0) {
        let (line, col) = line_col(bytes, i);
        return Err(Error::new("binary data (a NUL byte); expected CSV or JSON text").at(line, Some(col)));
    }
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let (line, col) = line_col(bytes, e.valid_up_to());
        Error::new("not UTF-8 text; expected CSV or JSON").at(line, Some(col))
    })?;
    Ok(text.strip_prefix('\u{feff}').unwrap_or(text))
}

fn line_col(bytes: &[u8], offset: usize) -> (usize, usize) {
    let before = &bytes[..offset.min(bytes.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let start = before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    (line, offset - start + 1)
}

/// Character column (1-based) where field `field` starts in a raw CSV line.
fn field_column(raw_line: &str, field: usize) -> usize {
    let mut col = 1;
    let mut seen = 0;
    let mut quoted = false;
    for ch in raw_line.chars() {
        if seen == field {
            break;
        }
        if ch == '"' {
            quoted = !quoted;
        } else if ch == ',' && !quoted {
            seen += 1;
        }
        col += 1;
    }
    col
}

fn parse_number(s: &str) -> std::result::Result<f64, String> {
    let s = s.trim();
    if s.is_empty() {
        return Err("empty value; expected a number".into());
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("`{s}` is not a finite number")),
        Err(_) => Err(format!("`{}` is not a number", truncate(s, 40))),
    }
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(n).collect::<String>())
    }
}

/// Which trial column feeds each model input, or the default when absent.
enum Source {
    Column(usize),
    Default(f64),
}

fn from_csv(text: &str, model: &Model) -> Result<Trial> {
    let raw_lines: Vec<&str> = text.split('\n').collect();
    let raw = |line: u64| raw_lines.get(line as usize - 1).copied().unwrap_or("").trim_end_matches('\r');
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut records = reader.records();
    let header = loop {
        match records.next() {
            None => return Err(Error::new("empty file: expected a header row such as `t,theta2,theta3,theta4,x,y,z`")),
            Some(Err(e)) => return Err(csv_error(&e)),
            Some(Ok(r)) if r.iter().all(|f| f.is_empty()) => continue,
            Some(Ok(r)) => break r,
        }
    };
    let header_line = header.position().map_or(1, |p| p.line());
    let names: Vec<String> = header.iter().map(|s| s.to_ascii_lowercase()).collect();
    for (i, n) in names.iter().enumerate() {
        if let Some(first) = names[..i].iter().position(|m| m == n) {
            return Err(Error::new(format!("duplicate column `{n}` (columns {} and {})", first + 1, i + 1))
                .at(header_line as usize, Some(field_column(raw(header_line), i))));
        }
    }
    let find = |n: &str| names.iter().position(|m| m == n);
    let mut sources = Vec::with_capacity(model.n_inputs());
    let mut missing = Vec::new();
    for input in model.inputs() {
        match (find(&input.name.to_ascii_lowercase()), input.default) {
            (Some(c), _) => sources.push(Source::Column(c)),
            (None, Some(d)) => sources.push(Source::Default(d)),
            (None, None) => missing.push(input.name.clone()),
        }
    }
    let xyz: Vec<Option<usize>> = ["x", "y", "z"].iter().map(|n| find(n)).collect();
    for (n, c) in ["x", "y", "z"].iter().zip(&xyz) {
        if c.is_none() {
            missing.push(n.to_string());
        }
    }
    if !missing.is_empty() {
        return Err(Error::new(format!(
            "missing required column{} `{}` (found: {})",
            if missing.len() > 1 { "s" } else { "" },
            missing.join("`, `"),
            names.join(", ")
        ))
        .at(header_line as usize, None));
    }
    let xyz: Vec<usize> = xyz.into_iter().flatten().collect();
    let t_col = find("t");

    let mut inputs = Vec::new();
    let mut measured = Vec::new();
    let mut time = Vec::new();
    for rec in records {
        let rec = rec.map_err(|e| csv_error(&e))?;
        let line = rec.position().map_or(0, |p| p.line());
        if rec.iter().all(|f| f.is_empty()) {
            continue; // blank line
        }
        if rec.len() != names.len() {
            return Err(Error::new(format!(
                "row has {} field{}, the header has {}",
                rec.len(),
                if rec.len() == 1 { "" } else { "s" },
                names.len()
            ))
            .at(line as usize, Some(field_column(raw(line), rec.len().min(names.len())))));
        }
        let get = |c: usize| -> Result<f64> {
            parse_number(&rec[c]).map_err(|msg| {
                Error::new(format!("column `{}`: {msg}", names[c])).at(line as usize, Some(field_column(raw(line), c)))
            })
        };
        for s in &sources {
            inputs.push(match *s {
                Source::Column(c) => get(c)?,
                Source::Default(d) => d,
            });
        }
        measured.push(Vector3::new(get(xyz[0])?, get(xyz[1])?, get(xyz[2])?));
        time.push(match t_col {
            Some(c) => get(c)?,
            None => measured.len().saturating_sub(1) as f64 / DEFAULT_RATE_HZ,
        });
    }
    if measured.is_empty() {
        return Err(Error::new("header only: the file has no data rows").at(header_line as usize, None));
    }
    Ok(Trial {
        name: String::new(),
        input_names: model.inputs().iter().map(|i| i.name.clone()).collect(),
        inputs,
        measured,
        time,
    })
}

fn csv_error(e: &csv::Error) -> Error {
    let line = e.position().map(|p| p.line() as usize);
    let msg = match e.kind() {
        csv::ErrorKind::Utf8 { .. } => "not UTF-8 text".to_string(),
        _ => e.to_string(),
    };
    let err = Error::new(msg);
    match line {
        Some(l) => err.at(l, None),
        None => err,
    }
}

fn from_json(text: &str, model: &Model) -> Result<Trial> {
    let value: Value = serde_json::from_str(text).map_err(|e| Error::from_json(&e))?;
    let poses = value
        .get("poses")
        .and_then(Value::as_array)
        .ok_or_else(|| Error::new("a JSON trial needs a `poses` array of objects"))?;
    if poses.is_empty() {
        return Err(Error::new("`poses` is empty: the trial has no poses"));
    }
    let mut inputs = Vec::with_capacity(poses.len() * model.n_inputs());
    let mut measured = Vec::with_capacity(poses.len());
    let mut time = Vec::with_capacity(poses.len());
    for (p, pose) in poses.iter().enumerate() {
        let obj = pose.as_object().ok_or_else(|| Error::new(format!("pose {} is not an object", p + 1)))?;
        let get = |key: &str, default: Option<f64>| -> Result<f64> {
            match obj.get(key) {
                Some(v) => v
                    .as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| Error::new(format!("pose {}: `{key}` is not a finite number", p + 1))),
                None => default.ok_or_else(|| Error::new(format!("pose {}: missing `{key}`", p + 1))),
            }
        };
        for input in model.inputs() {
            inputs.push(get(&input.name, input.default)?);
        }
        measured.push(Vector3::new(get("x", None)?, get("y", None)?, get("z", None)?));
        time.push(get("t", Some(p as f64 / DEFAULT_RATE_HZ))?);
    }
    Ok(Trial {
        name: String::new(),
        input_names: model.inputs().iter().map(|i| i.name.clone()).collect(),
        inputs,
        measured,
        time,
    })
}
