//! Files: trials in, reports out (DESIGN §4).

mod report;
mod trial;

pub use report::{AnalyzeReport, Correlation, HistoryEntry, ParameterReport, Report, Timing};
pub use trial::{Trial, DEFAULT_RATE_HZ, MAX_TRIAL_BYTES};
