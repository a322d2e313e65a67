//! The parameters of Tables 1 and 4: identify flags, editable initial values,
//! current values, change and standard error. All rows are always reachable:
//! the table takes the height it needs inside the side panel's scroll area.

use super::panel::Panel;
use super::session::AppState;

/// Below this width (points) the table is compact (`header_row`).
const COMPACT_WIDTH: f32 = 480.0;
/// Below this width (a portrait tablet's side panel) it is also packed
/// closer, with a digit less in the current values.
const NARROW_WIDTH: f32 = 340.0;

/// Initial values being dragged: the solver restarts once, on release.
#[derive(Default)]
pub struct ParameterTable {
    pending: Option<Vec<f64>>,
    /// Show the other estimator's converged values and standard errors beside these.
    pub both_estimators: bool,
}

/// The table's header: the fixed columns, then those shown only sometimes.
/// A narrow panel leaves out the unit and change columns (the unit is on
/// the name's hover), so that the standard errors stay in sight.
/// Returns the std err header's rectangle.
fn header_row(ui: &mut egui::Ui, compact: bool, truth: bool, ghost: Option<&str>, paper: bool) -> egui::Rect {
    let all = ["name", "unit", "id", "initial", "current", "change", "std err"];
    let mut std_err = egui::Rect::NOTHING;
    for h in all.into_iter().filter(|h| !compact || !["unit", "change"].contains(h)) {
        std_err = ui.strong(h).rect;
    }
    if truth {
        ui.strong("vs truth").on_hover_text("current − the value the trial was simulated with (hover a value for it)");
    }
    if let Some(label) = ghost {
        ui.strong("ghost").on_hover_text(format!("the kept run: {label}"));
    }
    if paper {
        ui.weak("paper").on_hover_text(
            "Table 4: the paper's calibrated values of its real trial; ours are fitted to the loaded trial, \
             and the samples are simulated from Table 4's finger with the paper's noise (section 3.6), \
             so they land near these, within their standard errors and the noise's bias",
        );
    }
    ui.end_row();
    std_err
}

fn fmt_value(v: f64, unit: &str) -> String {
    if unit == "mm" {
        format!("{v:.3}")
    } else {
        format!("{v:.5}")
    }
}

/// A current value; in a narrow table a digit less (10 µm and 100 µrad
/// are below any standard error here), so that the standard errors fit.
fn fmt_current(v: f64, unit: &str, narrow: bool) -> String {
    match (narrow, unit == "mm") {
        (false, _) => fmt_value(v, unit),
        (true, true) => format!("{v:.2}"),
        (true, false) => format!("{v:.4}"),
    }
}

/// The table's grid: `extra` optional columns beside the fixed ones; a
/// narrow one packs its columns closer.
fn table_grid(ui: &egui::Ui, compact: bool, narrow: bool, extra: usize) -> egui::Grid {
    let spacing = if narrow { egui::vec2(5.0, ui.spacing().item_spacing.y) } else { ui.spacing().item_spacing };
    let columns = if compact { 5 } else { 7 } + extra;
    egui::Grid::new("parameters").num_columns(columns).striped(true).spacing(spacing)
}

/// The other estimator's name, values, standard errors and whether it converged.
type Other = (crate::calibration::Estimator, Vec<f64>, Vec<Option<f64>>, bool);

impl ParameterTable {
    /// The title and the both-estimators switch; the other estimator's fit when on.
    fn header(&mut self, ui: &mut egui::Ui, state: &mut AppState) -> Option<Other> {
        ui.horizontal(|ui| {
            ui.label(egui::RichText::new("Parameters (Tables 1 and 4)").strong());
            let r = ui.checkbox(&mut self.both_estimators, "both estimators");
            state.layout.named("both_estimators", r).on_hover_text(
                "beside this fit, the other estimator's converged values and standard errors \
                 (least squares | errors in variables) on the same trial",
            );
        });
        self.both_estimators.then(|| {
            let o = state.other_estimator();
            (o.estimator, o.parameters.clone(), o.std_errors.clone(), o.converged)
        })
    }
}

