//! The menu bar: File (open, export), View (theme, zoom, what the finger
//! view shows), Lesson and Exercises (`classroom.rs`) and Help.

use super::{platform, FingercalApp};

impl FingercalApp {
    pub(super) fn menu(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            self.file_menu(ui);
            let view_menu = ui.menu_button("View", |ui| {
                let r = ui.checkbox(&mut self.dark, "Dark theme");
                if self.state.layout.named("dark_theme", r).changed() {
                    ui.ctx().set_theme(if self.dark { egui::Theme::Dark } else { egui::Theme::Light });
                }
                ui.horizontal(|ui| {
                    ui.label(format!("UI zoom {:.0} %", ui.ctx().zoom_factor() * 100.0));
                    if ui.button("−").on_hover_text("Ctrl −").clicked() {
                        egui::gui_zoom::zoom_out(ui.ctx());
                    }
                    let r = ui.button("+").on_hover_text("Ctrl +");
                    if self.state.layout.named("zoom_in", r).clicked() {
                        egui::gui_zoom::zoom_in(ui.ctx());
                    }
                    if ui.button("100 %").on_hover_text("Ctrl 0").clicked() {
                        ui.ctx().set_zoom_factor(1.0);
                    }
                });
                ui.checkbox(&mut self.view.show_frames, "Coordinate frames (Fig. 4)");
                ui.checkbox(&mut self.view.show_tracker_frame, "Tracker frame");
                let r = ui.checkbox(&mut self.view.show_jacobian, "Jacobian columns at the pose (section 3.1)");
                self.state.layout.record("jacobian_toggle", r.rect);
                ui.checkbox(&mut self.view.show_initial_trace, "Initial-estimate trace");
                let mut exploring = self.state.explorer.selected.is_some();
                if ui.checkbox(&mut exploring, "Singular-vector explorer").changed() {
                    self.state.explorer.selected = exploring.then(|| self.state.first_null_vector());
                }
                ui.checkbox(&mut self.debug_overlay, "Frame time overlay");
                if ui.button("Fit view (F)").clicked() {
                    self.view.needs_fit = true;
                    ui.close();
                }
            });
            self.state.layout.record("view_menu", view_menu.response.rect);
            self.teaching_menu(ui);
            self.class_menu(ui);
            if ui.button("Help").clicked() {
                self.help.open = !self.help.open;
            }
            ui.separator();
            ui.label(egui::RichText::new("fingercal — open-loop kinematic calibration of the index finger").weak());
        });
    }

    /// File: open, the sensor parameters, export.
    fn file_menu(&mut self, ui: &mut egui::Ui) {
        ui.menu_button("File", |ui| {
            if ui.button("Open trial…").clicked() {
                platform::pick_file(self.driver.tx.clone(), ui.ctx().clone(), platform::PickFor::Trial);
                ui.close();
            }
            if ui.button("Open model JSON…").clicked() {
                platform::pick_file(self.driver.tx.clone(), ui.ctx().clone(), platform::PickFor::Model);
                ui.close();
            }
            let mut sensors = self.state.sensor_parameters_on();
            let r = ui.checkbox(&mut sensors, "Glove sensors as parameters").on_hover_text(
                "read each glove input as a raw sensor, θ = gain · reading + offset, and identify every gain \
             and offset (gain_theta2, offset_theta2, …; DESIGN §4.12)",
            );
            self.state.layout.record("sensor_parameters", r.rect);
            if r.changed() {
                let _ = self.state.set_sensor_parameters(sensors);
            }
            ui.separator();
            if ui.button("Export report JSON").clicked() {
                platform::save_text("fingercal-report.json", self.state.report_json());
                ui.close();
            }
            if ui.button("Export calibrated model JSON").clicked() {
                platform::save_text("fingercal-model.json", self.state.calibrated_model_json());
                ui.close();
            }
            if ui.button("Export residuals CSV").clicked() {
                platform::save_text("fingercal-residuals.csv", self.state.residuals_csv());
                ui.close();
            }
            if ui
                .add_enabled(self.state.pose_selection().is_some(), egui::Button::new("Export pose selection JSON"))
                .clicked()
            {
                platform::save_text("fingercal-selection.json", self.state.selection_json());
                ui.close();
            }
        });
    }
}
