//! The paper's figures as live egui_plot panels; each reads the calibration
//! every frame, so every plot changes with every step.

use egui_plot::{GridMark, Legend, Line, LineStyle, MarkerShape, Plot, PlotPoints, Points, VLine};

use super::explorer::SvSet;
use super::palette::{color32, EXCLUDED, GHOST, OUTLIER, SELECTED, TEST};
use super::panel::Panel;
use super::state::AppState;
use crate::calibration::PoseSet;

const X: egui::Color32 = egui::Color32::from_rgb(230, 80, 70);
const Y: egui::Color32 = egui::Color32::from_rgb(80, 190, 90);
const Z: egui::Color32 = egui::Color32::from_rgb(80, 130, 235);
const XYZ: [egui::Color32; 3] = [X, Y, Z];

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

/// The readout under the cursor: the nearest curve's name and the point.
fn hover_label(y: YAxis) -> impl Fn(&egui_plot::HoverPosition<'_>) -> Option<String> {
    move |h| {
        let (name, p) = match h {
            egui_plot::HoverPosition::NearDataPoint { plot_name, position, .. } => (*plot_name, *position),
            egui_plot::HoverPosition::Elsewhere { position } => ("", *position),
        };
        let value = match y {
            YAxis::Linear => format!("{:.4}", p.y),
            YAxis::Log10 => format!("{:.4e}", 10f64.powf(p.y)),
        };
        let name = if name.is_empty() { String::new() } else { format!("{name}\n") };
        Some(format!("{name}x = {:.3}\ny = {value}", p.x))
    }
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
        .label_formatter(hover_label(y))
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
}

impl LegendIfRoom for Plot<'_> {
    fn legend_if_room(self, ui: &egui::Ui) -> Self {
        if ui.available_width() >= LEGEND_MIN_WIDTH {
            self.legend(small_legend())
        } else {
            self
        }
    }
}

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

/// Table 2: singular values on a log scale, unscaled and scaled. A click on
/// a planar or a scaled identified value opens it in the explorer. Its other
/// view sets the identified set's spectrum under each scaling side by side.
#[derive(Default)]
pub struct SingularValuePlot {
    pub by_scaling: bool,
}

