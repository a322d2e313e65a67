//! `fingercal select`: experiment design, the K poses that maximise an
//! observability index of the scaled D.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use fingercal::calibration::{select_for_trial, Criterion, Scaling};
use fingercal::io::SelectionFile;
use fingercal::Result;
use fingercal::Trial;

use super::options::{choice, load_model, write_output};
use super::output::{out, print_selection};

#[derive(Args)]
#[command(after_long_help = SELECT_HELP)]
pub struct SelectArgs {
    /// Trial file (CSV or JSON) whose poses are the candidates.
    trial: PathBuf,
    /// How many poses to select (K, at least ceil(L/3) for L identified parameters).
    #[arg(long, value_name = "K")]
    poses: usize,
    /// The index to maximise: o1 (D-optimal), o2 (1/kappa), o3 (sigma_L), o4 (sigma_L^2/sigma_1), o5.
    #[arg(long, default_value_t = Criterion::O1, value_parser = choice::<Criterion>())]
    criterion: Criterion,
    /// Scaling of D's columns (O1's selection does not depend on it).
    #[arg(long, default_value_t = Scaling::Extremal, value_parser = choice::<Scaling>())]
    scaling: Scaling,
    /// Model JSON (default: the built-in index finger); D is taken at its nominal values.
    #[arg(long, value_name = "MODEL.json")]
    model: Option<PathBuf>,
    /// Seed of the random K-subsets the selection is compared with.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Also write the JSON to this file (for `calibrate --poses-from`).
    #[arg(short, long, value_name = "SELECTION.json")]
    output: Option<PathBuf>,
}

const SELECT_HELP: &str = "D is the identification Jacobian of the identified parameters at the model's nominal \
values (the initial estimate), so selection works before any calibration. O1 is maximised by a DETMAX-style \
exchange: a greedy start adds the pose that multiplies det(D^T D) most, then a selected pose is swapped for an \
outside one while a swap raises it (rank-3 updates of the inverse information matrix, no SVD per candidate). \
O2-O5 start from that selection and swap on their own index. The JSON holds criterion, poses (0-based, \
ascending), value, value_all_poses and random_median (the median over 100 seeded random K-subsets).";

pub fn run(a: SelectArgs) -> Result<()> {
    let model = load_model(a.model.as_deref())?;
    let trial = Trial::load(&a.trial, &model)?;
    let identified = model.identified();
    let start = Instant::now();
    let s = select_for_trial(&model, &model.nominal(), &trial, &identified, a.scaling, a.poses, a.criterion, a.seed)?;
    let elapsed = start.elapsed().as_secs_f64();
    let file = SelectionFile::new(a.trial.display().to_string(), &model, &identified, a.scaling, &s, a.seed);
    let text = file.to_json();
    if let Some(path) = &a.output {
        write_output(path, &(text.clone() + "\n"))?;
    }
    if a.json {
        out!("{text}");
        return Ok(());
    }
    print_selection(&file, &trial, elapsed);
    Ok(())
}
