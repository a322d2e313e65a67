//! Convergence per iteration: the RMS (with the test RMS and a kept ghost),
//! the parameter trajectories, or the steps and the damping.

use egui_plot::{Line, LineStyle, MarkerShape, Plot, PlotPoints, Points};

use super::{base_plot, decade_grid, log10, log_axis, view_switch, LegendIfRoom, YAxis};
use crate::app::palette::{color32, OUTLIER, TEST};
use crate::app::panel::Panel;
use crate::app::session::AppState;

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
    let log = |series: &[[f64; 2]]| series.iter().map(|p| [p[0], log10(p[1])]).collect::<Vec<_>>();
    let pts = log(&state.rms_by_iteration());
    let initial_test = state.cal.test_rms_mm(state.cal.initial_fit()).map(|r| [0.0, log10(r)]);
    let test_rms: Vec<Option<[f64; 2]>> = std::iter::once(initial_test)
        .chain(state.cal.history().iter().map(|h| h.test_rms_mm.map(|r| [h.iteration as f64, log10(r)])))
        .collect();
    let ghost = state.ghost().map(|g| (format!("ghost: {}", g.label), log(&g.rms)));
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
    let names = cal.model().parameter_names(cal.identified());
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
        .legend_if_it_fits(ui, names.len(), height)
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
