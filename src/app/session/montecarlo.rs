//! The app's Monte Carlo job (section 3.6): many simulated trials from perturbed
//! initial estimates, with a progress bar and Cancel. Natively rayon runs it
//! on a worker thread; on the web it runs in chunks across frames, so the
//! page never freezes. The results show each parameter's error distribution
//! and the calibrations' own standard errors beside their real spread.

use super::AppState;
use crate::app::platform::now_ms;
use crate::calibration::{Estimator, Options};
use crate::kinematics::Model;
use crate::settings::Value;
use crate::sim::settings as T;
use crate::sim::{MonteCarlo, MonteCarloOptions, MonteCarloRun, Noise};

/// Wall time the web spends on Monte Carlo trials per frame, ms: at least
/// `WEB_BUDGET_MS` (a 60 Hz frame keeps its pace), or twice what the rest of
/// the frame took when frames are slow to draw (software WebGL draws a few a
/// second, and the trials would otherwise get a sliver of the time), at most
/// `WEB_BUDGET_MAX_MS`.
const WEB_BUDGET_MS: f64 = 12.0;
const WEB_BUDGET_MAX_MS: f64 = 250.0;
/// Trials per chunk of the native worker (progress is reported per chunk).
#[cfg(not(target_arch = "wasm32"))]
const NATIVE_CHUNK: usize = 16;

/// The settings of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonteCarloSettings {
    pub trials: usize,
    pub init_error: f64,
    pub noise: Noise,
    pub poses: usize,
    pub seed: u64,
    /// The fits' estimator (their noise model is the simulated noise).
    pub estimator: Estimator,
}

impl Default for MonteCarloSettings {
    fn default() -> Self {
        MonteCarloSettings {
            trials: T::TRIALS.count() as usize,
            init_error: T::INIT_ERROR.number(),
            noise: Noise { angle_rad: T::NOISE_ANGLE.number(), position_mm: T::NOISE_POS.number() },
            poses: T::POSES.count() as usize,
            seed: T::SEED.count(),
            estimator: Estimator::LeastSquares,
        }
    }
}

impl MonteCarloSettings {
    /// Sets the field of a Monte Carlo setting's key (`MONTECARLO_SETTINGS`),
    /// the value already checked against its range.
    pub fn set(&mut self, key: &str, v: Value) {
        match key {
            "trials" => self.trials = v.count() as usize,
            "init_error" => self.init_error = v.number(),
            "noise_angle" => self.noise.angle_rad = v.number(),
            "noise_pos" => self.noise.position_mm = v.number(),
            "poses" => self.poses = v.count() as usize,
            "seed" => self.seed = v.count(),
            _ => {}
        }
    }

    /// The engine's options for a run of these settings with the app's solver
    /// options (the fits' estimator is these settings' own).
    pub fn options(&self, solver: Options) -> MonteCarloOptions {
        MonteCarloOptions {
            trials: self.trials,
            init_error: self.init_error,
            noise: self.noise,
            poses: self.poses,
            seed: self.seed,
            solver: Options { estimator: self.estimator, ..solver },
            fit_noise: None,
        }
    }
}

enum Job {
    #[cfg(not(target_arch = "wasm32"))]
    Worker {
        progress: std::sync::Arc<std::sync::atomic::AtomicUsize>,
        cancel: std::sync::Arc<std::sync::atomic::AtomicBool>,
        done: std::sync::mpsc::Receiver<MonteCarloRun>,
        total: usize,
    },
    #[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
    Chunked(Box<MonteCarloRun>),
}

/// A run in progress, or the last run's result.
#[derive(Default)]
pub struct MonteCarloState {
    pub settings: MonteCarloSettings,
    pub open: bool,
    job: Option<Job>,
    started_ms: f64,
    /// When `poll` last ran and the budget it spent (the rest of the frame sets the next budget).
    last_poll_ms: Option<f64>,
    last_budget_ms: f64,
    /// The last result, its wall time (s) and whether it was cancelled.
    pub result: Option<(MonteCarlo, f64, bool)>,
    /// The settings of the run in progress (the window's may change meanwhile).
    running_settings: Option<MonteCarloSettings>,
    /// The last complete run of each estimator, with its settings: the
    /// window sets them side by side when they share trials and noise.
    pub by_estimator: Vec<(MonteCarloSettings, MonteCarlo)>,
    pub error: Option<String>,
}

