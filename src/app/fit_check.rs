//! "Is my calibration good?": the loss, the hold-out, outliers and the worst
//! poses, the selected pose (with *exclude*), residual export and *Compare
//! with…*. Every number here updates with each step.

use std::sync::mpsc::Sender;

use super::palette::{color32, EXCLUDED, OUTLIER, TEST};
use super::panel::Panel;
use super::platform::{self, PickFor, Picked};
use super::session::AppState;
use super::widgets::{choice_combo, setting_drag};
use crate::calibration::settings as S;
use crate::calibration::{Holdout, HoldoutBy, Loss, OutlierRule, PoseSet, AUTO_SCALE_FACTOR, OUTLIER_FACTOR};
use crate::samples::SAMPLES;

/// Rows of the worst-poses list.
const WORST_SHOWN: usize = 6;

/// The header of the panel: the question and the short answer.
pub fn headline(state: &AppState) -> String {
    let r = state.cal.residuals();
    let n = r.outliers().len();
    let mut s = format!("Is the fit good? {n} outlier{}", if n == 1 { "" } else { "s" });
    if let Some(rms) = r.test.and_then(|t| t.rms_mm) {
        s.push_str(&format!(", test RMS {rms:.2} mm"));
    }
    if state.cal.options().loss != Loss::Linear {
        s.push_str(&format!(", {} loss", state.cal.options().loss.name()));
    }
    if state.compare.is_some() {
        s.push_str(", comparing");
    }
    s
}

pub struct FitCheck {
    pub tx: Sender<Picked>,
    /// The hold-out fraction the slider shows while the hold-out is off.
    fraction: f64,
    seed: u64,
    by: HoldoutBy,
}

impl FitCheck {
    pub fn new(tx: Sender<Picked>) -> FitCheck {
        FitCheck { tx, fraction: 0.3, seed: 1, by: HoldoutBy::Block }
    }

    fn loss_controls(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let mut options = *state.cal.options();
        egui::Grid::new("loss_options").num_columns(2).show(ui, |ui| {
            ui.label("Loss");
            let combo = choice_combo(ui, "loss", &mut options.loss, &Loss::ALL, None);
            state.layout.named("loss", combo).on_hover_text(
                "on each pose's 3-D error norm, by iteratively reweighted least squares in the same steps",
            );
            ui.end_row();
            if options.loss != Loss::Linear {
                ui.label("Scale k");
                ui.horizontal(|ui| {
                    let mut auto = options.loss_scale.is_none();
                    ui.checkbox(&mut auto, "auto").on_hover_text(format!(
                        "re-estimated every iteration: {AUTO_SCALE_FACTOR} x the median pose error"
                    ));
                    let now = state.cal.residuals().loss_scale_mm;
                    match (auto, options.loss_scale) {
                        (true, _) => {
                            options.loss_scale = None;
                            ui.weak(now.map_or("-".into(), |k| format!("{k:.3} mm")));
                        }
                        (false, given) => {
                            let mut k = given.or(now).unwrap_or(1.0);
                            ui.add(setting_drag(&mut k, &S::LOSS_SCALE, 1000.0).speed(0.05).suffix(" mm"));
                            options.loss_scale = Some(k);
                        }
                    }
                });
                ui.end_row();
            }
            let rule = state.cal.outlier_rule();
            // Without a noise model only the median rule exists: no choice to show.
            if state.cal.noise_model().is_some() {
                ui.label("Outlier rule");
                let shown = match options.outlier_rule {
                    None => format!("auto: {}", rule.label()),
                    Some(r) => r.label().to_string(),
                };
                egui::ComboBox::from_id_salt("outlier_rule").selected_text(shown).show_ui(ui, |ui| {
                    ui.selectable_value(&mut options.outlier_rule, None, "auto");
                    for r in OutlierRule::ALL {
                        ui.selectable_value(&mut options.outlier_rule, Some(r), r.label());
                    }
                })
                .response
                .on_hover_text(
                    "auto: the noise model's rule when there is a noise model (errors in variables, or one set for \
                     least squares), else the median rule",
                );
                ui.end_row();
            }
            if rule == OutlierRule::Median {
                ui.label("Outlier above");
                ui.add(
                    setting_drag(&mut options.outlier_factor, &S::OUTLIER_FACTOR, 50.0).speed(0.05).suffix(" x median"),
                )
                .on_hover_text(format!(
                    "a pose is an outlier when its error exceeds this times the median (default {OUTLIER_FACTOR})"
                ));
                ui.end_row();
            }
        });
        state.set_options(options);
    }

