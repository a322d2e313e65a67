//! The fit at the current iteration: RMS, VAF, conditioning and why the
//! solver stopped. Every label says what its number is.

use super::panel::Panel;
use super::session::AppState;
use crate::calibration::FitQuality;

#[derive(Default)]
pub struct FitSummary {
    /// The fit against its noise floor, for the calibration revision it
    /// was computed at (once the solver stops: a floor costs a pass over
    /// every pose).
    quality: Option<(u64, Option<FitQuality>)>,
}

/// A value, or the reason it has none.
fn or_reason(v: Option<f64>, fmt: impl Fn(f64) -> String, reason: &str) -> String {
    v.map_or_else(|| reason.to_string(), fmt)
}

impl Panel for FitSummary {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let cal = &state.cal;
        if cal.stop_reason().is_some() && self.quality.as_ref().is_none_or(|q| q.0 != cal.revision()) {
            self.quality = Some((cal.revision(), cal.fit_quality()));
        }
        let wrong = self
            .quality
            .as_ref()
            .filter(|q| q.0 == cal.revision())
            .and_then(|q| q.1.as_ref())
            .filter(|q| q.too_large || q.rough);
        let stats = cal.statistics();
        egui::Grid::new("fit").num_columns(2).show(ui, |ui| {
            ui.label("Iteration");
            ui.strong(format!("{} ({})", cal.iterations(), cal.options().estimator.label()));
            ui.end_row();
            ui.label("RMS error");
            ui.strong(format!("{:.4} mm (initial {:.3})", cal.fit().rms_mm, cal.initial_fit().rms_mm));
            ui.end_row();
            ui.label("VAF");
            let pct = |v: f64| format!("{v:.2} %");
            ui.strong(format!(
                "{} (initial {})",
                or_reason(cal.fit().vaf_percent, pct, "undefined"),
                or_reason(cal.initial_fit().vaf_percent, pct, "undefined")
            ))
            .on_hover_text(
                "variance accounted for: 100 (1 − Σ var(e) / Σ var(y)) over x, y and z; the variance of the \
                 errors, so a constant offset does not lower it. Undefined when the measured endpoints have \
                 no variance",
            );
            ui.end_row();
            if let Some(chi2) = stats.chi2_per_dof {
                ui.label("χ²/dof");
                let text = egui::RichText::new(format!("{chi2:.3}")).strong();
                let warning = cal.noise_model_warning();
                let text = if warning.is_some() { text.color(ui.visuals().warn_fg_color) } else { text };
                ui.label(text).on_hover_text(warning.unwrap_or_else(|| {
                    "the weighted cost over its degrees of freedom: about 1 when the noise model is right".into()
                }));
                ui.end_row();
            }
            ui.label(format!("κ, {} scaling", cal.options().scaling.name()));
            ui.strong(or_reason(stats.condition_number, |k| format!("{k:.2}"), "rank deficient"))
                .on_hover_text("condition number sigma_1 / sigma_r of the scaled D at the current parameters");
            ui.end_row();
            ui.label("Status");
            if let (Some(r), Some(q)) = (cal.stop_reason(), wrong) {
                // Not "converged" as if all were well (DESIGN §4.5 fit_quality).
                let verdict = if q.too_large { "the fit is wrong" } else { "rougher than the noise allows" };
                let text = format!(
                    "stopped: {}, but {verdict}: RMS {:.1}x the {:.2} mm noise floor",
                    r.describe(),
                    q.ratio,
                    q.floor_mm
                );
                let tip = q.warning().unwrap_or_default();
                ui.label(egui::RichText::new(text).strong().color(ui.visuals().warn_fg_color)).on_hover_text(tip);
                ui.end_row();
                return;
            }
            ui.strong(match cal.stop_reason() {
                Some(r) => format!("stopped: {}", r.describe()),
                None if state.running => {
                    format!("running: iteration {} of at most {}", cal.iterations() + 1, cal.options().max_iterations)
                }
                None => "ready".into(),
            });
            ui.end_row();
        });
    }
}
