//! The Monte Carlo window (section 3.6): settings, progress with Cancel, and
//! each parameter's error distribution beside the calibrations' own standard
//! errors. The job itself is `session::montecarlo`.

use egui_plot::{Bar, BarChart, Plot};

use super::panel::Panel;
use super::session::{AppState, MonteCarloSettings};
use super::widgets::{choice_combo, setting_drag};
use crate::calibration::Estimator;
use crate::sim::settings as T;
use crate::sim::MonteCarlo;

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
        settings(ui, state);
        controls(ui, state);
        if let Some(e) = &state.montecarlo.error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        // Both estimators' runs first: the comparison the section is about.
        if let [(sa, a), (sb, b)] = &state.montecarlo.by_estimator[..] {
            ui.separator();
            side_by_side(ui, (sa, a), (sb, b));
        }
        if let Some((mc, seconds, cancelled)) = &state.montecarlo.result {
            ui.separator();
            results(ui, mc, *seconds, *cancelled);
        }
    }
}

/// The run's settings, fixed while it runs.
fn settings(ui: &mut egui::Ui, state: &mut AppState) {
    let running = state.montecarlo.running();
    let s = &mut state.montecarlo.settings;
    ui.add_enabled_ui(!running, |ui| {
        egui::Grid::new("mc_settings").num_columns(4).show(ui, |ui| {
            ui.label("Trials");
            ui.add(setting_drag(&mut s.trials, &T::TRIALS, 100_000.0));
            ui.label("Poses");
            ui.add(setting_drag(&mut s.poses, &T::POSES, 100_000.0));
            ui.end_row();
            ui.label("Initial error");
            ui.add(setting_drag(&mut s.init_error, &T::INIT_ERROR, 1.0).speed(0.01));
            ui.label("Seed");
            ui.add(egui::DragValue::new(&mut s.seed));
            ui.end_row();
            ui.label("Glove noise (rad)");
            ui.add(setting_drag(&mut s.noise.angle_rad, &T::NOISE_ANGLE, 0.5).speed(0.001));
            ui.label("Tracker noise (mm)");
            ui.add(setting_drag(&mut s.noise.position_mm, &T::NOISE_POS, 20.0).speed(0.01));
            ui.end_row();
            ui.label("Estimator");
            let combo = choice_combo(ui, "mc_estimator", &mut s.estimator, &Estimator::ALL, None);
            combo.on_hover_text(
                "errors in variables fits with the simulated noise as its noise model; run each estimator once \
                 to see them side by side",
            );
            ui.end_row();
        });
    });
}

/// Run, or Cancel beside the progress of a run.
fn controls(ui: &mut egui::Ui, state: &mut AppState) {
    ui.horizontal(|ui| {
        if state.montecarlo.running() {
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
                state.start_montecarlo();
            }
            ui.weak("simulates curl trials of the simulate panel's true finger");
        }
    });
}

/// The last run: convergence, each parameter's error histogram, and the
/// table of bias, spread and reported standard error.
fn results(ui: &mut egui::Ui, mc: &crate::sim::MonteCarlo, seconds: f64, cancelled: bool) {
    ui.label(format!(
        "{}converged {} of {} ({:.1} %) in {:.2} s; iterations: {}",
        if cancelled { "cancelled: " } else { "" },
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

/// The last run of each estimator: bias, spread and reported standard
/// error per parameter (the table, live). Only when both ran on the
/// same trials: same count, poses, noise, initial error and seed.
fn side_by_side(
    ui: &mut egui::Ui,
    (sa, a): (&MonteCarloSettings, &MonteCarlo),
    (sb, b): (&MonteCarloSettings, &MonteCarlo),
) {
    let same = MonteCarloSettings { estimator: sa.estimator, ..*sb } == *sa;
    if !same {
        ui.weak("Run both estimators with the same settings to set them side by side.");
        return;
    }
    let (a, b, ea, eb) = if sa.estimator == Estimator::LeastSquares {
        (a, b, sa.estimator, sb.estimator)
    } else {
        (b, a, sb.estimator, sa.estimator)
    };
    ui.label(format!("The same {} simulated trials, fitted by each estimator:", sa.trials));
    let cell = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:+.2e}"));
    let ratio = |p: &crate::sim::ParameterError| {
        p.mean_reported_std_error
            .zip(p.std_error)
            .filter(|(_, sd)| *sd > 0.0)
            .map_or("-".into(), |(a, b)| format!("{:.2}", a / b))
    };
    egui::Grid::new("mc_side_by_side").num_columns(7).striped(true).show(ui, |ui| {
        ui.strong("parameter");
        for e in [ea, eb] {
            ui.strong(format!("{} bias", e.name()));
            ui.strong(format!("{} sd", e.name()));
            ui.strong(format!("{} se/sd", e.name()));
        }
        ui.end_row();
        for name in &a.order {
            let (Some(pa), Some(pb)) = (a.parameters.get(name), b.parameters.get(name)) else { continue };
            ui.label(name);
            for p in [pa, pb] {
                ui.monospace(cell(p.mean_error));
                ui.monospace(cell(p.std_error).trim_start_matches('+').to_string());
                ui.monospace(ratio(p));
            }
            ui.end_row();
        }
    });
    ui.weak("bias: mean error against the truth; sd: the spread of the estimates; se/sd: the reported standard errors over that spread.");
}