    fn holdout_controls(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let current = state.cal.holdout();
        if let Some(h) = current {
            self.fraction = h.fraction;
            self.seed = h.seed;
            self.by = h.by;
        }
        let mut on = current.is_some();
        ui.horizontal(|ui| {
            let r = ui.checkbox(&mut on, "Hold out");
            state.layout.named("holdout", r).on_hover_text("fit on the rest; the held-out poses test the fit");
            ui.add_enabled(
                on,
                egui::Slider::new(&mut self.fraction, 0.05..=*S::HOLDOUT.widget_range(1.0).end()).fixed_decimals(2),
            );
            ui.label("seed");
            ui.add_enabled(on, setting_drag(&mut self.seed, &S::HOLDOUT_SEED, u32::MAX as f64));
        });
        // Only while holding out: the default layout keeps its rows.
        if on {
            ui.horizontal(|ui| {
                ui.label("test poses by");
                choice_combo(ui, "holdout_by", &mut self.by, &HoldoutBy::ALL, None).on_hover_text(
                    "block: whole curl cycles held out, so a model error shows in the test RMS; random: single \
                     poses, each with near-copies among its training neighbours",
                );
            });
        }
        let wanted = if on { Holdout::new(self.fraction, self.seed).ok().map(|h| h.by(self.by)) } else { None };
        if wanted != current {
            state.set_holdout(wanted);
        }
    }

    fn measures(&self, ui: &mut egui::Ui, state: &AppState) {
        let r = state.cal.residuals();
        let mm = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.3} mm"));
        egui::Grid::new("fit_check").num_columns(2).show(ui, |ui| {
            ui.label("Train RMS");
            ui.strong(format!("{} ({} poses)", mm(r.train.rms_mm), r.train.poses));
            ui.end_row();
            if let Some(test) = r.test {
                ui.colored_label(color32(TEST), "Test RMS");
                ui.strong(format!("{} ({} poses)", mm(test.rms_mm), test.poses))
                    .on_hover_text("the held-out poses at the parameters fitted without them");
                ui.end_row();
            }
            ui.label("Inlier RMS");
            ui.strong(format!(
                "{}, VAF {}",
                mm(r.inliers.rms_mm),
                r.inliers.vaf_percent.map_or("-".into(), |v| format!("{v:.2} %"))
            ));
            ui.end_row();
            ui.colored_label(color32(OUTLIER), "Outliers");
            let above = match r.distance_threshold {
                Some(d) => format!("above {d:.2} σ (Mahalanobis, 1 % family-wise)"),
                None => format!("above {}", mm(r.threshold_mm)),
            };
            ui.strong(format!("{} {above}", r.outliers().len()));
            ui.end_row();
        });
    }

    fn worst_poses(&self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.label("Worst poses (click to select):");
        let rows: Vec<(usize, f64, f64, bool, PoseSet)> = {
            let r = state.cal.residuals();
            r.worst(WORST_SHOWN).into_iter().map(|p| (p, r.norms[p], r.weights[p], r.outlier[p], r.sets[p])).collect()
        };
        egui::Grid::new("worst_poses").num_columns(4).striped(true).show(ui, |ui| {
            for (k, (p, norm, weight, outlier, set)) in rows.into_iter().enumerate() {
                let row = ui.selectable_label(state.playback.pose == p, format!("pose {p}"));
                if k == 0 {
                    state.layout.record("worst_pose_0", row.rect);
                }
                if row.clicked() {
                    state.playback.pose = p;
                }
                ui.monospace(format!("{norm:7.2} mm"));
                ui.monospace(format!("w {weight:.2}"));
                let (text, c) = match (set, outlier) {
                    (PoseSet::Excluded, _) => ("excluded", EXCLUDED),
                    (PoseSet::Test, true) => ("test, outlier", OUTLIER),
                    (PoseSet::Test, false) => ("test", TEST),
                    (PoseSet::Train, true) => ("outlier", OUTLIER),
                    (PoseSet::Train, false) => ("", TEST),
                };
                ui.colored_label(color32(c), text);
                ui.end_row();
            }
        });
    }

    fn selected_pose(&self, ui: &mut egui::Ui, state: &mut AppState) {
        let p = state.playback.pose;
        let (norm, weight, set) = {
            let r = state.cal.residuals();
            let Some(&norm) = r.norms.get(p) else { return };
            (norm, r.weights[p], r.sets[p])
        };
        ui.horizontal(|ui| {
            ui.label(format!("Pose {p}: {norm:.2} mm, weight {weight:.2}, {}", set.name()));
        });
        if let Some(text) = corrected_angles(state, p) {
            let r = ui.label(text);
            state.layout.record("corrected_angles", r.rect);
        }
        ui.horizontal(|ui| {
            let mut excluded = state.cal.is_excluded(p);
            let r = ui.checkbox(&mut excluded, "Exclude this pose");
            if state
                .layout
                .named("exclude_pose", r)
                .on_hover_text("leave it out of the fit and refit at once")
                .changed()
            {
                state.set_excluded(p, excluded);
            }
            let n = state.cal.poses_in(PoseSet::Excluded).len();
            if n > 0 && ui.small_button(format!("Bring back {n}")).clicked() {
                state.cal.clear_excluded();
                state.cal.solve();
            }
        });
    }

    fn compare_controls(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.horizontal(|ui| {
            let mut chosen = None;
            let combo = egui::ComboBox::from_id_salt("compare_with").selected_text("Compare with…").show_ui(ui, |ui| {
                for (k, s) in SAMPLES.iter().enumerate() {
                    if ui.selectable_label(false, s.name).clicked() {
                        chosen = Some(k);
                    }
                }
                if ui.selectable_label(false, "Open a file…").clicked() {
                    platform::pick_file(self.tx.clone(), ui.ctx().clone(), PickFor::Compare);
                }
            });
            state.layout.named("compare_with", combo.response);
            if let Some(k) = chosen {
                let _ = state.compare_with_sample(k);
            }
            if let Some(c) = state.compare.as_mut() {
                ui.toggle_value(&mut c.open, "table");
                if ui.small_button("Clear").clicked() {
                    state.compare = None;
                }
            }
        });
        if let Some(c) = &state.compare {
            ui.horizontal(|ui| {
                ui.colored_label(color32(super::palette::COMPARE), format!("B: {}", c.label));
                ui.label(format!("({} poses, dashed trace)", c.cal.trial().len()));
            });
        }
    }
}

