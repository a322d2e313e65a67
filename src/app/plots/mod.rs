//! The paper's figures as live egui_plot panels; each reads the calibration
//! every frame, so every plot changes with every step.

mod conditioning;
mod convergence;
pub(crate) mod lod;
mod spectrum;
mod time_series;

use egui_plot::{GridMark, Legend, Plot};

pub use conditioning::ConditioningPlot;
pub use convergence::ConvergencePlot;
pub use spectrum::{spectrum_points, SingularValuePlot};
pub use time_series::{EndpointPlot, ErrorPlot, JointAnglePlot};

use super::layout::Layout;
use super::panel::Panel;
use super::session::AppState;

/// Labels of an axis that plots log10 values: "1e3" at each decade.
fn log_axis(m: GridMark, _r: &std::ops::RangeInclusive<f64>) -> String {
    format!("1e{}", m.value.round() as i64)
}

/// Grid marks of a log10 axis at whole decades only (every 1, 2 or 5 decades
/// as the range grows), so that each decade is labelled once.
fn decade_grid(input: egui_plot::GridInput) -> Vec<GridMark> {
    let (lo, hi) = input.bounds;
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return Vec::new();
    }
    // At least about 18 px between labels: base_step_size is the value of one minimum step.
    let step =
        [1.0, 2.0, 5.0, 10.0, 20.0, 50.0].into_iter().find(|&s| s >= input.base_step_size * 3.0).unwrap_or(100.0);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last.min(first + 200)).map(|k| GridMark { value: k as f64 * step, step_size: step }).collect()
}

/// Where the singular-value plot draws numerically zero values (log10).
const NUMERICAL_ZERO: f64 = -16.0;

fn log10(x: f64) -> f64 {
    // Below machine precision a singular value is numerically zero: clamp there.
    if x > 0.0 {
        x.log10().max(-17.0)
    } else {
        -17.0
    }
}

/// How a plot's y values are shown under the cursor.
#[derive(Clone, Copy, PartialEq)]
enum YAxis {
    Linear,
    /// The plot holds log10 of the values: the readout gives the value itself.
    Log10,
}

/// The readout under the cursor: the nearest curve's name, then x (as
/// `x_name`, with `x_decimals`) and what `y_text` makes of the curve's name
/// and y.
fn hover_label(
    x_name: &'static str,
    x_decimals: usize,
    y_text: impl Fn(&str, f64) -> String,
) -> impl Fn(&egui_plot::HoverPosition<'_>) -> Option<String> {
    move |h| {
        let (name, p) = match h {
            egui_plot::HoverPosition::NearDataPoint { plot_name, position, .. } => (*plot_name, *position),
            egui_plot::HoverPosition::Elsewhere { position } => ("", *position),
        };
        let value = y_text(name, p.y);
        let name = if name.is_empty() { String::new() } else { format!("{name}\n") };
        Some(format!("{name}{x_name} = {:.*}\n{value}", x_decimals, p.x))
    }
}

/// The readout of a plot whose y axis is `y`.
fn value_label(y: YAxis) -> impl Fn(&egui_plot::HoverPosition<'_>) -> Option<String> {
    hover_label("x", 3, move |_, v| match y {
        YAxis::Linear => format!("y = {v:.4}"),
        YAxis::Log10 => format!("y = {:.4e}", 10f64.powf(v)),
    })
}

/// Every plot reads off the value under the cursor, drags to pan,
/// ctrl-scrolls (or pinches) and right-drags a box to zoom, and resets on a
/// double-click. A plain wheel scrolls the plot grid, not the plot.
fn base_plot(id: &str, height: f32, y: YAxis) -> Plot<'static> {
    Plot::new(id.to_string())
        .height(height)
        .allow_scroll(false)
        .allow_drag(true)
        .allow_zoom(true)
        .allow_boxed_zoom(true)
        .allow_double_click_reset(true)
        .label_formatter(value_label(y))
}

fn small_legend() -> Legend {
    Legend::default().position(egui_plot::Corner::RightTop).text_style(egui::TextStyle::Small).background_alpha(0.6)
}

/// In a narrower cell a legend covers most of its plot (a grid cell is about
/// 190 px wide at 1024x600, of which the plot itself gets 110-150 px, and
/// 280 px at 1280x800); there the hover label, which names the series under
/// the pointer, stands in for it.
const LEGEND_MIN_WIDTH: f32 = 240.0;

trait LegendIfRoom {
    fn legend_if_room(self, ui: &egui::Ui) -> Self;
    /// As `legend_if_room`, and only if a legend of `entries` rows fits in
    /// the plot's height (a reduced model has a dozen parameter curves).
    fn legend_if_it_fits(self, ui: &egui::Ui, entries: usize, height: f32) -> Self;
}

impl LegendIfRoom for Plot<'_> {
    fn legend_if_room(self, ui: &egui::Ui) -> Self {
        if ui.available_width() >= LEGEND_MIN_WIDTH {
            self.legend(small_legend())
        } else {
            self
        }
    }

    fn legend_if_it_fits(self, ui: &egui::Ui, entries: usize, height: f32) -> Self {
        let row = ui.text_style_height(&egui::TextStyle::Small) + ui.spacing().item_spacing.y;
        // The plot's own frame, its axes and the legend's margins take about 60 points.
        if entries as f32 * row + 60.0 <= height {
            self.legend_if_room(ui)
        } else {
            self
        }
    }
}

