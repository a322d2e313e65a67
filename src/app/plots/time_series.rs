//! The plots against the trial's time: joint angles (Fig. 8), the measured
//! and predicted endpoint (Fig. 9) and the errors (Fig. 10).

use egui_plot::{Line, LineStyle, MarkerShape, PlotPoints, Points, VLine};

use super::lod::{min_max_columns, visible_range, LodCache, LodKey};
use super::{base_plot, LegendIfRoom, YAxis};
use crate::app::palette::{color32, AXES, AXES_Y_LIGHT, EXCLUDED, OUTLIER, SELECTED, TEST};
use crate::app::panel::Panel;
use crate::app::session::AppState;
use crate::calibration::PoseSet;

/// x, y and z (and the joints after the base), from the shared palette.
/// The x, y and z colours; the y yellow is darker on the light theme.
fn xyz(ui: &egui::Ui) -> [egui::Color32; 3] {
    let y = if ui.visuals().dark_mode { AXES[1] } else { AXES_Y_LIGHT };
    [color32(AXES[0]), color32(y), color32(AXES[2])]
}

/// The poses' times, the visible range and the plot's width: what reduces a
/// curve to its level of detail (`lod`).
struct Reducer<'a> {
    t: &'a [f64],
    range: (f64, f64),
    columns: usize,
}

impl Reducer<'_> {
    /// A curve over every pose.
    fn all(&self, y: impl Fn(usize) -> f64) -> Vec<[f64; 2]> {
        // Only the poses near the visible range are looked at.
        let (a, b) = (self.t.partition_point(|&x| x < self.range.0), self.t.partition_point(|&x| x <= self.range.1));
        // The ends and the neighbours each side, in time order; a pose
        // repeated next to itself changes no column's extremes.
        let n = self.t.len();
        let last = n.saturating_sub(1);
        let poses = [0, a.saturating_sub(1)].into_iter().chain(a..b).chain([b.min(last), last]).filter(|&p| p < n);
        min_max_columns(poses, self.t, y, self.range, self.columns)
    }
    /// Markers at the poses `keep` picks.
    fn marked(&self, keep: impl Fn(usize) -> bool, y: impl Fn(usize) -> f64) -> Vec<[f64; 2]> {
        min_max_columns((0..self.t.len()).filter(|&p| keep(p)), self.t, y, self.range, self.columns)
    }
}