impl Panel for FitCheck {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        self.loss_controls(ui, state);
        self.holdout_controls(ui, state);
        self.measures(ui, state);
        self.worst_poses(ui, state);
        self.selected_pose(ui, state);
        ui.horizontal(|ui| {
            let r = ui.button("Export residuals CSV");
            if state.layout.named("export_residuals", r).clicked() {
                platform::save_text("fingercal-residuals.csv", state.residuals_csv());
            }
        });
        self.compare_controls(ui, state);
    }
}

/// The comparison table of *Compare with…* (Table 4, trials 1 and 2).
#[derive(Default)]
pub struct CompareWindow;

impl Panel for CompareWindow {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let Some(c) = state.comparison() else {
            ui.label("Nothing to compare.");
            return;
        };
        ui.label(format!("A: {}, B: {}", state.loaded.label, state.compare.as_ref().map_or("", |c| c.label.as_str())));
        egui::Grid::new("compare_table").num_columns(6).striped(true).show(ui, |ui| {
            for h in ["parameter", "A", "B", "B - A", "s.e.", "> 2 s.e."] {
                ui.strong(h);
            }
            ui.end_row();
            for p in &c.parameters {
                ui.label(format!("{} ({})", p.name, p.unit));
                ui.monospace(format!("{:.4}", p.a));
                ui.monospace(format!("{:.4}", p.b));
                ui.monospace(format!("{:+.4}", p.difference));
                ui.monospace(p.std_error.map_or("-".into(), |s| format!("{s:.4}")));
                match p.significant {
                    Some(true) => ui.colored_label(color32(OUTLIER), "yes"),
                    Some(false) => ui.label("no"),
                    None => ui.label("-"),
                };
                ui.end_row();
            }
        });
        let mm = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.3} mm"));
        ui.label(format!("A: RMS {} at its own parameters, {} at B's", mm(c.a.rms_mm), mm(c.a.rms_at_other_mm)));
        ui.label(format!("B: RMS {} at its own parameters, {} at A's", mm(c.b.rms_mm), mm(c.b.rms_at_other_mm)));
        ui.weak(format!(
            "{} of {} differ by more than 2 s.e., s.e. = sqrt(sA^2 + sB^2). Standard errors assume tracker noise only.",
            c.significant,
            c.parameters.len()
        ));
        for w in &c.warnings {
            ui.colored_label(ui.visuals().warn_fg_color, w);
        }
    }
}

/// Errors in variables: pose p's measured angles and the fit's corrected
/// ones, for the inputs the noise model takes as noisy.
fn corrected_angles(state: &AppState, p: usize) -> Option<String> {
    let q_hat = state.cal.corrected_inputs()?;
    let noise = state.cal.noise_model()?;
    let k = state.model().n_inputs();
    let q = state.trial().inputs.get(p * k..(p + 1) * k)?;
    let parts: Vec<String> = (0..k)
        .filter(|&i| noise.input_rad[i] > 0.0)
        .map(|i| {
            let (a, b) = (q[i], q_hat[p * k + i]);
            format!("{} {a:.3} → {b:.3} ({:+.2}°)", state.model().inputs()[i].name, (b - a).to_degrees())
        })
        .collect();
    (!parts.is_empty()).then(|| format!("Angles, measured → corrected (rad): {}", parts.join(", ")))
}
