//! Marker files (DESIGN §4.11): C3D (`c3d.rs`), OpenSim's TRC, a Qualisys
//! TSV export and a generic CSV/TSV with a time column and X/Y/Z columns per
//! marker. Each gives one marker's `MarkerTrack`, in mm, with its gaps.

use nalgebra::Vector3;

use super::c3d::{is_c3d, read_c3d};
use super::text::{cells, lines_of, number_or_gap, text_of};
use std::cell::RefCell;

use super::track::{unit_scale, MarkerTrack, Pick};
use crate::error::{Error, Result};
use crate::limits::MAX_FRAMES;

/// Reads marker `label` from a marker file of any of the formats; errors name the file.
pub fn read_markers(bytes: &[u8], name: &str, label: &str) -> Result<MarkerTrack> {
    let mut tracks = read_marker_set(bytes, name, &[label])?;
    tracks.pop().ok_or_else(|| Error::new("no marker read").in_file(name))
}

/// Reads the markers `labels` in one pass over the file, in that order.
pub fn read_marker_set(bytes: &[u8], name: &str, labels: &[&str]) -> Result<Vec<MarkerTrack>> {
    read_picked(bytes, &Pick::Labels(labels)).map_err(|e| e.in_file(name))
}

/// The marker labels of a marker file of any of the formats, in file order.
pub fn marker_labels(bytes: &[u8], name: &str) -> Result<Vec<String>> {
    let sink = RefCell::new(None);
    let read = read_picked(bytes, &Pick::List(&sink));
    match (sink.into_inner(), read) {
        (Some(labels), _) => Ok(labels),
        (None, Err(e)) => Err(e.in_file(name)),
        (None, Ok(tracks)) => Ok(tracks.into_iter().map(|t| t.label).collect()),
    }
}

/// What a lab file looks like it is, by its first bytes and header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabFile {
    Markers,
    Glove,
}

/// A marker file (C3D, TRC, Qualisys TSV, Vicon CSV, or a table with
/// `LABEL X` columns), a glove log (a time column and no x, y, z or marker
/// columns), or neither (our trial CSV has x, y and z).
pub fn lab_file_kind(bytes: &[u8]) -> Option<LabFile> {
    if is_c3d(bytes) {
        return Some(LabFile::Markers);
    }
    let text = text_of(bytes).ok()?;
    let header = text.lines().map(str::trim).find(|l| !l.is_empty() && !l.starts_with('#'))?;
    let first = header.split(['\t', ',']).next().unwrap_or("").trim();
    if ["PathFileType", "NO_OF_FRAMES"].contains(&first) || first.eq_ignore_ascii_case("trajectories") {
        return Some(LabFile::Markers);
    }
    let delimiter = if header.contains('\t') { '\t' } else { ',' };
    let names: Vec<String> = cells(header, delimiter).iter().map(|c| c.to_ascii_lowercase()).collect();
    if !names.iter().any(|n| super::text::is_time_column(n)) {
        return None;
    }
    if names.iter().filter(|n| marker_axis(n).is_some()).count() >= 3 {
        Some(LabFile::Markers)
    } else if ["x", "y", "z"].iter().any(|a| names.iter().any(|n| n == a)) {
        None
    } else {
        Some(LabFile::Glove)
    }
}

fn read_picked(bytes: &[u8], pick: &Pick<'_>) -> Result<Vec<MarkerTrack>> {
    if is_c3d(bytes) {
        read_c3d(bytes, pick)
    } else {
        read_text(bytes, pick)
    }
}

fn read_text(bytes: &[u8], label: &Pick<'_>) -> Result<Vec<MarkerTrack>> {
    let text = text_of(bytes)?;
    let first = text.trim_start().split(['\t', ',', '\n']).next().unwrap_or("");
    match first.trim() {
        "PathFileType" => read_trc(text, label),
        "NO_OF_FRAMES" => read_qualisys(text, label),
        t if t.eq_ignore_ascii_case("trajectories") => read_vicon(text, label),
        _ => read_table(text, label),
    }
}

