//! C3D marker files, read by our own walk (DESIGN §4.11), as ezc3d reads
//! them: the header, the parameter records up to the last (whatever block
//! count the section claims: Vicon's understates it), and the points of
//! the picked markers, integer or float, in any of the three processor
//! formats. Every read is bounds-checked, so no file makes it panic, and a
//! file is refused with a sentence, never a library's message. (c3dio, a
//! reader that fails on four of ezc3d's nine test files, now only writes
//! the simulated sessions.)

use std::collections::HashMap;

use nalgebra::Vector3;

use super::track::{unit_scale, MarkerTrack, Pick};
use crate::error::{Error, Result};
use crate::limits::MAX_FRAMES;

/// Whether the bytes look like a C3D file (the header's second byte is 0x50).
pub fn is_c3d(bytes: &[u8]) -> bool {
    bytes.len() >= 2 && bytes[1] == 0x50
}

/// The message of every structural refusal.
fn corrupt(what: impl std::fmt::Display) -> Error {
    Error::new(format!("not a readable C3D file: {what}"))
}

/// Reads the picked markers of a C3D file, in mm.
pub fn read_c3d(bytes: &[u8], pick: &Pick<'_>) -> Result<Vec<MarkerTrack>> {
    let file = C3dFile::open(bytes)?;
    let used = file.points_used();
    if used == 0 {
        return Err(Error::new(
            "the C3D file has no markers (POINT:USED is 0): it holds only analog, force-plate or other data",
        ));
    }
    let labels = file.labels(used);
    let columns = pick.indices(&labels)?;
    let rate = file.params.number("POINT", "RATE").unwrap_or(file.words.f32(bytes, 20) as f64);
    if !(rate.is_finite() && rate > 0.0) {
        return Err(corrupt(format!("the point rate is {rate} Hz")));
    }
    let claimed = file.frames()?;
    let layout = file.layout(used, claimed)?;
    let frames = layout.frames;
    let units = file.params.text("POINT", "UNITS").unwrap_or_default();
    let scale = unit_scale(&units)?;
    let times: Vec<f64> = (0..frames).map(|f| f as f64 / rate).collect();
    let shown = if units.is_empty() { "mm (POINT:UNITS absent; assumed)".to_string() } else { units };
    let track = |column: usize| {
        let mut zero_frames = 0;
        let positions = (0..frames)
            .map(|f| {
                let (xyz, valid) = layout.point(&file, f, column);
                let zero = valid && xyz == Vector3::zeros();
                zero_frames += usize::from(zero);
                (valid && !zero && xyz.iter().all(|v| v.is_finite())).then_some(xyz * scale)
            })
            .collect();
        let (times, units) = (times.clone(), shown.clone());
        let label = labels[column].clone();
        let frames_claimed = (layout.claimed > frames).then_some(layout.claimed);
        MarkerTrack { label, rate_hz: rate, times, positions, zero_frames, frames_claimed, units, format: "C3D" }
    };
    Ok(columns.into_iter().map(track).collect())
}

/// A little-endian or big-endian reader of the file's words.
#[derive(Clone, Copy)]
struct Words {
    big_endian: bool,
    dec: bool,
}

impl Words {
    fn u16(self, b: &[u8], at: usize) -> u16 {
        let w = [b[at], b[at + 1]];
        if self.big_endian {
            u16::from_be_bytes(w)
        } else {
            u16::from_le_bytes(w)
        }
    }
    fn i16(self, b: &[u8], at: usize) -> i16 {
        self.u16(b, at) as i16
    }
    fn f32(self, b: &[u8], at: usize) -> f32 {
        let w = [b[at], b[at + 1], b[at + 2], b[at + 3]];
        match (self.big_endian, self.dec) {
            (true, _) => f32::from_be_bytes(w),
            // DEC: the words swapped and the exponent off by 2.
            (false, true) => f32::from_le_bytes([w[2], w[3], w[0], w[1]]) / 4.0,
            (false, false) => f32::from_le_bytes(w),
        }
    }
}

/// The file, its word format and its parameters.
struct C3dFile<'a> {
    bytes: &'a [u8],
    words: Words,
    params: Parameters,
}

/// Where each frame's points lie, and how they are stored.
struct Layout {
    start: usize,
    frame_bytes: usize,
    float: bool,
    /// mm per integer unit (POINT:SCALE) for integer data.
    scale: f64,
    /// The frames read: those claimed, or as many whole ones as the file holds.
    frames: usize,
    claimed: usize,
}

