//! Simulate a trial of the Table 4 finger (section 3.6).

use super::panel::Panel;
use super::state::AppState;

#[derive(Default)]
pub struct SimulatePanel;

impl Panel for SimulatePanel {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let s = &mut state.simulate;
        egui::Grid::new("simulate").num_columns(2).show(ui, |ui| {
            ui.label("Poses");
            ui.add(egui::DragValue::new(&mut s.poses).range(10..=crate::limits::MAX_POSES));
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
    }
}
