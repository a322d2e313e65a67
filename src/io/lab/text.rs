//! What the text readers of lab files share: lines with their numbers,
//! cells, columns for messages, numbers where a gap may be empty.

use crate::error::{Error, Result};

/// The bytes as text: no NUL byte, UTF-8, a BOM dropped.
pub fn text_of(bytes: &[u8]) -> Result<&str> {
    if bytes.is_empty() {
        return Err(Error::new("empty file").at(1, Some(1)));
    }
    if let Some(i) = bytes.iter().position(|&b| b == 0) {
        let line = bytes[..i].iter().filter(|&&b| b == b'\n').count() + 1;
        return Err(Error::new("binary data (a NUL byte) in a text file").at(line, Some(1)));
    }
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count() + 1;
        Error::new("not UTF-8 text").at(line, Some(1))
    })?;
    Ok(text.strip_prefix('\u{feff}').unwrap_or(text))
}

/// The lines that are neither blank nor `#` comments, with their 1-based
/// numbers, CR dropped.
pub fn lines_of(text: &str) -> Vec<(usize, &str)> {
    text.split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .collect()
}

/// The cells of a line, trimmed, quotes around a cell dropped.
pub fn cells(line: &str, delimiter: char) -> Vec<&str> {
    line.split(delimiter).map(|c| c.trim().trim_matches('"').trim()).collect()
}

/// The 1-based character column where cell `k` starts (past the end: the
/// line's end).
pub fn column_of(line: &str, delimiter: char, k: usize) -> usize {
    let mut col = 1;
    let mut seen = 0;
    for ch in line.chars() {
        if seen == k {
            return col;
        }
        if ch == delimiter {
            seen += 1;
        }
        col += 1;
    }
    col
}

/// A cell as a number; empty, `NaN` or `NULL` is a gap (`None`).
pub fn number_or_gap(cell: &str) -> std::result::Result<Option<f64>, String> {
    if cell.is_empty() || cell.eq_ignore_ascii_case("nan") || cell.eq_ignore_ascii_case("null") {
        return Ok(None);
    }
    match cell.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        _ => Err(format!("`{}` is not a number", cell.chars().take(40).collect::<String>())),
    }
}

/// The time column's names, lower case: `t`, `time`, `time_s`, `time (s)`, `timestamp`.
pub fn is_time_column(name: &str) -> bool {
    matches!(name.trim(), "t" | "time" | "time_s" | "time (s)" | "time[s]" | "timestamp" | "seconds")
}

/// The rate of a time axis: one over its median step, a whole number of Hz
/// when it is one but for the rounding of the times written.
pub fn rate_of(times: &[f64]) -> Option<f64> {
    let mut steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    if steps.is_empty() {
        return None;
    }
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    let rate = 1.0 / median;
    let whole = rate.round();
    (median > 0.0).then_some(if (rate - whole).abs() < 1e-6 * rate { whole } else { rate })
}
