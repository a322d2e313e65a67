//! Simulation (section 3.6): curl/uncurl motions, random poses, seeded noise,
//! perturbed initial estimates and Monte Carlo runs.

mod hand_path;
mod lab;
mod montecarlo;
mod motion;

pub use hand_path::{hand_motion, hand_shape, HAND_LABELS};
pub use lab::{LabSession, LabSessionOptions, MARKER_LABELS};
pub use montecarlo::{
    montecarlo, Histogram, MonteCarlo, MonteCarloOptions, MonteCarloRun, Outcome, ParameterError, HISTOGRAM_BINS,
};
pub use motion::{
    add_glove_nonlinearity, add_outliers, curl_inputs, curl_motion, perturb, random_poses, simulate, CurlOptions,
    Noise, GLOVE_NONLINEARITY_KEY, OUTLIER_RANGE_MM,
};

/// The simulation's and Monte Carlo's settings tables (`crate::settings`).
pub mod settings {
    pub use super::montecarlo::{INIT_ERROR, MONTECARLO_SETTINGS, TRIALS};
    pub use super::motion::{
        ABDUCTION, CYCLES, GLOVE_NONLINEARITY, JOINT_RANGE, NOISE_ANGLE, NOISE_POS, OUTLIERS, POSES, RATE, SEED,
        SIMULATION_SETTINGS, SIM_INIT_ERROR,
    };
}