impl<'a> C3dFile<'a> {
    fn open(bytes: &'a [u8]) -> Result<C3dFile<'a>> {
        if bytes.len() < 512 {
            return Err(corrupt(format!("{} bytes, shorter than the 512-byte header", bytes.len())));
        }
        if !is_c3d(bytes) {
            return Err(corrupt("the header's second byte is not 0x50"));
        }
        let param_block = bytes[0] as usize;
        if param_block < 2 || bytes.len() < 512 * param_block {
            return Err(corrupt(format!("the parameter section (block {param_block}) is not in the file")));
        }
        let section = 512 * (param_block - 1);
        let words = match bytes[section + 3] {
            0x54 => Words { big_endian: false, dec: false },
            0x55 => Words { big_endian: false, dec: true },
            0x56 => Words { big_endian: true, dec: false },
            p => return Err(corrupt(format!("unknown processor type {p:#x}"))),
        };
        let params = Parameters::scan(&bytes[section..], section, words)?;
        Ok(C3dFile { bytes, words, params })
    }

    fn points_used(&self) -> usize {
        let used = self.params.number("POINT", "USED").map(|v| unsigned(v) as usize);
        used.unwrap_or(self.words.u16(self.bytes, 2) as usize)
    }

    /// POINT:LABELS, then LABELS2, LABELS3 … (past 255 markers), trimmed;
    /// a marker without a label is `unlabelled_N`.
    fn labels(&self, used: usize) -> Vec<String> {
        let mut all: Vec<String> = Vec::new();
        for k in 1.. {
            let name = if k == 1 { "LABELS".to_string() } else { format!("LABELS{k}") };
            match self.params.strings("POINT", &name) {
                Some(v) => all.extend(v),
                None => break,
            }
        }
        (0..used)
            .map(|m| all.get(m).cloned().filter(|l| !l.is_empty()).unwrap_or(format!("unlabelled_{}", m + 1)))
            .collect()
    }

    /// The frame count as ezc3d takes it: POINT:FRAMES (POINT:LONG_FRAMES
    /// when larger, past 16 bits), else the header's first to last frame.
    /// Optotrak's header claims 1149 frames where POINT:FRAMES and the data
    /// say 29.
    fn frames(&self) -> Result<usize> {
        let (first, last) = (self.words.u16(self.bytes, 6) as usize, self.words.u16(self.bytes, 8) as usize);
        let header = if last >= first { last - first + 1 } else { 0 };
        let param = |name: &str| self.params.number("POINT", name).map(unsigned);
        let frames = match (param("FRAMES"), param("LONG_FRAMES")) {
            (Some(f), Some(l)) => f.max(l),
            (Some(f), None) => f,
            (None, Some(l)) => l,
            (None, None) => header as f64,
        };
        if frames > MAX_FRAMES as f64 {
            return Err(Error::new(format!("the file claims {frames} frames; the limit is {MAX_FRAMES} (MAX_FRAMES)")));
        }
        Ok(frames as usize)
    }

    /// The data section's layout, checked against the file's length.
    fn layout(&self, used: usize, frames: usize) -> Result<Layout> {
        let b = self.bytes;
        let scale = self.params.number("POINT", "SCALE").unwrap_or(self.words.f32(b, 12) as f64);
        let float = scale < 0.0;
        // POINT:DATA_START, or the header's when that is missing or 0
        // (as in ezc3d's read_NOTworking2.c3d).
        let header = self.words.u16(b, 16) as f64;
        let block = self.params.number("POINT", "DATA_START").map(unsigned).filter(|&v| v >= 2.0).unwrap_or(header);
        if block < 2.0 {
            return Err(corrupt(format!("the data section starts at block {block}")));
        }
        let analog = self.words.u16(b, 4) as usize;
        let word = if float { 4 } else { 2 };
        let frame_bytes = (4 * used + analog) * word;
        let start = (block as usize - 1) * 512;
        let held = b.len().saturating_sub(start) / frame_bytes.max(1);
        // A file cut short is read to its last whole frame, as ezc3d reads
        // it (Optotrak's test file claims 1149 frames and holds 29); the
        // import warns. One without a whole frame is refused.
        if held == 0 && frames > 0 {
            return Err(corrupt(format!("it holds none of the {frames} frames it claims (truncated?)")));
        }
        Ok(Layout { start, frame_bytes, float, scale: scale.abs(), frames: held.min(frames), claimed: frames })
    }
}

impl Layout {
    /// Marker `m` at frame `f`, mm before units, and whether it is valid
    /// (its residual word is not negative, as C3D marks a point no camera saw).
    fn point(&self, file: &C3dFile, f: usize, m: usize) -> (Vector3<f64>, bool) {
        let (b, w) = (file.bytes, file.words);
        let at = self.start + f * self.frame_bytes;
        if self.float {
            let v = |k: usize| w.f32(b, at + 16 * m + 4 * k) as f64;
            (Vector3::new(v(0), v(1), v(2)), v(3) >= 0.0)
        } else {
            let v = |k: usize| w.i16(b, at + 8 * m + 2 * k) as f64;
            (Vector3::new(v(0), v(1), v(2)) * self.scale, v(3) >= 0.0)
        }
    }
}

/// A signed 16-bit count read back as the unsigned one it is.
fn unsigned(v: f64) -> f64 {
    if (-32768.0..0.0).contains(&v) {
        v + 65536.0
    } else {
        v
    }
}

/// A parameter's values: numbers, or a character array's rows.
enum Value {
    Numbers(Vec<f64>),
    Strings(Vec<String>),
}

/// The parameter section, by GROUP:NAME.
struct Parameters(HashMap<(String, String), Value>);

impl Parameters {
    /// Walks the records from the section's start to the last (a zero
    /// offset to the next, or a zero group id), every read bounds-checked.
    fn scan(b: &[u8], offset: usize, words: Words) -> Result<Parameters> {
        let mut groups = HashMap::new();
        let mut values = Vec::new();
        let mut index = 4;
        while index + 1 < b.len() && b[index + 1] != 0 && b[index] != 0 {
            let (name, id, next) = record_head(b, index, words, offset)?;
            if id < 0 {
                groups.insert(-(id as i16), name);
            } else {
                values.push((id as i16, name, parameter_data(b, next.1 + 2, words, offset)?));
            }
            if next.0 <= index {
                break;
            }
            index = next.0;
        }
        let mut map = HashMap::new();
        for (id, name, data) in values {
            let group = groups.get(&id).cloned().unwrap_or_else(|| id.to_string());
            map.insert((group.to_ascii_uppercase(), name.to_ascii_uppercase()), data);
        }
        Ok(Parameters(map))
    }

