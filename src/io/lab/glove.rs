//! Glove logs (DESIGN §4.11): a CSV (or TSV) with a time column in seconds
//! and one column per model input, at the glove's own rate and clock.

use super::text::{cells, column_of, is_time_column, lines_of, number_or_gap, rate_of, text_of};
use crate::error::{Error, Result};
use crate::kinematics::Model;
use crate::limits::MAX_FRAMES;

/// A glove log, its angles in rad and in the model's input order.
#[derive(Debug, Clone, PartialEq)]
pub struct GloveLog {
    pub rate_hz: f64,
    /// On the glove's clock, s, increasing.
    pub times: Vec<f64>,
    /// Row-major, one row a sample, k = the model's inputs.
    pub values: Vec<f64>,
    /// Whether the file's angles were degrees (converted).
    pub degrees: bool,
}

impl GloveLog {
    pub fn len(&self) -> usize {
        self.times.len()
    }
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
}

/// How to read a log: columns for inputs (`theta2=MCP`) and degrees or not.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GloveOptions {
    /// (model input, the log's column) pairs; other inputs go by their own name.
    pub map: Vec<(String, String)>,
    /// The angles are degrees (also when the header says `deg`).
    pub degrees: bool,
}

/// `theta2=MCP,theta3=PIP` as (input, column) pairs.
pub fn parse_map(spec: &str) -> Result<Vec<(String, String)>> {
    spec.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|item| match item.split_once('=') {
            Some((a, b)) if !a.trim().is_empty() && !b.trim().is_empty() => Ok((a.trim().into(), b.trim().into())),
            _ => Err(Error::new(format!("--map: `{item}` is not INPUT=COLUMN (e.g. theta2=MCP)"))),
        })
        .collect()
}

/// Whether a column name or comment says degrees: `MCP (deg)`, `mcp_deg`, `# units: deg`.
fn says_degrees(s: &str) -> bool {
    let s = s.to_ascii_lowercase();
    s.ends_with("(deg)") || s.ends_with("[deg]") || s.ends_with("_deg") || s.contains("degrees")
}

/// Reads a glove log for `model`; errors name the file, line and column.
pub fn read_glove(bytes: &[u8], name: &str, model: &Model, opts: &GloveOptions) -> Result<GloveLog> {
    read(bytes, model, opts).map_err(|e| e.in_file(name))
}

fn read(bytes: &[u8], model: &Model, opts: &GloveOptions) -> Result<GloveLog> {
    let text = text_of(bytes)?;
    let lines = lines_of(text);
    let (hline, header) =
        *lines.first().ok_or_else(|| Error::new("empty file: expected a header row").at(1, Some(1)))?;
    let delimiter = if header.contains('\t') { '\t' } else { ',' };
    let names = cells(header, delimiter);
    let lower: Vec<String> = names.iter().map(|n| strip_unit(n).to_ascii_lowercase()).collect();
    let time = lower.iter().position(|n| is_time_column(n)).ok_or_else(|| {
        Error::new(format!("no time column (t, time or timestamp, in seconds); found: {}", names.join(", ")))
            .at(hline, Some(1))
    })?;
    let sources = input_columns(model, &lower, &names, opts).map_err(|e| e.at(hline, Some(1)))?;
    let comment_deg = text.lines().take_while(|l| l.starts_with('#')).any(says_degrees);
    let degrees = opts.degrees || comment_deg || sources.iter().flatten().any(|&c| says_degrees(names[c]));
    let factor = if degrees { std::f64::consts::PI / 180.0 } else { 1.0 };
    let mut times: Vec<f64> = Vec::new();
    let mut values = Vec::new();
    for &(line, raw) in &lines[1..] {
        if times.len() == MAX_FRAMES {
            return Err(Error::new(format!("more than {MAX_FRAMES} rows (MAX_FRAMES)")).at(line, Some(1)));
        }
        let c = cells(raw, delimiter);
        let value =
            |k: usize| -> Result<f64> {
                let at = || column_of(raw, delimiter, k);
                match number_or_gap(c.get(k).copied().unwrap_or("")) {
                    Ok(Some(v)) => Ok(v),
                    Ok(None) => Err(Error::new(format!("column `{}`: empty value; expected a number", names[k]))
                        .at(line, Some(at()))),
                    Err(m) => Err(Error::new(format!("column `{}`: {m}", names[k])).at(line, Some(at()))),
                }
            };
        let t = value(time)?;
        if let Some(&last) = times.last() {
            if t <= last {
                let msg = format!("time runs backwards or stands still: {t} s after {last} s");
                return Err(Error::new(msg).at(line, Some(column_of(raw, delimiter, time))));
            }
        }
        times.push(t);
        for (s, input) in sources.iter().zip(model.inputs()) {
            values.push(match s {
                Some(k) => value(*k)? * factor,
                None => input.default.unwrap_or(0.0),
            });
        }
    }
    let rate_hz = rate_of(&times).ok_or_else(|| Error::new("fewer than two samples").at(hline, Some(1)))?;
    Ok(GloveLog { rate_hz, times, values, degrees })
}

/// `MCP (deg)` -> `MCP`.
fn strip_unit(name: &str) -> &str {
    let n = name.trim();
    for unit in ["(deg)", "[deg]", "(rad)", "[rad]", "(s)", "[s]"] {
        if let Some(s) = n.strip_suffix(unit) {
            return s.trim();
        }
    }
    n
}

/// For each model input, its column (`None`: its default); an error lists
/// what is missing and what the header has.
fn input_columns(model: &Model, lower: &[String], names: &[&str], opts: &GloveOptions) -> Result<Vec<Option<usize>>> {
    for (input, _) in &opts.map {
        if !model.inputs().iter().any(|i| i.name.eq_ignore_ascii_case(input)) {
            let inputs: Vec<&str> = model.inputs().iter().map(|i| i.name.as_str()).collect();
            return Err(Error::new(format!("--map: `{input}` is not an input of the model ({})", inputs.join(", "))));
        }
    }
    let mut out = Vec::new();
    let mut missing = Vec::new();
    for input in model.inputs() {
        let mapped = opts.map.iter().find(|(i, _)| i.eq_ignore_ascii_case(&input.name)).map(|(_, c)| c.as_str());
        let want = strip_unit(mapped.unwrap_or(&input.name)).to_ascii_lowercase();
        match (lower.iter().position(|n| *n == want), input.default) {
            (Some(k), _) => out.push(Some(k)),
            (None, Some(_)) if mapped.is_none() => out.push(None),
            (None, _) => {
                missing.push(mapped.map_or(input.name.clone(), |c| format!("{c} (for {})", input.name)));
                out.push(None);
            }
        }
    }
    if missing.is_empty() {
        return Ok(out);
    }
    Err(Error::new(format!(
        "missing glove column{} `{}` (found: {}); name them as the model's inputs or map them with --map theta2=COLUMN,...",
        if missing.len() > 1 { "s" } else { "" },
        missing.join("`, `"),
        names.join(", ")
    )))
}
