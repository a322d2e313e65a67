//! An exercise's starting state: the link format (`url.rs`) plus the keys
//! an exercise needs to set the scene (a simulated trial, the identified
//! set, the reduction row, the pose, the Jacobian arrow, a comparison, a
//! pose selection, the Monte Carlo window). Listed in `assets/exercises.md`.

use super::{stem, AppState, SimulatedMotion, UrlState};
use crate::calibration::ReductionRule;
use crate::samples::SAMPLES;

/// The link format's own keys, applied by `apply_url_state`.
const URL_KEYS: [&str; 6] = ["trial", "method", "scaling", "estimator", "iter", "sv"];
const SIM_KEYS: [&str; 7] = ["abduction", "noise_angle", "noise_pos", "seed", "poses", "init_error", "cycles"];
const MC_KEYS: [&str; 6] = ["mc_trials", "mc_poses", "mc_init_error", "mc_noise_angle", "mc_noise_pos", "mc_estimator"];
const OWN_KEYS: [&str; 8] = ["sim", "identify", "rule", "reduce", "pose", "jacobian", "compare", "window"];

/// A parsed setup: the link part, and the rest in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Setup {
    url: String,
    pairs: Vec<(String, String)>,
    /// `iter` and `sv` are applied after the identified set and the reduction.
    iter: Option<usize>,
    sv: Option<String>,
}

fn number(key: &str, value: &str) -> Result<f64, String> {
    value.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("`{key}={value}`: not a number"))
}

fn count(key: &str, value: &str) -> Result<usize, String> {
    value.parse::<usize>().map_err(|_| format!("`{key}={value}`: not a whole number"))
}

impl Setup {
    /// Checks every key and value that can be checked without a model.
    pub fn parse(text: &str) -> Result<Setup, String> {
        let mut setup = Setup::default();
        let mut url = Vec::new();
        for (key, value) in UrlState::pairs(text) {
            match key {
                "iter" => setup.iter = Some(count(key, value)?),
                "sv" => {
                    let (_, bad) = UrlState::parse(&format!("sv={value}"));
                    if let Some(b) = bad.first() {
                        return Err(b.clone());
                    }
                    setup.sv = Some(format!("sv={value}"));
                }
                k if URL_KEYS.contains(&k) => url.push(format!("{key}={value}")),
                k if SIM_KEYS.contains(&k) || MC_KEYS.contains(&k) || k.starts_with("truth.") => {
                    if k != "mc_estimator" {
                        number(key, value)?;
                    }
                    setup.pairs.push((key.into(), value.into()));
                }
                k if OWN_KEYS.contains(&k) => {
                    Self::check_own(key, value)?;
                    setup.pairs.push((key.into(), value.into()));
                }
                "select" => {
                    count(key, value)?;
                    setup.pairs.push((key.into(), value.into()));
                }
                _ => return Err(format!("unknown key `{key}`")),
            }
        }
        setup.url = url.join("&");
        let (_, bad) = UrlState::parse(&setup.url);
        if let Some(b) = bad.first() {
            return Err(b.clone());
        }
        if setup.get("sim").is_some() && UrlState::pairs(&setup.url).any(|(k, _)| k == "trial") {
            return Err("a state has a trial or sim, not both".into());
        }
        Ok(setup)
    }

    fn check_own(key: &str, value: &str) -> Result<(), String> {
        match key {
            "sim" => motion(value).map(|_| ()),
            "rule" => value.parse::<ReductionRule>().map(|_| ()),
            "reduce" if value != "all" => count(key, value).map(|_| ()),
            "pose" => count(key, value).map(|_| ()),
            "compare" => sample_index(value).map(|_| ()),
            "window" if !["compare", "montecarlo"].contains(&value) => {
                Err(format!("`window={value}`: use compare or montecarlo"))
            }
            _ => Ok(()),
        }
    }

    fn get(&self, key: &str) -> Option<&str> {
        self.pairs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }
}

