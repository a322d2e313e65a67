//! Widgets that read the engine's declarations: a combo box of a `Named`
//! choice, and a drag value bounded by its setting's range.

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