/// A row of small toggles above a plot.
/// A row of small toggles above a plot; each is recorded in the layout as
/// `{id}_{k}` (k from 0) for tests and the lesson.
fn view_switch<T: PartialEq + Copy>(
    ui: &mut egui::Ui,
    layout: &mut super::Layout,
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

/// The identified set's singular values under none, column and extremal
/// scaling, each with its kappa (section 3.3).
fn scalings_plot(ui: &mut egui::Ui, state: &mut AppState, height: f32) {
    let series: Vec<(String, Vec<[f64; 2]>)> = state
        .spectra_by_scaling()
        .iter()
        .map(|(sc, sp)| {
            let k = sp.condition_number.map_or("rank deficient".to_string(), |k| format!("{k:.3e}"));
            (format!("{}: κ {k}", sc.name()), spectrum_points(&sp.singular_values))
        })
        .collect();
    let colors = [egui::Color32::GRAY, egui::Color32::from_rgb(120, 200, 120), egui::Color32::from_rgb(90, 170, 240)];
    let shown = base_plot("singular_values_by_scaling", height, YAxis::Log10)
        .legend_if_room(ui)
        .x_axis_label("k")
        .y_axis_label("sigma_k")
        .y_axis_formatter(log_axis)
        .y_grid_spacer(decade_grid)
        .show(ui, |p| {
            for ((name, pts), c) in series.into_iter().zip(colors) {
                p.line(Line::new("", PlotPoints::from(pts.clone())).color(c.gamma_multiply(0.6)));
                p.points(Points::new(name, PlotPoints::from(pts)).color(c).radius(3.0));
            }
        });
    state.layout.record("singular_values_by_scaling", shown.response.rect);
}

/// The plotted points of a spectrum: numerically zero values (round-off,
/// different on every machine) on the floor of the axis.
pub(super) fn spectrum_points(sv: &[f64]) -> Vec<[f64; 2]> {
    let s1 = sv.first().copied().unwrap_or(0.0);
    sv.iter()
        .enumerate()
        .map(|(k, &s)| [k as f64 + 1.0, if s <= s1 * 1e-12 { NUMERICAL_ZERO } else { log10(s) }])
        .collect()
}

impl Panel for SingularValuePlot {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        view_switch(
            ui,
            &mut state.layout,
            "sv_view",
            &mut self.by_scaling,
            &[(false, "Table 2"), (true, "under each scaling")],
        );
        let height = ui.available_height();
        if self.by_scaling {
            scalings_plot(ui, state, height);
            return;
        }
        let (planar_pts, unscaled_pts, scaled_pts, n_planar) = {
            let d = state.derived();
            (
                spectrum_points(&d.planar.singular_values),
                spectrum_points(&d.current_unscaled.singular_values),
                spectrum_points(&d.identified_scaled.singular_values),
                d.planar_parameters.len(),
            )
        };
        // The explorer's D: every pose, unweighted; the fit summary's κ uses
        // the fitted poses with their weights, so say so when they differ.
        let subset =
            state.cal.fit_poses() < state.trial().len() || state.cal.options().loss != crate::calibration::Loss::Linear;
        let scaled = format!(
            "identified, {} scaling{}",
            state.cal.options().scaling.name(),
            if subset { ", all poses unweighted" } else { "" }
        );
        let planar = format!("{n_planar} planar, unscaled");
        let series = [
            (planar.as_str(), &planar_pts, egui::Color32::GRAY, Some(SvSet::Planar)),
            ("identified, unscaled", &unscaled_pts, egui::Color32::from_rgb(235, 160, 60), None),
            (scaled.as_str(), &scaled_pts, egui::Color32::from_rgb(90, 170, 240), Some(SvSet::Identified)),
        ];
        let selected = state.explorer.selected;
        let shown = base_plot("singular_values", height, YAxis::Log10)
            .legend_if_room(ui)
            .x_axis_label("k")
            .y_axis_label("sigma_k")
            .y_axis_formatter(log_axis)
            .y_grid_spacer(decade_grid)
            .include_y(NUMERICAL_ZERO)
            .include_y(4.0)
            .show(ui, |p| {
                for (name, pts, color, _) in &series {
                    p.line(Line::new("", PlotPoints::from((*pts).clone())).color(color.gamma_multiply(0.6)));
                    p.points(Points::new(*name, PlotPoints::from((*pts).clone())).color(*color).radius(3.0));
                }
                // The explorer's sigma_k, ringed.
                if let Some((set, k)) = selected {
                    let pts = if set == SvSet::Planar { &planar_pts } else { &scaled_pts };
                    if let Some(q) = pts.get(k) {
                        p.points(
                            Points::new("", PlotPoints::from(vec![*q]))
                                .shape(MarkerShape::Circle)
                                .filled(false)
                                .radius(7.0)
                                .color(color32(GHOST)),
                        );
                    }
                }
            });
        state.layout.record("singular_values", shown.response.rect);
        // Each clickable point, for tests and the lesson: "sv_planar_10", ...
        for (_, pts, _, set) in &series {
            let Some(set) = set else { continue };
            for (k, q) in pts.iter().enumerate() {
                let at = shown.transform.position_from_point(&egui_plot::PlotPoint::new(q[0], q[1]));
                let rect = egui::Rect::from_center_size(at, egui::vec2(6.0, 6.0));
                state.layout.record(format!("sv_{}_{}", set.name(), k + 1), rect);
            }
        }
        if shown.response.clicked() {
            let Some(at) = shown.response.interact_pointer_pos() else { return };
            let mut best: Option<(SvSet, usize, f32)> = None;
            for (_, pts, _, set) in &series {
                let Some(set) = set else { continue };
                for (k, q) in pts.iter().enumerate() {
                    let s = shown.transform.position_from_point(&egui_plot::PlotPoint::new(q[0], q[1]));
                    let d = s.distance(at);
                    if d <= 12.0 && best.is_none_or(|b| d < b.2) {
                        best = Some((*set, k, d));
                    }
                }
            }
            if let Some((set, k, _)) = best {
                state.explorer.selected = Some((set, k));
            }
        }
    }
}

/// Fig. 7: condition number and observability index against the number of
/// poses, on twin axes: log10 κ on the left, the observability measures on
/// the right (mapped onto the left axis's range, and read back on hover).
pub struct ConditioningPlot;

/// An affine map from a right-axis range onto a left-axis range.
#[derive(Clone, Copy, Debug, PartialEq)]
struct TwinAxis {
    left: (f64, f64),
    right: (f64, f64),
}

