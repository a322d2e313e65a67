//! Loading: a trial, a model, a built-in sample, a file of either kind, or a
//! trial simulated here. On error nothing changes and the message is kept.

use std::cell::RefCell;

use super::link::stem;
use super::{AppState, Derived};
use crate::calibration::Calibration;
use crate::kinematics::Model;
use crate::samples::SAMPLES;
use crate::settings::Value;
use crate::sim::settings as T;
use crate::sim::{
    add_glove_nonlinearity, add_outliers, curl_inputs, perturb, random_poses, simulate, CurlOptions, Noise,
    OUTLIER_RANGE_MM,
};
use crate::trial::Trial;

/// The motion of a simulated trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimulatedMotion {
    /// The paper's planar curl/uncurl (Fig. 8).
    Curl,
    /// Curl/uncurl with a side-to-side MCP motion: m becomes identifiable.
    CurlWithAbduction,
    /// Poses drawn uniformly over each input's range.
    Random,
}

impl SimulatedMotion {
    pub const ALL: [SimulatedMotion; 3] =
        [SimulatedMotion::Curl, SimulatedMotion::CurlWithAbduction, SimulatedMotion::Random];
    pub fn name(self) -> &'static str {
        match self {
            SimulatedMotion::Curl => "curl",
            SimulatedMotion::CurlWithAbduction => "curl_abduction",
            SimulatedMotion::Random => "random",
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            SimulatedMotion::Curl => "curl/uncurl (planar)",
            SimulatedMotion::CurlWithAbduction => "curl/uncurl with abduction",
            SimulatedMotion::Random => "random poses",
        }
    }
}

crate::names::named!(SimulatedMotion, "motion", label);

/// Settings of the simulate panel: every option of `fingercal simulate`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateSettings {
    pub motion: SimulatedMotion,
    pub poses: usize,
    pub cycles: f64,
    pub rate_hz: f64,
    pub coupled_dip: bool,
    /// Amplitude of the abduction motion (base sensor), rad.
    pub abduction: f64,
    pub noise: Noise,
    /// Fraction of tracker points displaced by `OUTLIER_RANGE_MM`.
    pub outliers: f64,
    /// Amplitude of each glove sensor's smooth non-linearity, rad (section 4.3).
    pub glove_nonlinearity: f64,
    pub seed: u64,
    /// Relative error put on the initial estimate (0: the initial values as they are).
    pub init_error: f64,
    /// Share of each joint's full flexion the curl reaches.
    pub joint_range: f64,
    /// The simulated finger: one value per model parameter (Table 4's calibrated values by default).
    pub truth: Vec<f64>,
}

impl Default for SimulateSettings {
    fn default() -> Self {
        SimulateSettings {
            motion: SimulatedMotion::Curl,
            poses: T::POSES.count() as usize,
            cycles: T::CYCLES.number(),
            rate_hz: T::RATE.number(),
            coupled_dip: false,
            abduction: T::ABDUCTION.number(),
            noise: Noise { angle_rad: T::NOISE_ANGLE.number(), position_mm: T::NOISE_POS.number() },
            outliers: T::OUTLIERS.number(),
            glove_nonlinearity: T::GLOVE_NONLINEARITY.number(),
            seed: T::SEED.count(),
            init_error: T::SIM_INIT_ERROR.number(),
            joint_range: T::JOINT_RANGE.number(),
            truth: Model::index_finger_truth(),
        }
    }
}

impl SimulateSettings {
    /// Sets the field of a simulation setting's key (`SIMULATION_SETTINGS`
    /// and `init_error`), the value already checked against its range.
    pub fn set(&mut self, key: &str, v: Value) {
        let x = v.number();
        match key {
            "poses" => self.poses = v.count() as usize,
            "seed" => self.seed = v.count(),
            "noise_angle" => self.noise.angle_rad = x,
            "noise_pos" => self.noise.position_mm = x,
            "cycles" => self.cycles = x,
            "abduction" => self.abduction = x,
            "rate_hz" => self.rate_hz = x,
            "outliers" => self.outliers = x,
            "glove_nonlinearity" => self.glove_nonlinearity = x,
            "init_error" => self.init_error = x,
            "joint_range" => self.joint_range = x,
            _ => {}
        }
    }
}

