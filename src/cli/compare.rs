//! `fingercal compare`: repeatability, two trials calibrated with one model (Table 4).

use std::path::{Path, PathBuf};

use clap::Args;

use fingercal::calibration::{compare, Calibration};
use fingercal::Result;
use fingercal::Trial;

use super::import::ModelArg;
use super::options::SolverArgs;
use super::output::{out, print_comparison};

#[derive(Args)]
pub struct CompareArgs {
    /// First trial (CSV or JSON).
    a: PathBuf,
    /// Second trial, calibrated with the same model and options.
    b: PathBuf,
    #[command(flatten)]
    model: ModelArg,
    #[command(flatten)]
    solver: SolverArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(a: CompareArgs) -> Result<()> {
    let model = a.model.load()?;
    let options = a.solver.options();
    let solved = |path: &Path| -> Result<Calibration> {
        let trial = Trial::load(path, &model)?;
        let noise = a.solver.noise_model_for(&model, Some(path))?;
        let mut cal =
            Calibration::new(model.clone(), trial, options).map_err(|e| e.in_file(path.display().to_string()))?;
        cal.set_noise_model(noise)?;
        cal.solve();
        Ok(cal)
    };
    let (ca, cb) = (solved(&a.a)?, solved(&a.b)?);
    let c = compare(&ca, &cb)?;
    if a.json {
        out!("{}", serde_json::to_string_pretty(&c).unwrap_or_default());
        return Ok(());
    }
    print_comparison(&c);
    Ok(())
}