impl TwinAxis {
    fn new(left: impl Iterator<Item = f64>, right: impl Iterator<Item = f64>) -> TwinAxis {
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
    fn to_left(self, v: f64) -> f64 {
        self.left.0 + (v - self.right.0) / (self.right.1 - self.right.0) * (self.left.1 - self.left.0)
    }
    /// A left-axis position as a right-axis value.
    fn to_right(self, y: f64) -> f64 {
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
            .label_formatter(move |h| {
                let (name, p) = match h {
                    egui_plot::HoverPosition::NearDataPoint { plot_name, position, .. } => (*plot_name, *position),
                    egui_plot::HoverPosition::Elsewhere { position } => ("", *position),
                };
                let value = if name.starts_with('O') {
                    format!("O = {:.4}", twin.to_right(p.y))
                } else if name.is_empty() {
                    format!("log10 κ = {:.3}, O = {:.4}", p.y, twin.to_right(p.y))
                } else {
                    format!("κ = {:.4e}", 10f64.powf(p.y))
                };
                let name = if name.is_empty() { String::new() } else { format!("{name}\n") };
                Some(format!("{name}poses = {:.0}\n{value}", p.x))
            })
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

/// What the convergence plot shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ConvergenceView {
    /// RMS per iteration, with the test RMS and a kept ghost run.
    #[default]
    Rms,
    /// Each identified parameter's change from the initial estimate, in
    /// units of its extremal factor t_j (about 1 mm at the fingertip each).
    Parameters,
    /// The scaled step's norm, the LM damping and the rejected tries.
    Step,
}

/// Convergence: the RMS, the parameter trajectories or the steps, per iteration.
#[derive(Default)]
pub struct ConvergencePlot {
    pub view: ConvergenceView,
}

const ORANGE: egui::Color32 = egui::Color32::from_rgb(235, 160, 60);

impl Panel for ConvergencePlot {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        view_switch(
            ui,
            &mut state.layout,
            "convergence_view",
            &mut self.view,
            &[
                (ConvergenceView::Rms, "RMS"),
                (ConvergenceView::Parameters, "parameters"),
                (ConvergenceView::Step, "step, damping"),
            ],
        );
        let height = ui.available_height();
        let shown = match self.view {
            ConvergenceView::Rms => rms_plot(ui, state, height),
            ConvergenceView::Parameters => trajectory_plot(ui, state, height),
            ConvergenceView::Step => step_plot(ui, state, height),
        };
        state.layout.record("convergence", shown);
    }
}

fn iteration_plot(id: &str, height: f32, y: YAxis) -> Plot<'static> {
    base_plot(id, height, y).x_axis_label("iteration").include_x(0.0).include_x(5.0)
}

fn rms_plot(ui: &mut egui::Ui, state: &AppState, height: f32) -> egui::Rect {
    let mut pts = vec![[0.0, log10(state.cal.initial_fit().rms_mm)]];
    pts.extend(state.cal.history().iter().map(|h| [h.iteration as f64, log10(h.rms_mm)]));
    let initial_test = state.cal.test_rms_mm(state.cal.initial_fit()).map(|r| [0.0, log10(r)]);
    let test_rms: Vec<Option<[f64; 2]>> = std::iter::once(initial_test)
        .chain(state.cal.history().iter().map(|h| h.test_rms_mm.map(|r| [h.iteration as f64, log10(r)])))
        .collect();
    let ghost = state
        .ghost()
        .map(|g| (format!("ghost: {}", g.label), g.rms.iter().map(|p| [p[0], log10(p[1])]).collect::<Vec<_>>()));
    let o = state.cal.options();
    let now = format!("RMS: {}, {} scaling", o.method.label(), o.scaling.name());
    let mut plot = iteration_plot("convergence", height, YAxis::Log10)
        .y_axis_label("RMS (mm)")
        .y_axis_formatter(log_axis)
        .y_grid_spacer(decade_grid);
    if ghost.is_some() {
        plot = plot.legend_if_room(ui);
    }
    plot.show(ui, |p| {
        if let Some((name, g)) = ghost {
            let c = egui::Color32::from_gray(150);
            p.line(Line::new(name.clone(), PlotPoints::from(g.clone())).color(c).style(LineStyle::dashed_loose()));
            p.points(Points::new(name, PlotPoints::from(g)).radius(2.5).color(c).shape(MarkerShape::Square));
        }
        // Held-out poses: the test RMS at each iteration, beside the training RMS.
        let test: Vec<[f64; 2]> = test_rms.iter().flatten().copied().collect();
        if !test.is_empty() {
            p.line(Line::new("test RMS", PlotPoints::from(test.clone())).color(color32(TEST)));
            p.points(Points::new("test RMS", PlotPoints::from(test)).radius(2.5).color(color32(TEST)));
        }
        p.line(Line::new(now.clone(), PlotPoints::from(pts.clone())).color(ORANGE));
        p.points(Points::new(now, PlotPoints::from(pts)).radius(3.0).color(ORANGE));
    })
    .response
    .rect
}

