//! `fingercal analyze`: the SVD analysis of a trial's D (rank, model reduction, conditioning).

use std::path::PathBuf;

use clap::Args;

use fingercal::calibration::{analyze, check_problem, ReductionRule};
use fingercal::io::AnalyzeReport;
use fingercal::Result;

use super::import::{load_trial, LabArgs};
use super::options::{choice, load_model};
use super::output::{out, print_analysis};

#[derive(Args)]
pub struct AnalyzeArgs {
    /// Trial file (CSV or JSON); or give the lab's pair with --markers, --marker and --glove.
    #[arg(required_unless_present = "markers")]
    trial: Option<PathBuf>,
    #[command(flatten)]
    lab: LabArgs,
    /// Model JSON (default: the built-in index finger).
    #[arg(long, value_name = "MODEL.json")]
    model: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// How model reduction picks what to remove while D is rank deficient:
    /// subset (lowest kappa over the null space's parameter sets) or
    /// null-vector (largest component of the last column of V).
    #[arg(long, default_value_t = ReductionRule::Subset, value_parser = choice::<ReductionRule>())]
    reduction: ReductionRule,
}

pub fn run(a: AnalyzeArgs) -> Result<()> {
    let model = load_model(a.model.as_deref())?;
    let (trial, _) = load_trial(a.trial.as_deref(), &a.lab, &model)?;
    check_problem(&model, &trial, &model.planar_parameters())?;
    let analysis = analyze(&model, &model.nominal(), &trial, a.reduction);
    let names = model.all_parameter_names();
    let r = AnalyzeReport::new(&analysis, &names);
    if a.json {
        out!("{}", r.to_json());
        return Ok(());
    }
    print_analysis(&r, &analysis, a.reduction, &trial);
    Ok(())
}
