//! Widgets that read the engine's declarations: a combo box of a `Named`
//! choice, and a drag value bounded by its setting's range; the veil over
//! views a lesson question locks.

use crate::names::Named;
use crate::settings::Setting;

/// A combo box of an engine choice: each of `options` shown by its label
/// (`Named::label`), with a hover text per option when `hover` gives one.
pub fn choice_combo<T: Named>(
    ui: &mut egui::Ui,
    id_salt: &str,
    value: &mut T,
    options: &[T],
    hover: Option<fn(T) -> &'static str>,
) -> egui::Response {
    egui::ComboBox::from_id_salt(id_salt)
        .selected_text(value.label())
        .show_ui(ui, |ui| {
            for &o in options {
                let r = ui.selectable_value(value, o, o.label());
                if let Some(h) = hover {
                    r.on_hover_text(h(o));
                }
            }
        })
        .response
}

/// A drag value for a setting: its range from the table, an unbounded end
/// capped at `cap` (a UI choice).
pub fn setting_drag<'a, N: egui::emath::Numeric>(value: &'a mut N, setting: &Setting, cap: f64) -> egui::DragValue<'a> {
    egui::DragValue::new(value).range(setting.widget_range(cap))
}

/// What stands in for views while a lesson question waits for its answer:
/// they would tell it, so they are not drawn and take no clicks.
pub fn veil(ui: &mut egui::Ui) -> egui::Rect {
    let rect = ui.available_rect_before_wrap();
    ui.painter().rect_filled(rect, 4.0, ui.visuals().faint_bg_color);
    ui.scope_builder(egui::UiBuilder::new().max_rect(rect.shrink(16.0)), |ui| {
        ui.vertical_centered(|ui| {
            ui.add_space(ui.available_height() * 0.3);
            ui.label(egui::RichText::new("Predict first.").strong());
            ui.label("These views open once you commit an answer (or skip the question, or reveal it).");
        });
    });
    ui.allocate_rect(rect, egui::Sense::hover());
    rect
}
