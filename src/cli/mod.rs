//! The batch CLI: a module per subcommand, each with its arguments and its
//! `run`; `options` holds what several share and `output` the text tables.

pub mod analyze;
pub mod calibrate;
pub mod compare;
pub mod import;
pub mod montecarlo;
pub mod options;
pub mod output;
#[cfg(feature = "app")]
pub mod render;
pub mod select;
pub mod simulate;

use clap::{Parser, Subcommand};

/// The hard limits, listed under `fingercal --help`.
static LIMITS_HELP: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| {
    let mut s = String::from("Limits (each exceeded limit is a one-line error naming it):\n");
    for (name, value, what) in fingercal::limits::table() {
        s.push_str(&format!("  {name:<22} {value:>12}  {what}\n"));
    }
    s
});

#[derive(Parser)]
#[command(
    name = "fingercal",
    version,
    about = "Open-loop kinematic calibration of the human index finger.",
    long_about = "Open-loop kinematic calibration of the human index finger.\n\nWith no subcommand, opens the visualiser with a sample trial loaded.",
    after_long_help = LIMITS_HELP.as_str()
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand)]
pub enum Command {
    /// Simulate a curl/uncurl trial of a finger and write it as CSV.
    Simulate(simulate::SimulateArgs),
    /// Make a trial of a lab's marker recording (C3D, TRC, TSV) and glove log: align the clocks, resample.
    Import(import::ImportArgs),
    /// Calibrate a trial: identify the link parameters and print the report.
    Calibrate(calibrate::CalibrateArgs),
    /// SVD analysis: rank, model reduction (Table 3), conditioning against poses (Fig. 7).
    Analyze(analyze::AnalyzeArgs),
    /// Monte Carlo robustness: many simulated trials from perturbed initial estimates.
    Montecarlo(montecarlo::MonteCarloArgs),
    /// Repeatability: calibrate two trials with one model and compare the parameters (Table 4).
    Compare(compare::CompareArgs),
    /// Experiment design: pick K poses that maximise an observability index of the scaled D.
    Select(select::SelectArgs),
    /// Write a screenshot of the whole app for a trial, headlessly.
    #[cfg(feature = "app")]
    Render(render::RenderArgs),
}
