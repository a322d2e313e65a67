//! Simulate a trial (section 3.6): every option of `fingercal simulate`, the
//! true finger editable. The initial values of the parameter table stay.

use super::panel::Panel;
use super::session::{AppState, SimulatedMotion};
use super::widgets::setting_drag;
use crate::kinematics::Model;
use crate::sim::settings as T;

#[derive(Default)]
pub struct SimulatePanel;

impl Panel for SimulatePanel {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let s = &mut state.simulate;
        egui::Grid::new("simulate").num_columns(2).show(ui, |ui| {
            ui.label("Motion");
            super::widgets::choice_combo(ui, "motion", &mut s.motion, &SimulatedMotion::ALL, None);
            ui.end_row();
            ui.label("Poses");
            ui.add(setting_drag(&mut s.poses, &T::POSES, 0.0));
            ui.end_row();
            if s.motion != SimulatedMotion::Random {
                ui.label("Cycles");
                ui.add(setting_drag(&mut s.cycles, &T::CYCLES, 200.0).speed(0.1));
                ui.end_row();
                ui.label("Joint range (share)");
                ui.add(setting_drag(&mut s.joint_range, &T::JOINT_RANGE, 1.0).speed(0.01)).on_hover_text(
                    "how far of each joint's full flexion the curl reaches (1: MCP 90°, PIP 100°, DIP 80°)",
                );
                ui.end_row();
                ui.label("Coupled DIP");
                ui.checkbox(&mut s.coupled_dip, "DIP = 2/3 PIP");
                ui.end_row();
            }
            if s.motion == SimulatedMotion::CurlWithAbduction {
                ui.label("Abduction (rad)");
                ui.add(setting_drag(&mut s.abduction, &T::ABDUCTION, 0.35).speed(0.005))
                    .on_hover_text("side-to-side swing of the MCP as the base sensor reads it: m becomes identifiable");
                ui.end_row();
            }
            ui.label("Rate (Hz)");
            ui.add(setting_drag(&mut s.rate_hz, &T::RATE, 1000.0).speed(0.5));
            ui.end_row();
            ui.label("Glove noise (rad)");
            ui.add(setting_drag(&mut s.noise.angle_rad, &T::NOISE_ANGLE, 0.5).speed(0.001));
            ui.end_row();
            ui.label("Tracker noise (mm)");
            ui.add(setting_drag(&mut s.noise.position_mm, &T::NOISE_POS, 20.0).speed(0.01));
            ui.end_row();
            ui.label("Tracker outliers");
            ui.add(setting_drag(&mut s.outliers, &T::OUTLIERS, 0.5).speed(0.005).fixed_decimals(3))
                .on_hover_text("fraction of tracker points displaced by 20-60 mm");
            ui.end_row();
            ui.label("Seed");
            ui.add(egui::DragValue::new(&mut s.seed));
            ui.end_row();
            ui.label("Initial error (fraction)");
            ui.add(setting_drag(&mut s.init_error, &T::SIM_INIT_ERROR, 1.0).speed(0.01))
                .on_hover_text("added to the initial values of the parameter table, which are kept");
            ui.end_row();
        });
        let names: Vec<(String, String)> =
            state.model().parameters().iter().map(|p| (p.name.clone(), p.unit.clone())).collect();
        let s = &mut state.simulate;
        if s.truth.len() != names.len() {
            s.truth = state.cal.model().nominal();
        }
        ui.collapsing("True finger (Table 4's values)", |ui| {
            egui::Grid::new("truth").num_columns(4).show(ui, |ui| {
                for (k, ((name, unit), v)) in names.iter().zip(s.truth.iter_mut()).enumerate() {
                    ui.label(format!("{name} ({unit})"));
                    ui.add(egui::DragValue::new(v).speed(0.01).max_decimals(5));
                    if k % 2 == 1 {
                        ui.end_row();
                    }
                }
            });
            if ui.small_button("Back to Table 4").clicked() && names.len() == Model::index_finger().n_parameters() {
                s.truth = Model::index_finger_truth();
            }
        });
        let r = ui.button("Simulate");
        if state.layout.named("simulate", r).clicked() {
            state.simulate();
        }
    }
}
