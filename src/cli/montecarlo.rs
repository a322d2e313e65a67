//! `fingercal montecarlo`: robustness over many simulated trials from
//! perturbed initial estimates.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use fingercal::sim::{self, MonteCarloOptions, Noise};
use fingercal::Result;

use super::options::{model_and_truth, non_negative, SolverArgs};
use super::output::{out, print_montecarlo};

#[derive(Args)]
pub struct MonteCarloArgs {
    /// Model JSON whose nominal values are the true chain (default: the index finger, Table 4's values).
    #[arg(long, value_name = "MODEL.json")]
    model: Option<PathBuf>,
    /// Number of simulated trials.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    trials: u64,
    /// Largest relative error of the initial estimate (0.8 = 80 %).
    #[arg(long, default_value_t = 0.8, value_parser = non_negative)]
    init_error: f64,
    #[arg(long, default_value_t = 0.035, value_parser = non_negative)]
    noise_angle: f64,
    #[arg(long, default_value_t = 0.5, value_parser = non_negative)]
    noise_pos: f64,
    #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    poses: u64,
    #[arg(long, default_value_t = 1)]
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
