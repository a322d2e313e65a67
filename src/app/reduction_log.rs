//! *Reduce model* as a walkthrough of Table 3: each click removes one
//! parameter and shows why (the singular values before and after, the null
//! space's weight on each parameter, kappa before and after, one sentence);
//! the last click applies the scaling. Back undoes a row. The log belongs to
//! one problem and disappears when the trial, the initial values or the flags
//! change.

use egui_plot::{Line, Plot, PlotPoints, Points};

use super::explorer::component_bars;
use super::panel::Panel;
use super::plots::spectrum_points;
use super::session::signed_column;
use super::session::AppState;
use crate::calibration::{null_participation, Reduction, ReductionRule, Spectrum};

#[derive(Default)]
pub struct ReductionLog;

fn kappa(v: Option<f64>) -> String {
    v.map_or("rank deficient".to_string(), |k| format!("{k:.3e}"))
}

/// What the null space (or, at full rank, the last singular vector) says
/// about each parameter: the bar chart's values and its caption.
fn evidence(s: &Spectrum) -> (Vec<f64>, String) {
    let n = s.v.ncols();
    if s.rank + 1 == n || (s.rank == n && n > 0) {
        // One vector: v_n itself, signed as in the explorer.
        let v = signed_column(s, n - 1);
        let what = if s.rank < n { "the null vector" } else { "the last singular vector" };
        (v, format!("v{n}, {what}"))
    } else {
        // Several null vectors: any basis will do, so show each parameter's
        // weight in the null space (the row norms of V's null columns).
        (null_participation(s), format!("weight in the null space of v{}–v{n}", s.rank + 1))
    }
}

/// Singular values before (grey) and after (orange) a removal, log scale.
fn before_after(ui: &mut egui::Ui, before: &[f64], after: &[f64]) {
    Plot::new("reduction_sv")
        .height(110.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .legend(egui_plot::Legend::default().position(egui_plot::Corner::RightTop).text_style(egui::TextStyle::Small))
        .y_axis_formatter(|m, _| format!("1e{}", m.value.round() as i64))
        .include_y(-16.0)
        .include_y(4.0)
        .show(ui, |p| {
            for (name, sv, c) in
                [("before", before, egui::Color32::GRAY), ("after", after, egui::Color32::from_rgb(235, 160, 60))]
            {
                let q = spectrum_points(sv);
                p.line(Line::new("", PlotPoints::from(q.clone())).color(c.gamma_multiply(0.6)));
                p.points(Points::new(name, PlotPoints::from(q)).color(c).radius(3.0));
            }
        });
}

/// The row just applied, explained.
fn explain(ui: &mut egui::Ui, state: &AppState, r: &Reduction, shown: usize) {
    let names = |idx: &[usize]| -> Vec<String> { state.model().parameter_names(idx) };
    if shown == 0 {
        ui.label(format!(
            "Start: the {} planar parameters, κ {}. Reduce model removes one parameter per click.",
            r.start.len(),
            kappa(r.start_spectrum.condition_number)
        ));
        return;
    }
    if shown > r.steps.len() {
        let before = r.steps.last().map_or(r.start_spectrum.condition_number, |s| s.condition_number);
        ui.label(egui::RichText::new(format!("Row {shown}: extremal parameter scaling")).strong());
        let rank = r.steps.last().map_or(r.start_spectrum.rank, |s| s.rank);
        let full = rank == r.remaining.len();
        ui.label(format!(
            "{}scaling the columns by the extremal factors t_j (section 3.3) takes κ from {} to {}.",
            if full { "D is full rank; " } else { "D is still rank deficient; " },
            kappa(before),
            kappa(r.scaled_condition_number)
        ));
        return;
    }
    let step = &r.steps[shown - 1];
    ui.label(egui::RichText::new(format!("Row {shown}: remove {}", step.removed)).strong());
    ui.label(&step.why);
    ui.label(format!(
        "κ before {}, after {}; rank {} of {}, then {} of {}.",
        kappa(step.spectrum_before.condition_number),
        kappa(step.condition_number),
        step.spectrum_before.rank,
        step.before.len(),
        step.rank,
        step.parameters_left
    ));
    before_after(ui, &step.spectrum_before.singular_values, &step.singular_values_after);
    let (values, caption) = evidence(&step.spectrum_before);
    let chosen: Vec<usize> = step.before.iter().position(|&j| j == step.removed_index).into_iter().collect();
    ui.label(egui::RichText::new(format!("{caption}; {} highlighted", step.removed)).small());
    component_bars(ui, "reduction_bars", &names(&step.before), &values, &chosen, 16.0 * values.len() as f32 + 40.0);
}

impl Panel for ReductionLog {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let walk = state.reduction_walk().map(|(r, shown)| (r.steps.len() + 1, shown));
        let next_label = match state.reduction_walk() {
            Some((r, shown)) if shown < r.steps.len() => format!("Reduce model: remove {}", r.steps[shown].removed),
            Some((r, shown)) if shown == r.steps.len() => "Reduce model: apply scaling".to_string(),
            Some(_) => "Reduce model (done)".to_string(),
            None => "Reduce model".to_string(),
        };
        ui.horizontal(|ui| {
            let done = walk.is_some_and(|(n, shown)| shown >= n);
            let b = ui.add_enabled(!done, egui::Button::new(next_label)).on_hover_text(
                "Table 3, one row per click: from the model's planar start set (the finger's 12) to a full-rank, well-conditioned set",
            );
            if state.layout.named("reduce_model", b).clicked() {
                state.reduction_forward();
            }
            if walk.is_some() {
                let r = ui.add_enabled(walk.is_some_and(|(_, s)| s > 0), egui::Button::new("Back"));
                if state.layout.named("reduce_back", r).clicked() {
                    state.reduction_back();
                }
                let r = ui.add_enabled(!done, egui::Button::new("All"));
                if state.layout.named("reduce_all", r).clicked() {
                    state.reduce_model();
                }
            }
            let describe: fn(ReductionRule) -> &'static str = ReductionRule::describe;
            super::widgets::choice_combo(ui, "reduction_rule", &mut state.reduction.rule, &ReductionRule::ALL, Some(describe));
        });
        let Some((r, shown)) = state.reduction_walk() else { return };
        ui.weak(format!("rule: {}", r.rule.describe()));
        table(ui, state.is_the_papers_finger(), r, shown);
        for n in &r.notes {
            ui.colored_label(ui.visuals().warn_fg_color, n);
        }
        let frame = egui::Frame::group(ui.style()).show(ui, |ui| explain(ui, state, r, shown));
        state.layout.record("reduction_step", frame.response.rect);
    }
}

