//! Files: trials in (`impl Trial { load, from_bytes, to_csv }`), reports out (DESIGN §4).

mod report;
mod trial_file;

pub use report::{AnalyzeReport, Correlation, HistoryEntry, ParameterReport, Report, Timing, Tolerances};