/// A row of small toggles above a plot; each is recorded in the layout as
/// `{id}_{k}` (k from 0) for tests and the lesson.
fn view_switch<T: PartialEq + Copy>(
    ui: &mut egui::Ui,
    layout: &mut Layout,
    id: &str,
    value: &mut T,
    options: &[(T, &str)],
) {
    ui.horizontal(|ui| {
        ui.spacing_mut().item_spacing.x = 4.0;
        for (k, (v, label)) in options.iter().enumerate() {
            let r = ui.selectable_value(value, *v, egui::RichText::new(*label).small());
            layout.record(format!("{id}_{k}"), r.rect);
        }
    });
}

/// All six plots in a grid: every figure in view at once.
pub struct PlotGrid {
    joint: JointAnglePlot,
    endpoint: EndpointPlot,
    errors: ErrorPlot,
    singular: SingularValuePlot,
    conditioning: ConditioningPlot,
    convergence: ConvergencePlot,
}

impl Default for PlotGrid {
    fn default() -> Self {
        PlotGrid {
            joint: JointAnglePlot::default(),
            endpoint: EndpointPlot::default(),
            errors: ErrorPlot::default(),
            singular: SingularValuePlot::default(),
            conditioning: ConditioningPlot,
            convergence: ConvergencePlot::default(),
        }
    }
}

impl Panel for PlotGrid {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        // The grid fills exactly the panel's size: titles never wrap and the
        // cells never ask for more height than there is, so the panel cannot
        // grow frame by frame.
        let spacing = ui.spacing().item_spacing;
        let title_h = ui.text_style_height(&egui::TextStyle::Body);
        // Three columns of two rows; two columns of three where the grid is
        // narrow and tall enough for three rows (a portrait screen).
        let narrow = ui.available_width() < NARROW_GRID && ui.available_height() >= TALL_GRID;
        let columns = if narrow { 2 } else { 3 };
        let rows = 6 / columns;
        let w = ((ui.available_width() - (columns - 1) as f32 * spacing.x) / columns as f32).max(60.0);
        let h = ((ui.available_height() - rows as f32 * (title_h + spacing.y) - spacing.y) / rows as f32).max(60.0);
        let convergence =
            if state.cal.holdout().is_some() { "Convergence: train, test (dark blue)" } else { "Convergence" };
        let mut cells: [(&str, &mut dyn Panel); 6] = [
            ("Joint angles (Fig. 8)", &mut self.joint),
            ("Endpoint (Fig. 9): measured solid, predicted dashed", &mut self.endpoint),
            ("Errors (Fig. 10): initial faint, now bright", &mut self.errors),
            ("Singular values (Table 2); zeros on the floor", &mut self.singular),
            ("Conditioning vs poses (Fig. 7)", &mut self.conditioning),
            (convergence, &mut self.convergence),
        ];
        egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
            for row in cells.chunks_mut(columns) {
                ui.horizontal(|ui| {
                    for (title, plot) in row.iter_mut() {
                        ui.vertical(|ui| {
                            ui.set_width(w);
                            ui.add(egui::Label::new(egui::RichText::new(*title).strong()).truncate());
                            ui.allocate_ui(egui::vec2(w, h), |ui| plot.ui(ui, state));
                        });
                    }
                });
            }
        });
    }
}

/// Below this width and from this height (points) the plot grid has two columns.
const NARROW_GRID: f32 = 600.0;
const TALL_GRID: f32 = 400.0;

#[cfg(test)]
mod tests {
    use super::conditioning::TwinAxis;
    use super::*;

    #[test]
    fn the_twin_axis_maps_its_range_onto_the_left_and_back() {
        let t = TwinAxis::new([1.0, 3.0].into_iter(), [0.2, 0.6, 0.4].into_iter());
        assert!((t.to_left(0.2) - 1.0).abs() < 1e-12 && (t.to_left(0.6) - 3.0).abs() < 1e-12);
        for v in [0.2, 0.35, 0.6, 0.9] {
            assert!((t.to_right(t.to_left(v)) - v).abs() < 1e-12);
        }
        // Empty or flat ranges never divide by zero; no left values: identity.
        let t = TwinAxis::new(std::iter::empty(), [0.5].into_iter());
        assert!(t.to_left(0.5).is_finite() && t.to_right(0.3).is_finite());
        assert_eq!(t.to_left(0.7), 0.7);
    }

    #[test]
    fn log_axes_label_each_decade_once() {
        for (lo, hi, base) in [(-0.3, 1.7, 0.01), (-16.0, 4.0, 0.05), (-16.0, 4.0, 0.5), (0.0, 0.4, 0.001)] {
            let marks = decade_grid(egui_plot::GridInput { bounds: (lo, hi), base_step_size: base });
            let labels: Vec<String> = marks.iter().map(|m| log_axis(*m, &(lo..=hi))).collect();
            let mut unique = labels.clone();
            unique.dedup();
            assert_eq!(labels, unique, "repeated labels for {lo}..{hi}");
            assert!(marks.iter().all(|m| m.value.fract() == 0.0 && m.value >= lo && m.value <= hi));
        }
        // 20 decades on a small plot: every 5th, not 21 crowded labels.
        let marks = decade_grid(egui_plot::GridInput { bounds: (-16.0, 4.0), base_step_size: 1.0 });
        assert!(marks.len() <= 5, "{marks:?}");
    }
}
