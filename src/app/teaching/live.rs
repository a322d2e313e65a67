//! The lesson's live numbers: placeholders in its prose that the engine
//! fills from the session on screen.

use crate::app::session::AppState;
use crate::calibration::{noise_floor_mm, Estimator, NoiseModel};

/// A lesson paragraph with its live placeholders filled: `{estimators}`
/// becomes d2 and s1 as each estimator fits this trial, beside the truth
/// when the trial has one; `{glove_noise_rms}` the RMS that the paper's
/// noise (0.035 rad, 0.5 mm) allows a fit of this trial at its current
/// parameters (`noise_floor_mm`), in mm. Text without a placeholder is
/// returned as it is.
pub fn lesson_live(state: &AppState, paragraph: &str) -> String {
    let mut text = paragraph.to_string();
    if text.contains("{estimators}") {
        text = text.replace("{estimators}", &estimators_sentence(state));
    }
    if text.contains("{glove_noise_rms}") {
        let noise = NoiseModel::paper(state.model());
        let floor =
            noise_floor_mm(&state.cal, &noise).map_or("(not defined for this trial)".into(), |f| format!("{f:.2}"));
        text = text.replace("{glove_noise_rms}", &floor);
    }
    text
}

fn estimators_sentence(state: &AppState) -> String {
    let model = state.model();
    let other = state.other_estimator();
    let this = (state.cal.options().estimator, state.cal.parameters(), &state.cal.statistics().std_errors);
    let that = (other.estimator, &other.parameters[..], &other.std_errors);
    let (ls, eiv) = if this.0 == Estimator::LeastSquares { (this, that) } else { (that, this) };
    let names = ["d2", "s1"];
    let value = |(_, p, se): (Estimator, &[f64], &Vec<Option<f64>>), j: usize| match se[j] {
        Some(e) => format!("{:.2} ± {e:.2}", p[j]),
        None => format!("{:.2}", p[j]),
    };
    let mut parts = Vec::new();
    for name in names {
        let Some(j) = model.parameter_index(name) else { continue };
        let truth = state.truth().map_or(String::new(), |t| format!(", truth {:.2}", t[j]));
        parts.push(format!(
            "**{name}**: least squares {}, errors in variables {} mm{truth}",
            value(ls, j),
            value(eiv, j)
        ));
    }
    if parts.is_empty() {
        return "this model has no d2 or s1 to compare".into();
    }
    format!("On this trial, fitted live: {}.", parts.join("; "))
}