impl MonteCarloState {
    /// Starts a run of the model's identified set, simulating the finger `truth`.
    pub fn start(&mut self, model: &Model, truth: &[f64], solver: Options) {
        let s = self.settings;
        self.running_settings = Some(s);
        let opts = s.options(solver);
        let run = match MonteCarloRun::new(model, truth, opts) {
            Ok(r) => r,
            Err(e) => {
                self.error = Some(e.to_string());
                return;
            }
        };
        self.error = None;
        self.started_ms = now_ms();
        self.last_poll_ms = None;
        #[cfg(not(target_arch = "wasm32"))]
        {
            use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
            let progress = std::sync::Arc::new(AtomicUsize::new(0));
            let cancel = std::sync::Arc::new(AtomicBool::new(false));
            let (tx, done) = std::sync::mpsc::channel();
            let (p, c) = (progress.clone(), cancel.clone());
            let total = run.total();
            std::thread::spawn(move || {
                let mut run = run;
                while !c.load(Ordering::Relaxed) && !run.run_chunk(NATIVE_CHUNK) {
                    p.store(run.done(), Ordering::Relaxed);
                }
                p.store(run.done(), Ordering::Relaxed);
                let _ = tx.send(run);
            });
            self.job = Some(Job::Worker { progress, cancel, done, total });
        }
        #[cfg(target_arch = "wasm32")]
        {
            self.job = Some(Job::Chunked(Box::new(run)));
        }
    }

    pub fn running(&self) -> bool {
        self.job.is_some()
    }

    /// (trials done, trials in all) of the run in progress.
    pub fn progress(&self) -> Option<(usize, usize)> {
        match self.job.as_ref()? {
            #[cfg(not(target_arch = "wasm32"))]
            Job::Worker { progress, total, .. } => Some((progress.load(std::sync::atomic::Ordering::Relaxed), *total)),
            Job::Chunked(run) => Some((run.done(), run.total())),
        }
    }

    /// Stops the run; the trials done so far are summarised.
    pub fn cancel(&mut self) {
        match self.job.take() {
            #[cfg(not(target_arch = "wasm32"))]
            Some(Job::Worker { cancel, done, .. }) => {
                cancel.store(true, std::sync::atomic::Ordering::Relaxed);
                if let Ok(run) = done.recv() {
                    self.finish(&run, true);
                }
            }
            Some(Job::Chunked(run)) => self.finish(&run, true),
            None => {}
        }
    }

    fn finish(&mut self, run: &MonteCarloRun, cancelled: bool) {
        let seconds = (now_ms() - self.started_ms) / 1e3;
        let summary = run.summary();
        if !cancelled {
            let settings = self.running_settings.unwrap_or(self.settings);
            self.by_estimator.retain(|(s, _)| s.estimator != settings.estimator);
            self.by_estimator.push((settings, summary.clone()));
        }
        self.result = Some((summary, seconds, cancelled));
    }

    /// Advances the run (the web: trials for about `WEB_BUDGET_MS`); returns
    /// whether it is still running.
    pub fn poll(&mut self) -> bool {
        match self.job.take() {
            #[cfg(not(target_arch = "wasm32"))]
            Some(Job::Worker { progress, cancel, done, total }) => match done.try_recv() {
                Ok(run) => {
                    self.finish(&run, false);
                    false
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => {
                    self.job = Some(Job::Worker { progress, cancel, done, total });
                    true
                }
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    self.error = Some("the Monte Carlo worker stopped unexpectedly".into());
                    false
                }
            },
            Some(Job::Chunked(mut run)) => {
                let start = now_ms();
                let rest_of_frame = self.last_poll_ms.map_or(0.0, |t| start - t - self.last_budget_ms);
                self.last_poll_ms = Some(start);
                let budget = (2.0 * rest_of_frame).clamp(WEB_BUDGET_MS, WEB_BUDGET_MAX_MS);
                self.last_budget_ms = budget;
                while !run.is_done() && now_ms() - start < budget {
                    run.run_chunk(1);
                }
                if run.is_done() {
                    self.finish(&run, false);
                    false
                } else {
                    self.job = Some(Job::Chunked(run));
                    true
                }
            }
            None => false,
        }
    }

    /// Runs to the end at once (tests and the JS API).
    pub fn run_blocking(&mut self) {
        while self.poll() {
            std::thread::yield_now();
        }
    }
}

/// A session dropped with a run in progress (a teaching session closed)
/// stops its worker instead of leaving it to run on.
impl Drop for MonteCarloState {
    fn drop(&mut self) {
        #[cfg(not(target_arch = "wasm32"))]
        if let Some(Job::Worker { cancel, .. }) = &self.job {
            cancel.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }
}

impl AppState {
    /// Starts a Monte Carlo run of the loaded model's identified set with the
    /// app's solver options, simulating the simulate panel's true finger.
    pub fn start_montecarlo(&mut self) {
        let mut model = self.model().clone();
        model.set_identified(self.cal.identified());
        let truth = self.simulate.truth.clone();
        self.montecarlo.start(&model, &truth, *self.cal.options());
    }
}
