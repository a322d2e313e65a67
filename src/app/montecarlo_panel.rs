//! Monte Carlo in the app (section 3.6): many simulated trials from perturbed
//! initial estimates, with a progress bar and Cancel. Natively rayon runs it
//! on a worker thread; on the web it runs in chunks across frames, so the
//! page never freezes. The results show each parameter's error distribution
//! and the calibrations' own standard errors beside their real spread.

use egui_plot::{Bar, BarChart, Plot};

use super::panel::Panel;
use super::state::AppState;
use crate::calibration::Options;
use crate::kinematics::Model;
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
}

impl Default for MonteCarloSettings {
    fn default() -> Self {
        MonteCarloSettings { trials: 200, init_error: 0.8, noise: Noise::PAPER, poses: 500, seed: 1 }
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
    pub error: Option<String>,
}

impl MonteCarloState {
    /// Starts a run of the model's identified set, simulating the finger `truth`.
    pub fn start(&mut self, model: &Model, truth: &[f64], solver: Options) {
        let s = self.settings;
        let opts = MonteCarloOptions {
            trials: s.trials,
            init_error: s.init_error,
            noise: s.noise,
            poses: s.poses,
            seed: s.seed,
            solver,
        };
        let run = match MonteCarloRun::new(model, truth, opts) {
            Ok(r) => r,
            Err(e) => {
                self.error = Some(e.to_string());
                return;
            }
        };
        self.error = None;
        self.started_ms = super::now_ms();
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
        let seconds = (super::now_ms() - self.started_ms) / 1e3;
        self.result = Some((run.summary(), seconds, cancelled));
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
                let start = super::now_ms();
                let rest_of_frame = self.last_poll_ms.map_or(0.0, |t| start - t - self.last_budget_ms);
                self.last_poll_ms = Some(start);
                let budget = (2.0 * rest_of_frame).clamp(WEB_BUDGET_MS, WEB_BUDGET_MAX_MS);
                self.last_budget_ms = budget;
                while !run.is_done() && super::now_ms() - start < budget {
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

/// The Monte Carlo window's contents.
#[derive(Default)]
pub struct MonteCarloPanel;

fn histogram(ui: &mut egui::Ui, id: &str, name: &str, h: &crate::sim::Histogram, color: egui::Color32) {
    let width = (h.hi - h.lo) / h.counts.len() as f64;
    let bars: Vec<Bar> = h
        .counts
        .iter()
        .enumerate()
        .map(|(k, &n)| Bar::new(h.lo + (k as f64 + 0.5) * width, n as f64).width(width * 0.95).fill(color))
        .collect();
    Plot::new(id.to_string())
        .height(70.0)
        .width(130.0)
        .show_axes([true, false])
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .show_x(false)
        .show_y(false)
        .show(ui, |p| p.bar_chart(BarChart::new(name.to_string(), bars).color(color)));
}

impl Panel for MonteCarloPanel {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let running = state.montecarlo.running();
        let s = &mut state.montecarlo.settings;
        ui.add_enabled_ui(!running, |ui| {
            egui::Grid::new("mc_settings").num_columns(4).show(ui, |ui| {
                ui.label("Trials");
                ui.add(egui::DragValue::new(&mut s.trials).range(1..=100_000));
                ui.label("Poses");
                ui.add(egui::DragValue::new(&mut s.poses).range(4..=100_000));
                ui.end_row();
                ui.label("Initial error");
                ui.add(egui::DragValue::new(&mut s.init_error).range(0.0..=0.95).speed(0.01));
                ui.label("Seed");
                ui.add(egui::DragValue::new(&mut s.seed));
                ui.end_row();
                ui.label("Glove noise (rad)");
                ui.add(egui::DragValue::new(&mut s.noise.angle_rad).range(0.0..=0.5).speed(0.001));
                ui.label("Tracker noise (mm)");
                ui.add(egui::DragValue::new(&mut s.noise.position_mm).range(0.0..=20.0).speed(0.01));
                ui.end_row();
            });
        });
        ui.horizontal(|ui| {
            if running {
                let (done, total) = state.montecarlo.progress().unwrap_or((0, 1));
                let r = ui.button("Cancel");
                if state.layout.named("mc_cancel", r).clicked() {
                    state.montecarlo.cancel();
                }
                ui.add(
                    egui::ProgressBar::new(done as f32 / total.max(1) as f32)
                        .text(format!("{done} / {total} trials"))
                        .desired_width(260.0),
                );
            } else {
                let r = ui.button("Run Monte Carlo");
                if state.layout.named("mc_run", r).clicked() {
                    let mut model = state.model().clone();
                    model.set_identified(state.cal.identified());
                    let truth = state.simulate.truth.clone();
                    let solver = *state.cal.options();
                    state.montecarlo.start(&model, &truth, solver);
                }
                ui.weak("simulates curl trials of the simulate panel's true finger");
            }
        });
        if let Some(e) = &state.montecarlo.error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        let Some((mc, seconds, cancelled)) = &state.montecarlo.result else { return };
        ui.separator();
        ui.label(format!(
            "{}converged {} of {} ({:.1} %) in {:.2} s; iterations: {}",
            if *cancelled { "cancelled: " } else { "" },
            mc.converged,
            mc.trials,
            100.0 * mc.convergence_rate,
            seconds,
            mc.iterations_histogram.iter().map(|(k, n)| format!("{k}×{n}")).collect::<Vec<_>>().join(" ")
        ));
        for (reason, n) in &mc.not_converged {
            ui.weak(format!("{n} stopped: {}", reason.replace('_', " ")));
        }
        let color = ui.visuals().selection.bg_fill;
        egui::Grid::new("mc_histograms").num_columns(3).show(ui, |ui| {
            for (k, name) in mc.order.iter().enumerate() {
                ui.vertical(|ui| {
                    ui.small(format!("{name}: error against the truth"));
                    match &mc.parameters[name].histogram {
                        Some(h) => histogram(ui, &format!("mc_hist_{name}"), name, h, color),
                        None => {
                            ui.weak("no converged trial");
                        }
                    }
                });
                if k % 3 == 2 {
                    ui.end_row();
                }
            }
        });
        let cell = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.2e}"));
        egui::Grid::new("mc_table").num_columns(5).striped(true).show(ui, |ui| {
            for h in ["parameter", "mean error", "spread (sd)", "reported se", "se / sd"] {
                ui.strong(h);
            }
            ui.end_row();
            for name in &mc.order {
                let p = &mc.parameters[name];
                ui.label(name);
                ui.monospace(cell(p.mean_error));
                ui.monospace(cell(p.std_error));
                ui.monospace(cell(p.mean_reported_std_error));
                let ratio = p.mean_reported_std_error.zip(p.std_error).filter(|(_, sd)| *sd > 0.0).map(|(a, b)| a / b);
                ui.monospace(ratio.map_or("-".into(), |r| format!("{r:.2}")));
                ui.end_row();
            }
        });
        ui.weak("se / sd near 1: the calibrations' standard errors tell the truth about their spread.");
    }
}