/// TRC: three header lines, marker names, X1/Y1/Z1 names, then the frames.
fn read_trc(text: &str, label: &Pick<'_>) -> Result<Vec<MarkerTrack>> {
    let lines = lines_of(text);
    if lines.len() < 6 {
        return Err(Error::new("a TRC file needs 5 header lines and data").at(lines.len().max(1), Some(1)));
    }
    let keys = cells(lines[1].1, '\t');
    let values = cells(lines[2].1, '\t');
    let value = |key: &str| keys.iter().position(|k| k.eq_ignore_ascii_case(key)).and_then(|i| values.get(i));
    let rate = value("DataRate").and_then(|v| v.parse::<f64>().ok()).filter(|r| r.is_finite() && *r > 0.0);
    let rate = rate.ok_or_else(|| Error::new("the TRC header has no DataRate > 0").at(lines[2].0, Some(1)))?;
    let units = value("Units").map_or("mm", |v| v).to_string();
    let scale = unit_scale(&units).map_err(|e| e.at(lines[2].0, Some(1)))?;
    let names = cells(lines[3].1, '\t');
    let labels: Vec<String> = names.iter().skip(2).step_by(3).map(|s| without_subject(s)).collect();
    let m = label.indices(&labels).map_err(|e| e.at(lines[3].0, Some(1)))?;
    let rows = &lines[5..];
    let xyz = m.iter().map(|&m| 2 + 3 * m).collect();
    let tracks = Columns { time: Some(1), xyz, scale, rate, delimiter: '\t' }.read(rows)?;
    Ok(named(tracks, &labels, &m, &units, "TRC"))
}

/// Qualisys: `KEY<TAB>value` lines, then the data (with or without a
/// Frame/Time header line), X/Y/Z per marker in MARKER_NAMES order, mm.
fn read_qualisys(text: &str, label: &Pick<'_>) -> Result<Vec<MarkerTrack>> {
    let lines = lines_of(text);
    let mut rate = None;
    let mut labels = Vec::new();
    let mut start = lines.len();
    for (k, (line, raw)) in lines.iter().enumerate() {
        let c = cells(raw, '\t');
        let key = c.first().copied().unwrap_or("");
        if key.starts_with(|ch: char| ch.is_ascii_digit()) || key.eq_ignore_ascii_case("frame") {
            start = k;
            break;
        }
        match key {
            "FREQUENCY" => rate = c.get(1).and_then(|v| v.parse::<f64>().ok()).filter(|r| r.is_finite() && *r > 0.0),
            "MARKER_NAMES" => labels = c[1..].iter().map(|s| s.to_string()).collect(),
            "NO_OF_FRAMES" => check_count(c.get(1).copied(), *line)?,
            _ => {}
        }
    }
    let rate = rate.ok_or_else(|| Error::new("the TSV header has no FREQUENCY > 0").at(1, Some(1)))?;
    let m = label.indices(&labels)?;
    let mut rows = &lines[start..];
    let (time, first) = match rows.first().map(|(_, r)| cells(r, '\t')) {
        // A header line: Frame, Time, then NAME X/Y/Z.
        Some(h) if h.first().is_some_and(|c| c.eq_ignore_ascii_case("frame")) => {
            rows = &rows[1..];
            (h.iter().position(|c| c.eq_ignore_ascii_case("time")), 2)
        }
        Some(r) if r.len() == 3 * labels.len() + 2 => (Some(1), 2),
        _ => (None, 0),
    };
    let xyz = m.iter().map(|&m| first + 3 * m).collect();
    let tracks = Columns { time, xyz, scale: 1.0, rate, delimiter: '\t' }.read(rows)?;
    Ok(named(tracks, &labels, &m, "mm", "Qualisys TSV"))
}

