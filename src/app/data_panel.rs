//! Data: sample trials, opening and dropping files, simulation, export.

use std::sync::mpsc::Sender;

use super::platform::{self, Picked};
use super::state::AppState;
use crate::samples::SAMPLES;

pub struct DataPanel {
    pub tx: Sender<Picked>,
}

impl DataPanel {
    pub fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.heading("Data");
        ui.horizontal(|ui| {
            ui.label("Trial:");
            ui.strong(&state.trial_label);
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
            if ui.button("Open CSV/JSON…").clicked() {
                platform::pick_file(self.tx.clone(), ui.ctx().clone());
            }
            ui.weak("or drop a file");
        });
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
        ui.collapsing("Simulate a trial", |ui| {
            let s = &mut state.simulate;
            egui::Grid::new("simulate").num_columns(2).show(ui, |ui| {
                ui.label("Poses");
                ui.add(egui::DragValue::new(&mut s.poses).range(10..=20_000));
                ui.end_row();
                ui.label("Glove noise (rad)");
                ui.add(egui::DragValue::new(&mut s.noise.angle_rad).range(0.0..=0.5).speed(0.001));
                ui.end_row();
                ui.label("Tracker noise (mm)");
                ui.add(egui::DragValue::new(&mut s.noise.position_mm).range(0.0..=20.0).speed(0.01));
                ui.end_row();
                ui.label("Seed");
                ui.add(egui::DragValue::new(&mut s.seed));
                ui.end_row();
                ui.label("Initial error (fraction)");
                ui.add(egui::DragValue::new(&mut s.init_error).range(0.0..=0.9).speed(0.01));
                ui.end_row();
            });
            if ui.button("Simulate").clicked() {
                state.simulate();
            }
        });
        ui.horizontal(|ui| {
            if ui.button("Export report JSON").clicked() {
                platform::save_text("fingercal-report.json", state.report_json());
            }
            if ui.button("Export model JSON").clicked() {
                platform::save_text("fingercal-model.json", state.calibrated_model_json());
            }
        });
    }
}
