//! Step, Run and Reset, and the solver's options (method, damping, scaling).

use super::panel::Panel;
use super::session::AppState;
use crate::calibration::{Method, Scaling};

#[derive(Default)]
pub struct SolverControls;

impl Panel for SolverControls {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.horizontal(|ui| {
            let stopped = state.cal.stop_reason().is_some();
            let idle = !stopped && !state.running;
            let step = ui.add_enabled(idle, egui::Button::new("Step")).on_hover_text("Space");
            if state.layout.named("step", step).clicked() {
                state.step();
            }
            let run_label = if state.running { "Running…" } else { "Run" };
            let run = ui.add_enabled(idle, egui::Button::new(run_label)).on_hover_text("R");
            if state.layout.named("run", run).clicked() {
                state.running = true;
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
        let mut options = *state.cal.options();
        egui::Grid::new("solver_options").num_columns(2).show(ui, |ui| {
            ui.label("Method");
            egui::ComboBox::from_id_salt("method").selected_text(options.method.label()).show_ui(ui, |ui| {
                for m in [Method::GaussNewton, Method::LevenbergMarquardt] {
                    ui.selectable_value(&mut options.method, m, m.label());
                }
            });
            ui.end_row();
            if options.method == Method::LevenbergMarquardt {
                ui.label("Damping");
                ui.add(egui::DragValue::new(&mut options.damping).range(0.0..=1e3).speed(1e-4).max_decimals(6))
                    .on_hover_text("initial lambda as a fraction of sigma_1 squared");
                ui.end_row();
            }
            ui.label("Scaling");
            egui::ComboBox::from_id_salt("scaling").selected_text(options.scaling.name()).show_ui(ui, |ui| {
                for s in Scaling::ALL {
                    ui.selectable_value(&mut options.scaling, s, s.name());
                }
            });
            ui.end_row();
        });
        state.set_options(options);
    }
}
