//! C3D marker files through `c3dio` (DESIGN §4.11). c3dio trusts the file's
//! sizes and indexes without bounds checks, so `check` walks the header and
//! the parameter section first, as c3dio will, and refuses what would make
//! it index out of range or allocate more than the file could hold. A panic
//! left in c3dio is caught natively and reported as a corrupt file.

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
    let expected = check(bytes)?;
    let c3d = parse_guarded(bytes)?;
    let points = &c3d.points;
    if points.rows() < expected {
        return Err(corrupt(format!("it holds {} of the {expected} frames it claims (truncated?)", points.rows())));
    }
    let labels: Vec<String> = points.labels.iter().map(|l| l.trim().to_string()).collect();
    let columns = pick.indices(&labels)?;
    let rate = points.frame_rate as f64;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(corrupt(format!("the point rate is {rate} Hz")));
    }
    if points.rows() > MAX_FRAMES {
        return Err(Error::new(format!("{} frames; the limit is {MAX_FRAMES} (MAX_FRAMES)", points.rows())));
    }
    let units: String = points.units.iter().collect::<String>().trim().trim_matches('\0').to_string();
    let scale = unit_scale(&units)?;
    let times: Vec<f64> = (0..points.rows()).map(|f| f as f64 / rate).collect();
    let shown = if units.is_empty() { "mm (POINT:UNITS absent; assumed)".to_string() } else { units };
    let track = |column: usize| {
        let mut zero_frames = 0;
        let positions = (0..points.rows())
            .map(|f| {
                let p = points.points[f][column];
                let xyz = Vector3::new(p.point[0] as f64, p.point[1] as f64, p.point[2] as f64);
                let zero = p.residual >= 0.0 && xyz == Vector3::zeros();
                zero_frames += usize::from(zero);
                let gap = p.residual < 0.0 || !xyz.iter().all(|v| v.is_finite()) || zero;
                (!gap).then_some(xyz * scale)
            })
            .collect();
        let label = labels[column].clone();
        let (times, units) = (times.clone(), shown.clone());
        MarkerTrack { label, rate_hz: rate, times, positions, zero_frames, units, format: "C3D" }
    };
    Ok(columns.into_iter().map(track).collect())
}

/// c3dio's parse, with a panic it still has turned into an error (natively;
/// on wasm32 a panic aborts, so `check` is all there is).
fn parse_guarded(bytes: &[u8]) -> Result<c3dio::C3d> {
    let parsed = quiet_catch(|| c3dio::C3d::from_bytes(bytes));
    match parsed {
        Some(Ok(c3d)) => Ok(c3d),
        Some(Err(e)) => Err(corrupt(c3d_message(&e))),
        None => Err(corrupt(PANIC_MESSAGE)),
    }
}

/// What a file c3dio panicked on reads as (the fuzz test counts these).
pub const PANIC_MESSAGE: &str = "c3dio failed on its structure";

#[cfg(not(target_arch = "wasm32"))]
fn quiet_catch<T>(f: impl FnOnce() -> T) -> Option<T> {
    use std::cell::Cell;
    thread_local!(static QUIET: Cell<bool> = const { Cell::new(false) });
    static HOOK: std::sync::Once = std::sync::Once::new();
    // One hook that stays silent on this thread while c3dio runs, and
    // passes every other panic to the hook that was there before.
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(Cell::get) {
                previous(info)
            }
        }));
    });
    QUIET.with(|q| q.set(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).ok();
    QUIET.with(|q| q.set(false));
    result
}

#[cfg(target_arch = "wasm32")]
fn quiet_catch<T>(f: impl FnOnce() -> T) -> Option<T> {
    Some(f())
}