impl AppState {
    /// Replaces the trial; on error nothing changes and the message is kept.
    pub fn load_trial(&mut self, bytes: &[u8], name: &str) -> Result<(), String> {
        let result = Trial::from_bytes(bytes, name, self.model()).and_then(|trial| {
            let mut model = self.model().clone();
            model.set_identified(self.cal.identified());
            Calibration::with_initial(model, trial, *self.cal.options(), self.cal.initial_parameters().to_vec())
        });
        let cal = self.keep_error(result)?;
        let truth = std::str::from_utf8(bytes).ok().and_then(|t| Trial::truth_of(t, cal.model()));
        self.install(cal, name.to_string(), truth);
        Ok(())
    }

    /// A trial together with its model; on error nothing changes.
    fn load_trial_with_model(&mut self, model: Model, bytes: &[u8], name: &str) -> Result<(), String> {
        let result = Trial::from_bytes(bytes, name, &model)
            .and_then(|trial| Calibration::new(model, trial, *self.cal.options()));
        let cal = self.keep_error(result)?;
        let truth = std::str::from_utf8(bytes).ok().and_then(|t| Trial::truth_of(t, cal.model()));
        self.install_model(cal, name.to_string(), truth);
        Ok(())
    }

    /// Loads another chain (model JSON). The trial stays if its inputs are the
    /// model's; otherwise a curl trial of the model at its nominal values is
    /// simulated, so that there is something to see. On error nothing changes.
    pub fn load_model(&mut self, bytes: &[u8], name: &str) -> Result<(), String> {
        let mut simulated_here = false;
        let result = crate::error::check_size(bytes, crate::limits::MAX_MODEL_BYTES, "MAX_MODEL_BYTES", name)
            .and_then(|()| {
                std::str::from_utf8(bytes).map_err(|_| crate::Error::new("model file is not UTF-8 text").in_file(name))
            })
            .and_then(|text| Model::from_json(text.trim_start_matches('\u{feff}')).map_err(|e| e.in_file(name)))
            .and_then(|model| {
                let names: Vec<&str> = model.inputs().iter().map(|i| i.name.as_str()).collect();
                let fits = self.trial().input_names.iter().map(String::as_str).eq(names.iter().copied());
                let trial = if fits {
                    self.trial().clone()
                } else {
                    simulated_here = true;
                    let curl = CurlOptions::default();
                    let inputs = curl_inputs(&model, &curl);
                    let noise = Noise { angle_rad: 0.002, position_mm: 0.3 };
                    let mut t = simulate(&model, &model.nominal(), &inputs, curl.rate_hz, noise, 1);
                    t.name = format!("simulated for {}", model.name());
                    t
                };
                Calibration::new(model, trial, *self.cal.options())
            });
        let cal = self.keep_error(result)?;
        let label = cal.trial().name.clone();
        // A trial simulated here has the model's nominal values as its
        // truth; a kept trial's truth belonged to the old model.
        let truth = simulated_here.then(|| cal.model().nominal());
        self.install_model(cal, label, truth);
        Ok(())
    }

    /// A file picked or dropped: a model JSON (it has `links`) or a trial.
    pub fn load_file(&mut self, bytes: &[u8], name: &str) -> Result<(), String> {
        if crate::io::looks_like_model(bytes) {
            self.load_model(bytes, name)
        } else {
            self.load_trial(bytes, name)
        }
    }

    pub fn load_sample(&mut self, index: usize) {
        let Some(s) = SAMPLES.get(index) else { return };
        let model = match s.model {
            Some(text) => Model::from_json(text),
            None => Ok(Model::index_finger()),
        };
        let Ok(model) = model else { return };
        // The sample's own model, unless it is loaded already (edits stay).
        let result = if model.name() != self.model().name() {
            self.load_trial_with_model(model, s.text.as_bytes(), s.file)
        } else {
            self.load_trial(s.text.as_bytes(), s.file)
        };
        if result.is_ok() {
            self.loaded.label = s.name.to_string();
            self.loaded.sample = Some((self.loaded.revision, stem(s.file)));
        }
    }