    fn get(&self, group: &str, name: &str) -> Option<&Value> {
        self.0.get(&(group.to_string(), name.to_string()))
    }

    fn number(&self, group: &str, name: &str) -> Option<f64> {
        match self.get(group, name)? {
            Value::Numbers(v) => v.first().copied().filter(|v| v.is_finite()),
            Value::Strings(_) => None,
        }
    }

    fn strings(&self, group: &str, name: &str) -> Option<Vec<String>> {
        match self.get(group, name)? {
            Value::Strings(v) => Some(v.clone()),
            Value::Numbers(_) => None,
        }
    }

    fn text(&self, group: &str, name: &str) -> Option<String> {
        self.strings(group, name).and_then(|v| v.into_iter().next())
    }
}

/// `len` bytes at `at` lie inside `b`.
fn check_span(b: &[u8], at: usize, len: usize, offset: usize) -> Result<()> {
    match at.checked_add(len) {
        Some(end) if end <= b.len() => Ok(()),
        _ => Err(corrupt(format!("a parameter record runs past the end of the file (byte {})", offset + at))),
    }
}

/// A record's name, group id, and (next record, offset of its type byte - 2).
fn record_head(b: &[u8], index: usize, words: Words, offset: usize) -> Result<(String, i8, (usize, usize))> {
    let (len, id) = (b[index] as i8, b[index + 1] as i8);
    if len == i8::MIN || id == i8::MIN {
        return Err(corrupt(format!("a parameter record at byte {} has an invalid name or id", offset + index)));
    }
    let n = len.unsigned_abs() as usize;
    check_span(b, index + 2, n + 2, offset)?;
    let name = String::from_utf8_lossy(&b[index + 2..index + 2 + n]).trim().to_string();
    let i = index + 2 + n;
    let step = words.u16(b, i) as usize;
    let next = if step == 0 { 0 } else { step + i };
    Ok((name, id, (next, i)))
}

/// A parameter's values (a character array as its rows, trimmed).
fn parameter_data(b: &[u8], at: usize, words: Words, offset: usize) -> Result<Value> {
    check_span(b, at, 2, offset)?;
    let kind = b[at] as i8;
    let size = match kind {
        -1 | 1 => 1,
        2 => 2,
        4 => 4,
        t => return Err(corrupt(format!("parameter type {t} at byte {}", offset + at))),
    };
    let dims_n = b[at + 1] as usize;
    check_span(b, at + 2, dims_n, offset)?;
    let dims: Vec<usize> = b[at + 2..at + 2 + dims_n].iter().map(|&d| d as usize).collect();
    let count = dims.iter().try_fold(1usize, |n, &d| n.checked_mul(d));
    let count = count.filter(|n| n.checked_mul(size).is_some_and(|bytes| bytes <= b.len()));
    let count = count.ok_or_else(|| corrupt(format!("a parameter at byte {} is larger than the file", offset + at)))?;
    let data = at + 2 + dims_n;
    check_span(b, data, count * size, offset)?;
    if kind == -1 {
        // Rows of dims[0] characters (a single string when 0 or 1 dimension).
        let width = dims.first().copied().unwrap_or(count).max(1);
        let text = &b[data..data + count];
        let rows = text.chunks(width).map(|r| String::from_utf8_lossy(r).trim_matches(['\0', ' ']).to_string());
        return Ok(Value::Strings(rows.collect()));
    }
    Ok(Value::Numbers(
        (0..count)
            .map(|k| match size {
                2 => words.i16(b, data + 2 * k) as f64,
                4 => words.f32(b, data + 4 * k) as f64,
                _ => b[data + k] as f64,
            })
            .collect(),
    ))
}