fn motion(value: &str) -> Result<SimulatedMotion, String> {
    match value {
        "curl" => Ok(SimulatedMotion::Curl),
        "curl_abduction" => Ok(SimulatedMotion::CurlWithAbduction),
        "random" => Ok(SimulatedMotion::Random),
        v => Err(format!("`sim={v}`: use curl, curl_abduction or random")),
    }
}

fn sample_index(value: &str) -> Result<usize, String> {
    SAMPLES.iter().position(|s| stem(s.file) == value).ok_or_else(|| format!("no built-in trial `{value}`"))
}

impl AppState {
    /// Applies a setup on top of the current state, in the order of
    /// `assets/exercises.md`: the simulation or the trial, the method,
    /// scaling and estimator; the identified set, rule and reduction; the
    /// iterations; the pose, arrow, comparison, window, selection and Monte
    /// Carlo settings; the singular value. The first error stops it and is
    /// returned.
    pub fn apply_setup(&mut self, text: &str) -> Result<(), String> {
        let setup = Setup::parse(text)?;
        if let Some(m) = setup.get("sim") {
            self.simulate_for_setup(&setup, motion(m)?)?;
        }
        let bad = self.apply_url_state(&setup.url);
        if let Some(b) = bad.first() {
            return Err(b.clone());
        }
        for (key, value) in &setup.pairs {
            self.apply_scene_key(key, value)?;
        }
        if let Some(n) = setup.iter {
            self.reset();
            self.cal.run(n);
        }
        for (key, value) in &setup.pairs {
            self.apply_late_key(key, value)?;
        }
        if let Some(sv) = &setup.sv {
            if let Some(b) = self.apply_url_state(sv).first() {
                return Err(b.clone());
            }
        }
        Ok(())
    }

    fn simulate_for_setup(&mut self, setup: &Setup, motion: SimulatedMotion) -> Result<(), String> {
        let mut s = super::SimulateSettings { motion, ..Default::default() };
        for (key, value) in &setup.pairs {
            let v = || number(key, value);
            match key.as_str() {
                "abduction" => s.abduction = v()?,
                "noise_angle" => s.noise.angle_rad = v()?,
                "noise_pos" => s.noise.position_mm = v()?,
                "seed" => s.seed = v()? as u64,
                "poses" => s.poses = count(key, value)?.max(1),
                "init_error" => s.init_error = v()?,
                "cycles" => s.cycles = v()?,
                k => {
                    if let Some(name) = k.strip_prefix("truth.") {
                        let j = self.model().parameter_index(name).ok_or(format!("`{k}`: no such parameter"))?;
                        s.truth[j] = v()?;
                    }
                }
            }
        }
        self.simulate = s;
        self.simulate();
        self.error.clone().map_or(Ok(()), Err)
    }

    /// The keys that change the problem (before the iterations).
    fn apply_scene_key(&mut self, key: &str, value: &str) -> Result<(), String> {
        match key {
            "identify" => {
                let identified = self.identify_list(value)?;
                let initial = self.cal.initial_parameters().to_vec();
                self.set_problem(initial, identified);
                if let Some(e) = self.error.clone() {
                    return Err(e);
                }
            }
            "rule" => self.reduction_rule = value.parse()?,
            "reduce" if value == "all" => self.reduce_model(),
            "reduce" => (0..count(key, value)?).for_each(|_| self.reduction_forward()),
            _ => {}
        }
        Ok(())
    }

    /// `identify=a,b,c` (that set) or `identify=+s1,-m` (edits of the current set).
    fn identify_list(&self, value: &str) -> Result<Vec<usize>, String> {
        let names: Vec<&str> = value.split(',').map(str::trim).filter(|n| !n.is_empty()).collect();
        let edits = names.iter().all(|n| n.starts_with(['+', '-']));
        let mut set: Vec<usize> = if edits { self.cal.identified().to_vec() } else { Vec::new() };
        for n in names {
            let name = n.trim_start_matches(['+', '-']);
            let j = self.model().parameter_index(name).ok_or(format!("`identify`: no parameter `{name}`"))?;
            set.retain(|&i| i != j);
            if !n.starts_with('-') {
                set.push(j);
            }
        }
        set.sort_unstable();
        Ok(set)
    }

