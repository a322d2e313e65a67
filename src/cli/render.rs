//! `fingercal render`: a screenshot of the whole app for a trial, headlessly.

use std::path::PathBuf;

use clap::Args;

use fingercal::kinematics::Model;
use fingercal::Trial;
use fingercal::{Error, Result};

use super::options::parse_size;

#[derive(Args)]
pub struct RenderArgs {
    /// Trial file (CSV or JSON); may be left out when --state names a built-in trial.
    #[arg(required_unless_present = "state")]
    trial: Option<PathBuf>,
    /// A link's state, as the web app's hash holds it:
    /// "trial=trial2&method=gn&scaling=column&iter=3&lesson=4&sv=12".
    /// trial= names a built-in sample (trial1, trial2, noise_free,
    /// planar_arm_trial); sv=k opens the singular-vector explorer on the
    /// planar set's sigma_k (sv=identified:k for the identified set), held at
    /// the peak of its swing. A bad value is an error.
    #[arg(long, value_name = "STATE")]
    state: Option<String>,
    /// Output PNG.
    #[arg(long, value_name = "SHOT.png")]
    out: PathBuf,
    /// Image size in pixels.
    #[arg(long, default_value = "1280x800", value_parser = parse_size)]
    size: (u32, u32),
    /// Take N calibration steps before the shot (with --state, use iter=N).
    #[arg(long, conflicts_with_all = ["converged", "state"])]
    iterations: Option<usize>,
    /// Run to convergence before the shot.
    #[arg(long)]
    converged: bool,
    /// Light theme instead of dark.
    #[arg(long)]
    light: bool,
}

pub fn run(a: RenderArgs) -> Result<()> {
    let file = match &a.trial {
        Some(path) => {
            let name = path.display().to_string();
            let bytes = fingercal::error::read_file(path, fingercal::limits::MAX_TRIAL_BYTES, "MAX_TRIAL_BYTES")?;
            // Parse first so that a bad file fails before any rendering starts.
            Trial::from_bytes(&bytes, &name, &Model::index_finger())?;
            Some((bytes, name))
        }
        None => None,
    };
    let steps = if a.converged {
        Some(fingercal::app::Steps::Converged)
    } else {
        a.iterations.map(fingercal::app::Steps::Iterations)
    };
    let image = match (&a.state, &file) {
        (Some(state), file) => {
            if file.is_some() && fingercal::app::UrlState::pairs(state).any(|(key, _)| key == "trial") {
                return Err(Error::new("give either a trial file or trial= in --state, not both"));
            }
            let file = file.as_ref().map(|(b, n)| (&b[..], n.as_str()));
            fingercal::app::render_state_screenshot(file, state, a.size, steps, !a.light)?
        }
        (None, Some((bytes, name))) => fingercal::app::render_screenshot(
            bytes,
            name,
            a.size,
            steps.unwrap_or(fingercal::app::Steps::Iterations(0)),
            !a.light,
        )?,
        (None, None) => return Err(Error::new("render needs a trial file or --state")),
    };
    image
        .save(&a.out)
        .map_err(|e| Error::new(format!("cannot write PNG: {e}")).in_file(a.out.display().to_string()))?;
    eprintln!("wrote {}x{} screenshot to {}", a.size.0, a.size.1, a.out.display());
    Ok(())
}
