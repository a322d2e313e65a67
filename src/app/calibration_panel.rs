//! Calibration controls, the parameter table (Tables 1 and 4) and the model
//! reduction log (Table 3).

use super::state::AppState;
use crate::calibration::{Method, Scaling};

#[derive(Default)]
pub struct CalibrationPanel;

fn fmt_value(v: f64, unit: &str) -> String {
    if unit == "mm" {
        format!("{v:.3}")
    } else {
        format!("{v:.5}")
    }
}

impl CalibrationPanel {
    pub fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.heading("Calibration");
        ui.horizontal(|ui| {
            let stopped = state.cal.stop_reason().is_some();
            if ui.add_enabled(!stopped && !state.running, egui::Button::new("Step")).on_hover_text("Space").clicked() {
                state.step();
            }
            let run_label = if state.running { "Running…" } else { "Run" };
            if ui.add_enabled(!stopped && !state.running, egui::Button::new(run_label)).on_hover_text("R").clicked() {
                state.running = true;
            }
            if ui.button("Reset").on_hover_text("Backspace").clicked() {
                state.reset();
            }
        });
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
                ui.add(egui::DragValue::new(&mut options.damping).range(0.0..=1e3).speed(1e-4).max_decimals(6));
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

        let stats = state.cal.statistics().clone();
        egui::Grid::new("fit").num_columns(2).show(ui, |ui| {
            ui.label("Iteration");
            ui.strong(state.cal.iterations().to_string());
            ui.end_row();
            ui.label("RMS error");
            ui.strong(format!("{:.4} mm (initial {:.3})", state.cal.fit().rms_mm, state.cal.initial_fit().rms_mm));
            ui.end_row();
            ui.label("VAF");
            ui.strong(format!(
                "{:.2} % (initial {:.2})",
                state.cal.fit().vaf_percent,
                state.cal.initial_fit().vaf_percent
            ));
            ui.end_row();
            ui.label("Condition number");
            ui.strong(stats.condition_number.map_or("none (rank deficient)".to_string(), |k| format!("{k:.2}")));
            ui.end_row();
            ui.label("Status");
            ui.strong(match state.cal.stop_reason() {
                Some(r) => format!("stopped: {}", r.describe()),
                None if state.running => "running".into(),
                None => "ready".into(),
            });
            ui.end_row();
        });

        ui.separator();
        ui.horizontal(|ui| {
            if ui
                .button("Reduce model")
                .on_hover_text("Table 3: from the 12 planar parameters to a full-rank, well-conditioned set")
                .clicked()
            {
                state.reduce_model();
            }
        });
        if let Some(r) = &state.reduction {
            egui::Grid::new("reduction").num_columns(3).striped(true).show(ui, |ui| {
                ui.strong("params");
                ui.strong("eliminated");
                ui.strong("kappa");
                ui.end_row();
                ui.label(format!("{}", r.steps.first().map_or(r.remaining.len(), |s| s.parameters_left + 1)));
                ui.label("");
                ui.label("inf");
                ui.end_row();
                for s in &r.steps {
                    ui.label(s.parameters_left.to_string());
                    ui.label(&s.removed);
                    ui.label(s.condition_number.map_or("inf".to_string(), |k| format!("{k:.3e}")));
                    ui.end_row();
                }
                ui.label(r.remaining.len().to_string());
                ui.label("parameter scaling");
                ui.label(stats.condition_number.map_or("inf".to_string(), |k| format!("{k:.1}")));
                ui.end_row();
            });
        }
        ui.separator();
        ui.label(egui::RichText::new("Parameters (Tables 1 and 4)").strong());
        let model = state.model().clone();
        let mut initial = state.cal.initial_parameters().to_vec();
        let mut identified: Vec<bool> =
            (0..model.n_parameters()).map(|j| state.cal.identified().contains(&j)).collect();
        let mut changed = false;
        egui::ScrollArea::vertical().id_salt("params").max_height(260.0).show(ui, |ui| {
            egui::Grid::new("parameters").num_columns(7).striped(true).show(ui, |ui| {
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
        });
        if changed {
            let ids = identified.iter().enumerate().filter(|(_, &b)| b).map(|(j, _)| j).collect();
            state.set_problem(initial, ids);
        }
        ui.collapsing("Correlation of the estimates", |ui| correlation_ui(ui, state, &stats));
    }
}

/// The correlation matrix of the identified parameters as coloured cells
/// (blue negative, red positive); hover a cell for its value.
fn correlation_ui(ui: &mut egui::Ui, state: &AppState, stats: &crate::calibration::Statistics) {
    let names: Vec<&str> =
        state.cal.identified().iter().map(|&j| state.model().parameters()[j].name.as_str()).collect();
    let c = &stats.correlation;
    if c.nrows() != names.len() || names.is_empty() {
        ui.weak("no degrees of freedom left");
        return;
    }
    let cell = 22.0;
    egui::Grid::new("correlation").spacing([2.0, 2.0]).show(ui, |ui| {
        ui.label("");
        for n in &names {
            ui.small(*n);
        }
        ui.end_row();
        for (r, n) in names.iter().enumerate() {
            ui.small(*n);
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
