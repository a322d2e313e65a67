//! The correlation matrix of the estimates as coloured cells (blue negative,
//! red positive); hover a cell for its value.

use super::panel::Panel;
use super::session::AppState;

#[derive(Default)]
pub struct CorrelationView;

impl Panel for CorrelationView {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let names = state.model().parameter_names(state.cal.identified());
        let stats = state.cal.statistics();
        let Some(c) = stats.correlation.as_ref().filter(|c| c.nrows() == names.len() && !names.is_empty()) else {
            ui.weak(stats.std_error_note.unwrap_or("no correlations"));
            return;
        };
        let cell = 22.0;
        egui::Grid::new("correlation").spacing([2.0, 2.0]).show(ui, |ui| {
            ui.label("");
            for n in &names {
                ui.small(n);
            }
            ui.end_row();
            for (r, n) in names.iter().enumerate() {
                ui.small(n);
                for (k, other) in names.iter().enumerate() {
                    let v = c[(r, k)] as f32;
                    let strength = (v.abs() * 255.0) as u8;
                    let color = if v >= 0.0 {
                        egui::Color32::from_rgb(strength, 40, 40)
                    } else {
                        egui::Color32::from_rgb(40, 40, strength)
                    };
                    let (rect, resp) = ui.allocate_exact_size(egui::vec2(cell, cell), egui::Sense::hover());
                    ui.painter().rect_filled(rect, 2.0, color);
                    resp.on_hover_text(format!("corr({n}, {other}) = {v:.3}"));
                }
                ui.end_row();
            }
        });
    }
}