/// The identified parameters as each estimator fits them, least squares
/// first, with their standard errors and the difference in the larger one.
fn side_by_side(ui: &mut egui::Ui, state: &mut AppState, this_se: &[Option<f64>], other: &Other) {
    let (e_other, other_values, other_se, converged) = other;
    let this = (state.cal.options().estimator, state.cal.parameters().to_vec(), this_se.to_vec());
    let that = (*e_other, other_values.clone(), other_se.clone());
    let (a, b) = if this.0 == crate::calibration::Estimator::LeastSquares { (this, that) } else { (that, this) };
    ui.add_space(4.0);
    let note = if *converged { "" } else { " (the other did not converge)" };
    ui.label(egui::RichText::new(format!("Least squares | errors in variables{note}")).strong());
    let se = |v: Option<f64>| v.map_or("-".to_string(), |e| format!("{e:.2e}"));
    let grid = egui::Grid::new("estimators_side_by_side").num_columns(6).striped(true).show(ui, |ui| {
        for h in ["name", "ls", "ls err", "eiv", "eiv err", "Δ / err"] {
            ui.strong(h);
        }
        ui.end_row();
        let model = state.model();
        for &j in state.cal.identified() {
            let unit = &model.parameters()[j].unit;
            ui.label(model.parameter_name(j));
            ui.monospace(fmt_value(a.1[j], unit));
            ui.monospace(se(a.2[j]));
            ui.monospace(fmt_value(b.1[j], unit));
            ui.monospace(se(b.2[j]));
            let larger = a.2[j].zip(b.2[j]).map(|(x, y)| x.max(y)).filter(|e| *e > 0.0);
            ui.monospace(larger.map_or("-".into(), |e| format!("{:+.2}", (b.1[j] - a.1[j]) / e)))
                .on_hover_text("(eiv − ls) over the larger standard error");
            ui.end_row();
        }
    });
    state.layout.record("estimators_side_by_side", grid.response.rect);
}

impl Panel for ParameterTable {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let other = self.header(ui, state);
        let model = state.model().clone();
        let stats = state.cal.statistics().clone();
        // A drag's values, unless the model changed under it.
        self.pending = self.pending.take().filter(|p| p.len() == model.n_parameters());
        let mut initial = self.pending.clone().unwrap_or_else(|| state.cal.initial_parameters().to_vec());
        let truth = state.truth().map(<[f64]>::to_vec);
        let ghost = state.ghost().map(|g| (g.label.clone(), g.parameters.clone()));
        let mut identified: Vec<bool> =
            (0..model.n_parameters()).map(|j| state.cal.identified().contains(&j)).collect();
        let (mut changed, mut dragging) = (false, false);
        // Table 4's values beside ours, for the paper's finger only.
        let paper = state
            .is_the_papers_finger()
            .then(|| model.parameters().iter().map(|p| crate::paper::table_4(&p.name)).collect::<Vec<_>>());
        let (compact, narrow) = (ui.available_width() < COMPACT_WIDTH, ui.available_width() < NARROW_WIDTH);
        let extra = [truth.is_some(), ghost.is_some(), paper.is_some()].iter().filter(|&&b| b).count();
        let mut std_err_cells = egui::Rect::NOTHING;
        let table = table_grid(ui, compact, narrow, extra).show(ui, |ui| {
            let std_err =
                header_row(ui, compact, truth.is_some(), ghost.as_ref().map(|g| g.0.as_str()), paper.is_some());
            state.layout.record("std_err_header", std_err);
            for (j, p) in model.parameters().iter().enumerate() {
                // A click on the name draws its Jacobian column in the finger view.
                let picked = state.jacobian.parameter == Some(j);
                let hover = format!("{} ({}): show its column of C at the selected pose", p.name, p.unit);
                let r = ui.selectable_label(picked, &p.name).on_hover_text(hover);
                if r.clicked() {
                    state.jacobian.parameter = if picked { None } else { Some(j) };
                }
                (!compact).then(|| ui.weak(&p.unit));
                changed |= ui.checkbox(&mut identified[j], "").on_hover_text("identify").changed();
                let speed = if p.unit == "mm" { 0.1 } else { 0.001 };
                let r = ui.add(egui::DragValue::new(&mut initial[j]).speed(speed).max_decimals(5));
                state.layout.record(format!("initial_{}", p.name), r.rect);
                // While dragging, only the shown value changes; release applies it.
                if r.dragged() {
                    dragging = true;
                } else {
                    changed |= r.changed() || r.drag_stopped();
                }
                let v = state.cal.parameters()[j];
                ui.monospace(fmt_current(v, &p.unit, narrow));
                (!compact).then(|| ui.monospace(fmt_value(v - state.cal.initial_parameters()[j], &p.unit)));
                let r = ui.monospace(stats.std_errors[j].map_or("-".to_string(), |e| format!("{e:.2e}")));
                std_err_cells = std_err_cells.union(r.rect);
                if let Some(t) = &truth {
                    ui.monospace(fmt_value(v - t[j], &p.unit))
                        .on_hover_text(format!("truth {}", fmt_value(t[j], &p.unit)));
                }
                if let Some((_, g)) = &ghost {
                    ui.monospace(fmt_value(g[j], &p.unit));
                }
                if let Some(paper) = &paper {
                    ui.weak(paper[j].map_or(String::new(), |v| fmt_value(v, &p.unit)));
                }
                ui.end_row();
            }
        });
        state.layout.record("parameter_table", table.response.rect);
        state.layout.record("std_err_cells", std_err_cells);
        if let Some(note) = stats.std_error_note {
            ui.weak(note);
        }
        if let Some(other) = &other {
            side_by_side(ui, state, &stats.std_errors, other);
        }
        if dragging {
            self.pending = Some(initial);
            return;
        }
        self.pending = None;
        if changed {
            let ids = identified.iter().enumerate().filter(|(_, &b)| b).map(|(j, _)| j).collect();
            state.set_problem(initial, ids);
        }
    }
}
