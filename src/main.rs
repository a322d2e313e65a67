//! `fingercal`: the batch CLI over the engine; with no subcommand it opens the app.

mod cli;

use std::process::ExitCode;

use clap::Parser;

use cli::{Cli, Command};
use fingercal::{Error, Result};

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Some(Command::Simulate(a)) => cli::simulate::run(a),
        Some(Command::Import(a)) => cli::import::run(a),
        Some(Command::Calibrate(a)) => cli::calibrate::run(a),
        Some(Command::Analyze(a)) => cli::analyze::run(a),
        Some(Command::Montecarlo(a)) => cli::montecarlo::run(a),
        Some(Command::Compare(a)) => cli::compare::run(a),
        Some(Command::Select(a)) => cli::select::run(a),
        #[cfg(feature = "app")]
        Some(Command::Render(a)) => cli::render::run(a),
        None => open_app(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(feature = "app")]
fn open_app() -> Result<()> {
    fingercal::app::run_native().map_err(|e| Error::new(format!("could not open the window: {e}")))
}

#[cfg(not(feature = "app"))]
fn open_app() -> Result<()> {
    Err(Error::new("built without the `app` feature: give a subcommand (see `fingercal --help`)"))
}
