//! `fingercal montecarlo`: robustness over many simulated trials from
//! perturbed initial estimates.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use fingercal::sim::settings as T;
use fingercal::sim::{self, MonteCarloOptions, Noise};
use fingercal::Result;

use super::options::{count, model_and_truth, number, SolverArgs};
use super::output::{out, print_montecarlo};

#[derive(Args)]
pub struct MonteCarloArgs {
    /// Model JSON whose nominal values are the true chain (default: the index finger, Table 4's values).
    #[arg(long, value_name = "MODEL.json")]
    model: Option<PathBuf>,
    #[arg(long = T::TRIALS.flag, help = T::TRIALS.help, default_value_t = T::TRIALS.count(), value_parser = count(&T::TRIALS))]
    trials: u64,
    #[arg(long = T::INIT_ERROR.flag, help = T::INIT_ERROR.help, default_value_t = T::INIT_ERROR.number(), value_parser = number(&T::INIT_ERROR))]
    init_error: f64,
    #[arg(long = T::NOISE_ANGLE.flag, help = T::NOISE_ANGLE.help, default_value_t = T::NOISE_ANGLE.number(), value_parser = number(&T::NOISE_ANGLE))]
    noise_angle: f64,
    #[arg(long = T::NOISE_POS.flag, help = T::NOISE_POS.help, default_value_t = T::NOISE_POS.number(), value_parser = number(&T::NOISE_POS))]
    noise_pos: f64,
    #[arg(long = T::POSES.flag, help = T::POSES.help, default_value_t = T::POSES.count(), value_parser = count(&T::POSES))]
    poses: u64,
    #[arg(long = T::SEED.flag, help = T::SEED.help, default_value_t = T::SEED.count(), value_parser = count(&T::SEED))]
    seed: u64,
    #[command(flatten)]
    solver: SolverArgs,
    #[arg(long)]
    json: bool,
    /// With --json: every trial's outcome (errors, reported standard errors, iterations, stop reason).
    #[arg(long, requires = "json")]
    raw: bool,
}

pub fn run(a: MonteCarloArgs) -> Result<()> {
    let (model, truth) = model_and_truth(a.model.as_deref())?;
    let noise = Noise { angle_rad: a.noise_angle, position_mm: a.noise_pos };
    // The fits' noise model: the simulated noise unless overridden (to show
    // what a wrong noise model does).
    let fit_noise = match a.solver.noise_scalars()? {
        (None, None) => None,
        (angle, pos) => {
            Some(Noise { angle_rad: angle.unwrap_or(noise.angle_rad), position_mm: pos.unwrap_or(noise.position_mm) })
        }
    };
    let opts = MonteCarloOptions {
        trials: a.trials as usize,
        init_error: a.init_error,
        noise,
        poses: a.poses as usize,
        seed: a.seed,
        solver: a.solver.options(),
        fit_noise,
    };
    opts.check(&model)?;
    let bar = (!a.json && std::io::stderr().is_terminal()).then(|| progress_bar(opts.trials as u64));
    let start = Instant::now();
    let tick = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let mut mc = sim::montecarlo(&model, &truth, &opts, &tick);
    if !a.raw {
        mc.raw = None;
    }
    let elapsed = start.elapsed().as_secs_f64();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if a.json {
        out!("{}", serde_json::to_string_pretty(&mc).unwrap_or_default());
        return Ok(());
    }
    print_montecarlo(&mc, &opts, elapsed);
    Ok(())
}

/// The trials' progress on a terminal's standard error.
fn progress_bar(trials: u64) -> indicatif::ProgressBar {
    let b = indicatif::ProgressBar::new(trials);
    b.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} trials  {elapsed_precise} (eta {eta})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    b
}