/// Table 3 as far as the walk has gone, with the paper's κ beside ours when
/// the model is the paper's finger.
fn table(ui: &mut egui::Ui, paper: bool, r: &Reduction, shown: usize) {
    // Table 3's own κ, faint, row by row (the paper's finger only).
    let paper_kappa = |ui: &mut egui::Ui, row: usize| {
        if paper {
            let k = crate::paper::TABLE_3
                .get(row)
                .map_or(String::new(), |r| r.2.map_or("∞".into(), |k| format!("{k:.3e}")));
            ui.weak(k);
        }
    };
    egui::Grid::new("reduction").num_columns(if paper { 4 } else { 3 }).striped(true).show(ui, |ui| {
        ui.strong("params");
        ui.strong("eliminated");
        ui.strong("κ (unscaled)");
        if paper {
            ui.weak("paper");
        }
        ui.end_row();
        ui.label(r.start.len().to_string());
        ui.label("");
        ui.label(kappa(r.start_spectrum.condition_number));
        paper_kappa(ui, 0);
        ui.end_row();
        for (k, s) in r.steps.iter().take(shown).enumerate() {
            ui.label(s.parameters_left.to_string());
            ui.label(&s.removed).on_hover_text(&s.why);
            ui.label(kappa(s.condition_number));
            paper_kappa(ui, k + 1);
            ui.end_row();
        }
        if shown > r.steps.len() {
            ui.label(r.remaining.len().to_string());
            ui.label("extremal scaling");
            ui.label(egui::RichText::new(kappa(r.scaled_condition_number)).strong())
                .on_hover_text("κ of the scaled D (extremal factors), not the unscaled one");
            paper_kappa(ui, r.steps.len() + 1);
            ui.end_row();
        }
    });
    if paper {
        ui.weak(
            "paper: Table 3, from its own simulated poses (Table 2 too). Its 5.00e17 and 2.20e16 divide by a \
             rounding error: D is rank deficient there, as shown here. Its real trial reached 61.9 (section 3.4).",
        );
    }
}
