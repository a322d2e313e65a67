//! Fig. 7: conditioning against the number of poses, on twin axes.

use egui_plot::{Line, PlotPoints, Points};

use super::{base_plot, hover_label, LegendIfRoom, YAxis};
use crate::app::palette::{color32, SELECTED};
use crate::app::panel::Panel;
use crate::app::session::AppState;

/// Fig. 7: condition number and observability index against the number of
/// poses, on twin axes: log10 κ on the left, the observability measures on
/// the right (mapped onto the left axis's range, and read back on hover).
pub struct ConditioningPlot;

/// An affine map from a right-axis range onto a left-axis range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct TwinAxis {
    left: (f64, f64),
    right: (f64, f64),
}

impl TwinAxis {
    pub(super) fn new(left: impl Iterator<Item = f64>, right: impl Iterator<Item = f64>) -> TwinAxis {
        let range = |it: &mut dyn Iterator<Item = f64>| {
            let (lo, hi) = it.filter(|v| v.is_finite()).fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
            if lo > hi {
                None
            } else if hi - lo < 1e-12 * hi.abs().max(1.0) {
                Some((lo - 0.5, hi + 0.5))
            } else {
                Some((lo, hi))
            }
        };
        let (mut left, mut right) = (left, right);
        let right = range(&mut right).unwrap_or((0.0, 1.0));
        // Without left values (no kappa: rank deficient) the right axis is the plot's own.
        TwinAxis { left: range(&mut left).unwrap_or(right), right }
    }
    /// A right-axis value on the left axis.
    pub(super) fn to_left(self, v: f64) -> f64 {
        self.left.0 + (v - self.right.0) / (self.right.1 - self.right.0) * (self.left.1 - self.left.0)
    }
    /// A left-axis position as a right-axis value.
    pub(super) fn to_right(self, y: f64) -> f64 {
        self.right.0 + (y - self.left.0) / (self.left.1 - self.left.0) * (self.right.1 - self.right.0)
    }
}

impl Panel for ConditioningPlot {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let height = ui.available_height();
        let (pts, scaling) = {
            let d = state.derived();
            (d.by_pose_count.clone(), d.scaling)
        };
        let selected: Option<(String, Vec<[f64; 2]>)> = state.pose_selection_state().map(|sel| {
            let name = format!("{}, selected K poses", sel.selection.criterion.name().to_uppercase());
            (name, sel.by_k.iter().filter_map(|&(k, v)| v.map(|v| [k as f64, v])).collect())
        });
        let kappa: Vec<[f64; 2]> =
            pts.iter().filter_map(|q| q.condition_number.map(|k| [q.poses as f64, k.log10()])).collect();
        let o1: Vec<[f64; 2]> = pts.iter().filter_map(|q| q.observability_index.map(|o| [q.poses as f64, o])).collect();
        let twin = TwinAxis::new(
            kappa.iter().map(|p| p[1]),
            o1.iter().chain(selected.iter().flat_map(|s| s.1.iter())).map(|p| p[1]),
        );
        let kappa_label = format!("log10 κ ({} scaling)", scaling.name());
        let o_color = egui::Color32::from_rgb(90, 170, 240);
        let right_axis = egui_plot::AxisHints::new_y()
            .placement(egui_plot::HPlacement::Right)
            .tick_label_color(o_color)
            .formatter(move |m, _| format!("{:.3}", twin.to_right(m.value)));
        let left_axis = egui_plot::AxisHints::new_y().label("log10 κ (left)");
        let ui_warn = ui.visuals().warn_fg_color;
        let shown = base_plot("conditioning", height, YAxis::Linear)
            .legend_if_room(ui)
            .x_axis_label("poses")
            .custom_y_axes(vec![left_axis, right_axis])
            .label_formatter(hover_label("poses", 0, move |name, y| {
                if name.starts_with('O') {
                    format!("O = {:.4}", twin.to_right(y))
                } else if name.is_empty() {
                    format!("log10 κ = {:.3}, O = {:.4}", y, twin.to_right(y))
                } else {
                    format!("κ = {:.4e}", 10f64.powf(y))
                }
            }))
            .show(ui, |p| {
                if kappa.is_empty() {
                    let at = egui_plot::PlotPoint::new(
                        pts.last().map_or(1.0, |q| q.poses as f64) / 2.0,
                        (twin.left.0 + twin.left.1) / 2.0,
                    );
                    p.text(egui_plot::Text::new("", at, "κ does not exist: D is rank deficient").color(ui_warn));
                }
                p.line(
                    Line::new(kappa_label, PlotPoints::from(kappa.clone()))
                        .color(egui::Color32::from_rgb(235, 160, 60)),
                );
                let on_left =
                    |v: &[[f64; 2]]| -> Vec<[f64; 2]> { v.iter().map(|q| [q[0], twin.to_left(q[1])]).collect() };
                p.line(Line::new("O1, first poses (right axis)", PlotPoints::from(on_left(&o1))).color(o_color));
                // The criterion of the selected K poses against K (experiment design).
                if let Some((name, pts)) = &selected {
                    let name = format!("{name} (right axis)");
                    p.line(Line::new(name.clone(), PlotPoints::from(on_left(pts))).color(color32(SELECTED)));
                    p.points(Points::new(name, PlotPoints::from(on_left(pts))).color(color32(SELECTED)).radius(2.5));
                }
            });
        state.layout.record("conditioning", shown.response.rect);
    }
}
