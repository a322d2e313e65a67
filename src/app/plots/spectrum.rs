//! Table 2: the singular values of D, and the identified set's spectrum
//! under each scaling.

use egui_plot::{Line, MarkerShape, PlotPoints, Points};

use super::{base_plot, decade_grid, log10, log_axis, view_switch, LegendIfRoom, YAxis, NUMERICAL_ZERO};
use crate::app::palette::{color32, GHOST};
use crate::app::panel::Panel;
use crate::app::session::{AppState, SvSet};

/// Table 2: singular values on a log scale, unscaled and scaled. A click on
/// a planar or a scaled identified value opens it in the explorer. Its other
/// view sets the identified set's spectrum under each scaling side by side.
#[derive(Default)]
pub struct SingularValuePlot {
    pub by_scaling: bool,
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

/// Table 2's own values: its unscaled 12 and scaled 9.
type PaperSeries = [(&'static str, Vec<[f64; 2]>, egui::Color32); 2];

fn paper_series() -> PaperSeries {
    [
        ("paper, Table 2, unscaled", spectrum_points(&crate::paper::TABLE_2_UNSCALED), egui::Color32::GRAY),
        (
            "paper, Table 2, scaled",
            spectrum_points(&crate::paper::TABLE_2_SCALED),
            egui::Color32::from_rgb(90, 170, 240),
        ),
    ]
}

/// Table 2's values as faint crosses: from the paper's simulated poses, not ours.
fn draw_paper(p: &mut egui_plot::PlotUi<'_>, paper: &PaperSeries) {
    for (name, pts, color) in paper {
        p.points(
            Points::new(*name, PlotPoints::from(pts.clone()))
                .shape(MarkerShape::Cross)
                .radius(4.0)
                .color(color.gamma_multiply(0.5)),
        );
    }
}

/// The plotted points of a spectrum: numerically zero values (round-off,
/// different on every machine) on the floor of the axis.
pub fn spectrum_points(sv: &[f64]) -> Vec<[f64; 2]> {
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
        let scaled = scaled_series_name(state);
        let planar = format!("{n_planar} planar, unscaled");
        let series = [
            (planar.as_str(), &planar_pts, egui::Color32::GRAY, Some(SvSet::Planar)),
            ("identified, unscaled", &unscaled_pts, egui::Color32::from_rgb(235, 160, 60), None),
            (scaled.as_str(), &scaled_pts, egui::Color32::from_rgb(90, 170, 240), Some(SvSet::Identified)),
        ];
        let paper = state.is_the_papers_finger().then(paper_series);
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
                if let Some(paper) = &paper {
                    draw_paper(p, paper);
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
        // The clickable values: the planar and the scaled identified spectrum.
        let clickable: Vec<(SvSet, &Vec<[f64; 2]>)> =
            series.iter().filter_map(|(_, pts, _, set)| set.map(|s| (s, *pts))).collect();
        // Each clickable point, for tests and the lesson: "sv_planar_10", ...
        for (set, pts) in &clickable {
            for (k, q) in pts.iter().enumerate() {
                let at = shown.transform.position_from_point(&egui_plot::PlotPoint::new(q[0], q[1]));
                let rect = egui::Rect::from_center_size(at, egui::vec2(6.0, 6.0));
                state.layout.record(format!("sv_{}_{}", set.name(), k + 1), rect);
            }
        }
        if shown.response.clicked() {
            let at = shown.response.interact_pointer_pos();
            if let Some(picked) = at.and_then(|at| nearest_value(&shown.transform, &clickable, at)) {
                state.explorer.selected = Some(picked);
            }
        }
    }
}

/// The scaled identified spectrum's name. It is the explorer's D: every pose,
/// unweighted; the fit summary's κ uses the fitted poses with their weights,
/// so the name says so when they differ.
fn scaled_series_name(state: &AppState) -> String {
    let subset =
        state.cal.fit_poses() < state.trial().len() || state.cal.options().loss != crate::calibration::Loss::Linear;
    format!(
        "identified, {} scaling{}",
        state.cal.options().scaling.name(),
        if subset { ", all poses unweighted" } else { "" }
    )
}

/// The clickable singular value drawn nearest `at` (within 12 points).
fn nearest_value(
    transform: &egui_plot::PlotTransform,
    clickable: &[(SvSet, &Vec<[f64; 2]>)],
    at: egui::Pos2,
) -> Option<(SvSet, usize)> {
    let mut best: Option<(SvSet, usize, f32)> = None;
    for (set, pts) in clickable {
        for (k, q) in pts.iter().enumerate() {
            let d = transform.position_from_point(&egui_plot::PlotPoint::new(q[0], q[1])).distance(at);
            if d <= 12.0 && best.is_none_or(|b| d < b.2) {
                best = Some((*set, k, d));
            }
        }
    }
    best.map(|(set, k, _)| (set, k))
}
