use serde::Serialize;

use super::motion::{self, perturb, simulate, CurlOptions, Noise};
use crate::calibration::{Calibration, Estimator, Fit, NoiseModel, Options, StopReason};
use crate::error::{Error, Result};
use crate::kinematics::Model;
use crate::limits::MAX_MONTECARLO_POSES;
use crate::settings::{DefaultValue as D, Range, Setting};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonteCarloOptions {
    pub trials: usize,
    pub init_error: f64,
    pub noise: Noise,
    pub poses: usize,
    pub seed: u64,
    pub solver: Options,
    /// The noise model of the fits (EIV, or least squares' outlier test);
    /// `None`: the simulated noise, `noise`.
    pub fit_noise: Option<Noise>,
}

/// A Monte Carlo run's settings: `fingercal montecarlo`'s flags, the Monte
/// Carlo window, the JS `start_montecarlo` and an exercise's `mc_*` setup.
/// The noise, poses and seed are the simulation's settings.
pub static MONTECARLO_SETTINGS: [&Setting; 6] =
    [&TRIALS, &INIT_ERROR, &motion::NOISE_ANGLE, &motion::NOISE_POS, &motion::POSES, &motion::SEED];

pub static TRIALS: Setting = Setting {
    key: "trials",
    flag: "trials",
    default: D::Count(200),
    range: Range::Count { min: 1, max: crate::limits::MAX_MONTECARLO_TRIALS },
    unit: "",
    help: "Number of simulated trials (trials x poses at most MAX_MONTECARLO_POSES).",
};
pub static INIT_ERROR: Setting = Setting {
    key: "init_error",
    flag: "init-error",
    default: D::Number(0.8),
    range: Range::Number { min: 0.0, min_open: false, max: 1.0, max_open: true },
    unit: "",
    help: "Largest relative error of the initial estimate (0.8 = 80 %): each identified parameter starts at \
           its true value times 1 + u, u uniform in [-e, e].",
};

impl Default for MonteCarloOptions {
    fn default() -> Self {
        MonteCarloOptions {
            trials: TRIALS.count() as usize,
            init_error: INIT_ERROR.number(),
            noise: Noise::PAPER,
            poses: motion::POSES.count() as usize,
            seed: motion::SEED.count(),
            solver: Options::default(),
            fit_noise: None,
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
        if self.solver.estimator == Estimator::ErrorsInVariables {
            self.noise_model(model).check(model).map_err(|e| {
                Error::new(format!("an errors-in-variables Monte Carlo needs a noise model: {}", e.message))
            })?;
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

    /// The noise model the fits are given: `fit_noise`, else the simulated noise.
    pub fn noise_model(&self, model: &Model) -> NoiseModel {
        let n = self.fit_noise.unwrap_or(self.noise);
        NoiseModel::uniform(model, n.angle_rad, n.position_mm)
    }
}

/// Bins of a histogram over [lo, hi]; `counts` sums to the values binned.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Histogram {
    pub lo: f64,
    pub hi: f64,
    pub counts: Vec<usize>,
}

/// Bins of the parameter-error histograms.
pub const HISTOGRAM_BINS: usize = 21;

impl Histogram {
    /// `bins` equal bins over the range of `values` (a value on `hi` goes in
    /// the last bin); `None` for no finite values.
    pub fn of(values: &[f64], bins: usize) -> Option<Histogram> {
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if finite.is_empty() || bins == 0 {
            return None;
        }
        // One value (or all equal): one bin around it.
        let (lo, hi) =
            if hi > lo { (lo, hi) } else { (lo - 0.5 * lo.abs().max(1e-12), hi + 0.5 * hi.abs().max(1e-12)) };
        let mut counts = vec![0; bins];
        for v in finite {
            let k = (((v - lo) / (hi - lo)) * bins as f64).floor() as usize;
            counts[k.min(bins - 1)] += 1;
        }
        Some(Histogram { lo, hi, counts })
    }
}

/// The error of one identified parameter against the truth, over the
/// converged trials; `null` when no trial converged.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterError {
    /// Mean |identified - truth| over the converged trials.
    pub mean_abs_error: Option<f64>,
    /// Standard deviation of (identified - truth) over the converged trials.
    pub std_error: Option<f64>,
    /// Mean of (identified - truth): the bias.
    pub mean_error: Option<f64>,
    /// Mean of the standard errors the calibrations reported: their own
    /// claim, to set beside `std_error`, the spread they really have.
    pub mean_reported_std_error: Option<f64>,
    /// Of (identified - truth) over the converged trials.
    pub histogram: Option<Histogram>,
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
    /// How many trials took each number of iterations (every trial); sums to `trials`.
    pub iterations_histogram: std::collections::BTreeMap<usize, usize>,
    pub parameters: std::collections::BTreeMap<String, ParameterError>,
    /// Why values are null, if any are.
    pub warnings: Vec<String>,
    #[serde(skip)]
    pub order: Vec<String>,
    /// Each trial's outcome (`montecarlo --raw`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub raw: Option<Vec<Outcome>>,
}

/// One simulated trial's calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    pub trial: usize,
    pub converged: bool,
    /// The stop reason's name, or why the trial did not run.
    pub reason: &'static str,
    pub iterations: usize,
    /// identified - truth, per identified parameter.
    pub errors: Vec<f64>,
    /// The standard errors the calibration reported (`None` where undefined).
    pub reported_std_errors: Vec<Option<f64>>,
}