/// c3dio's errors as phrases (the two LABDATA warns of spelled out).
fn c3d_message(e: &c3dio::C3dParseError) -> String {
    use c3dio::C3dParseError as E;
    match e {
        E::FrameRateMismatch(h, p) => format!("the header's point rate {h} Hz differs from POINT:RATE {p} Hz"),
        E::ScaleFactorMismatch(h, p) => format!("the header's scale {h} differs from POINT:SCALE {p}"),
        E::MissingParameter(p) | E::RequiredParameterNotFound(p) => format!("parameter {p} is missing"),
        E::ParameterNotFound(g, p) => format!("parameter {g}:{p} is missing"),
        other => format!("{other:?}"),
    }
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

/// The header and the parameter section, checked as c3dio will read them;
/// the number of frames the file claims.
fn check(bytes: &[u8]) -> Result<usize> {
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
    let words = match bytes[512 * (param_block - 1) + 3] {
        0x54 => Words { big_endian: false, dec: false },
        0x55 => Words { big_endian: false, dec: true },
        0x56 => Words { big_endian: true, dec: false },
        p => return Err(corrupt(format!("unknown processor type {p:#x}"))),
    };
    let data_block = words.u16(bytes, 16) as usize;
    // c3dio reads the parameters from block 2 up to the data.
    if param_block != 2 || data_block < 3 || bytes.len() < 512 * (data_block - 1) {
        return Err(corrupt(format!("the data section (block {data_block}) is not where the header says")));
    }
    let params = Parameters::scan(&bytes[512..512 * (data_block - 1)], words)?;
    check_sizes(bytes, words, &params)
}

/// Frame counts and array sizes: within MAX_FRAMES and what the file holds;
/// the frames claimed, counted as c3dio counts them.
fn check_sizes(bytes: &[u8], words: Words, params: &Parameters) -> Result<usize> {
    let markers = words.u16(bytes, 2) as usize;
    let analog_per_frame = words.u16(bytes, 4) as usize;
    let (first, last) = (words.u16(bytes, 6) as usize, words.u16(bytes, 8) as usize);
    if last < first || last - first + 1 > u16::MAX as usize {
        return Err(corrupt(format!("frames {first} to {last}")));
    }
    let header_frames = last - first + 1;
    let claimed = params.frames(header_frames);
    if claimed > MAX_FRAMES {
        return Err(Error::new(format!("the file claims {claimed} frames; the limit is {MAX_FRAMES} (MAX_FRAMES)")));
    }
    // c3dio allocates the header's frames x markers first, 24 bytes a cell.
    let room = bytes.len() / 8 + (1 << 20);
    if markers * header_frames > room {
        return Err(corrupt(format!("{markers} markers x {header_frames} frames is more than the file holds")));
    }
    // c3dio reads each event's time from the header (18 at most there).
    if let Some(events) = params.first("EVENT", "USED").filter(|n| !(0.0..=18.0).contains(n)) {
        return Err(corrupt(format!("EVENT:USED is {events}; the header holds 0 to 18 events")));
    }
    let used = params.first("ANALOG", "USED").unwrap_or(0.0).max(0.0) as usize;
    let per_channel = words.u16(bytes, 18) as usize;
    if used > 0 && (used * per_channel != analog_per_frame || claimed * analog_per_frame > room) {
        return Err(corrupt(format!(
            "{used} analog channels x {per_channel} samples do not fit {analog_per_frame} analog samples a frame"
        )));
    }
    Ok(claimed)
}

/// The numbers of the parameter section, by GROUP:NAME (only what `check` needs).
struct Parameters(HashMap<(String, String), Vec<f64>>);

impl Parameters {
    /// Walks the records as c3dio does, every read bounds-checked.
    fn scan(b: &[u8], words: Words) -> Result<Parameters> {
        if b.len() < 512 {
            return Err(corrupt("the parameter section is shorter than a block"));
        }
        let mut groups = HashMap::new();
        let mut values = Vec::new();
        let mut index = 4;
        while index + 1 < b.len() && b[index + 1] != 0 {
            let (name, id, next) = record_head(b, index, words)?;
            if id < 0 {
                groups.insert(-(id as i16), name);
                let desc = next.1 + 2;
                check_span(b, desc, 1)?;
                check_span(b, desc + 1, b[desc] as usize)?;
            } else {
                values.push((id as i16, name, parameter_data(b, next.1 + 2, words)?));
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

    fn first(&self, group: &str, name: &str) -> Option<f64> {
        self.0.get(&(group.into(), name.into())).and_then(|v| v.first().copied())
    }

    /// The frame count as c3dio takes it: POINT:FRAMES over the header's,
    /// TRIAL:ACTUAL_*_FIELD over that, POINT:LONG_FRAMES when larger; an
    /// inconsistent one reads as huge.
    fn frames(&self, header: usize) -> usize {
        let count = |v: f64| if v.is_finite() && v >= 0.0 { v as usize } else { usize::MAX };
        let field = |name: &str| {
            self.0.get(&("TRIAL".into(), name.into())).map(|v| match v[..] {
                [lo, hi] if (0.0..=1.0).contains(&hi) => (lo as i16 as u16) as usize + hi as usize * 65535,
                _ => 0,
            })
        };
        let mut n = self.first("POINT", "FRAMES").map_or(0, count);
        if n == 0 && !self.0.contains_key(&("POINT".into(), "FRAMES".into())) {
            n = header;
        }
        match (field("ACTUAL_START_FIELD"), field("ACTUAL_END_FIELD")) {
            (Some(s), Some(e)) if e >= s => n = e - s + 1,
            (Some(_), Some(_)) => n = usize::MAX,
            _ => {}
        }
        n.max(self.first("POINT", "LONG_FRAMES").map_or(0, count))
    }
}

/// `len` bytes at `at` lie inside `b`.
fn check_span(b: &[u8], at: usize, len: usize) -> Result<()> {
    match at.checked_add(len) {
        Some(end) if end <= b.len() => Ok(()),
        _ => Err(corrupt(format!("a parameter record runs past the parameter section (byte {})", 512 + at))),
    }
}

/// A record's name, group id, and (next record, offset of its type byte - 2).
fn record_head(b: &[u8], index: usize, words: Words) -> Result<(String, i8, (usize, usize))> {
    let (len, id) = (b[index] as i8, b[index + 1] as i8);
    if len == i8::MIN || id == i8::MIN {
        return Err(corrupt(format!("a parameter record at byte {} has an invalid name or id", 512 + index)));
    }
    let n = len.unsigned_abs() as usize;
    check_span(b, index + 2, n + 2)?;
    let name = String::from_utf8_lossy(&b[index + 2..index + 2 + n]).into_owned();
    let i = index + 2 + n;
    let next = words.u16(b, i) as usize + i;
    Ok((name, id, (next, i)))
}

/// A parameter's values as numbers (chars and bytes as their codes).
fn parameter_data(b: &[u8], at: usize, words: Words) -> Result<Vec<f64>> {
    check_span(b, at, 2)?;
    let size = match b[at] as i8 {
        -1 | 1 => 1,
        2 => 2,
        4 => 4,
        t => return Err(corrupt(format!("parameter type {t} at byte {}", 512 + at))),
    };
    let dims = b[at + 1] as usize;
    check_span(b, at + 2, dims)?;
    // c3dio drops zero dimensions, and reads one value when none is left.
    let count =
        b[at + 2..at + 2 + dims].iter().filter(|&&d| d != 0).try_fold(1usize, |n, &d| n.checked_mul(d as usize));
    let count = count.filter(|n| n.checked_mul(size).is_some_and(|bytes| bytes < b.len()));
    let count = count.ok_or_else(|| corrupt(format!("a parameter at byte {} is larger than the section", 512 + at)))?;
    let data = at + 2 + dims;
    check_span(b, data, count * size + 1)?;
    check_span(b, data + count * size + 1, b[data + count * size] as usize)?;
    Ok((0..count)
        .map(|k| match size {
            2 => words.i16(b, data + 2 * k) as f64,
            4 => words.f32(b, data + 4 * k) as f64,
            _ => b[data + k] as f64,
        })
        .collect())
}
