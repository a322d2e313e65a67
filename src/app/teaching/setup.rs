//! An exercise's starting state: the link format (`session/link.rs`) plus the keys
//! an exercise needs to set the scene (a simulated trial, the identified
//! set, the reduction row, the pose, the Jacobian arrow, a comparison, a
//! pose selection, the Monte Carlo window). Listed in `assets/exercises.md`.
//! Only the parser: `scene.rs` applies a setup to a session.

use crate::app::session::{stem, SimulatedMotion, UrlState};
use crate::calibration::settings::ESTIMATOR;
use crate::calibration::{Estimator, ReductionRule};
use crate::samples::SAMPLES;
use crate::settings::Setting;
use crate::sim::settings as T;

/// The link format's own keys, applied by `apply_url_state`.
const URL_KEYS: [&str; 6] = ["trial", "method", "scaling", "estimator", "iter", "sv"];
/// The prefix of a Monte Carlo setting's key in a setup (`mc_trials`).
pub(super) const MC: &str = "mc_";
const OWN_KEYS: [&str; 9] = ["sim", "sensors", "identify", "rule", "reduce", "pose", "jacobian", "compare", "window"];

/// A parsed setup: the link part, and the rest in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Setup {
    pub(super) url: String,
    pub(super) pairs: Vec<(String, String)>,
    /// `iter` and `sv` are applied after the identified set and the reduction.
    pub(super) iter: Option<usize>,
    pub(super) sv: Option<String>,
}

pub(super) fn number(key: &str, value: &str) -> Result<f64, String> {
    value.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("`{key}={value}`: not a number"))
}

/// A simulation setting of a setup's key (`SIMULATION_SETTINGS`).
pub(super) fn sim_setting(key: &str) -> Option<&'static Setting> {
    crate::settings::find(&T::SIMULATION_SETTINGS, key)
}

/// A Monte Carlo setting of a setup's `mc_` key (`MONTECARLO_SETTINGS`).
pub(super) fn mc_setting(key: &str) -> Option<&'static Setting> {
    key.strip_prefix(MC).and_then(|k| crate::settings::find(&T::MONTECARLO_SETTINGS, k))
}

pub(super) fn count(key: &str, value: &str) -> Result<usize, String> {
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
                k if k.starts_with("truth.") || k.starts_with("initial.") => {
                    number(key, value)?;
                    setup.pairs.push((key.into(), value.into()));
                }
                "mc_estimator" => {
                    ESTIMATOR.parse_choice::<Estimator>(value)?;
                    setup.pairs.push((key.into(), value.into()));
                }
                k if sim_setting(k).is_some() => {
                    sim_setting(k).map_or(Ok(0.0), |s| s.parse(value))?;
                    setup.pairs.push((key.into(), value.into()));
                }
                k if mc_setting(k).is_some() => {
                    // The refusal names the key as written (`mc_trials`), then the setting's own words.
                    mc_setting(k).map_or(Ok(0.0), |s| s.parse(value)).map_err(|e| format!("`{k}`: {e}"))?;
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
            "sensors" if !["identify", "off"].contains(&value) => {
                Err(format!("`sensors={value}`: use identify or off"))
            }
            "reduce" if value != "all" => count(key, value).map(|_| ()),
            "pose" => count(key, value).map(|_| ()),
            "compare" => match value.strip_prefix("seed:") {
                Some(seed) => count(key, seed).map(|_| ()),
                None => sample_index(value).map(|_| ()),
            },
            "window" if !["compare", "montecarlo"].contains(&value) => {
                Err(format!("`window={value}`: use compare or montecarlo"))
            }
            _ => Ok(()),
        }
    }

    pub(super) fn get(&self, key: &str) -> Option<&str> {
        self.pairs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }
}

pub(super) fn motion(value: &str) -> Result<SimulatedMotion, String> {
    value.parse().map_err(|_| format!("`sim={value}`: use {}", crate::names::expected::<SimulatedMotion>()))
}

pub(super) fn sample_index(value: &str) -> Result<usize, String> {
    SAMPLES.iter().position(|s| stem(s.file) == value).ok_or_else(|| format!("no built-in trial `{value}`"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_setups_are_refused_with_the_key() {
        for (text, want) in [
            ("colour=red", "unknown key `colour`"),
            ("sim=spin", "`sim=spin`"),
            ("trial=trial1&sim=curl", "not both"),
            ("poses=many", "`poses` must be a whole number from 1 to 100000, not `many`"),
            ("reduce=x", "`reduce=x`"),
            ("compare=nope", "no built-in trial `nope`"),
            ("scaling=huge", "scaling=huge"),
            ("sensors=maybe", "use identify or off"),
        ] {
            let e = Setup::parse(text).unwrap_err();
            assert!(e.contains(want), "{text}: `{e}`");
        }
    }
}