fn one_trial(model: &Model, truth: &[f64], opts: &MonteCarloOptions, i: usize) -> Outcome {
    let failed = |reason| Outcome {
        trial: i,
        converged: false,
        reason,
        iterations: 0,
        errors: vec![],
        reported_std_errors: vec![],
    };
    let seed = opts.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(i as u64);
    let curl = CurlOptions { poses: opts.poses, ..CurlOptions::default() };
    let inputs = super::motion::curl_inputs(model, &curl);
    let trial = simulate(model, truth, &inputs, curl.rate_hz, opts.noise, seed);
    let identified = model.identified();
    let initial = perturb(truth, &identified, opts.init_error, seed ^ 0xdead_beef);
    let eiv = opts.solver.estimator == Estimator::ErrorsInVariables;
    let noise = (eiv || opts.fit_noise.is_some()).then(|| opts.noise_model(model));
    // The global minimum's cost can be no larger than the cost at the true
    // parameters (and, for errors in variables, the true inputs).
    let floor = match (&noise, eiv) {
        (Some(n), true) => eiv_cost_at_truth(model, truth, &inputs, &trial, n),
        _ => Fit::new(model, truth, &trial).cost(),
    };
    let Ok(mut cal) = Calibration::with_initial(model.clone(), trial, opts.solver, initial) else {
        return failed("not_started");
    };
    if cal.set_noise_model(noise).is_err() {
        return failed("not_started");
    }
    let reason = cal.solve();
    // Converged means: the solver says so (a stall is not convergence), and it
    // found the global minimum.
    let global = cal.fit().cost() <= floor * (1.0 + 1e-9) + 1e-9;
    let converged = reason == StopReason::Converged && global;
    let reason = if reason == StopReason::Converged && !global { "local_minimum" } else { reason.name() };
    let errors = identified.iter().map(|&j| cal.parameters()[j] - truth[j]).collect();
    let reported_std_errors = identified.iter().map(|&j| cal.statistics().std_errors[j]).collect();
    Outcome { trial: i, converged, reason, iterations: cal.iterations(), errors, reported_std_errors }
}

/// The errors-in-variables cost (twice `Fit::cost`) at the true parameters
/// and the true inputs `inputs`.
fn eiv_cost_at_truth(model: &Model, truth: &[f64], inputs: &[f64], trial: &crate::Trial, noise: &NoiseModel) -> f64 {
    let k = model.n_inputs();
    let st2 = noise.position_mm.powi(2);
    let predicted = model.endpoints(truth, inputs);
    let mut cost = 0.0;
    for (p, (y, f)) in trial.measured.iter().zip(&predicted).enumerate() {
        cost += (y - f).norm_squared() / st2;
        for (i, s) in noise.input_rad.iter().enumerate().filter(|(_, s)| **s > 0.0) {
            cost += (trial.inputs[p * k + i] - inputs[p * k + i]).powi(2) / (s * s);
        }
    }
    0.5 * cost
}

/// A Monte Carlo run that can be advanced a few trials at a time (the app:
/// chunks across frames on the web, so the page never freezes) and cancelled.
pub struct MonteCarloRun {
    model: Model,
    truth: Vec<f64>,
    opts: MonteCarloOptions,
    outcomes: Vec<Outcome>,
}

