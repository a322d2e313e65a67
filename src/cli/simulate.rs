//! `fingercal simulate`: a simulated curl/uncurl trial, written as CSV.

use std::path::{Path, PathBuf};

use clap::Args;

use fingercal::sim::settings as T;
use fingercal::sim::{self, CurlOptions, Noise};
use fingercal::Result;

use super::options::{count, model_and_truth, number, write_output};

#[derive(Args)]
pub struct SimulateArgs {
    #[arg(long = T::POSES.flag, help = T::POSES.help, default_value_t = T::POSES.count(), value_parser = count(&T::POSES))]
    poses: u64,
    #[arg(long = T::SEED.flag, help = T::SEED.help, default_value_t = T::SEED.count(), value_parser = count(&T::SEED))]
    seed: u64,
    #[arg(long = T::NOISE_ANGLE.flag, help = T::NOISE_ANGLE.help, default_value_t = T::NOISE_ANGLE.number(), value_parser = number(&T::NOISE_ANGLE))]
    noise_angle: f64,
    #[arg(long = T::NOISE_POS.flag, help = T::NOISE_POS.help, default_value_t = T::NOISE_POS.number(), value_parser = number(&T::NOISE_POS))]
    noise_pos: f64,
    /// Model JSON whose nominal values are the true finger (default: Table 4's calibrated values).
    #[arg(long, value_name = "MODEL.json")]
    truth: Option<PathBuf>,
    #[arg(long = T::CYCLES.flag, help = T::CYCLES.help, default_value_t = T::CYCLES.number(), value_parser = number(&T::CYCLES))]
    cycles: f64,
    /// Couple the DIP to 2/3 of the PIP.
    #[arg(long)]
    coupled_dip: bool,
    /// Random unconstrained poses instead of a curl motion.
    #[arg(long, conflicts_with = "abduction")]
    random: bool,
    #[arg(long = T::ABDUCTION.flag, help = T::ABDUCTION.help, value_parser = number(&T::ABDUCTION), value_name = "RAD")]
    abduction: Option<f64>,
    #[arg(long = T::RATE.flag, help = T::RATE.help, default_value_t = T::RATE.number(), value_parser = number(&T::RATE))]
    rate: f64,
    #[arg(long = T::OUTLIERS.flag, help = T::OUTLIERS.help, default_value_t = T::OUTLIERS.number(), value_parser = number(&T::OUTLIERS), value_name = "FRAC")]
    outliers: f64,
    #[arg(long = T::GLOVE_NONLINEARITY.flag, help = T::GLOVE_NONLINEARITY.help, default_value_t = T::GLOVE_NONLINEARITY.number(), value_parser = number(&T::GLOVE_NONLINEARITY), value_name = "RAD")]
    glove_nonlinearity: f64,
    #[arg(long = T::JOINT_RANGE.flag, help = T::JOINT_RANGE.help, default_value_t = T::JOINT_RANGE.number(), value_parser = number(&T::JOINT_RANGE), value_name = "SHARE")]
    joint_range: f64,
    /// Output CSV ('-' for standard output).
    #[arg(short, long, value_name = "TRIAL.csv")]
    output: PathBuf,
}

pub fn run(a: SimulateArgs) -> Result<()> {
    let (model, truth) = model_and_truth(a.truth.as_deref())?;
    let abduction = a.abduction.unwrap_or(0.0);
    let curl = CurlOptions {
        poses: a.poses as usize,
        cycles: a.cycles,
        coupled_dip: a.coupled_dip,
        rate_hz: a.rate,
        abduction,
        ..CurlOptions::default()
    }
    .with_joint_range(a.joint_range);
    let inputs = if a.random {
        sim::random_poses(&model, curl.poses, a.seed ^ 0x7261_6e64)
    } else {
        sim::curl_inputs(&model, &curl)
    };
    let noise = Noise { angle_rad: a.noise_angle, position_mm: a.noise_pos };
    let mut trial = sim::simulate(&model, &truth, &inputs, curl.rate_hz, noise, a.seed);
    sim::add_glove_nonlinearity(&mut trial, &model, &inputs, a.glove_nonlinearity);
    let moved = sim::add_outliers(&mut trial, a.outliers, sim::OUTLIER_RANGE_MM, a.seed);
    let mut truth_text: Vec<String> =
        model.parameters().iter().zip(&truth).map(|(p, v)| format!("{}={}", p.name, v)).collect();
    if a.glove_nonlinearity > 0.0 {
        truth_text.push(format!("{}={}", sim::GLOVE_NONLINEARITY_KEY, a.glove_nonlinearity));
    }
    let comment = format!(
        "fingercal simulate: {} {} poses at {} Hz, seed {}\nnoise: glove {} rad, tracker {} mm, {} outliers of {}-{} mm\ntruth: {}",
        trial.len(),
        match (a.random, abduction > 0.0) {
            (true, _) => "random".to_string(),
            (false, true) => format!("curl/uncurl with {abduction} rad abduction"),
            (false, false) => "curl/uncurl".to_string(),
        },
        curl.rate_hz,
        a.seed.to_string() + &if a.joint_range < 1.0 { format!(", to {} of full flexion", a.joint_range) } else { String::new() },
        a.noise_angle,
        a.noise_pos,
        moved.len(),
        sim::OUTLIER_RANGE_MM.0,
        sim::OUTLIER_RANGE_MM.1,
        truth_text.join(" ")
    );
    write_output(&a.output, &trial.to_csv(&comment))?;
    if a.output != Path::new("-") {
        eprintln!("wrote {} poses to {}", trial.len(), a.output.display());
    }
    Ok(())
}
