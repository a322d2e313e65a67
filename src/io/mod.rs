//! Files: trials in (`impl Trial { load, from_bytes, to_csv }`), reports out (DESIGN §4).

pub mod lab;
mod report;
mod selection_file;
mod sensor_file;
mod trial_file;

pub use report::{
    residuals_csv, AnalyzeReport, Correlation, HistoryEntry, OtherTrial, ParameterReport, Report, Timing, Tolerances,
    Validation,
};
pub use selection_file::{parse_selection, read_selection, SelectionFile};
pub use sensor_file::{Sensor, SensorFile};

/// Whether a file's bytes are a model JSON (an object with `links`) rather than a trial.
pub fn looks_like_model(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(1 << 16)];
    let text = String::from_utf8_lossy(head);
    text.trim_start_matches('\u{feff}').trim_start().starts_with('{') && text.contains("\"links\"")
}