    /// The keys that look at the problem (after the iterations).
    fn apply_late_key(&mut self, key: &str, value: &str) -> Result<(), String> {
        let mc = &mut self.montecarlo.settings;
        match key {
            "pose" => self.pose = count(key, value)?.min(self.trial().len().saturating_sub(1)),
            "jacobian" if value == "all" => self.jacobian_all = true,
            "jacobian" => {
                let j = self.model().parameter_index(value).ok_or(format!("`jacobian`: no parameter `{value}`"))?;
                self.jacobian_parameter = Some(j);
            }
            // Compared, but its window (which shows the answer) stays closed: `window=compare` opens it.
            "compare" => {
                self.compare_with_sample(sample_index(value)?)?;
                if let Some(c) = self.compare.as_mut() {
                    c.open = false;
                }
            }
            "window" if value == "compare" => {
                if let Some(c) = self.compare.as_mut() {
                    c.open = true;
                }
            }
            "window" => self.montecarlo.open = true,
            "select" => {
                self.select_k = count(key, value)?;
                self.select_poses();
            }
            "mc_trials" => mc.trials = count(key, value)?.max(1),
            "mc_poses" => mc.poses = count(key, value)?.max(1),
            "mc_init_error" => mc.init_error = number(key, value)?,
            "mc_noise_angle" => mc.noise.angle_rad = number(key, value)?,
            "mc_noise_pos" => mc.noise.position_mm = number(key, value)?,
            "mc_estimator" => mc.estimator = value.parse()?,
            _ => return Ok(()),
        }
        if key.starts_with("mc_") {
            self.montecarlo.open = true;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_setup_builds_the_scene_it_names() {
        let mut s = AppState::new();
        s.apply_setup("trial=trial1&identify=theta0,alpha0,s0,s1,a0,d2,d3,d4,b&pose=120&jacobian=d2&iter=2").unwrap();
        assert_eq!(s.cal.identified().len(), 9);
        assert!(s.cal.identified().contains(&s.model().parameter_index("a0").unwrap()));
        assert_eq!((s.pose, s.cal.iterations()), (120, 2));
        assert_eq!(s.jacobian_parameter, s.model().parameter_index("d2"));
        s.apply_setup("identify=-a0,+m").unwrap();
        assert!(s.cal.identified().contains(&s.model().parameter_index("m").unwrap()));
        s.apply_setup("sim=curl_abduction&abduction=0.02&poses=200&truth.alpha2=0.1&mc_trials=7").unwrap();
        assert_eq!((s.trial().len(), s.simulate.abduction, s.montecarlo.settings.trials), (200, 0.02, 7));
        assert_eq!(s.truth().unwrap()[s.model().parameter_index("alpha2").unwrap()], 0.1);
        assert!(s.montecarlo.open);
    }

    #[test]
    fn bad_setups_are_refused_with_the_key() {
        for (text, want) in [
            ("colour=red", "unknown key `colour`"),
            ("sim=spin", "`sim=spin`"),
            ("trial=trial1&sim=curl", "not both"),
            ("poses=many", "`poses=many`"),
            ("reduce=x", "`reduce=x`"),
            ("compare=nope", "no built-in trial `nope`"),
            ("scaling=huge", "scaling=huge"),
        ] {
            let e = Setup::parse(text).unwrap_err();
            assert!(e.contains(want), "{text}: `{e}`");
        }
        let mut s = AppState::new();
        assert!(s.apply_setup("identify=d9").unwrap_err().contains("no parameter `d9`"));
        assert!(s.apply_setup("jacobian=q").unwrap_err().contains("no parameter `q`"));
    }
}