    pub(super) fn install(&mut self, cal: Calibration, label: String, truth: Option<Vec<f64>>) {
        // The noise model set stays, while it fits the new model's inputs.
        let mut cal = cal;
        if let Some(noise) = self.cal.given_noise_model().filter(|n| n.check(cal.model()).is_ok()).cloned() {
            let _ = cal.set_noise_model(Some(noise));
        }
        let revision = super::next_trial_revision();
        self.loaded.truth = truth.filter(|t| t.len() == cal.model().n_parameters()).map(|t| (revision, t));
        self.cal = cal;
        self.loaded.label = label;
        self.error = None;
        self.playback.pose = 0;
        self.running = false;
        self.loaded.revision = revision;
        // The compared trial is calibrated again for the new one's options.
        self.refresh_compare();
    }

    /// Installs a calibration of another model: what belonged to the old one goes.
    pub(super) fn install_model(&mut self, cal: Calibration, label: String, truth: Option<Vec<f64>>) {
        self.simulate.truth = cal.model().nominal();
        self.compare = None;
        self.select.last = None;
        self.reduction.walk = None;
        self.cache.derived = RefCell::new(Derived::of(&cal));
        self.jacobian.parameter = None;
        self.explorer.selected = None;
        self.install(cal, label, truth);
    }

    /// A trial simulated with settings `s` from this session's model and
    /// identified set, and the poses made outliers.
    pub fn simulated_trial(&self, s: &SimulateSettings) -> Result<(crate::trial::Trial, Vec<usize>), String> {
        let mut model = self.model().clone();
        model.set_identified(self.cal.identified());
        if s.truth.len() != model.n_parameters() || s.truth.iter().any(|v| !v.is_finite()) {
            return Err("the true finger needs a finite value for every parameter".into());
        }
        let curl = CurlOptions {
            poses: s.poses.max(1),
            cycles: s.cycles,
            rate_hz: s.rate_hz,
            coupled_dip: s.coupled_dip,
            abduction: if s.motion == SimulatedMotion::CurlWithAbduction { s.abduction } else { 0.0 },
            ..CurlOptions::default()
        }
        .with_joint_range(s.joint_range);
        let inputs = match s.motion {
            SimulatedMotion::Random => random_poses(&model, curl.poses, s.seed ^ 0x7261_6e64),
            _ => curl_inputs(&model, &curl),
        };
        let mut trial = simulate(&model, &s.truth, &inputs, curl.rate_hz, s.noise, s.seed);
        add_glove_nonlinearity(&mut trial, &model, &inputs, s.glove_nonlinearity);
        let moved = add_outliers(&mut trial, s.outliers, OUTLIER_RANGE_MM, s.seed);
        Ok((trial, moved))
    }

    /// A fresh simulated trial of the Table 4 finger; the initial estimate is the
    /// model's nominal values, perturbed by `init_error`.
    pub fn simulate(&mut self) {
        let s = self.simulate.clone();
        let Ok((trial, moved)) = self.simulated_trial(&s).inspect_err(|e| self.error = Some(e.clone())) else {
            return;
        };
        let mut model = self.model().clone();
        model.set_identified(self.cal.identified());
        // The user's initial values stay; only an asked-for error is added.
        let initial = perturb(self.cal.initial_parameters(), self.cal.identified(), s.init_error, s.seed ^ 0xdead_beef);
        let Ok(cal) = self.keep_error(Calibration::with_initial(model, trial, *self.cal.options(), initial)) else {
            return;
        };
        let motion = match s.motion {
            SimulatedMotion::CurlWithAbduction => format!("{} of {} rad", s.motion.label(), s.abduction),
            _ => s.motion.label().to_string(),
        };
        let mut label = format!("Simulated: {} poses, {motion}, seed {}", s.poses, s.seed);
        if s.joint_range < 1.0 {
            label.push_str(&format!(", {:.0} % of full flexion", 100.0 * s.joint_range));
        }
        self.install(cal, label, Some(s.truth.clone()));
        if !moved.is_empty() {
            self.loaded.label.push_str(&format!(", {} outliers", moved.len()));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_over_the_limit_is_refused_and_the_model_stays() {
        let mut state = AppState::new();
        let before = state.model().name().to_string();
        let big = vec![b' '; crate::limits::MAX_MODEL_BYTES as usize + 1];
        let e = state.load_model(&big, "huge.json").unwrap_err();
        assert!(e.contains("huge.json") && e.contains("MAX_MODEL_BYTES"), "{e}");
        assert_eq!(state.error.as_deref(), Some(e.as_str()));
        assert_eq!(state.model().name(), before);
    }
}
