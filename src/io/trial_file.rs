//! Trial files (DESIGN §4): what a tracker plus glove export looks like.
//!
//! CSV: a header row, then one row a pose; columns in any order; `#` comments;
//! a UTF-8 BOM, CRLF line endings and extra columns are accepted. JSON:
//! `{"name": "...", "poses": [{"theta2": .., "x": .., ...}, ...]}`.

use nalgebra::Vector3;
use serde_json::Value;

use crate::error::{Error, Result};
use crate::kinematics::Model;
use crate::limits::{MAX_COLUMNS, MAX_POSES, MAX_TRIAL_BYTES};
use crate::trial::{Trial, DEFAULT_RATE_HZ};

impl Trial {
    /// Loads a `.csv` or `.json` trial (chosen by content: JSON starts with `{`).
    pub fn load(path: &std::path::Path, model: &Model) -> Result<Trial> {
        let bytes = crate::error::read_file(path, MAX_TRIAL_BYTES, "MAX_TRIAL_BYTES")?;
        let name = path.display().to_string();
        Trial::from_bytes(&bytes, &name, model)
    }

    /// Parses trial text handed over without a path (the app, the JS API).
    pub fn from_bytes(bytes: &[u8], name: &str, model: &Model) -> Result<Trial> {
        crate::error::check_size(bytes, MAX_TRIAL_BYTES, "MAX_TRIAL_BYTES", name)?;
        let text = text_of(bytes).map_err(|e| e.in_file(name))?;
        let result = if text.trim_start().starts_with('{') { from_json(text, model) } else { from_csv(text, model) };
        result
            .map(|mut t| {
                t.name = short_name(name);
                t
            })
            .map_err(|e| e.in_file(name))
    }

    /// The noise a trial's `# noise: glove 0.035 rad, tracker 0.5 mm`
    /// comment declares (`fingercal simulate` writes it; a lab can too).
    pub fn declared_noise(text: &str) -> Option<crate::calibration::Noise> {
        let line = text.lines().take_while(|l| l.trim_start().starts_with('#')).find_map(|l| {
            l.trim_start().trim_start_matches('#').trim_start().strip_prefix("noise:").map(str::to_string)
        })?;
        let number_after = |key: &str| -> Option<f64> {
            let rest = &line[line.find(key)? + key.len()..];
            let v: f64 = rest.split_whitespace().next()?.trim_end_matches(',').parse().ok()?;
            (v.is_finite() && v >= 0.0).then_some(v)
        };
        let angle_rad = number_after("glove")?;
        let position_mm = number_after("tracker").filter(|&v| v > 0.0)?;
        Some(crate::calibration::Noise { angle_rad, position_mm })
    }

    /// `declared_noise` of a trial file; `None` when it cannot be read.
    pub fn declared_noise_of(path: &std::path::Path) -> Option<crate::calibration::Noise> {
        let bytes = crate::error::read_file(path, MAX_TRIAL_BYTES, "MAX_TRIAL_BYTES").ok()?;
        Trial::declared_noise(std::str::from_utf8(&bytes).ok()?)
    }

