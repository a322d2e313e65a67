//! `fingercal calibrate`: identify a trial's link parameters and report them.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;

use fingercal::calibration::settings as S;
use fingercal::calibration::{Calibration, Holdout, HoldoutBy};
use fingercal::io::{read_selection, residuals_csv, Report, Timing};
use fingercal::Trial;
use fingercal::{Error, Result};

use super::import::TrialArgs;
use super::options::{choice_of, count, number, write_output, SolverArgs};
use super::output::{out, print_report};

#[derive(Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    input: TrialArgs,
    #[command(flatten)]
    solver: SolverArgs,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// Time the solve N times and add best and median times to the report.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=100_000))]
    repeat: Option<u64>,
    /// Write the calibrated model (identified values as nominal) to this JSON file.
    #[arg(long, value_name = "MODEL.json")]
    save_model: Option<PathBuf>,
    /// Write the identified sensor calibration (gain, offset, their standard
    /// errors, the trial) to this JSON file, for `import --sensors`.
    #[arg(long, value_name = "SENSORS.json")]
    write_sensors: Option<PathBuf>,
    #[arg(long = S::HOLDOUT.flag, help = S::HOLDOUT.help, value_name = "FRAC", value_parser = number(&S::HOLDOUT))]
    holdout: Option<f64>,
    #[arg(long = S::HOLDOUT_BY.flag, help = S::HOLDOUT_BY.help, default_value_t = HoldoutBy::Block, value_parser = choice_of::<HoldoutBy>(&S::HOLDOUT_BY), requires = "holdout")]
    holdout_by: HoldoutBy,
    #[arg(long = S::HOLDOUT_SEED.flag, help = S::HOLDOUT_SEED.help, default_value_t = S::HOLDOUT_SEED.count(), value_parser = count(&S::HOLDOUT_SEED), requires = "holdout")]
    seed: u64,
    /// Also report this trial's RMS and VAF at the calibrated parameters (may be repeated).
    #[arg(long, value_name = "TRIAL.csv")]
    validate: Vec<PathBuf>,
    /// Write the per-pose residuals (pose,t,ex,ey,ez,norm,weight,outlier,set) to this CSV ('-' for stdout).
    #[arg(long, value_name = "OUT.csv")]
    residuals: Option<PathBuf>,
    /// Fit only the poses of this selection (`fingercal select -o`); the rest are test poses.
    #[arg(long, value_name = "SELECTION.json", conflicts_with = "holdout")]
    poses_from: Option<PathBuf>,
}

pub fn run(a: CalibrateArgs) -> Result<()> {
    let (model, trial, source) = a.input.load()?;
    // Sensor gains and offsets this trial cannot identify stay fixed, and the report says why.
    let (model, sensor_notes) = fingercal::calibration::fix_unidentifiable_sensors(&model, &trial.inputs);
    let options = a.solver.options();
    let noise = a.solver.noise_model_for(&model, a.input.trial.as_deref())?;
    let mut cal = Calibration::new(model.clone(), trial.clone(), options).map_err(|e| e.in_file(&source))?;
    cal.set_noise_model(noise.clone())?;
    if a.json && a.residuals.as_deref() == Some(Path::new("-")) {
        return Err(Error::new("--json and --residuals - both write to standard output: give --residuals a file"));
    }
    let holdout = a.holdout.map(|f| Holdout::new(f, a.seed).map(|h| h.by(a.holdout_by))).transpose()?;
    cal.set_holdout(holdout).map_err(|e| e.in_file(&source))?;
    let selection = a.poses_from.as_deref().map(|p| read_selection(p, trial.len())).transpose()?;
    if let Some(poses) = &selection {
        cal.set_selection(Some(poses)).map_err(|e| e.in_file(&source))?;
    }
    // Every --validate file parses before the solve: a typo costs nothing.
    let others = a.validate.iter().map(|p| Trial::load(p, &model).map(|t| (p, t))).collect::<Result<Vec<_>>>()?;
    cal.solve();
    let mut report = Report::new(&cal);
    report.warnings.extend(sensor_notes);
    for (path, other) in &others {
        let fit = cal.validate_on(other)?;
        report.add_other_trial(&cal, &path.display().to_string(), fit);
    }
    if let Some(path) = &a.residuals {
        write_output(path, &residuals_csv(&cal))?;
    }
    if let Some(n) = a.repeat {
        let mut times = Vec::with_capacity(n as usize);
        for _ in 0..n {
            let start = Instant::now();
            let mut c = Calibration::new(model.clone(), trial.clone(), options)?;
            c.set_noise_model(noise.clone())?;
            c.set_holdout(holdout)?;
            c.set_selection(selection.as_deref())?;
            c.solve();
            std::hint::black_box(c.parameters());
            times.push(start.elapsed().as_secs_f64());
        }
        report.timing = Timing::of(times);
    }
    if let Some(path) = &a.save_model {
        let calibrated = cal.model().with_nominal(cal.parameters());
        write_output(path, &(calibrated.to_json() + "\n"))?;
    }
    if let Some(path) = &a.write_sensors {
        let mut sensors = fingercal::io::SensorFile::of(&cal)?;
        sensors.trial = source.clone();
        write_output(path, &(sensors.to_json() + "\n"))?;
    }
    if a.json {
        out!("{}", report.to_json());
    } else if a.residuals.as_deref() != Some(Path::new("-")) {
        print_report(&report, &trial);
    }
    Ok(())
}
