//! The lesson's live numbers: placeholders in its prose that the engine
//! fills from the session on screen.

use crate::app::session::AppState;
use crate::calibration::{endpoint_spread_mm, noise_floor_mm, spread_from_vaf, Estimator, NoiseModel};
use crate::paper::TABLE_2_SCALED;

/// A lesson paragraph with its live placeholders filled: `{estimators}`
/// becomes d2 and s1 as each estimator fits this trial, beside the truth
/// when the trial has one; `{glove_noise_rms}` the RMS that the paper's
/// noise (0.035 rad, 0.5 mm) allows a fit of this trial at its current
/// parameters (`noise_floor_mm`), in mm; `{vaf_table_4}` the endpoint
/// spreads that Table 4's two columns imply (`spread_from_vaf`), and
/// `{vaf_live}` this trial's spread with its initial and current RMS and
/// VAF; `{code_check}` the fit's RMS and largest errors against the truth;
/// the worked examples' placeholders as their functions below say. Text
/// without a placeholder is returned as it is.
pub fn lesson_live(state: &AppState, paragraph: &str) -> String {
    const PLACEHOLDERS: [(&str, fn(&AppState) -> String); 10] = [
        ("{estimators}", estimators_sentence),
        ("{glove_noise_rms}", glove_noise_rms),
        ("{vaf_table_4}", |_| vaf_table_4()),
        ("{vaf_live}", vaf_live),
        ("{code_check}", code_check),
        ("{scaling_by_hand}", scaling_by_hand),
        ("{error_budget}", error_budget),
        ("{dh_tilt}", dh_tilt),
        ("{kappa_range}", kappa_range),
        ("{sensor_offset}", sensor_offset),
    ];
    let mut text = paragraph.to_string();
    for (name, fill) in PLACEHOLDERS {
        if text.contains(name) {
            text = text.replace(name, &fill(state));
        }
    }
    text
}

/// The RMS that the paper's noise (0.035 rad, 0.5 mm) allows a fit of this
/// trial at its current parameters (`noise_floor_mm`), in mm.
fn glove_noise_rms(state: &AppState) -> String {
    let noise = NoiseModel::paper(state.model());
    noise_floor_mm(&state.cal, &noise).map_or("(not defined for this trial)".into(), |f| format!("{f:.2}"))
}

/// A value computed once per `key` and kept (the lesson's text is filled
/// every frame; these take a fit or an SVD of the whole trial).
fn kept<T: Clone>(slot: &std::sync::Mutex<Option<(String, T)>>, key: String, make: impl FnOnce() -> T) -> T {
    let mut slot = slot.lock().unwrap_or_else(|p| p.into_inner());
    match slot.as_ref().filter(|(k, _)| *k == key) {
        Some((_, v)) => v.clone(),
        None => {
            let v = make();
            *slot = Some((key, v.clone()));
            v
        }
    }
}

/// Section 3.3's factor by hand for s1 and theta0 at the pose shown and over
/// the random pose set, and κ from Table 2's scaled singular values.
pub fn scaling_by_hand(state: &AppState) -> String {
    let model = state.model();
    let (Some(s1), Some(t0)) = (model.parameter_index("s1"), model.parameter_index("theta0")) else {
        return "(this model has no s1 and theta0)".into();
    };
    let trial = state.trial();
    let k = trial.n_inputs();
    let p = state.playback.pose.min(trial.len().saturating_sub(1));
    let mut c = vec![nalgebra::Vector3::zeros(); model.n_parameters()];
    if let Some(q) = trial.inputs.get(p * k..(p + 1) * k) {
        model.pose_jacobian(state.cal.parameters(), q, &mut c);
    }
    // The factors the solver scales by (cached per model); both columns move the tip, so t = 1 / longest.
    let factors = crate::calibration::extremal_scaling_of(model);
    let most: Vec<f64> = factors.iter().map(|t| 1.0 / t).collect();
    let t = |n: f64| if n > 0.0 { 1.0 / n } else { f64::NAN };
    let (a, b) = (TABLE_2_SCALED[0], TABLE_2_SCALED[TABLE_2_SCALED.len() - 1]);
    let kappa =
        state.cal.statistics().condition_number.map_or("undefined (rank deficient)".into(), |k| format!("{k:.1}"));
    format!(
        "at pose {p}, s1's column of C_p is {:.3} mm long per mm, so there t_s1 = 1 mm / {:.3} = {:.3} mm; over the {} \
         random poses its longest is {:.3}, so t_s1 = {:.3} mm. theta0's column at the pose is {:.1} mm per rad long, \
         t there {:.4} rad; at its longest {:.1} mm per rad, so t_theta0 = {:.4} rad. Table 2's scaled singular values \
         run from {a:.3} to {b:.3}: κ = {a:.3} / {b:.3} = {:.2}. This trial's D, scaling {}, has κ {kappa} now",
        c[s1].norm(),
        c[s1].norm(),
        t(c[s1].norm()),
        crate::calibration::EXTREMAL_POSES,
        most[s1],
        t(most[s1]),
        c[t0].norm(),
        t(c[t0].norm()),
        most[t0],
        t(most[t0]),
        a / b,
        state.cal.options().scaling.name(),
    )
}