    /// The true parameter values a simulated trial's `# truth: name=value ...`
    /// comment records (`fingercal simulate` writes it), in the model's
    /// order; `None` unless every parameter of the model is given, once.
    pub fn truth_of(text: &str, model: &Model) -> Option<Vec<f64>> {
        let line = text.lines().take_while(|l| l.trim_start().starts_with('#')).find_map(|l| {
            l.trim_start().trim_start_matches('#').trim_start().strip_prefix("truth:").map(str::to_string)
        })?;
        let mut values = vec![None; model.n_parameters()];
        for pair in line.split_whitespace() {
            let (name, v) = pair.split_once('=')?;
            // What simulate says of the glove, not a parameter.
            if name == crate::sim::GLOVE_NONLINEARITY_KEY {
                continue;
            }
            let j = model.parameter_index(name)?;
            let v: f64 = v.parse().ok().filter(|v: &f64| v.is_finite())?;
            if values[j].replace(v).is_some() {
                return None;
            }
        }
        values.into_iter().collect()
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
        return Err(Error::new("empty file: expected a header row").at(1, Some(1)));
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

fn too_many_poses(line: usize) -> Error {
    Error::new(format!("more than {MAX_POSES} poses (MAX_POSES); split the trial")).at(line, Some(1))
}

/// The raw lines of a CSV text, for the columns of error messages.
struct RawLines<'a>(Vec<&'a str>);

impl<'a> RawLines<'a> {
    fn of(text: &'a str) -> RawLines<'a> {
        RawLines(text.split('\n').collect())
    }

    /// Line `line` (1-based) without its CR; a missing one (never expected) reads as empty.
    fn get(&self, line: usize) -> &'a str {
        self.0.get(line.saturating_sub(1)).copied().unwrap_or("").trim_end_matches('\r')
    }
}

/// The 1-based line of a record; csv positions are 1-based, and a missing
/// one (never expected) reads as line 1.
fn line_of(r: &csv::StringRecord) -> usize {
    r.position().map_or(1, |p| p.line().max(1) as usize)
}

type Records<'r> = csv::StringRecordsIter<'r, &'r [u8]>;

/// The header: the first record that is not blank.
fn read_header(records: &mut Records) -> Result<csv::StringRecord> {
    loop {
        match records.next() {
            None => {
                return Err(Error::new("empty file: expected a header row such as `t,theta2,theta3,theta4,x,y,z`")
                    .at(1, Some(1)))
            }
            Some(Err(e)) => return Err(csv_error(&e)),
            Some(Ok(r)) if r.iter().all(|f| f.is_empty()) => continue,
            Some(Ok(r)) => return Ok(r),
        }
    }
}

/// The header's column names, lower case: at most `MAX_COLUMNS`, none twice.
fn column_names(header: &csv::StringRecord, raw: &RawLines) -> Result<Vec<String>> {
    let header_line = line_of(header);
    if header.len() > MAX_COLUMNS {
        return Err(Error::new(format!(
            "the header has {} columns; the limit is {MAX_COLUMNS} (MAX_COLUMNS)",
            header.len()
        ))
        .at(header_line, Some(field_column(raw.get(header_line), MAX_COLUMNS))));
    }
    let names: Vec<String> = header.iter().map(|s| s.to_ascii_lowercase()).collect();
    let mut first_seen = std::collections::HashMap::with_capacity(names.len());
    for (i, n) in names.iter().enumerate() {
        if let Some(first) = first_seen.insert(n.as_str(), i) {
            return Err(Error::new(format!("duplicate column `{n}` (columns {} and {})", first + 1, i + 1))
                .at(header_line, Some(field_column(raw.get(header_line), i))));
        }
    }
    Ok(names)
}

/// Where each value of a pose comes from: the model's inputs (a column or
/// a default), the measured x, y, z, and the time if the trial has a `t`.
struct Columns {
    sources: Vec<Source>,
    xyz: [usize; 3],
    t: Option<usize>,
}

impl Columns {
    /// The columns of `names`; an error names every required column missing.
    fn find(names: &[String], model: &Model, header_line: usize) -> Result<Columns> {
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
        let xyz = ["x", "y", "z"].map(find);
        for (n, c) in ["x", "y", "z"].iter().zip(&xyz) {
            if c.is_none() {
                missing.push(n.to_string());
            }
        }
        match xyz {
            [Some(x), Some(y), Some(z)] if missing.is_empty() => Ok(Columns { sources, xyz: [x, y, z], t: find("t") }),
            _ => Err(Error::new(format!(
                "missing required column{} `{}` (found: {})",
                if missing.len() > 1 { "s" } else { "" },
                missing.join("`, `"),
                names.join(", ")
            ))
            .at(header_line, Some(1))),
        }
    }
}

/// The poses read from the data rows.
#[derive(Default)]
struct Rows {
    inputs: Vec<f64>,
    measured: Vec<Vector3<f64>>,
    time: Vec<f64>,
}

impl Rows {
    /// Appends one data row (line `line`, not blank) of `names.len()` fields.
    fn push(
        &mut self,
        rec: &csv::StringRecord,
        line: usize,
        names: &[String],
        cols: &Columns,
        raw: &RawLines,
    ) -> Result<()> {
        if self.measured.len() == MAX_POSES {
            return Err(too_many_poses(line));
        }
        if rec.len() != names.len() {
            return Err(Error::new(format!(
                "row has {} field{}, the header has {}",
                rec.len(),
                if rec.len() == 1 { "" } else { "s" },
                names.len()
            ))
            .at(line, Some(field_column(raw.get(line), rec.len().min(names.len())))));
        }
        let get = |c: usize| -> Result<f64> {
            parse_number(&rec[c]).map_err(|msg| {
                Error::new(format!("column `{}`: {msg}", names[c])).at(line, Some(field_column(raw.get(line), c)))
            })
        };
        for s in &cols.sources {
            self.inputs.push(match *s {
                Source::Column(c) => get(c)?,
                Source::Default(d) => d,
            });
        }
        let [x, y, z] = cols.xyz;
        self.measured.push(Vector3::new(get(x)?, get(y)?, get(z)?));
        self.time.push(match cols.t {
            Some(c) => get(c)?,
            None => self.measured.len().saturating_sub(1) as f64 / DEFAULT_RATE_HZ,
        });
        Ok(())
    }
}

fn from_csv(text: &str, model: &Model) -> Result<Trial> {
    let raw = RawLines::of(text);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut records = reader.records();
    let header = read_header(&mut records)?;
    let header_line = line_of(&header);
    let names = column_names(&header, &raw)?;
    let cols = Columns::find(&names, model, header_line)?;
    let mut rows = Rows::default();
    for rec in records {
        let rec = rec.map_err(|e| csv_error(&e))?;
        if rec.iter().all(|f| f.is_empty()) {
            continue; // blank line
        }
        rows.push(&rec, line_of(&rec), &names, &cols, &raw)?;
    }
    if rows.measured.is_empty() {
        return Err(Error::new("header only: the file has no data rows").at(header_line, Some(1)));
    }
    Ok(parsed(model, rows.inputs, rows.measured, rows.time))
}

/// A parsed trial in the model's input order (the name is set by `from_bytes`).
fn parsed(model: &Model, inputs: Vec<f64>, measured: Vec<Vector3<f64>>, time: Vec<f64>) -> Trial {
    Trial {
        name: String::new(),
        input_names: model.inputs().iter().map(|i| i.name.clone()).collect(),
        inputs,
        measured,
        time,
    }
}

fn csv_error(e: &csv::Error) -> Error {
    let line = e.position().map(|p| p.line() as usize);
    let msg = match e.kind() {
        csv::ErrorKind::Utf8 { .. } => "not UTF-8 text".to_string(),
        _ => e.to_string(),
    };
    Error::new(msg).at(line.unwrap_or(1).max(1), Some(1))
}

/// Byte offsets into a JSON text that serde_json has already accepted, so that
/// errors about its content can name a line and column: the top-level object,
/// the `poses` value, and each pose's start and keys.
struct JsonPlaces {
    poses: Option<usize>,
    /// Per pose: its start and (key, offset of the value) pairs.
    items: Vec<(usize, Vec<(String, usize)>)>,
}

impl JsonPlaces {
    fn scan(text: &str) -> JsonPlaces {
        let b = text.as_bytes();
        let mut places = JsonPlaces { poses: None, items: Vec::new() };
        let mut i = skip_ws(b, 0);
        if b.get(i) != Some(&b'{') {
            return places;
        }
        i += 1;
        loop {
            i = skip_ws(b, i);
            if b.get(i) != Some(&b'"') {
                return places;
            }
            let (key, after) = json_string(text, i);
            i = skip_ws(b, after) + 1; // ':'
            i = skip_ws(b, i);
            if key == "poses" && b.get(i) == Some(&b'[') {
                places.poses = Some(i);
                let mut j = i + 1;
                loop {
                    j = skip_ws(b, j);
                    if j >= b.len() || b[j] == b']' {
                        break;
                    }
                    let keys = if b[j] == b'{' { object_keys(text, j) } else { Vec::new() };
                    places.items.push((j, keys));
                    j = skip_ws(b, skip_value(b, j));
                    if b.get(j) == Some(&b',') {
                        j += 1;
                    }
                }
            }
            i = skip_ws(b, skip_value(b, i));
            if b.get(i) != Some(&b',') {
                return places;
            }
            i += 1;
        }
    }
}

fn skip_ws(b: &[u8], mut i: usize) -> usize {
    while i < b.len() && b[i].is_ascii_whitespace() {
        i += 1;
    }
    i
}

/// The string starting at the quote `i`, and the offset after its closing quote.
fn json_string(text: &str, i: usize) -> (String, usize) {
    let after = skip_string(text.as_bytes(), i);
    let raw = &text[i..after.min(text.len())];
    (serde_json::from_str(raw).unwrap_or_default(), after)
}

fn skip_string(b: &[u8], mut i: usize) -> usize {
    i += 1;
    while i < b.len() {
        match b[i] {
            b'\\' => i += 2,
            b'"' => return i + 1,
            _ => i += 1,
        }
    }
    i
}

/// The offset after the value starting at `i` (valid JSON assumed).
fn skip_value(b: &[u8], i: usize) -> usize {
    match b.get(i) {
        Some(b'"') => skip_string(b, i),
        Some(b'{' | b'[') => {
            let mut depth = 0usize;
            let mut j = i;
            while j < b.len() {
                match b[j] {
                    b'"' => {
                        j = skip_string(b, j);
                        continue;
                    }
                    b'{' | b'[' => depth += 1,
                    b'}' | b']' => {
                        depth -= 1;
                        if depth == 0 {
                            return j + 1;
                        }
                    }
                    _ => {}
                }
                j += 1;
            }
            j
        }
        _ => {
            let mut j = i;
            while j < b.len() && !matches!(b[j], b',' | b'}' | b']') && !b[j].is_ascii_whitespace() {
                j += 1;
            }
            j
        }
    }
}

fn object_keys(text: &str, start: usize) -> Vec<(String, usize)> {
    let b = text.as_bytes();
    let mut keys = Vec::new();
    let mut i = start + 1;
    loop {
        i = skip_ws(b, i);
        if b.get(i) != Some(&b'"') {
            return keys;
        }
        let (key, after) = json_string(text, i);
        let value = skip_ws(b, skip_ws(b, after) + 1);
        keys.push((key, value));
        i = skip_ws(b, skip_value(b, value));
        if b.get(i) != Some(&b',') {
            return keys;
        }
        i += 1;
    }
}

fn from_json(text: &str, model: &Model) -> Result<Trial> {
    let value: Value = serde_json::from_str(text).map_err(|e| Error::from_json(&e))?;
    let places = JsonPlaces::scan(text);
    let at = |offset: usize, e: Error| {
        let (line, col) = line_col(text.as_bytes(), offset);
        e.at(line, Some(col))
    };
    let top = skip_ws(text.as_bytes(), 0);
    let poses = value
        .get("poses")
        .and_then(Value::as_array)
        .ok_or_else(|| at(top, Error::new("a JSON trial needs a `poses` array of objects")))?;
    let poses_at = places.poses.unwrap_or(top);
    if poses.is_empty() {
        return Err(at(poses_at, Error::new("`poses` is empty: the trial has no poses")));
    }
    if poses.len() > MAX_POSES {
        return Err(at(poses_at, Error::new(format!("{} poses; the limit is {MAX_POSES} (MAX_POSES)", poses.len()))));
    }
    let mut inputs = Vec::with_capacity(poses.len() * model.n_inputs());
    let mut measured = Vec::with_capacity(poses.len());
    let mut time = Vec::with_capacity(poses.len());
    for (p, pose) in poses.iter().enumerate() {
        let (start, keys) = places.items.get(p).map_or((poses_at, &[][..]), |(s, k)| (*s, &k[..]));
        let obj = pose.as_object().ok_or_else(|| at(start, Error::new(format!("pose {} is not an object", p + 1))))?;
        let get = |key: &str, default: Option<f64>| -> Result<f64> {
            // The last occurrence wins in serde_json, so point at the last one.
            let key_at = keys.iter().rev().find(|(k, _)| k == key).map_or(start, |(_, o)| *o);
            match obj.get(key) {
                Some(v) => v
                    .as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| at(key_at, Error::new(format!("pose {}: `{key}` is not a finite number", p + 1)))),
                None => default.ok_or_else(|| at(start, Error::new(format!("pose {}: missing `{key}`", p + 1)))),
            }
        };
        for input in model.inputs() {
            inputs.push(get(&input.name, input.default)?);
        }
        measured.push(Vector3::new(get("x", None)?, get("y", None)?, get("z", None)?));
        time.push(get("t", Some(p as f64 / DEFAULT_RATE_HZ))?);
    }
    Ok(parsed(model, inputs, measured, time))
}
