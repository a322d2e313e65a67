use serde::Serialize;

use super::motion::{perturb, simulate, CurlOptions, Noise};
use crate::calibration::{Calibration, Fit, Options, StopReason};
use crate::error::{Error, Result};
use crate::kinematics::Model;
use crate::limits::MAX_MONTECARLO_POSES;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonteCarloOptions {
    pub trials: usize,
    pub init_error: f64,
    pub noise: Noise,
    pub poses: usize,
    pub seed: u64,
    pub solver: Options,
}

impl Default for MonteCarloOptions {
    fn default() -> Self {
        MonteCarloOptions {
            trials: 100,
            init_error: 0.8,
            noise: Noise::PAPER,
            poses: 500,
            seed: 1,
            solver: Options::default(),
        }
    }
}

impl MonteCarloOptions {
    /// The limits of a run: enough poses for the identified parameters, and
    /// trials x poses within `MAX_MONTECARLO_POSES`.
    pub fn check(&self, model: &Model) -> Result<()> {
        if self.trials == 0 {
            return Err(Error::new("a Monte Carlo run needs at least one trial"));
        }
        let n = model.identified().len();
        if 3 * self.poses <= n {
            return Err(Error::new(format!(
                "{} poses give {} equations, too few for the {n} identified parameters",
                self.poses,
                3 * self.poses
            )));
        }
        let total = (self.trials as u64).saturating_mul(self.poses as u64);
        if total > MAX_MONTECARLO_POSES {
            return Err(Error::new(format!(
                "{} trials x {} poses = {total} simulated poses; the limit is {MAX_MONTECARLO_POSES} (MAX_MONTECARLO_POSES)",
                self.trials, self.poses
            )));
        }
        Ok(())
    }
}

/// The error of one identified parameter against the truth, over the
/// converged trials; `null` when no trial converged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ParameterError {
    /// Mean |identified - truth| over the converged trials.
    pub mean_abs_error: Option<f64>,
    /// Standard deviation of (identified - truth) over the converged trials.
    pub std_error: Option<f64>,
}

/// `montecarlo --json` (DESIGN §4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarlo {
    pub trials: usize,
    pub converged: usize,
    pub convergence_rate: f64,
    pub mean_iterations: Option<f64>,
    /// Trials that stopped for another reason than convergence, by reason.
    pub not_converged: std::collections::BTreeMap<String, usize>,
    pub parameters: std::collections::BTreeMap<String, ParameterError>,
    /// Why values are null, if any are.
    pub warnings: Vec<String>,
    #[serde(skip)]
    pub order: Vec<String>,
}

struct Outcome {
    converged: bool,
    /// The stop reason's name, or why the trial did not run.
    reason: &'static str,
    iterations: usize,
    error: Vec<f64>,
}

fn one_trial(model: &Model, truth: &[f64], opts: &MonteCarloOptions, i: usize) -> Outcome {
    let seed = opts.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(i as u64);
    let curl = CurlOptions { poses: opts.poses, ..CurlOptions::default() };
    let inputs = super::motion::curl_inputs(model, &curl);
    let trial = simulate(model, truth, &inputs, curl.rate_hz, opts.noise, seed);
    let identified = model.identified();
    let initial = perturb(truth, &identified, opts.init_error, seed ^ 0xdead_beef);
    let floor = Fit::new(model, truth, &trial).rms_mm;
    let Ok(mut cal) = Calibration::with_initial(model.clone(), trial, opts.solver, initial) else {
        return Outcome { converged: false, reason: "not_started", iterations: 0, error: vec![] };
    };
    let reason = cal.solve();
    // Converged means: the solver says so (a stall is not convergence), and it
    // found the global minimum, whose RMS can be no larger than the RMS at the
    // true parameters.
    let global = cal.fit().rms_mm <= floor * (1.0 + 1e-9) + 1e-9;
    let converged = reason == StopReason::Converged && global;
    let reason = if reason == StopReason::Converged && !global { "local_minimum" } else { reason.name() };
    let error = identified.iter().map(|&j| cal.parameters()[j] - truth[j]).collect();
    Outcome { converged, reason, iterations: cal.iterations(), error }
}

/// Calibrates `opts.trials` simulated curl trials of the finger `truth`, each
/// with fresh noise and a fresh perturbed initial estimate. `progress` is
/// called once per finished trial.
pub fn montecarlo(model: &Model, truth: &[f64], opts: &MonteCarloOptions, progress: &(dyn Fn() + Sync)) -> MonteCarlo {
    let run = |i: usize| {
        let o = one_trial(model, truth, opts, i);
        progress();
        o
    };
    #[cfg(not(target_arch = "wasm32"))]
    let outcomes: Vec<Outcome> = {
        use rayon::prelude::*;
        (0..opts.trials).into_par_iter().map(run).collect()
    };
    #[cfg(target_arch = "wasm32")]
    let outcomes: Vec<Outcome> = (0..opts.trials).map(run).collect();

    let identified = model.identified();
    let ok: Vec<&Outcome> = outcomes.iter().filter(|o| o.converged).collect();
    let converged = ok.len();
    let mut not_converged = std::collections::BTreeMap::new();
    for o in outcomes.iter().filter(|o| !o.converged) {
        *not_converged.entry(o.reason.to_string()).or_insert(0) += 1;
    }
    let mut warnings = Vec::new();
    if converged == 0 {
        warnings.push("no trial converged: the parameter errors are null".to_string());
    }
    let mut parameters = std::collections::BTreeMap::new();
    let mut order = Vec::new();
    for (c, &j) in identified.iter().enumerate() {
        let errs: Vec<f64> = ok.iter().map(|o| o.error[c]).collect();
        let name = model.parameters()[j].name.clone();
        order.push(name.clone());
        let error = if errs.is_empty() {
            ParameterError { mean_abs_error: None, std_error: None }
        } else {
            let n = errs.len() as f64;
            let mean = errs.iter().sum::<f64>() / n;
            let mean_abs = errs.iter().map(|e| e.abs()).sum::<f64>() / n;
            let var = errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n;
            ParameterError { mean_abs_error: Some(mean_abs), std_error: Some(var.sqrt()) }
        };
        parameters.insert(name, error);
    }
    let trials = opts.trials;
    MonteCarlo {
        trials,
        converged,
        convergence_rate: if trials > 0 { converged as f64 / trials as f64 } else { 0.0 },
        mean_iterations: (trials > 0)
            .then(|| outcomes.iter().map(|o| o.iterations as f64).sum::<f64>() / trials as f64),
        not_converged,
        parameters,
        warnings,
        order,
    }
}