/// A plot against the trial's time with the current pose marked; a click
/// selects the pose nearest in time. `build` makes the curves (at their level
/// of detail, kept in `lod` while the data, range and width stay), `draw`
/// draws them.
#[allow(clippy::too_many_arguments)]
fn time_plot(
    ui: &mut egui::Ui,
    id: &'static str,
    y_label: &str,
    state: &mut AppState,
    legend: bool,
    lod: &mut LodCache,
    build: impl FnOnce(&AppState, &Reducer<'_>) -> Vec<Vec<[f64; 2]>>,
    draw: impl FnOnce(&mut egui_plot::PlotUi<'_>, &AppState, &[Vec<[f64; 2]>]),
) {
    let height = ui.available_height();
    let columns = ui.available_width().max(1.0).round() as usize;
    let t_now = state.trial().time.get(state.playback.pose).copied().unwrap_or(0.0);
    let marker = ui.visuals().warn_fg_color;
    let mut plot = base_plot(id, height, YAxis::Linear).x_axis_label("t (s)").y_axis_label(y_label.to_string());
    if legend {
        plot = plot.legend_if_room(ui);
    }
    let shown = plot.show(ui, |p| {
        let state: &AppState = state;
        let t = &state.trial().time;
        let span = (t.first().copied().unwrap_or(0.0), t.last().copied().unwrap_or(0.0));
        let b = p.plot_bounds();
        let range = visible_range((b.min()[0], b.max()[0]), span, !lod.drawn);
        let key = LodKey { data: (state.cal.revision(), state.loaded.revision), range, columns };
        let curves = lod.get(key, || build(state, &Reducer { t, range, columns }));
        draw(p, state, curves);
        p.vline(VLine::new("", t_now).color(marker));
    });
    lod.drawn = true;
    state.layout.record(id, shown.response.rect);
    if shown.response.clicked() {
        if let Some(at) = shown.response.interact_pointer_pos() {
            let t = shown.transform.value_from_position(at).x;
            if let Some(p) = nearest_in_time(&state.trial().time, t) {
                state.pick_pose(p);
            }
        }
    }
}

/// The pose whose time is nearest `t` (times increase).
fn nearest_in_time(time: &[f64], t: f64) -> Option<usize> {
    let i = time.partition_point(|&x| x < t);
    [i.checked_sub(1), (i < time.len()).then_some(i)]
        .into_iter()
        .flatten()
        .min_by(|&a, &b| (time[a] - t).abs().total_cmp(&(time[b] - t).abs()))
}

/// Markers at the held-out, excluded and outlying poses of one curve
/// (`value(p)`: the curve at pose p), as three point sets.
fn pose_markers(state: &AppState, r: &Reducer<'_>, value: impl Fn(usize) -> f64 + Copy) -> [Vec<[f64; 2]>; 3] {
    let res = state.cal.residuals();
    [
        r.marked(|q| res.sets[q] == PoseSet::Test && !res.outlier[q], value),
        r.marked(|q| res.sets[q] == PoseSet::Excluded, value),
        r.marked(|q| res.outlier[q], value),
    ]
}

fn draw_markers(p: &mut egui_plot::PlotUi<'_>, sets: &[Vec<[f64; 2]>]) {
    let points = |v: &Vec<[f64; 2]>| v.iter().copied().collect::<PlotPoints<'static>>();
    p.points(Points::new("held out", points(&sets[0])).color(color32(TEST)).radius(1.8));
    p.points(Points::new("excluded", points(&sets[1])).color(color32(EXCLUDED)).shape(MarkerShape::Cross).radius(3.0));
    p.points(Points::new("outliers", points(&sets[2])).color(color32(OUTLIER)).filled(false).radius(3.5));
}

fn line(v: &[[f64; 2]]) -> PlotPoints<'static> {
    v.iter().copied().collect()
}

/// Fig. 8: joint angles against time.
#[derive(Default)]
pub struct JointAnglePlot {
    lod: LodCache,
}
impl Panel for JointAnglePlot {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let build = |state: &AppState, r: &Reducer<'_>| {
            let trial = state.trial();
            (0..trial.input_names.len()).map(|k| r.all(|i| trial.pose(i)[k].to_degrees())).collect()
        };
        let xyz = xyz(ui);
        time_plot(ui, "joint_angles", "deg", state, true, &mut self.lod, build, |p, state, curves| {
            for (k, name) in state.trial().input_names.iter().enumerate() {
                let color = if k == 0 { egui::Color32::GRAY } else { xyz[(k - 1) % 3] };
                p.line(Line::new(name.clone(), line(&curves[k])).color(color));
                // The selected poses (a few), on every joint's curve.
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
#[derive(Default)]
pub struct EndpointPlot {
    lod: LodCache,
}
impl Panel for EndpointPlot {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let build = |state: &AppState, r: &Reducer<'_>| {
            let trial = state.trial();
            let n = trial.len().max(1) as f64;
            let mut curves = Vec::new();
            for k in 0..3 {
                let mean = trial.measured.iter().map(|y| y[k]).sum::<f64>() / n;
                curves.push(r.all(|i| trial.measured[i][k] - mean));
                curves.push(r.all(|i| state.cal.fit().predicted[i][k] - mean));
                curves.extend(pose_markers(state, r, |q| trial.measured[q][k] - mean));
            }
            curves
        };
        let xyz = xyz(ui);
        time_plot(ui, "endpoint", "mm from mean", state, false, &mut self.lod, build, |p, _, curves| {
            for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
                let c = &curves[5 * k..5 * k + 5];
                p.line(Line::new(format!("{axis} measured"), line(&c[0])).color(xyz[k]));
                p.line(
                    Line::new(format!("{axis} predicted"), line(&c[1])).color(xyz[k]).style(LineStyle::dashed_loose()),
                );
                draw_markers(p, &c[2..]);
            }
        });
    }
}

/// Fig. 10: endpoint errors with the initial estimate (faint) and now.
#[derive(Default)]
pub struct ErrorPlot {
    lod: LodCache,
}
impl Panel for ErrorPlot {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let build = |state: &AppState, r: &Reducer<'_>| {
            let mut curves = Vec::new();
            for k in 0..3 {
                curves.push(r.all(|i| state.cal.initial_fit().errors[i][k]));
                curves.push(r.all(|i| state.cal.fit().errors[i][k]));
                curves.extend(pose_markers(state, r, |q| state.cal.fit().errors[q][k]));
            }
            curves
        };
        let xyz = xyz(ui);
        time_plot(ui, "errors", "error (mm)", state, false, &mut self.lod, build, |p, _, curves| {
            for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
                let c = &curves[5 * k..5 * k + 5];
                p.line(Line::new(format!("{axis} initial"), line(&c[0])).color(xyz[k].gamma_multiply(0.35)));
                p.line(Line::new(format!("{axis} current"), line(&c[1])).color(xyz[k]));
                draw_markers(p, &c[2..]);
            }
        });
    }
}