/// Vicon Nexus CSV: `Trajectories`, the rate, the marker names (`Subject:NAME`
/// above each X column), `Frame,Sub Frame,X,Y,Z,...`, the units row, then
/// the frames until the next section (a line that does not start with a number).
fn read_vicon(text: &str, label: &Pick<'_>) -> Result<Vec<MarkerTrack>> {
    let lines = lines_of(text);
    if lines.len() < 6 {
        return Err(Error::new("a Vicon CSV needs 5 header lines and data").at(lines.len().max(1), Some(1)));
    }
    let rate = cells(lines[1].1, ',').first().and_then(|v| v.parse::<f64>().ok()).filter(|r| r.is_finite() && *r > 0.0);
    let rate = rate.ok_or_else(|| Error::new("the second line is not the rate in Hz").at(lines[1].0, Some(1)))?;
    let names = cells(lines[2].1, ',');
    let columns: Vec<(usize, String)> =
        names.iter().enumerate().filter(|(_, n)| !n.is_empty()).map(|(k, n)| (k, without_subject(n))).collect();
    let labels: Vec<String> = columns.iter().map(|(_, n)| n.clone()).collect();
    let m = label.indices(&labels).map_err(|e| e.at(lines[2].0, Some(1)))?;
    let first = m.first().map_or(0, |&m| columns[m].0);
    let units = cells(lines[4].1, ',').get(first).map_or("mm", |u| u).to_string();
    let scale = unit_scale(&units).map_err(|e| e.at(lines[4].0, Some(1)))?;
    let data = &lines[5..];
    let end = data.iter().position(|(_, l)| cells(l, ',').first().is_none_or(|c| c.parse::<f64>().is_err()));
    let rows = &data[..end.unwrap_or(data.len())];
    let xyz = m.iter().map(|&m| columns[m].0).collect();
    let tracks = Columns { time: None, xyz, scale, rate, delimiter: ',' }.read(rows)?;
    Ok(named(tracks, &labels, &m, &units, "Vicon CSV"))
}

/// NO_OF_FRAMES within MAX_FRAMES, before the data are read.
fn check_count(value: Option<&str>, line: usize) -> Result<()> {
    match value.and_then(|v| v.parse::<usize>().ok()) {
        Some(n) if n > MAX_FRAMES => {
            Err(Error::new(format!("NO_OF_FRAMES is {n}; the limit is {MAX_FRAMES} (MAX_FRAMES)")).at(line, Some(1)))
        }
        _ => Ok(()),
    }
}

/// A generic table: a header row with a time column (`time`, `t`, `time (s)`)
/// and `LABEL X`, `LABEL Y`, `LABEL Z` (or `LABEL_X`, `LABEL.X`, `LABEL:X`),
/// comma- or tab-separated, mm unless a `# units: m` comment says otherwise.
fn read_table(text: &str, pick: &Pick<'_>) -> Result<Vec<MarkerTrack>> {
    let lines = lines_of(text);
    let (line, header) =
        *lines.first().ok_or_else(|| Error::new("empty file: expected a header row").at(1, Some(1)))?;
    let delimiter = if header.contains('\t') { '\t' } else { ',' };
    let original: Vec<&str> = cells(header, delimiter);
    let names: Vec<String> = original.iter().map(|s| s.to_ascii_lowercase()).collect();
    let time = names.iter().position(|n| super::text::is_time_column(n));
    let time =
        time.ok_or_else(|| Error::new(format!("no time column (found: {})", names.join(", "))).at(line, Some(1)))?;
    // The labels as the header spells them, each once.
    let mut labels: Vec<String> = Vec::new();
    for (k, n) in names.iter().enumerate() {
        if let Some((l, _)) = marker_axis(n) {
            let spelled = original[k][..l.len()].to_string();
            if !labels.iter().any(|x| x.eq_ignore_ascii_case(&spelled)) {
                labels.push(spelled);
            }
        }
    }
    let m = pick.indices(&labels).map_err(|e| e.at(line, Some(1)))?;
    let mut xyz = Vec::with_capacity(m.len());
    for &k in &m {
        let want = labels[k].to_ascii_lowercase();
        let axis = |a: char| names.iter().position(|n| marker_axis(n) == Some((want.as_str(), a)));
        match (axis('x'), axis('y'), axis('z')) {
            (Some(x), Some(y), Some(z)) if y == x + 1 && z == x + 2 => xyz.push(x),
            _ => {
                let msg = format!("marker `{}` needs adjacent X, Y and Z columns", labels[k]);
                return Err(Error::new(msg).at(line, Some(1)));
            }
        }
    }
    let units = text
        .lines()
        .take_while(|l| l.starts_with('#'))
        .find_map(|l| l.trim_start_matches('#').trim().strip_prefix("units:").map(|u| u.trim().to_string()));
    let scale = unit_scale(units.as_deref().unwrap_or("mm")).map_err(|e| e.at(1, Some(1)))?;
    let rows = &lines[1..];
    let mut tracks = Columns { time: Some(time), xyz, scale, rate: 0.0, delimiter }.read(rows)?;
    let times = tracks.first().map_or(&[][..], |t| &t.times[..]);
    let rate = super::text::rate_of(times).ok_or_else(|| Error::new("fewer than two frames").at(line, Some(1)))?;
    for t in &mut tracks {
        t.rate_hz = rate;
    }
    Ok(named(tracks, &labels, &m, units.as_deref().unwrap_or("mm"), "CSV"))
}