impl MonteCarloRun {
    /// Checks the options (`MonteCarloOptions::check`) and prepares the run.
    pub fn new(model: &Model, truth: &[f64], opts: MonteCarloOptions) -> Result<MonteCarloRun> {
        opts.check(model)?;
        if truth.len() != model.n_parameters() {
            return Err(Error::new("the true finger needs one value per model parameter"));
        }
        Ok(MonteCarloRun {
            model: model.clone(),
            truth: truth.to_vec(),
            opts,
            outcomes: Vec::with_capacity(opts.trials),
        })
    }

    /// Runs up to `n` more trials (in parallel natively); returns whether the run is complete.
    pub fn run_chunk(&mut self, n: usize) -> bool {
        let start = self.outcomes.len();
        let end = (start + n).min(self.opts.trials);
        let (model, truth, opts) = (&self.model, &self.truth, &self.opts);
        #[cfg(not(target_arch = "wasm32"))]
        {
            use rayon::prelude::*;
            let more: Vec<Outcome> = (start..end).into_par_iter().map(|i| one_trial(model, truth, opts, i)).collect();
            self.outcomes.extend(more);
        }
        #[cfg(target_arch = "wasm32")]
        self.outcomes.extend((start..end).map(|i| one_trial(model, truth, opts, i)));
        self.is_done()
    }

    pub fn done(&self) -> usize {
        self.outcomes.len()
    }
    pub fn total(&self) -> usize {
        self.opts.trials
    }
    pub fn is_done(&self) -> bool {
        self.outcomes.len() >= self.opts.trials
    }
    pub fn options(&self) -> &MonteCarloOptions {
        &self.opts
    }

    /// The summary of the trials run so far.
    pub fn summary(&self) -> MonteCarlo {
        summarise(&self.model, &self.outcomes)
    }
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

    // Every outcome is kept: `montecarlo --raw` prints them, the rest drop them.
    let mut mc = summarise(model, &outcomes);
    mc.raw = Some(outcomes);
    mc
}

fn summarise(model: &Model, outcomes: &[Outcome]) -> MonteCarlo {
    let identified = model.identified();
    let ok: Vec<&Outcome> = outcomes.iter().filter(|o| o.converged).collect();
    let converged = ok.len();
    let mut not_converged = std::collections::BTreeMap::new();
    for o in outcomes.iter().filter(|o| !o.converged) {
        *not_converged.entry(o.reason.to_string()).or_insert(0) += 1;
    }
    let mut iterations_histogram = std::collections::BTreeMap::new();
    for o in outcomes {
        *iterations_histogram.entry(o.iterations).or_insert(0) += 1;
    }
    let mut warnings = Vec::new();
    if converged == 0 {
        warnings.push("no trial converged: the parameter errors are null".to_string());
    }
    let mut parameters = std::collections::BTreeMap::new();
    let mut order = Vec::new();
    for (c, &j) in identified.iter().enumerate() {
        let errs: Vec<f64> = ok.iter().map(|o| o.errors[c]).collect();
        let reported: Vec<f64> = ok.iter().filter_map(|o| o.reported_std_errors[c]).collect();
        let name = model.parameter_name(j).to_string();
        order.push(name.clone());
        let n = errs.len() as f64;
        let mean = (!errs.is_empty()).then(|| errs.iter().sum::<f64>() / n);
        let error = ParameterError {
            mean_abs_error: mean.map(|_| errs.iter().map(|e| e.abs()).sum::<f64>() / n),
            std_error: mean.map(|m| (errs.iter().map(|e| (e - m).powi(2)).sum::<f64>() / n).sqrt()),
            mean_error: mean,
            mean_reported_std_error: (!reported.is_empty())
                .then(|| reported.iter().sum::<f64>() / reported.len() as f64),
            histogram: Histogram::of(&errs, HISTOGRAM_BINS),
        };
        parameters.insert(name, error);
    }
    let trials = outcomes.len();
    MonteCarlo {
        trials,
        converged,
        convergence_rate: if trials > 0 { converged as f64 / trials as f64 } else { 0.0 },
        mean_iterations: (trials > 0)
            .then(|| outcomes.iter().map(|o| o.iterations as f64).sum::<f64>() / trials as f64),
        not_converged,
        iterations_histogram,
        parameters,
        warnings,
        order,
        raw: None,
    }
}
