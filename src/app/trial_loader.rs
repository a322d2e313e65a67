//! Data in and out: sample trials, opening and dropping files, the error of a
//! bad file (the data already loaded stays), and export.

use std::sync::mpsc::Sender;

use super::panel::Panel;
use super::platform::{self, PickFor, Picked};
use super::session::AppState;
use crate::samples::SAMPLES;

pub struct TrialLoader {
    pub tx: Sender<Picked>,
}

impl Panel for TrialLoader {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.horizontal(|ui| {
            ui.label("Trial:");
            ui.strong(&state.loaded.label);
        });
        ui.label(format!("{} poses, {:.1} s", state.trial().len(), state.trial().time.last().copied().unwrap_or(0.0)));
        let mut chosen = None;
        egui::ComboBox::from_label("Sample").selected_text("Load a sample…").show_ui(ui, |ui| {
            for (k, s) in SAMPLES.iter().enumerate() {
                if ui.selectable_label(false, s.name).clicked() {
                    chosen = Some(k);
                }
            }
        });
        if let Some(k) = chosen {
            state.load_sample(k);
        }
        ui.horizontal(|ui| {
            let open = ui.button("Open CSV/JSON…");
            if state.layout.named("open_trial", open).clicked() {
                platform::pick_file(self.tx.clone(), ui.ctx().clone(), PickFor::Trial);
            }
            let lab = ui.toggle_value(&mut state.lab.open, "From the lab…");
            state.layout.named("lab_open_window", lab).on_hover_text(
                "a marker file (C3D, TRC, TSV, CSV) and a glove log on their own clocks, aligned into one trial",
            );
        });
        ui.weak("or drop a trial, a model, or a lab's two recordings");
        if let Some(err) = state.error.clone() {
            egui::Frame::new()
                .fill(ui.visuals().error_fg_color.gamma_multiply(0.15))
                .stroke(egui::Stroke::new(1.0, ui.visuals().error_fg_color))
                .inner_margin(6.0)
                .corner_radius(4.0)
                .show(ui, |ui| {
                    ui.colored_label(ui.visuals().error_fg_color, format!("Error: {err}"));
                    ui.weak("The trial and calibration loaded before are unchanged.");
                    if ui.small_button("Dismiss").clicked() {
                        state.error = None;
                    }
                });
        }
        ui.horizontal(|ui| {
            let report = ui.button("Export report JSON");
            if state.layout.named("export_report", report).clicked() {
                platform::save_text("fingercal-report.json", state.report_json());
            }
            let model = ui.button("Export model JSON");
            if state.layout.named("export_model", model).clicked() {
                platform::save_text("fingercal-model.json", state.calibrated_model_json());
            }
        });
    }
}
