//! An exercise's setup applied to a session (the parser is `setup.rs`),
//! in the order of `assets/exercises.md`.

use super::blocks::comma_list;
use super::setup::{count, mc_setting, motion, number, sample_index, sim_setting, Setup, MC};
use crate::app::session::{AppState, SimulateSettings, SimulatedMotion};
use crate::calibration::settings::ESTIMATOR;

/// Applies a setup on top of the current state, in the order of
/// `assets/exercises.md`: the simulation or the trial, the method,
/// scaling and estimator; the identified set, rule and reduction; the
/// iterations; the pose, arrow, comparison, window, selection and Monte
/// Carlo settings; the singular value. The first error stops it and is
/// returned.
pub fn apply_setup(state: &mut AppState, text: &str) -> Result<(), String> {
    let setup = Setup::parse(text)?;
    if let Some(m) = setup.get("sim") {
        simulate_for_setup(state, &setup, motion(m)?)?;
    }
    let bad = state.apply_url_state(&setup.url);
    if let Some(b) = bad.first() {
        return Err(b.clone());
    }
    for (key, value) in &setup.pairs {
        apply_scene_key(state, key, value)?;
    }
    if let Some(n) = setup.iter {
        state.reset();
        state.cal.run(n);
    }
    for (key, value) in &setup.pairs {
        apply_late_key(state, key, value)?;
    }
    if let Some(sv) = &setup.sv {
        if let Some(b) = state.apply_url_state(sv).first() {
            return Err(b.clone());
        }
    }
    Ok(())
}

fn simulate_for_setup(state: &mut AppState, setup: &Setup, motion: SimulatedMotion) -> Result<(), String> {
    let mut s = SimulateSettings { motion, ..Default::default() };
    for (key, value) in &setup.pairs {
        if let Some(setting) = sim_setting(key) {
            s.set(setting.key, setting.read(value)?);
        } else if let Some(name) = key.strip_prefix("truth.") {
            let j = state.model().parameter_index(name).ok_or(format!("`{key}`: no such parameter"))?;
            s.truth[j] = number(key, value)?;
        }
    }
    state.simulate = s;
    state.simulate();
    state.error.clone().map_or(Ok(()), Err)
}

/// Sets one parameter's initial value (the parameter table's *initial*
/// column), the identified set kept: the run starts over from it.
pub fn set_initial_value(state: &mut AppState, name: &str, v: f64) -> Result<(), String> {
    let j = state.model().parameter_index(name).ok_or(format!("`initial.{name}`: no such parameter"))?;
    let mut initial = state.cal.initial_parameters().to_vec();
    initial[j] = v;
    let identified = state.cal.identified().to_vec();
    state.set_problem(initial, identified);
    state.error.clone().map_or(Ok(()), Err)
}

/// The keys that change the problem (before the iterations).
fn apply_scene_key(state: &mut AppState, key: &str, value: &str) -> Result<(), String> {
    if let Some(name) = key.strip_prefix("initial.") {
        return set_initial_value(state, name, number(key, value)?);
    }
    match key {
        "sensors" => state.set_sensor_parameters(value == "identify")?,
        "identify" => {
            let identified = identify_list(state, value)?;
            let initial = state.cal.initial_parameters().to_vec();
            state.set_problem(initial, identified);
            if let Some(e) = state.error.clone() {
                return Err(e);
            }
        }
        "rule" => state.reduction.rule = value.parse()?,
        "reduce" if value == "all" => state.reduce_model(),
        "reduce" => (0..count(key, value)?).for_each(|_| state.reduction_forward()),
        _ => {}
    }
    Ok(())
}

/// `identify=a,b,c` (that set) or `identify=+s1,-m` (edits of the current set).
fn identify_list(state: &AppState, value: &str) -> Result<Vec<usize>, String> {
    let names = comma_list(value);
    let edits = names.iter().all(|n| n.starts_with(['+', '-']));
    let mut set: Vec<usize> = if edits { state.cal.identified().to_vec() } else { Vec::new() };
    for n in names {
        let name = n.trim_start_matches(['+', '-']);
        let j = state.model().parameter_index(name).ok_or(format!("`identify`: no parameter `{name}`"))?;
        set.retain(|&i| i != j);
        if !n.starts_with('-') {
            set.push(j);
        }
    }
    set.sort_unstable();
    Ok(set)
}

/// The keys that look at the problem (after the iterations).
fn apply_late_key(state: &mut AppState, key: &str, value: &str) -> Result<(), String> {
    let mc = &mut state.montecarlo.settings;
    match key {
        "pose" => state.playback.pose = count(key, value)?.min(state.trial().len().saturating_sub(1)),
        "jacobian" if value == "all" => state.jacobian.all = true,
        "jacobian" => {
            let j = state.model().parameter_index(value).ok_or(format!("`jacobian`: no parameter `{value}`"))?;
            state.jacobian.parameter = Some(j);
        }
        // Compared, but its window (which shows the answer) stays closed: `window=compare` opens it.
        "compare" => {
            match value.strip_prefix("seed:") {
                Some(seed) => state.compare_with_simulated(count(key, seed)? as u64)?,
                None => state.compare_with_sample(sample_index(value)?)?,
            }
            if let Some(c) = state.compare.as_mut() {
                c.open = false;
            }
        }
        "window" if value == "compare" => {
            if let Some(c) = state.compare.as_mut() {
                c.open = true;
            }
        }
        "window" => state.montecarlo.open = true,
        "select" => {
            state.select.k = count(key, value)?;
            state.select_poses();
        }
        "mc_estimator" => mc.estimator = ESTIMATOR.parse_choice(value)?,
        k => match mc_setting(k) {
            Some(setting) => mc.set(setting.key, setting.read(value).map_err(|e| format!("`{k}`: {e}"))?),
            None => return Ok(()),
        },
    }
    if key.starts_with(MC) {
        state.montecarlo.open = true;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_setup_builds_the_scene_it_names() {
        let mut s = AppState::new();
        apply_setup(&mut s, "trial=trial1&identify=theta0,alpha0,s0,s1,a0,d2,d3,d4,b&pose=120&jacobian=d2&iter=2")
            .unwrap();
        assert_eq!(s.cal.identified().len(), 9);
        assert!(s.cal.identified().contains(&s.model().parameter_index("a0").unwrap()));
        assert_eq!((s.playback.pose, s.cal.iterations()), (120, 2));
        assert_eq!(s.jacobian.parameter, s.model().parameter_index("d2"));
        apply_setup(&mut s, "identify=-a0,+m").unwrap();
        assert!(s.cal.identified().contains(&s.model().parameter_index("m").unwrap()));
        apply_setup(&mut s, "sim=curl_abduction&abduction=0.02&poses=200&truth.alpha2=0.1&mc_trials=7").unwrap();
        assert_eq!((s.trial().len(), s.simulate.abduction, s.montecarlo.settings.trials), (200, 0.02, 7));
        assert_eq!(s.truth().unwrap()[s.model().parameter_index("alpha2").unwrap()], 0.1);
        assert!(s.montecarlo.open);
    }

    #[test]
    fn a_setup_naming_a_parameter_the_model_lacks_is_refused() {
        let mut s = AppState::new();
        assert!(apply_setup(&mut s, "identify=d9").unwrap_err().contains("no parameter `d9`"));
        assert!(apply_setup(&mut s, "jacobian=q").unwrap_err().contains("no parameter `q`"));
    }
}
