//! The checks of the lesson's worked examples (`checks.rs` runs them):
//! section 3.3's factor of one parameter, section 4.3's glove error as
//! white noise and as a non-linearity, κ of a shorter curl, and where DH's
//! common normal of two nearly parallel axes falls.

use super::found::{found, round, solved, Found, Truth};
use crate::app::session::AppState;
use crate::calibration::Calibration;

/// Section 3.3's t_j of parameter `name`: 1 mm over the most a unit change
/// of it moves the tip over the random pose set (`largest_tip_motion`).
pub(super) fn extremal_factor(state: &AppState, name: &str) -> Result<Found, String> {
    let model = state.model();
    let j = model.parameter_index(name).ok_or(format!("no parameter `{name}`"))?;
    let motion = crate::calibration::largest_tip_motion(model, &model.nominal())[j];
    if motion <= 0.0 {
        return Err(format!("{name} never moves the tip: it has no extremal factor"));
    }
    let unit = &model.parameters()[j].unit;
    let t = 1.0 / motion;
    let detail = format!(
        "Over the {} random poses a unit change of {name} moves the tip at most {motion:.4} mm per {unit}, so t = 1 mm / {motion:.4} = {t:.4} {unit}.",
        crate::calibration::EXTREMAL_POSES
    );
    found(Truth::Number(round(t, 4)), detail)
}

/// The state's calibration (model, identified set, options, initial
/// estimate) on a trial simulated with settings `s` instead of its own.
fn simulated_calibration(state: &AppState, s: &crate::app::SimulateSettings) -> Result<Calibration, String> {
    let (trial, _) = state.simulated_trial(s)?;
    let mut model = state.model().clone();
    model.set_identified(state.cal.identified());
    Calibration::with_initial(model, trial, *state.cal.options(), state.cal.initial_parameters().to_vec())
        .map_err(|e| e.to_string())
}

/// The RMS of the fit under each glove error, white or systematic, of the
/// same size; the state's simulation gives the seed and the tracker's noise.
pub fn glove_error_budget(state: &AppState) -> Result<(f64, f64), String> {
    let size = crate::sim::settings::NOISE_ANGLE.number();
    let rms = |white: f64, smooth: f64| -> Result<f64, String> {
        let s = crate::app::SimulateSettings {
            noise: crate::calibration::Noise { angle_rad: white, ..state.simulate.noise },
            glove_nonlinearity: smooth,
            ..state.simulate.clone()
        };
        Ok(solved(&simulated_calibration(state, &s)?).fit().rms_mm)
    };
    Ok((rms(size, 0.0)?, rms(0.0, size)?))
}

pub(super) fn systematic_glove(state: &AppState) -> Result<Found, String> {
    let (white, smooth) = glove_error_budget(state)?;
    let key = if white > 1.1 * smooth {
        "white"
    } else if smooth > 1.1 * white {
        "systematic"
    } else {
        "same"
    };
    let detail =
        format!("White noise of 0.035 rad leaves {white:.2} mm RMS; a ±0.035 rad non-linearity, {smooth:.2} mm.");
    found(Truth::Option(key.into()), detail)
}

/// κ of the scaled D, at the initial estimate, of the state's simulation
/// with the curl reaching `share` of each joint's full flexion.
pub fn kappa_at_joint_range(state: &AppState, share: f64) -> Result<Option<f64>, String> {
    let s = crate::app::SimulateSettings { joint_range: share, ..state.simulate.clone() };
    Ok(simulated_calibration(state, &s)?.statistics().condition_number)
}

pub(super) fn kappa_with_joint_range(state: &AppState, share: f64) -> Result<Found, String> {
    let full = kappa_at_joint_range(state, 1.0)?.ok_or("D is rank deficient at full flexion")?;
    let short = kappa_at_joint_range(state, share)?.ok_or("D is rank deficient on the shorter curl")?;
    let key = if short > 1.1 * full {
        "rises"
    } else if short < full / 1.1 {
        "falls"
    } else {
        "same"
    };
    let detail = format!("κ of the scaled D is {full:.1} at full flexion and {short:.1} at {share} of it.");
    found(Truth::Option(key.into()), detail)
}

/// Where DH's common normal of the MCP axis z1 and the PIP axis z2 meets
/// z1, from frame 1's origin (mm), at the pose shown with beta2 = `beta2`
/// (`None`: parallel axes); and the distance between the frames' origins.
pub fn dh_offset_at(state: &AppState, beta2: f64) -> Result<(Option<f64>, f64), String> {
    let model = state.model();
    let j = model.parameter_index("beta2").ok_or("this model has no beta2")?;
    let mut params = state.cal.parameters().to_vec();
    params[j] = beta2;
    let trial = state.trial();
    let k = trial.n_inputs();
    let p = state.playback.pose.min(trial.len().saturating_sub(1));
    let q = trial.inputs.get(p * k..(p + 1) * k).ok_or("the trial has no poses")?;
    let f = model.frames(&params, q);
    let (Some(f1), Some(f2)) = (f.get(2), f.get(3)) else { return Err("the chain has fewer than three links".into()) };
    let along = crate::kinematics::common_normal(f1.origin, f1.z(), f2.origin, f2.z()).map(|(t, _)| t);
    Ok((along, (f2.origin - f1.origin).norm()))
}

pub(super) fn dh_offset_jump(state: &AppState, tilt: f64) -> Result<Found, String> {
    let (plus, link) = dh_offset_at(state, tilt)?;
    let (minus, _) = dh_offset_at(state, -tilt)?;
    let (Some(plus), Some(minus)) = (plus, minus) else { return Err("the tilted axes are still parallel".into()) };
    let key = if plus.abs() < 10.0 && minus.abs() < 10.0 {
        "near"
    } else if plus.signum() != minus.signum() {
        "opposite"
    } else {
        "same_side"
    };
    let detail = format!(
        "At beta2 = {tilt} rad the common normal meets z1 {plus:.0} mm from frame 1's origin, at -{tilt} rad {minus:.0} mm, \
         while the two frames' origins stay {link:.2} mm apart."
    );
    found(Truth::Option(key.into()), detail)
}
