//! What the app owns: one `Calibration` plus view settings. Panels read it each
//! frame and call into it; nothing mirrors engine state.

use crate::calibration::{
    conditioning_by_pose_count, jacobian_of, model_reduction, Calibration, Options, PoseCountPoint, Reduction,
    Spectrum, WELL_CONDITIONED,
};
use crate::io::{Report, Trial};
use crate::kinematics::Model;
use crate::samples::SAMPLES;
use crate::sim::{perturb, simulate, CurlOptions, Noise};

/// Settings of the simulate panel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulateSettings {
    pub poses: usize,
    pub noise: Noise,
    pub seed: u64,
    pub init_error: f64,
}

impl Default for SimulateSettings {
    fn default() -> Self {
        SimulateSettings { poses: 500, noise: Noise::PAPER, seed: 1, init_error: 0.0 }
    }
}

/// Spectra that change only with the trial or the identified set.
#[derive(Debug, Clone)]
pub struct TrialAnalysis {
    /// Unscaled D of the 12 planar parameters at the initial estimate (Table 2, left).
    pub planar_unscaled: Vec<f64>,
    pub planar_rank: usize,
}

pub struct AppState {
    pub cal: Calibration,
    pub trial_label: String,
    pub error: Option<String>,
    pub analysis: TrialAnalysis,
    /// Fig. 7 at the current parameters, recomputed after each step.
    pub by_pose_count: Vec<PoseCountPoint>,
    /// Unscaled spectrum of the identified set at the current parameters.
    pub current_unscaled: Vec<f64>,
    pub reduction: Option<Reduction>,
    pub pose: usize,
    pub playing: bool,
    /// Run to convergence, one step per frame so the learner sees it happen.
    pub running: bool,
    pub simulate: SimulateSettings,
    /// Poses the view advanced while playing, for deterministic playback.
    pub play_speed: usize,
}

impl AppState {
    pub fn new() -> AppState {
        let model = Model::index_finger();
        let sample = &SAMPLES[0];
        let trial =
            Trial::from_bytes(sample.text.as_bytes(), sample.file, &model).expect("the shipped sample trial parses");
        let cal = Calibration::new(model, trial, Options::default()).expect("the shipped sample trial calibrates");
        let mut s = AppState {
            analysis: analyse_trial(&cal),
            cal,
            trial_label: sample.name.to_string(),
            error: None,
            by_pose_count: Vec::new(),
            current_unscaled: Vec::new(),
            reduction: None,
            pose: 0,
            playing: false,
            running: false,
            simulate: SimulateSettings::default(),
            play_speed: 1,
        };
        s.refresh();
        s
    }

    pub fn model(&self) -> &Model {
        self.cal.model()
    }
    pub fn trial(&self) -> &Trial {
        self.cal.trial()
    }

    /// Recomputes what depends on the current parameters.
    fn refresh(&mut self) {
        let d = self.cal.jacobian();
        let t: Vec<f64> = self.cal.identified().iter().map(|&j| self.cal.extremal_factors()[j]).collect();
        self.by_pose_count = conditioning_by_pose_count(&d, &t);
        self.current_unscaled = Spectrum::of(d).singular_values;
        self.pose = self.pose.min(self.trial().len().saturating_sub(1));
    }

    /// Replaces the trial; on error nothing changes and the message is kept.
    pub fn load_trial(&mut self, bytes: &[u8], name: &str) -> Result<(), String> {
        let result = Trial::from_bytes(bytes, name, self.model()).and_then(|trial| {
            let mut model = self.model().clone();
            model.set_identified(self.cal.identified());
            Calibration::with_initial(model, trial, *self.cal.options(), self.cal.initial_parameters().to_vec())
        });
        match result {
            Ok(cal) => {
                self.install(cal, name.to_string());
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                self.error = Some(msg.clone());
                Err(msg)
            }
        }
    }

    fn install(&mut self, cal: Calibration, label: String) {
        self.cal = cal;
        self.trial_label = label;
        self.error = None;
        self.analysis = analyse_trial(&self.cal);
        self.reduction = None;
        self.pose = 0;
        self.running = false;
        self.refresh();
    }

    pub fn load_sample(&mut self, index: usize) {
        if let Some(s) = SAMPLES.get(index) {
            if self.load_trial(s.text.as_bytes(), s.file).is_ok() {
                self.trial_label = s.name.to_string();
            }
        }
    }

    /// A fresh simulated trial of the Table 4 finger; the initial estimate is the
    /// model's nominal values, perturbed by `init_error`.
    pub fn simulate(&mut self) {
        let s = self.simulate;
        let model = self.model().clone();
        let curl = CurlOptions { poses: s.poses.max(1), ..CurlOptions::default() };
        let inputs = model.curl_inputs(&curl);
        let trial = simulate(&model, &Model::index_finger_truth(), &inputs, curl.rate_hz, s.noise, s.seed);
        let initial = perturb(&model.nominal(), self.cal.identified(), s.init_error, s.seed ^ 0xdead_beef);
        match Calibration::with_initial(model, trial, *self.cal.options(), initial) {
            Ok(cal) => self.install(cal, format!("Simulated ({} poses, seed {})", s.poses, s.seed)),
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// One iteration; returns false once the solver has stopped.
    pub fn step(&mut self) -> bool {
        let stepped = self.cal.step().is_some();
        if stepped {
            self.refresh();
        }
        stepped
    }

    /// Runs to convergence at once (the JS API; the UI animates instead).
    pub fn run_to_end(&mut self) {
        self.running = false;
        while self.step() {}
    }

    pub fn reset(&mut self) {
        self.running = false;
        self.cal.reset();
        self.refresh();
    }

    pub fn set_options(&mut self, options: Options) {
        if options != *self.cal.options() {
            self.running = false;
            self.cal.set_options(options);
            self.refresh();
        }
    }

    /// Changes the initial estimate or the identified set and starts over.
    pub fn set_problem(&mut self, initial: Vec<f64>, identified: Vec<usize>) {
        self.running = false;
        match self.cal.set_problem(initial, identified) {
            Ok(()) => {
                self.error = None;
                self.analysis = analyse_trial(&self.cal);
                self.refresh();
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Table 3: reduce from the 12 planar parameters and identify what is left.
    pub fn reduce_model(&mut self) {
        let model = self.model().clone();
        let start = model.planar_parameters();
        let r = model_reduction(&model, self.cal.initial_parameters(), self.trial(), &start, WELL_CONDITIONED);
        let remaining = r.remaining.clone();
        self.reduction = Some(r);
        self.set_problem(self.cal.initial_parameters().to_vec(), remaining);
    }

    pub fn report_json(&self) -> String {
        Report::new(&self.cal).to_json()
    }

    pub fn calibrated_model_json(&self) -> String {
        self.model().with_nominal(self.cal.parameters()).to_json()
    }
}

impl Default for AppState {
    fn default() -> Self {
        AppState::new()
    }
}

fn analyse_trial(cal: &Calibration) -> TrialAnalysis {
    let planar = cal.model().planar_parameters();
    let s = Spectrum::of(jacobian_of(cal.model(), cal.initial_parameters(), cal.trial(), &planar));
    TrialAnalysis { planar_unscaled: s.singular_values, planar_rank: s.rank }
}
