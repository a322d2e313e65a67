//! `fingercal analyze`: the SVD analysis of a trial's D (rank, model reduction, conditioning).

use clap::Args;

use fingercal::calibration::{analyze, check_problem, ReductionRule};
use fingercal::io::AnalyzeReport;
use fingercal::Result;

use super::import::TrialArgs;
use super::options::choice;
use super::output::{out, print_analysis};

#[derive(Args)]
pub struct AnalyzeArgs {
    #[command(flatten)]
    input: TrialArgs,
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
    let (model, trial, _) = a.input.load()?;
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
