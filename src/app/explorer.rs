//! The singular-vector explorer's panel (the model is `session::explorer`).

use egui_plot::{Bar, BarChart, GridMark, Plot};

use super::palette::{color32, GHOST};
use super::panel::Panel;
use super::session::{AppState, SvSet, TraceMotion};

/// A signed bar chart of a vector's components by parameter name, the
/// `highlight`ed ones (e.g. the dominant, or the parameter a reduction removes)
/// drawn strong.
pub fn component_bars(ui: &mut egui::Ui, id: &str, names: &[String], v: &[f64], highlight: &[usize], height: f32) {
    let strong = color32(GHOST);
    let weak = ui.visuals().weak_text_color().gamma_multiply(0.8);
    let bars: Vec<Bar> = v
        .iter()
        .enumerate()
        .map(|(c, &x)| {
            let y = (names.len() - 1 - c) as f64;
            Bar::new(y, x).name(&names[c]).fill(if highlight.contains(&c) { strong } else { weak }).width(0.7)
        })
        .collect();
    let labels: Vec<String> = names.to_vec();
    let n = names.len();
    let axis = egui_plot::AxisHints::new_y()
        .label_spacing(8.0..=14.0)
        .tick_label_font(egui::FontId::proportional(11.0))
        .formatter(move |m, _| {
            let k = m.value.round() as i64;
            if (m.value - k as f64).abs() < 1e-6 && k >= 0 && (k as usize) < labels.len() {
                labels[labels.len() - 1 - k as usize].clone()
            } else {
                String::new()
            }
        });
    Plot::new(id.to_string())
        .height(height)
        .custom_y_axes(vec![axis])
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .show_x(false)
        .include_x(-1.0)
        .include_x(1.0)
        .y_grid_spacer(move |_| (0..n).map(|k| GridMark { value: k as f64, step_size: 1.0 }).collect())
        .show(ui, |p| p.bar_chart(BarChart::new("v_k", bars).horizontal()));
}

/// (problem revision, revision, selection, amplitude bits) a motion was computed for.
type MotionKey = (u64, u64, Option<(SvSet, usize)>, u64);

/// The explorer's controls and the bar chart of v_k, beside the finger view.
#[derive(Default)]
pub struct ExplorerPanel {
    cached: Option<(MotionKey, TraceMotion)>,
}

impl Panel for ExplorerPanel {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.heading("Singular vectors");
        ui.label(
            egui::RichText::new("Click a singular value in the Table 2 plot, or pick one here. The linkage moves along v_k (ghost trace); D (e = D Δφ, section 3.1) maps that motion to what the tracker sees.")
                .small(),
        );
        let n_planar = state.derived().planar.singular_values.len();
        let n_identified = state.cal.identified().len();
        let (mut set, mut k) = state.explorer.selected.unwrap_or((SvSet::Planar, n_planar.saturating_sub(1)));
        let before = (set, k);
        egui::ComboBox::from_id_salt("sv_set").selected_text(set.label()).width(ui.available_width() - 8.0).show_ui(
            ui,
            |ui| {
                ui.selectable_value(&mut set, SvSet::Planar, SvSet::Planar.label());
                ui.selectable_value(&mut set, SvSet::Identified, SvSet::Identified.label());
            },
        );
        let n = if set == SvSet::Planar { n_planar } else { n_identified };
        k = k.min(n.saturating_sub(1));
        let mut k1 = k + 1;
        ui.horizontal(|ui| {
            ui.label("k");
            let r = ui.add(egui::DragValue::new(&mut k1).range(1..=n.max(1)));
            state.layout.named("sv_k", r);
            let label = if state.explorer.paused { "Play" } else { "Pause" };
            let r = ui.toggle_value(&mut state.explorer.paused, label);
            state.layout.named("sv_pause", r);
            if ui.button("Close").clicked() {
                state.explorer.selected = None;
            }
        });
        k = k1.saturating_sub(1);
        if (set, k) != before {
            state.explorer.selected = Some((set, k));
        }
        let r = ui.add(egui::Slider::new(&mut state.explorer.amplitude, 0.0..=3.0).text("amplitude"));
        state.layout.named("sv_amplitude", r);
        let Some(sv) = state.singular_vector() else {
            ui.label("No singular value selected.");
            return;
        };
        // The sentence describes a swing of amplitude 1, whatever the slider says.
        let key = (state.cal.problem_revision(), state.cal.revision(), state.explorer.selected, 1f64.to_bits());
        let motion = match self.cached {
            Some((k, m)) if k == key => m,
            _ => {
                let m = sv.motion_at_peak(state.model(), state.trial(), 1.0);
                self.cached = Some((key, m));
                m
            }
        };
        ui.label(egui::RichText::new(sv.sentence(&motion, state.trial().len())).strong());
        let d = sv.displacement(state.explorer.amplitude, std::f64::consts::FRAC_PI_2);
        let peaks: Vec<String> = sv
            .dominant()
            .iter()
            .take(3)
            .map(|&c| format!("{} ±{:.3} {}", sv.names[c], d[c].abs(), sv.units[c]))
            .collect();
        ui.label(egui::RichText::new(format!("peak change: {}", peaks.join(", "))).small());
        // Every component gets a labelled row; the panel scrolls if it must.
        let h = 16.0 * sv.v.len() as f32 + 40.0;
        component_bars(ui, "sv_bars", &sv.names, &sv.v, &sv.dominant(), h);
    }
}