/// `fingertip x` -> ("fingertip", 'x'); also `_x`, `.x`, `:x`.
fn marker_axis(name: &str) -> Option<(&str, char)> {
    let axis = name.chars().last()?;
    if !matches!(axis, 'x' | 'y' | 'z') || name.len() < 3 {
        return None;
    }
    let stem = &name[..name.len() - 1];
    let label = stem.strip_suffix([' ', '_', '.', ':'])?.trim();
    (!label.is_empty()).then_some((label, axis))
}

/// A label without the subject prefix Vicon and TRC exports give it
/// (`Subject:NAME`), spaces kept.
fn without_subject(label: &str) -> String {
    label.rsplit(':').next().unwrap_or(label).trim().to_string()
}

/// The tracks read, with their labels, units and format.
fn named(
    tracks: Vec<MarkerTrack>,
    labels: &[String],
    m: &[usize],
    units: &str,
    format: &'static str,
) -> Vec<MarkerTrack> {
    tracks
        .into_iter()
        .zip(m)
        .map(|(t, &k)| MarkerTrack { label: labels[k].clone(), units: units.to_string(), format, ..t })
        .collect()
}

/// Where the picked markers' numbers are in each data row.
struct Columns {
    time: Option<usize>,
    /// Each marker's X column.
    xyz: Vec<usize>,
    /// mm per file unit.
    scale: f64,
    rate: f64,
    delimiter: char,
}

impl Columns {
    /// The frames of `rows`, one track per marker: a cell empty or NaN, or
    /// all three exactly zero (counted), is a gap; other text, or time not
    /// increasing, is an error at its line and column.
    fn read(&self, rows: &[(usize, &str)]) -> Result<Vec<MarkerTrack>> {
        let mut times = Vec::with_capacity(rows.len());
        let mut positions: Vec<Vec<Option<Vector3<f64>>>> = vec![Vec::with_capacity(rows.len()); self.xyz.len()];
        let mut zeros = vec![0usize; self.xyz.len()];
        for &(line, raw) in rows {
            if times.len() == MAX_FRAMES {
                return Err(Error::new(format!("more than {MAX_FRAMES} frames (MAX_FRAMES)")).at(line, Some(1)));
            }
            let c = cells(raw, self.delimiter);
            let at = |k: usize| super::text::column_of(raw, self.delimiter, k);
            let value = |k: usize| {
                number_or_gap(c.get(k).copied().unwrap_or("")).map_err(|m| Error::new(m).at(line, Some(at(k))))
            };
            let t = match self.time {
                Some(k) => value(k)?.ok_or_else(|| Error::new("empty time").at(line, Some(at(k))))?,
                None => times.len() as f64 / self.rate,
            };
            if times.last().is_some_and(|&last| t <= last) {
                return Err(
                    Error::new(format!("time {t} s does not increase")).at(line, Some(at(self.time.unwrap_or(0))))
                );
            }
            for (m, &x0) in self.xyz.iter().enumerate() {
                let p = match (value(x0)?, value(x0 + 1)?, value(x0 + 2)?) {
                    (Some(x), Some(y), Some(z)) if (x, y, z) == (0.0, 0.0, 0.0) => {
                        zeros[m] += 1;
                        None
                    }
                    (Some(x), Some(y), Some(z)) => Some(Vector3::new(x, y, z) * self.scale),
                    _ => None,
                };
                positions[m].push(p);
            }
            times.push(t);
        }
        if times.len() < 2 {
            return Err(Error::new("fewer than two frames").at(rows.first().map_or(1, |r| r.0), Some(1)));
        }
        let track = |(positions, zero_frames)| MarkerTrack {
            label: String::new(),
            rate_hz: self.rate,
            times: times.clone(),
            positions,
            zero_frames,
            frames_claimed: None,
            units: String::new(),
            format: "",
        };
        Ok(positions.into_iter().zip(zeros).map(track).collect())
    }
}
