//! The parameters of Tables 1 and 4: identify flags, editable initial values,
//! current values, change and standard error. All rows are always reachable:
//! the table takes the height it needs inside the side panel's scroll area.

use super::panel::Panel;
use super::state::AppState;

#[derive(Default)]
pub struct ParameterTable;

fn fmt_value(v: f64, unit: &str) -> String {
    if unit == "mm" {
        format!("{v:.3}")
    } else {
        format!("{v:.5}")
    }
}

impl Panel for ParameterTable {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.label(egui::RichText::new("Parameters (Tables 1 and 4)").strong());
        let model = state.model().clone();
        let stats = state.cal.statistics().clone();
        let mut initial = state.cal.initial_parameters().to_vec();
        let mut identified: Vec<bool> =
            (0..model.n_parameters()).map(|j| state.cal.identified().contains(&j)).collect();
        let mut changed = false;
        let table = egui::Grid::new("parameters").num_columns(7).striped(true).show(ui, |ui| {
            for h in ["name", "unit", "id", "initial", "current", "change", "std err"] {
                ui.strong(h);
            }
            ui.end_row();
            for (j, p) in model.parameters().iter().enumerate() {
                ui.label(&p.name);
                ui.weak(&p.unit);
                changed |= ui.checkbox(&mut identified[j], "").on_hover_text("identify").changed();
                let speed = if p.unit == "mm" { 0.1 } else { 0.001 };
                changed |= ui.add(egui::DragValue::new(&mut initial[j]).speed(speed).max_decimals(5)).changed();
                let v = state.cal.parameters()[j];
                ui.monospace(fmt_value(v, &p.unit));
                ui.monospace(fmt_value(v - state.cal.initial_parameters()[j], &p.unit));
                ui.monospace(stats.std_errors[j].map_or("-".to_string(), |e| format!("{e:.2e}")));
                ui.end_row();
            }
        });
        state.layout.record("parameter_table", table.response.rect);
        if let Some(note) = stats.std_error_note {
            ui.weak(note);
        }
        if changed {
            let ids = identified.iter().enumerate().filter(|(_, &b)| b).map(|(j, _)| j).collect();
            state.set_problem(initial, ids);
        }
    }
}