/// Section 4.3's glove error as white noise and as a smooth non-linearity
/// of the same size, each fitted (`glove_error_budget`, kept per trial).
fn error_budget(state: &AppState) -> String {
    static KEPT: std::sync::Mutex<Option<(String, Result<(f64, f64), String>)>> = std::sync::Mutex::new(None);
    let key = format!("{:?} {:?} {:?}", state.simulate, state.cal.identified(), state.cal.options());
    let budget = kept(&KEPT, key, || super::worked::glove_error_budget(state));
    let Ok((white, smooth)) = budget else { return "(the budget needs a simulated finger)".into() };
    let size = crate::sim::settings::NOISE_ANGLE.number();
    format!(
        "with the tracker's {} mm on each coordinate, white glove noise of {size} rad leaves {white:.2} mm RMS after \
         calibration, and a smooth error of ±{size} rad {smooth:.2} mm (the same seed); this trial's fit is at {:.2} mm now",
        state.simulate.noise.position_mm,
        state.cal.fit().rms_mm
    )
}

/// The identified set's weakest direction with the glove's sensor
/// parameters, and what the engine's sensor check fixes.
fn sensor_offset(state: &AppState) -> String {
    let stats = state.cal.statistics();
    let n = state.cal.identified().len();
    let (first, last) = (stats.singular_values.first().copied(), stats.singular_values.last().copied());
    let (Some(first), Some(last)) = (first, last) else { return "(nothing is identified)".into() };
    static KEPT: std::sync::Mutex<Option<(String, Vec<String>)>> = std::sync::Mutex::new(None);
    let key = format!("{} {:?}", state.loaded.revision, state.model().identified());
    let notes =
        kept(&KEPT, key, || crate::calibration::fix_unidentifiable_sensors(state.model(), &state.trial().inputs).1);
    let check =
        if notes.is_empty() { "every sensor parameter left is identifiable".to_string() } else { notes.join("; ") };
    format!(
        "with {n} parameters identified, the scaled D's singular values run from {first:.3e} to {last:.3e} (rank {} \
         of {n}); the engine's sensor check says: {check}",
        stats.rank
    )
}

/// Section 3.6's code check, live: the fit's RMS and its largest errors
/// against the truth the trial was simulated with, in mm and in rad.
pub fn code_check(state: &AppState) -> String {
    let Some(truth) = state.truth() else { return "(this trial has no truth to check against)".into() };
    let model = state.model();
    let worst = |unit: &str| {
        state
            .cal
            .identified()
            .iter()
            .filter(|&&j| model.parameters()[j].unit == unit)
            .map(|&j| ((state.cal.parameters()[j] - truth[j]).abs(), model.parameter_name(j)))
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .map_or("none".into(), |(e, name)| format!("{e:.1e} {unit} ({name})"))
    };
    format!(
        "after {} iterations the RMS is {:.1e} mm, and the largest errors against the truth are {} and {}",
        state.cal.iterations(),
        state.cal.fit().rms_mm,
        worst("mm"),
        worst("rad")
    )
}

/// Table 4's two columns, each read as a spread of the tip's positions.
pub fn vaf_table_4() -> String {
    use crate::paper::{TABLE_4_FIT_AFTER as A, TABLE_4_FIT_BEFORE as B};
    let spread = |(rms, vaf): (f64, f64)| {
        spread_from_vaf(rms, vaf).map_or("no spread".into(), |s| format!("a spread of {s:.2} mm"))
    };
    // As Table 4 prints them: RMS to 0.01 mm, VAF to 0.1 %.
    format!("{:.2} mm at {:.1} % imply {}, and {:.2} mm at {:.1} % {}", B.0, B.1, spread(B), A.0, A.1, spread(A))
}

/// This trial's spread, and the VAF its initial and current errors leave.
fn vaf_live(state: &AppState) -> String {
    let Some(spread) = endpoint_spread_mm(&state.trial().measured) else { return "(this trial has no spread)".into() };
    let (initial, now) = (state.cal.initial_fit(), state.cal.fit());
    let pct = |v: Option<f64>| v.map_or("undefined".into(), |v| format!("{v:.2} %"));
    format!(
        "on this trial the tip's positions spread {spread:.2} mm about their mean; the initial estimate's errors, \
         {:.2} mm RMS, leave a VAF of {}, and the fit now, {:.2} mm, {}",
        initial.rms_mm,
        pct(initial.vaf_percent),
        now.rms_mm,
        pct(now.vaf_percent)
    )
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

/// How far the curl reaches and κ of the scaled D on it now.
fn kappa_range(state: &AppState) -> String {
    let share = state.simulate.joint_range;
    let [mcp, pip, dip] = crate::sim::CurlOptions::default().with_joint_range(share).range.map(f64::to_degrees);
    let kappa =
        state.cal.statistics().condition_number.map_or("undefined (rank deficient)".into(), |k| format!("{k:.1}"));
    format!(
        "at {share:.2} of full flexion the curl reaches {mcp:.0}° at the MCP, {pip:.0}° at the PIP and {dip:.0}° at \
         the DIP, and κ of the scaled D is {kappa} at the current parameters"
    )
}

/// DH's offset of the tilted PIP axis against Hayati's link, at beta2 now.
fn dh_tilt(state: &AppState) -> String {
    let Some(j) = state.model().parameter_index("beta2") else { return "(this model has no beta2)".into() };
    let beta = state.cal.parameters()[j];
    match super::worked::dh_offset_at(state, beta) {
        Ok((Some(s), link)) => format!(
            "at beta2 = {beta:.4} rad the PIP axis z2 crosses the MCP axis z1, so DH would put link 2's common normal \
             {s:.1} mm along z1 from frame 1's origin, its offset, with a length of zero; Hayati keeps the link as it \
             is, its origin {link:.2} mm from frame 1's, with beta2 = {beta:.4} rad"
        ),
        Ok((None, link)) => format!(
            "at beta2 = 0 the axes are parallel: any common normal will do, so DH's offset along z1 is arbitrary, \
             while Hayati's link has its origin {link:.2} mm from frame 1's and beta2 = 0"
        ),
        Err(e) => format!("({e})"),
    }
}
