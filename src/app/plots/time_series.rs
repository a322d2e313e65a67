//! The plots against the trial's time: joint angles (Fig. 8), the measured
//! and predicted endpoint (Fig. 9) and the errors (Fig. 10).

use egui_plot::{Line, LineStyle, MarkerShape, PlotPoints, Points, VLine};

use super::{base_plot, LegendIfRoom, YAxis};
use crate::app::palette::{color32, EXCLUDED, OUTLIER, SELECTED, TEST};
use crate::app::panel::Panel;
use crate::app::session::AppState;
use crate::calibration::PoseSet;

const X: egui::Color32 = egui::Color32::from_rgb(230, 80, 70);
const Y: egui::Color32 = egui::Color32::from_rgb(80, 190, 90);
const Z: egui::Color32 = egui::Color32::from_rgb(80, 130, 235);
const XYZ: [egui::Color32; 3] = [X, Y, Z];

/// A plot against the trial's time with the current pose marked; a click
/// selects the pose nearest in time.
fn time_plot(
    ui: &mut egui::Ui,
    id: &'static str,
    y_label: &str,
    state: &mut AppState,
    legend: bool,
    body: impl FnOnce(&mut egui_plot::PlotUi<'_>, &AppState),
) {
    let height = ui.available_height();
    let t_now = state.trial().time.get(state.pose).copied().unwrap_or(0.0);
    let marker = ui.visuals().warn_fg_color;
    let mut plot = base_plot(id, height, YAxis::Linear).x_axis_label("t (s)").y_axis_label(y_label.to_string());
    if legend {
        plot = plot.legend_if_room(ui);
    }
    let shown = plot.show(ui, |p| {
        body(p, state);
        p.vline(VLine::new("", t_now).color(marker));
    });
    state.layout.record(id, shown.response.rect);
    if shown.response.clicked() {
        if let Some(at) = shown.response.interact_pointer_pos() {
            let t = shown.transform.value_from_position(at).x;
            if let Some(p) = nearest_in_time(&state.trial().time, t) {
                state.pose = p;
            }
        }
    }
}

/// The pose whose time is nearest `t`.
fn nearest_in_time(time: &[f64], t: f64) -> Option<usize> {
    (0..time.len()).min_by(|&a, &b| (time[a] - t).abs().total_cmp(&(time[b] - t).abs()))
}

/// Markers at the held-out, excluded and outlying poses of one curve:
/// `value(p)` is the curve's value at pose p.
fn pose_markers(p: &mut egui_plot::PlotUi<'_>, state: &AppState, value: impl Fn(usize) -> f64) {
    let res = state.cal.residuals();
    let t = &state.trial().time;
    let pick = |keep: &dyn Fn(usize) -> bool| -> PlotPoints<'static> {
        (0..t.len()).filter(|&q| keep(q)).map(|q| [t[q], value(q)]).collect()
    };
    let test = pick(&|q| res.sets[q] == PoseSet::Test && !res.outlier[q]);
    let excluded = pick(&|q| res.sets[q] == PoseSet::Excluded);
    let outliers = pick(&|q| res.outlier[q]);
    p.points(Points::new("held out", test).color(color32(TEST)).radius(1.8));
    p.points(Points::new("excluded", excluded).color(color32(EXCLUDED)).shape(MarkerShape::Cross).radius(3.0));
    p.points(Points::new("outliers", outliers).color(color32(OUTLIER)).filled(false).radius(3.5));
}

/// (t, f(pose)) for every pose of the trial.
fn against_time(state: &AppState, f: impl Fn(usize) -> f64) -> PlotPoints<'static> {
    let t = &state.trial().time;
    (0..t.len()).map(|i| [t[i], f(i)]).collect()
}

/// Fig. 8: joint angles against time.
pub struct JointAnglePlot;
impl Panel for JointAnglePlot {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        time_plot(ui, "joint_angles", "deg", state, true, |p, state| {
            for (k, name) in state.trial().input_names.iter().enumerate() {
                let color = if k == 0 { egui::Color32::GRAY } else { XYZ[(k - 1) % 3] };
                p.line(
                    Line::new(name.clone(), against_time(state, |i| state.trial().pose(i)[k].to_degrees()))
                        .color(color),
                );
                // The selected poses, on every joint's curve.
                if let Some(sel) = state.pose_selection() {
                    let t = &state.trial().time;
                    let pts: PlotPoints =
                        sel.poses.iter().map(|&q| [t[q], state.trial().pose(q)[k].to_degrees()]).collect();
                    p.points(Points::new("selected", pts).color(color32(SELECTED)).radius(3.0));
                }
            }
        });
    }
}

/// Fig. 9: measured (solid) and predicted (dashed) endpoint coordinates.
pub struct EndpointPlot;
impl Panel for EndpointPlot {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        time_plot(ui, "endpoint", "mm from mean", state, false, |p, state| {
            let trial = state.trial();
            let n = trial.len().max(1) as f64;
            for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
                let mean = trial.measured.iter().map(|y| y[k]).sum::<f64>() / n;
                let meas = against_time(state, |i| trial.measured[i][k] - mean);
                let pred = against_time(state, |i| state.cal.fit().predicted[i][k] - mean);
                p.line(Line::new(format!("{axis} measured"), meas).color(XYZ[k]));
                p.line(Line::new(format!("{axis} predicted"), pred).color(XYZ[k]).style(LineStyle::dashed_loose()));
                pose_markers(p, state, |q| trial.measured[q][k] - mean);
            }
        });
    }
}

/// Fig. 10: endpoint errors with the initial estimate (faint) and now.
pub struct ErrorPlot;
impl Panel for ErrorPlot {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        time_plot(ui, "errors", "error (mm)", state, false, |p, state| {
            for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
                let init = against_time(state, |i| state.cal.initial_fit().errors[i][k]);
                let now = against_time(state, |i| state.cal.fit().errors[i][k]);
                p.line(Line::new(format!("{axis} initial"), init).color(XYZ[k].gamma_multiply(0.35)));
                p.line(Line::new(format!("{axis} current"), now).color(XYZ[k]));
                pose_markers(p, state, |q| state.cal.fit().errors[q][k]);
            }
        });
    }
}
