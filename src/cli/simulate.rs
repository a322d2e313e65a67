//! `fingercal simulate`: a simulated curl/uncurl trial, written as CSV.

use std::path::{Path, PathBuf};

use clap::Args;

use fingercal::sim::{self, CurlOptions, Noise};
use fingercal::Result;

use super::options::{fraction, model_and_truth, non_negative, positive, write_output};

#[derive(Args)]
pub struct SimulateArgs {
    /// Number of poses.
    #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    poses: u64,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Standard deviation of the glove angle noise, rad.
    #[arg(long, default_value_t = 0.035, value_parser = non_negative)]
    noise_angle: f64,
    /// Standard deviation of the tracker noise, mm.
    #[arg(long, default_value_t = 0.5, value_parser = non_negative)]
    noise_pos: f64,
    /// Model JSON whose nominal values are the true finger (default: Table 4's calibrated values).
    #[arg(long, value_name = "MODEL.json")]
    truth: Option<PathBuf>,
    /// Curl/uncurl cycles over the trial.
    #[arg(long, default_value_t = 5.0, value_parser = positive)]
    cycles: f64,
    /// Couple the DIP to 2/3 of the PIP.
    #[arg(long)]
    coupled_dip: bool,
    /// Random unconstrained poses instead of a curl motion.
    #[arg(long, conflicts_with = "abduction")]
    random: bool,
    /// Add a side-to-side MCP motion of this amplitude (base sensor, rad; e.g. 0.15): m becomes identifiable.
    #[arg(long, default_value_t = 0.0, value_parser = non_negative, value_name = "RAD")]
    abduction: f64,
    /// Sample rate, Hz.
    #[arg(long, default_value_t = 25.0, value_parser = positive)]
    rate: f64,
    /// Displace this fraction of the tracker points by 20-60 mm in random directions (outliers).
    #[arg(long, default_value_t = 0.0, value_parser = fraction, value_name = "FRAC")]
    outliers: f64,
    /// Add a smooth angle-dependent error of this amplitude to each glove reading (rad; section 4.3's Hall
    /// sensors: about 0.035 = 2°): A sin(2π u + 1.1 i), u the true angle's place in its range. No estimator
    /// removes it; the `# truth:` header records it.
    #[arg(long, default_value_t = 0.0, value_parser = non_negative, value_name = "RAD")]
    glove_nonlinearity: f64,
    /// Output CSV ('-' for standard output).
    #[arg(short, long, value_name = "TRIAL.csv")]
    output: PathBuf,
}

pub fn run(a: SimulateArgs) -> Result<()> {
    let (model, truth) = model_and_truth(a.truth.as_deref())?;
    let curl = CurlOptions {
        poses: a.poses as usize,
        cycles: a.cycles,
        coupled_dip: a.coupled_dip,
        rate_hz: a.rate,
        abduction: a.abduction,
        ..CurlOptions::default()
    };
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
        "fingercal simulate: {} {} poses at {} Hz, seed {}\nnoise: glove {} rad, tracker {} mm, {} outliers of 20-60 mm\ntruth: {}",
        trial.len(),
        match (a.random, a.abduction > 0.0) {
            (true, _) => "random".to_string(),
            (false, true) => format!("curl/uncurl with {} rad abduction", a.abduction),
            (false, false) => "curl/uncurl".to_string(),
        },
        curl.rate_hz,
        a.seed,
        a.noise_angle,
        a.noise_pos,
        moved.len(),
        truth_text.join(" ")
    );
    write_output(&a.output, &trial.to_csv(&comment))?;
    if a.output != Path::new("-") {
        eprintln!("wrote {} poses to {}", trial.len(), a.output.display());
    }
    Ok(())
}
