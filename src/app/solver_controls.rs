//! Step, Run and Reset, and the solver's options (method, damping, scaling,
//! estimator and its noise model).

use super::panel::Panel;
use super::session::AppState;
use super::widgets::{choice_combo, setting_drag};
use crate::calibration::settings as S;
use crate::calibration::{Estimator, Method, NoiseModel, Scaling};

#[derive(Default)]
pub struct SolverControls {
    /// A noise model being typed or dragged: applied (and the solver
    /// restarted) once no field has the focus, not at every keystroke.
    pending_noise: Option<NoiseModel>,
}

impl Panel for SolverControls {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        buttons(ui, state);
        options(ui, state, &mut self.pending_noise);
    }
}

/// Step, Run, Reset, the ghost, and the iteration scrubber.
fn buttons(ui: &mut egui::Ui, state: &mut AppState) {
    ui.horizontal(|ui| {
        let stopped = state.cal.stop_reason().is_some();
        let idle = !stopped && !state.running;
        let step = ui.add_enabled(idle, egui::Button::new("Step")).on_hover_text("Space");
        if state.layout.named("step", step).clicked() {
            state.step();
        }
        // A run takes one iteration a frame; while it runs the button stops it.
        let run_label = if state.running { "Stop" } else { "Run" };
        let run = ui.add_enabled(idle || state.running, egui::Button::new(run_label)).on_hover_text("R");
        if state.layout.named("run", run).clicked() {
            state.running = !state.running;
        }
        if state.running {
            ui.spinner();
        }
        let reset = ui.button("Reset").on_hover_text("Backspace");
        if state.layout.named("reset", reset).clicked() {
            state.reset();
        }
        let keep = ui.button("Keep as ghost").on_hover_text(
            "keep this run's convergence and result; then change the method or scaling and run again to compare",
        );
        if state.layout.named("keep_ghost", keep).clicked() {
            state.keep_as_ghost();
        }
        if state.ghost().is_some() && ui.button("Clear ghost").clicked() {
            state.clear_ghost();
        }
    });
    // Back to any iteration of this run, and forward again.
    let max = state.scrub_max();
    if max > 0 {
        ui.horizontal(|ui| {
            let mut k = state.cal.iterations();
            let r = ui.add(egui::Slider::new(&mut k, 0..=max).text("iteration shown"));
            if state.layout.named("scrubber", r).changed() {
                state.scrub_to(k);
            }
        });
    }
}

/// Method, damping, scaling, estimator, then the noise model.
fn options(ui: &mut egui::Ui, state: &mut AppState, pending: &mut Option<NoiseModel>) {
    let mut options = *state.cal.options();
    let mut toggled = None;
    egui::Grid::new("solver_options").num_columns(2).show(ui, |ui| {
        ui.label("Method");
        choice_combo(ui, "method", &mut options.method, &Method::ALL, None);
        ui.end_row();
        if options.method == Method::LevenbergMarquardt {
            ui.label("Damping");
            ui.add(setting_drag(&mut options.damping, &S::DAMPING, 1e3).speed(1e-4).max_decimals(6))
                .on_hover_text("initial lambda as a fraction of sigma_1 squared");
            ui.end_row();
        }
        ui.label("Scaling");
        choice_combo(ui, "scaling", &mut options.scaling, &Scaling::ALL, None);
        ui.end_row();
        ui.label("Estimator");
        ui.horizontal(|ui| {
            let combo = choice_combo(ui, "estimator", &mut options.estimator, &Estimator::ALL, None);
            state.layout.named("estimator", combo).on_hover_text(
                "least squares takes the glove angles as exact (the paper's method); errors in variables \
                     estimates each pose's true angles too, weighed by the noise model (section 3.6's noise)",
            );
            if options.estimator == Estimator::LeastSquares {
                let mut on = state.cal.given_noise_model().is_some();
                let r = ui.checkbox(&mut on, "noise model").on_hover_text(
                    "tests outliers by each pose's Mahalanobis distance under the noise model, and reports χ²/dof",
                );
                if state.layout.named("noise_model", r).changed() {
                    toggled = Some(on);
                }
            }
        });
        ui.end_row();
    });
    state.set_options(options);
    noise_model(ui, state, toggled, pending);
}

/// The noise model: σ of each glove input and of the tracker. Errors in
/// variables always has one (the paper's until edited); least squares may
/// take one for its outlier test and χ²/dof (`toggled`: its checkbox was
/// just switched).
fn noise_model(ui: &mut egui::Ui, state: &mut AppState, toggled: Option<bool>, pending: &mut Option<NoiseModel>) {
    let mut given = state.cal.given_noise_model().cloned();
    if let Some(on) = toggled {
        given = on.then(|| NoiseModel::paper(state.model()));
        *pending = None;
    }
    let shown = pending.clone().or_else(|| given.clone()).or_else(|| state.cal.noise_model().cloned());
    if let Some(mut noise) = shown {
        let names: Vec<String> = state.model().inputs().iter().map(|i| i.name.clone()).collect();
        let mut editing = false;
        egui::Grid::new("noise_model").num_columns(4).show(ui, |ui| {
            for (k, (name, sigma)) in names.iter().zip(noise.input_rad.iter_mut()).enumerate() {
                ui.label(format!("σ {name}"));
                let r = ui
                    .add(setting_drag(sigma, &S::INPUT_NOISE, 0.5).speed(0.001).max_decimals(4).suffix(" rad"))
                    .on_hover_text("0: the input is taken as exact");
                editing |= r.has_focus() || r.dragged();
                state.layout.record(format!("noise_{name}"), r.rect);
                if k % 2 == 1 {
                    ui.end_row();
                }
            }
            ui.label("σ tracker");
            let r = ui.add(setting_drag(&mut noise.position_mm, &S::POSITION_NOISE, 50.0).speed(0.01).suffix(" mm"));
            editing |= r.has_focus() || r.dragged();
            ui.end_row();
        });
        if editing {
            *pending = Some(noise);
            return;
        }
        *pending = None;
        if Some(&noise) != state.cal.noise_model() {
            given = Some(noise);
        }
    }
    state.set_noise_model(given);
}
