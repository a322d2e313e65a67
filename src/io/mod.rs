//! Files: trials in (`impl Trial { load, from_bytes, to_csv }`), reports out (DESIGN §4).

mod report;
mod selection_file;
mod trial_file;

pub use report::{
    residuals_csv, AnalyzeReport, Correlation, HistoryEntry, OtherTrial, ParameterReport, Report, Timing, Tolerances,
    Validation,
};
pub use selection_file::{parse_selection, read_selection};
