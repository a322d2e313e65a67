//! *Reduce model* and its log (Table 3): each elimination with its condition
//! number and why, then the scaled row. The log belongs to one problem and
//! disappears when the trial, the initial values or the flags change.

use super::panel::Panel;
use super::state::AppState;
use crate::calibration::ReductionRule;

#[derive(Default)]
pub struct ReductionLog;

fn kappa(v: Option<f64>) -> String {
    v.map_or("rank deficient".to_string(), |k| format!("{k:.3e}"))
}

impl Panel for ReductionLog {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.horizontal(|ui| {
            let b = ui.button("Reduce model").on_hover_text(
                "Table 3: from the model's planar start set (the finger's 12) to a full-rank, well-conditioned set",
            );
            if state.layout.named("reduce_model", b).clicked() {
                state.reduce_model();
            }
            egui::ComboBox::from_id_salt("reduction_rule").selected_text(state.reduction_rule.name()).show_ui(
                ui,
                |ui| {
                    for r in ReductionRule::ALL {
                        ui.selectable_value(&mut state.reduction_rule, r, r.name()).on_hover_text(r.describe());
                    }
                },
            );
        });
        let Some(r) = state.reduction() else { return };
        ui.weak(format!("rule: {}", r.rule.describe()));
        egui::Grid::new("reduction").num_columns(3).striped(true).show(ui, |ui| {
            ui.strong("params");
            ui.strong("eliminated");
            ui.strong("κ (unscaled)");
            ui.end_row();
            ui.label(r.start.len().to_string());
            ui.label("");
            ui.label(kappa(r.start_spectrum.condition_number));
            ui.end_row();
            for s in &r.steps {
                ui.label(s.parameters_left.to_string());
                ui.label(&s.removed).on_hover_text(&s.why);
                ui.label(kappa(s.condition_number));
                ui.end_row();
            }
            ui.label(r.remaining.len().to_string());
            ui.label("extremal scaling");
            ui.label(kappa(r.scaled_condition_number));
            ui.end_row();
        });
        for n in &r.notes {
            ui.colored_label(ui.visuals().warn_fg_color, n);
        }
    }
}
