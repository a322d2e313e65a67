//! Experiment design (section 3.6, Fig. 7): select K poses that maximise an
//! observability index of the scaled D at the initial estimate, see them on
//! the trace and in Fig. 8, and calibrate on them alone.

use super::panel::Panel;
use super::session::AppState;
use crate::calibration::{min_poses, Criterion};

#[derive(Default)]
pub struct SelectPanel;

impl Panel for SelectPanel {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let l = state.cal.identified().len();
        let m = state.trial().len();
        egui::Grid::new("select_poses").num_columns(2).show(ui, |ui| {
            ui.label("Poses K");
            ui.add(egui::DragValue::new(&mut state.select.k).range(min_poses(l)..=m.max(min_poses(l))))
                .on_hover_text(format!("at least {} for {l} parameters (3K >= L)", min_poses(l)));
            ui.end_row();
            ui.label("Criterion");
            super::widgets::choice_combo(ui, "criterion", &mut state.select.criterion, &Criterion::ALL, None);
            ui.end_row();
        });
        ui.horizontal(|ui| {
            let r = ui.button("Select poses").on_hover_text("DETMAX exchange on the scaled D at the initial estimate");
            if state.layout.named("select_poses", r).clicked() {
                state.select_poses();
            }
            let has = state.pose_selection().is_some();
            let r = ui.add_enabled(has, egui::Button::new("Calibrate on selection"));
            if state.layout.named("calibrate_on_selection", r).clicked() {
                state.calibrate_on_selection();
            }
            if ui.add_enabled(has, egui::Button::new("Export")).on_hover_text("the selection JSON").clicked() {
                super::platform::save_text("fingercal-selection.json", state.selection_json());
            }
        });
        if let Some(s) = state.pose_selection() {
            let v = |x: Option<f64>| x.map_or("-".into(), |x| format!("{x:.4}"));
            ui.label(format!(
                "{} of {m} poses: {} {}; random {}-subsets {}, all poses {}",
                s.k,
                s.criterion.name().to_uppercase(),
                v(s.value),
                s.k,
                v(s.random_median),
                v(s.value_all_poses)
            ));
        }
        if state.cal.selection().is_some() {
            ui.horizontal(|ui| {
                ui.weak("Fitting the selection only; the other poses test it.");
                if ui.small_button("Fit all poses").clicked() {
                    state.set_holdout(None);
                }
            });
        }
    }
}