fn trajectory_plot(ui: &mut egui::Ui, state: &AppState, height: f32) -> egui::Rect {
    let cal = &state.cal;
    let names: Vec<String> = cal.identified().iter().map(|&j| cal.model().parameters()[j].name.clone()).collect();
    let curves: Vec<Vec<[f64; 2]>> = cal
        .identified()
        .iter()
        .map(|&j| {
            let t = cal.extremal_factors()[j].max(f64::MIN_POSITIVE);
            let p0 = cal.initial_parameters()[j];
            std::iter::once([0.0, 0.0])
                .chain(cal.history().iter().map(|h| [h.iteration as f64, (h.parameters[j] - p0) / t]))
                .filter(|q| q[1].is_finite())
                .collect()
        })
        .collect();
    iteration_plot("convergence_parameters", height, YAxis::Linear)
        .y_axis_label("Δφ_j / t_j")
        .legend_if_room(ui)
        .show(ui, |p| {
            for (k, (name, c)) in names.into_iter().zip(curves).enumerate() {
                let color = egui::epaint::Hsva::new(k as f32 / 9.0, 0.7, 0.9, 1.0);
                p.line(Line::new(name.clone(), PlotPoints::from(c.clone())).color(color));
                p.points(Points::new(name, PlotPoints::from(c)).radius(2.0).color(color));
            }
        })
        .response
        .rect
}

fn step_plot(ui: &mut egui::Ui, state: &AppState, height: f32) -> egui::Rect {
    let h = state.cal.history();
    let step: Vec<[f64; 2]> = h.iter().map(|r| [r.iteration as f64, log10(r.step_norm)]).collect();
    let damping: Vec<[f64; 2]> =
        h.iter().filter_map(|r| r.damping.filter(|d| *d > 0.0).map(|d| [r.iteration as f64, log10(d)])).collect();
    let rejected: Vec<[f64; 2]> =
        h.iter().filter(|r| r.rejected > 0).map(|r| [r.iteration as f64, log10(r.step_norm)]).collect();
    let counts: Vec<(f64, f64, usize)> =
        h.iter().filter(|r| r.rejected > 0).map(|r| (r.iteration as f64, log10(r.step_norm), r.rejected)).collect();
    iteration_plot("convergence_steps", height, YAxis::Log10)
        .y_axis_label("|step|, λ")
        .y_axis_formatter(log_axis)
        .y_grid_spacer(decade_grid)
        .legend_if_room(ui)
        .show(ui, |p| {
            p.line(Line::new("scaled step norm", PlotPoints::from(step.clone())).color(ORANGE));
            p.points(Points::new("scaled step norm", PlotPoints::from(step)).radius(3.0).color(ORANGE));
            if !damping.is_empty() {
                let c = egui::Color32::from_rgb(90, 170, 240);
                p.line(Line::new("LM damping λ", PlotPoints::from(damping.clone())).color(c));
                p.points(Points::new("LM damping λ", PlotPoints::from(damping)).radius(3.0).color(c));
            }
            if !rejected.is_empty() {
                let c = color32(OUTLIER);
                p.points(
                    Points::new("after rejected tries", PlotPoints::from(rejected)).radius(6.0).filled(false).color(c),
                );
                for (x, y, n) in counts {
                    p.text(
                        egui_plot::Text::new("", egui_plot::PlotPoint::new(x, y + 0.4), format!("{n} rejected"))
                            .color(c),
                    );
                }
            }
        })
        .response
        .rect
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
            joint: JointAnglePlot,
            endpoint: EndpointPlot,
            errors: ErrorPlot,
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
        let w = ((ui.available_width() - 2.0 * spacing.x) / 3.0).max(60.0);
        let h = ((ui.available_height() - 2.0 * title_h - 3.0 * spacing.y) / 2.0).max(60.0);
        let cell = |ui: &mut egui::Ui, title: &str, plot: &mut dyn Panel, state: &mut AppState| {
            ui.vertical(|ui| {
                ui.set_width(w);
                ui.add(egui::Label::new(egui::RichText::new(title).strong()).truncate());
                ui.allocate_ui(egui::vec2(w, h), |ui| plot.ui(ui, state));
            });
        };
        egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
            ui.horizontal(|ui| {
                cell(ui, "Joint angles (Fig. 8)", &mut self.joint, state);
                cell(ui, "Endpoint (Fig. 9): measured solid, predicted dashed", &mut self.endpoint, state);
                cell(ui, "Errors (Fig. 10): initial faint, now bright", &mut self.errors, state);
            });
            ui.horizontal(|ui| {
                cell(ui, "Singular values (Table 2); zeros on the floor", &mut self.singular, state);
                cell(ui, "Conditioning vs poses (Fig. 7)", &mut self.conditioning, state);
                let title =
                    if state.cal.holdout().is_some() { "Convergence: train, test (cyan)" } else { "Convergence" };
                cell(ui, title, &mut self.convergence, state);
            });
        });
    }
}

#[cfg(test)]
mod tests {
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
