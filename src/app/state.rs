//! What the app owns: one `Calibration` plus view settings, and the derived
//! views of it. Panels read it each frame and call into it; nothing mirrors
//! engine state by hand.

use std::cell::{Ref, RefCell};

use super::derived::Derived;
use super::explorer::{Explorer, SingularVector, SvSet};
use super::layout::Layout;
use super::url_state::UrlState;
use crate::calibration::{
    compare, min_poses, model_reduction, select_for_trial, Calibration, Comparison, Criterion, Holdout, Loss, Method,
    Options, Reduction, ReductionRule, Scaling, Selection, WELL_CONDITIONED,
};
use crate::io::Report;
use crate::kinematics::Model;
use crate::samples::SAMPLES;
use crate::sim::{add_outliers, curl_inputs, perturb, random_poses, simulate, CurlOptions, Noise, OUTLIER_RANGE_MM};
use crate::trial::Trial;

/// The motion of a simulated trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// The paper's planar curl/uncurl (Fig. 8).
    Curl,
    /// Curl/uncurl with a side-to-side MCP motion: m becomes identifiable.
    CurlWithAbduction,
    /// Poses drawn uniformly over each input's range.
    Random,
}

impl Motion {
    pub const ALL: [Motion; 3] = [Motion::Curl, Motion::CurlWithAbduction, Motion::Random];
    pub fn label(self) -> &'static str {
        match self {
            Motion::Curl => "curl/uncurl (planar)",
            Motion::CurlWithAbduction => "curl/uncurl with abduction",
            Motion::Random => "random poses",
        }
    }
}

/// Settings of the simulate panel: every option of `fingercal simulate`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateSettings {
    pub motion: Motion,
    pub poses: usize,
    pub cycles: f64,
    pub rate_hz: f64,
    pub coupled_dip: bool,
    /// Amplitude of the abduction motion (base sensor), rad.
    pub abduction: f64,
    pub noise: Noise,
    /// Fraction of tracker points displaced by 20-60 mm.
    pub outliers: f64,
    pub seed: u64,
    /// Relative error put on the initial estimate (0: the initial values as they are).
    pub init_error: f64,
    /// The simulated finger: one value per model parameter (Table 4's calibrated values by default).
    pub truth: Vec<f64>,
}

impl Default for SimulateSettings {
    fn default() -> Self {
        let curl = CurlOptions::default();
        SimulateSettings {
            motion: Motion::Curl,
            poses: 500,
            cycles: curl.cycles,
            rate_hz: curl.rate_hz,
            coupled_dip: false,
            abduction: 0.15,
            noise: Noise::PAPER,
            outliers: 0.0,
            seed: 1,
            init_error: 0.0,
            truth: Model::index_finger_truth(),
        }
    }
}

/// The Table 3 log of the last *Reduce model*, valid for one problem.
struct ReductionLog {
    reduction: Reduction,
    /// The problem (trial, initial values, identified set) it was made for.
    problem_revision: u64,
    /// Walkthrough: how many of Table 3's rows are applied (the eliminations,
    /// then the scaling row).
    shown: usize,
    /// The scaling in force before the walk: Back from the scaling row restores it.
    scaling_before: Scaling,
}

/// A second trial, calibrated with the first one's model and options (*Compare with…*).
pub struct CompareTrial {
    pub label: String,
    pub cal: Calibration,
    /// Whether the comparison window is open.
    pub open: bool,
}

/// A pose selection and the Fig. 7 curve of its criterion against K, valid for one problem.
pub struct PoseSelection {
    pub selection: Selection,
    /// (K, criterion of the selected K poses) for Fig. 7.
    pub by_k: Vec<(usize, Option<f64>)>,
    problem_revision: u64,
    scaling: Scaling,
}

/// A kept run (*Keep as ghost*): its convergence and result, to overlay on
/// a run with another method or scaling.
#[derive(Debug, Clone, PartialEq)]
pub struct Ghost {
    /// e.g. "Gauss-Newton, extremal scaling".
    pub label: String,
    /// (iteration, RMS mm), from iteration 0.
    pub rms: Vec<[f64; 2]>,
    pub parameters: Vec<f64>,
    pub iterations: usize,
    pub stop: Option<String>,
    /// The problem and the fitted poses it was run on: a ghost of another
    /// trial, set or pose selection is dropped.
    problem_revision: u64,
    in_fit: Vec<bool>,
}

/// The most poses the Fig. 7 curve of selected sets goes up to (each K is one selection).
const SELECTION_CURVE_MAX_K: usize = 120;

pub struct AppState {
    pub cal: Calibration,
    pub trial_label: String,
    pub error: Option<String>,
    pub pose: usize,
    pub playing: bool,
    /// Run to convergence, one step per frame so the learner sees it happen.
    pub running: bool,
    pub simulate: SimulateSettings,
    /// Poses the view advances per frame while playing.
    pub play_speed: usize,
    /// Which rule *Reduce model* uses.
    pub reduction_rule: ReductionRule,
    /// Changes with every trial loaded (the finger view refits its camera).
    pub trial_revision: u64,
    /// Named widget rectangles of the last frame (for tests and the lesson).
    pub layout: Layout,
    /// The trial compared with the loaded one, if any.
    pub compare: Option<CompareTrial>,
    /// *Select poses*: K and the criterion, and the last selection.
    pub select_k: usize,
    pub select_criterion: Criterion,
    selection: Option<PoseSelection>,
    /// The Monte Carlo window: its settings, a run in progress, the last result.
    pub montecarlo: super::montecarlo_panel::MonteCarloState,
    /// The singular-vector explorer's selection and animation.
    pub explorer: Explorer,
    /// The kept run, if any.
    ghost: Option<Ghost>,
    /// The parameter whose Jacobian column the finger view draws (model index).
    pub jacobian_parameter: Option<usize>,
    /// The furthest iteration of this run: the iteration scrubber's range.
    /// Keyed to the problem and options, as the solver is deterministic
    /// given them.
    scrub: (u64, crate::calibration::Options, Vec<bool>, usize),
    /// The true parameter values of a simulated trial (from the app's
    /// simulation or a `# truth:` comment), with the trial revision they belong to.
    truth: Option<(u64, Vec<f64>)>,
    /// The guided lesson's open step (0-based), if the lesson is open.
    pub lesson_step: Option<usize>,
    /// Set when a lesson step opens: its side-panel views are scrolled into sight once.
    pub lesson_focus: bool,
    /// The built-in sample loaded (file stem), with the trial revision it
    /// was loaded at: a later load of anything else makes it stale.
    sample: Option<(u64, &'static str)>,
    reduction: Option<ReductionLog>,
    derived: RefCell<Derived>,
}

impl AppState {
    pub fn new() -> AppState {
        let model = Model::index_finger();
        let sample = &SAMPLES[0];
        let trial =
            Trial::from_bytes(sample.text.as_bytes(), sample.file, &model).expect("the shipped sample trial parses");
        let cal = Calibration::new(model, trial, Options::default()).expect("the shipped sample trial calibrates");
        AppState {
            derived: RefCell::new(Derived::of(&cal)),
            cal,
            trial_label: sample.name.to_string(),
            error: None,
            pose: 0,
            playing: false,
            running: false,
            simulate: SimulateSettings::default(),
            play_speed: 1,
            reduction_rule: ReductionRule::default(),
            trial_revision: 0,
            layout: Layout::default(),
            compare: None,
            select_k: 30,
            select_criterion: Criterion::O1,
            selection: None,
            montecarlo: Default::default(),
            explorer: Explorer::default(),
            truth: Trial::truth_of(sample.text, &Model::index_finger()).map(|t| (0, t)),
            ghost: None,
            jacobian_parameter: None,
            scrub: (0, Options::default(), Vec::new(), 0),
            lesson_step: None,
            lesson_focus: false,
            sample: Some((0, super::url_state::stem(sample.file))),
            reduction: None,
        }
    }

    /// The explorer's selected singular vector, with what moving along it needs.
    pub fn singular_vector(&self) -> Option<SingularVector> {
        let (set, k) = self.explorer.selected?;
        let d = self.derived();
        match set {
            SvSet::Planar => {
                let ones = vec![1.0; d.planar_parameters.len()];
                let base = self.cal.initial_parameters();
                SingularVector::of(set, k, &d.planar, &d.planar_parameters, &ones, base, self.model())
            }
            SvSet::Identified => SingularVector::of(
                set,
                k,
                &d.identified_scaled,
                self.cal.identified(),
                &d.scale_factors,
                self.cal.parameters(),
                self.model(),
            ),
        }
    }

    /// The explorer for the JS API and tests: the selection, the vector, the
    /// motion it causes at the peak of the swing, and the animation's state.
    pub fn explorer_json(&self) -> String {
        let e = &self.explorer;
        let selected = self.singular_vector().map(|sv| {
            // At amplitude 1, as the explorer's sentence.
            let motion = sv.motion_at_peak(self.model(), self.trial(), 1.0);
            serde_json::json!({
                "set": sv.set.name(),
                "k": sv.k + 1,
                "sigma": sv.sigma,
                "numerically_zero": sv.is_numerically_zero(),
                "parameters": sv.names,
                "vector": sv.v,
                "dominant": sv.dominant().iter().map(|&c| sv.names[c].clone()).collect::<Vec<_>>(),
                "trace_rms_mm": motion.trace_rms_mm,
                "trace_max_mm": motion.trace_max_mm,
                "joints_max_mm": motion.joints_max_mm,
                "sentence": sv.sentence(&motion, self.trial().len()),
            })
        });
        serde_json::json!({ "selected": selected, "amplitude": e.amplitude, "paused": e.paused, "phase": e.phase })
            .to_string()
    }

    /// Where the explorer opens: the planar set's first numerically zero
    /// singular value (sigma_10 for the index finger), else its smallest.
    pub fn first_null_vector(&self) -> (SvSet, usize) {
        let d = self.derived();
        (SvSet::Planar, d.planar.rank.min(d.planar.singular_values.len().saturating_sub(1)))
    }

    /// Selects sigma_k (1-based, as the paper counts) of a set; an out-of-range k is an error.
    pub fn select_singular_value(&mut self, set: SvSet, k: usize) -> Result<(), String> {
        let n = match set {
            SvSet::Planar => self.derived().planar.singular_values.len(),
            SvSet::Identified => self.cal.identified().len(),
        };
        if k == 0 || k > n {
            return Err(format!("singular value {k} does not exist: the {} has {n} (1 to {n})", set.label()));
        }
        self.explorer.selected = Some((set, k - 1));
        Ok(())
    }

    pub fn model(&self) -> &Model {
        self.cal.model()
    }
    pub fn trial(&self) -> &Trial {
        self.cal.trial()
    }

    /// Everything computed from the calibration (spectra, Fig. 7), brought up
    /// to date with it first: it can never be stale.
    pub fn derived(&self) -> Ref<'_, Derived> {
        // While another `Ref` is alive the state is borrowed, so the
        // calibration cannot have changed since that `Ref` brought it up to date.
        if let Ok(mut d) = self.derived.try_borrow_mut() {
            d.update(&self.cal);
        }
        self.derived.borrow()
    }

    /// The Table 3 log, while it still describes the current problem.
    pub fn reduction(&self) -> Option<&Reduction> {
        self.reduction.as_ref().filter(|r| r.problem_revision == self.cal.problem_revision()).map(|r| &r.reduction)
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
                let truth = std::str::from_utf8(bytes).ok().and_then(|t| Trial::truth_of(t, cal.model()));
                self.install(cal, name.to_string(), truth);
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                self.error = Some(msg.clone());
                Err(msg)
            }
        }
    }

    /// Calibrates a second trial with this one's model, identified set,
    /// initial estimate and options, to compare. On error the current
    /// comparison stays and the message is kept.
    pub fn compare_with(&mut self, bytes: &[u8], name: &str, label: &str) -> Result<(), String> {
        let result = Trial::from_bytes(bytes, name, self.model()).and_then(|trial| {
            let mut model = self.model().clone();
            model.set_identified(self.cal.identified());
            let mut cal =
                Calibration::with_initial(model, trial, *self.cal.options(), self.cal.initial_parameters().to_vec())?;
            cal.solve();
            compare(&self.cal, &cal)?;
            Ok(cal)
        });
        match result {
            Ok(cal) => {
                self.compare = Some(CompareTrial { label: label.to_string(), cal, open: true });
                self.error = None;
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                self.error = Some(msg.clone());
                Err(msg)
            }
        }
    }

    pub fn compare_with_sample(&mut self, index: usize) -> Result<(), String> {
        let s = SAMPLES.get(index).ok_or_else(|| format!("there is no sample {index}"))?;
        self.compare_with(s.text.as_bytes(), s.file, s.name)
    }

    /// Keeps the compared trial calibrated like the loaded one: when the
    /// options or the identified set change, it is solved again.
    pub fn refresh_compare(&mut self) {
        let (options, identified, initial) =
            (*self.cal.options(), self.cal.identified().to_vec(), self.cal.initial_parameters().to_vec());
        let Some(c) = self.compare.as_mut() else { return };
        let stale = *c.cal.options() != options || c.cal.identified() != identified.as_slice();
        if stale {
            c.cal.set_options(options);
            if c.cal.set_problem(initial, identified).is_err() {
                self.compare = None;
                return;
            }
            c.cal.solve();
        } else if c.cal.stop_reason().is_none() {
            c.cal.solve();
        }
    }

    /// The comparison of the loaded trial (A, as it stands now) with the compared one (B).
    pub fn comparison(&self) -> Option<Comparison> {
        self.compare.as_ref().and_then(|c| compare(&self.cal, &c.cal).ok())
    }

    /// Selects `select_k` poses by `select_criterion` on the scaled D at the
    /// initial estimate, and the Fig. 7 curve of the criterion against K.
    pub fn select_poses(&mut self) {
        let cal = &self.cal;
        let scaling = cal.options().scaling;
        let select = |k: usize| {
            select_for_trial(
                cal.model(),
                cal.initial_parameters(),
                cal.trial(),
                cal.identified(),
                scaling,
                k,
                self.select_criterion,
                1,
            )
        };
        match select(self.select_k) {
            Ok(selection) => {
                let m = cal.trial().len();
                let k_min = min_poses(cal.identified().len());
                let ks = crate::calibration::pose_counts(m, cal.identified().len());
                let by_k = std::iter::once(k_min)
                    .chain(ks.into_iter().filter(|&k| k > k_min && k <= SELECTION_CURVE_MAX_K.min(m)))
                    .map(|k| (k, select(k).ok().and_then(|s| s.value)))
                    .collect();
                self.selection =
                    Some(PoseSelection { selection, by_k, problem_revision: cal.problem_revision(), scaling });
                self.error = None;
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// The last pose selection, while it still describes the current problem and scaling.
    pub fn pose_selection(&self) -> Option<&Selection> {
        self.pose_selection_state().map(|s| &s.selection)
    }

    pub fn pose_selection_state(&self) -> Option<&PoseSelection> {
        self.selection
            .as_ref()
            .filter(|s| s.problem_revision == self.cal.problem_revision() && s.scaling == self.cal.options().scaling)
    }

    /// Fits the selected poses only (the rest become test poses) and runs to convergence.
    pub fn calibrate_on_selection(&mut self) {
        let Some(poses) = self.pose_selection().map(|s| s.poses.clone()) else { return };
        self.running = false;
        match self.cal.set_selection(Some(&poses)) {
            Ok(()) => {
                self.error = None;
                self.cal.solve();
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// The selection as `fingercal select --json` writes it (`calibrate --poses-from` reads it).
    pub fn selection_json(&self) -> String {
        let Some(s) = self.pose_selection() else { return "null".into() };
        let names: Vec<&str> =
            self.cal.identified().iter().map(|&j| self.model().parameters()[j].name.as_str()).collect();
        serde_json::to_string_pretty(&serde_json::json!({
            "trial": self.trial().name,
            "criterion": s.criterion,
            "k": s.k,
            "scaling": self.cal.options().scaling.name(),
            "parameters": names,
            "poses": s.poses,
            "value": s.value,
            "value_all_poses": s.value_all_poses,
            "random_median": s.random_median,
            "random_subsets": crate::calibration::RANDOM_SUBSETS,
            "swaps": s.swaps,
        }))
        .unwrap_or_else(|_| "null".into())
    }

    /// Holds out a fraction of the poses (`None`: fit them all) and starts over.
    pub fn set_holdout(&mut self, holdout: Option<Holdout>) {
        self.running = false;
        match self.cal.set_holdout(holdout) {
            Ok(()) => self.error = None,
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Excludes pose p from the fit by hand (or brings it back) and refits at once.
    pub fn set_excluded(&mut self, p: usize, excluded: bool) {
        self.running = false;
        match self.cal.set_excluded(p, excluded) {
            Ok(()) => {
                self.error = None;
                self.cal.solve();
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Options by name, for the JS API: `{"loss": "huber", "holdout": 0.3}`.
    /// Keys: method (gn|lm), scaling (none|column|extremal), loss
    /// (linear|huber|cauchy), loss_scale (mm, or null for automatic),
    /// outlier_factor, max_iterations, holdout (a fraction in (0, 0.9], or
    /// 0 / null for none) and seed. Any bad key or value is an error and
    /// changes nothing.
    pub fn set_options_json(&mut self, json: &str) -> Result<(), String> {
        let value: serde_json::Value = serde_json::from_str(json).map_err(|e| format!("options JSON: {e}"))?;
        let obj = value.as_object().ok_or("options JSON: expected an object such as {\"loss\": \"huber\"}")?;
        let mut options = *self.cal.options();
        let mut holdout = self.cal.holdout();
        let mut seed = holdout.map_or(1, |h| h.seed);
        let mut fraction = holdout.map(|h| h.fraction);
        let num = |k: &str, v: &serde_json::Value| v.as_f64().ok_or(format!("options JSON: `{k}` must be a number"));
        let name = |k: &str, v: &serde_json::Value| -> Result<String, String> {
            v.as_str().map(str::to_string).ok_or(format!("options JSON: `{k}` must be a string"))
        };
        for (k, v) in obj {
            match k.as_str() {
                "method" => {
                    options.method = match name(k, v)?.as_str() {
                        "gn" => Method::GaussNewton,
                        "lm" => Method::LevenbergMarquardt,
                        other => return Err(format!("options JSON: unknown method `{other}` (gn, lm)")),
                    }
                }
                "scaling" => {
                    let n = name(k, v)?;
                    options.scaling = Scaling::ALL
                        .into_iter()
                        .find(|s| s.name() == n)
                        .ok_or(format!("options JSON: unknown scaling `{n}` (none, column, extremal)"))?;
                }
                "loss" => {
                    let n = name(k, v)?;
                    options.loss = Loss::ALL
                        .into_iter()
                        .find(|l| l.name() == n)
                        .ok_or(format!("options JSON: unknown loss `{n}` (linear, huber, cauchy)"))?;
                }
                "loss_scale" if v.is_null() => options.loss_scale = None,
                "loss_scale" => {
                    let x = num(k, v)?;
                    if !(x > 0.0 && x.is_finite()) {
                        return Err(format!("options JSON: `loss_scale` must be a number > 0 (mm), got {x}"));
                    }
                    options.loss_scale = Some(x);
                }
                "outlier_factor" => {
                    let x = num(k, v)?;
                    if !(x > 0.0 && x.is_finite()) {
                        return Err(format!("options JSON: `outlier_factor` must be a number > 0, got {x}"));
                    }
                    options.outlier_factor = x;
                }
                "max_iterations" => {
                    let x = v.as_u64().filter(|&n| (1..=100_000).contains(&n));
                    options.max_iterations =
                        x.ok_or("options JSON: `max_iterations` must be a whole number in 1-100000")? as usize;
                }
                "holdout" if v.is_null() => fraction = None,
                "holdout" => {
                    let x = num(k, v)?;
                    fraction = (x != 0.0).then_some(x);
                }
                "seed" => seed = v.as_u64().ok_or("options JSON: `seed` must be a whole number >= 0")?,
                other => {
                    return Err(format!(
                        "options JSON: unknown key `{other}` (method, scaling, loss, loss_scale, outlier_factor, \
                     max_iterations, holdout, seed)"
                    ))
                }
            }
        }
        if let Some(f) = fraction {
            holdout = Some(Holdout::new(f, seed).map_err(|e| format!("options JSON: {e}"))?);
        } else {
            holdout = None;
        }
        // Everything else is checked: a hold-out that fails changes nothing either.
        if holdout != self.cal.holdout() {
            self.running = false;
            self.cal.set_holdout(holdout).map_err(|e| e.to_string())?;
        }
        self.set_options(options);
        Ok(())
    }

    /// Starts a Monte Carlo run (the JS API): `{"trials": 200, "poses": 500,
    /// "init_error": 0.8, "noise_angle": 0.035, "noise_pos": 0.5, "seed": 1}`,
    /// every key optional. The model, identified set and options are the app's;
    /// the truth is the simulate panel's.
    pub fn start_montecarlo_json(&mut self, json: &str) -> Result<(), String> {
        let value: serde_json::Value = serde_json::from_str(json).map_err(|e| format!("Monte Carlo JSON: {e}"))?;
        let obj = value.as_object().ok_or("Monte Carlo JSON: expected an object")?;
        let mut s = self.montecarlo.settings;
        for (k, v) in obj {
            let n = v.as_f64().ok_or(format!("Monte Carlo JSON: `{k}` must be a number"))?;
            let whole = v.as_u64().map(|x| x as usize);
            match k.as_str() {
                "trials" => s.trials = whole.ok_or("Monte Carlo JSON: `trials` must be a whole number")?,
                "poses" => s.poses = whole.ok_or("Monte Carlo JSON: `poses` must be a whole number")?,
                "seed" => s.seed = v.as_u64().ok_or("Monte Carlo JSON: `seed` must be a whole number")?,
                "init_error" if (0.0..1.0).contains(&n) => s.init_error = n,
                "noise_angle" if n >= 0.0 && n.is_finite() => s.noise.angle_rad = n,
                "noise_pos" if n >= 0.0 && n.is_finite() => s.noise.position_mm = n,
                "init_error" | "noise_angle" | "noise_pos" => return Err(format!("Monte Carlo JSON: bad `{k}`: {n}")),
                other => return Err(format!("Monte Carlo JSON: unknown key `{other}`")),
            }
        }
        let before = std::mem::replace(&mut self.montecarlo.settings, s);
        let mut model = self.model().clone();
        model.set_identified(self.cal.identified());
        let truth = self.simulate.truth.clone();
        self.montecarlo.start(&model, &truth, *self.cal.options());
        match self.montecarlo.error.clone() {
            // Refused settings change nothing.
            Some(e) => {
                self.montecarlo.settings = before;
                Err(e)
            }
            None => Ok(()),
        }
    }

    /// `{"running", "done", "total", "seconds", "cancelled", "result"}` of the Monte Carlo window.
    pub fn montecarlo_json(&self) -> String {
        let mc = &self.montecarlo;
        let (done, total) = mc.progress().unwrap_or((0, 0));
        serde_json::json!({
            "running": mc.running(),
            "done": done,
            "total": total,
            "seconds": mc.result.as_ref().map(|r| r.1),
            "cancelled": mc.result.as_ref().map(|r| r.2),
            "result": mc.result.as_ref().map(|r| &r.0),
        })
        .to_string()
    }

    pub fn residuals_csv(&self) -> String {
        crate::io::residuals_csv(&self.cal)
    }

    fn install(&mut self, cal: Calibration, label: String, truth: Option<Vec<f64>>) {
        self.truth = truth.filter(|t| t.len() == cal.model().n_parameters()).map(|t| (self.trial_revision + 1, t));
        self.cal = cal;
        self.trial_label = label;
        self.error = None;
        self.pose = 0;
        self.running = false;
        self.trial_revision += 1;
        // The compared trial is calibrated again for the new one's options.
        self.refresh_compare();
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
            self.trial_label = s.name.to_string();
            self.sample = Some((self.trial_revision, super::url_state::stem(s.file)));
        }
    }

    /// The identified set's spectrum under none, column and extremal scaling
    /// (computed when first asked for, then kept until the parameters change).
    pub fn spectra_by_scaling(&self) -> Vec<(Scaling, crate::calibration::Spectrum)> {
        drop(self.derived());
        let mut d = self.derived.borrow_mut();
        d.by_scaling.get_or_insert_with(|| Derived::spectra_by_scaling(&self.cal)).clone()
    }

    /// Keeps the current run as the ghost.
    pub fn keep_as_ghost(&mut self) {
        let o = self.cal.options();
        let mut rms = vec![[0.0, self.cal.initial_fit().rms_mm]];
        rms.extend(self.cal.history().iter().map(|h| [h.iteration as f64, h.rms_mm]));
        self.ghost = Some(Ghost {
            label: format!("{}, {} scaling", o.method.label(), o.scaling.name()),
            rms,
            parameters: self.cal.parameters().to_vec(),
            iterations: self.cal.iterations(),
            stop: self.cal.stop_reason().map(|s| s.name().to_string()),
            problem_revision: self.cal.problem_revision(),
            in_fit: self.cal.in_fit().to_vec(),
        });
    }

    pub fn clear_ghost(&mut self) {
        self.ghost = None;
    }

    /// The kept run, while it belongs to the current problem.
    pub fn ghost(&self) -> Option<&Ghost> {
        self.ghost
            .as_ref()
            .filter(|g| g.problem_revision == self.cal.problem_revision() && g.in_fit == self.cal.in_fit())
    }

    /// The iteration scrubber's range: the furthest iteration this run (same
    /// problem and options) has reached.
    pub fn scrub_max(&self) -> usize {
        let (rev, options, in_fit, max) = &self.scrub;
        if *rev == self.cal.problem_revision() && options == self.cal.options() && in_fit == self.cal.in_fit() {
            (*max).max(self.cal.iterations())
        } else {
            self.cal.iterations()
        }
    }

    /// Shows the run as it was after iteration k (0 = the initial estimate):
    /// the solver is deterministic, so it starts over and takes k steps. The
    /// later iterations stay within the scrubber's reach.
    pub fn scrub_to(&mut self, k: usize) {
        let max = self.scrub_max();
        let k = k.min(max);
        if k == self.cal.iterations() {
            return;
        }
        self.running = false;
        self.cal.reset();
        self.cal.run(k);
        self.scrub = (self.cal.problem_revision(), *self.cal.options(), self.cal.in_fit().to_vec(), max);
    }

    /// The true values of the shown trial's parameters, when it was simulated.
    pub fn truth(&self) -> Option<&[f64]> {
        self.truth.as_ref().filter(|(rev, _)| *rev == self.trial_revision).map(|(_, t)| &t[..])
    }

    /// The loaded built-in sample's file stem, while it is still the trial shown.
    pub fn sample_stem(&self) -> Option<&'static str> {
        self.sample.filter(|(rev, _)| *rev == self.trial_revision).map(|(_, s)| s)
    }

    /// The state a link reproduces (the page's hash).
    pub fn url_state(&self) -> UrlState {
        let options = self.cal.options();
        // Iterations and a singular value mean something only on a trial the
        // link can load: a built-in sample.
        let sample = self.sample_stem();
        UrlState {
            trial: sample.map(str::to_string),
            method: Some(options.method),
            scaling: Some(options.scaling),
            iter: sample.map(|_| self.cal.iterations()),
            lesson: self.lesson_step.map(|s| s + 1),
            sv: self.explorer.selected.filter(|_| sample.is_some()).map(|(set, k)| (set, k + 1)),
        }
    }

    /// Applies a link's state (`trial=trial2&method=gn&iter=3&sv=12`, see
    /// `UrlState`): the sample, then the method and scaling, then that many
    /// iterations from the start, the lesson step and the singular value.
    /// Bad values are shown as the app's error and returned; the rest applies.
    pub fn apply_url_state(&mut self, text: &str) -> Vec<String> {
        self.apply_url(text, false)
    }

    /// As `apply_url_state`, for a whole link (the page's hash): a lesson or
    /// singular value it leaves out is closed.
    pub fn apply_url_state_complete(&mut self, text: &str) -> Vec<String> {
        self.apply_url(text, true)
    }

    fn apply_url(&mut self, text: &str, complete: bool) -> Vec<String> {
        let (url, mut bad) = UrlState::parse(text);
        if complete {
            if url.lesson.is_none() {
                self.lesson_step = None;
            }
            if url.sv.is_none() {
                self.explorer.selected = None;
            }
        }
        if let Some(stem) = &url.trial {
            if let Some(k) = SAMPLES.iter().position(|s| super::url_state::stem(s.file) == stem) {
                if self.sample_stem() != Some(super::url_state::stem(SAMPLES[k].file)) {
                    self.load_sample(k);
                }
            }
        }
        let mut options = *self.cal.options();
        options.method = url.method.unwrap_or(options.method);
        options.scaling = url.scaling.unwrap_or(options.scaling);
        self.set_options(options);
        if let Some(n) = url.iter {
            self.reset();
            self.cal.run(n);
        }
        if let Some(step) = url.lesson {
            match super::lesson::Lesson::builtin().steps.len() {
                n if step <= n => {
                    self.lesson_step = Some(step - 1);
                    self.lesson_focus = true;
                }
                n => {
                    bad.push(format!("`lesson={step}` in the link: the lesson has steps 1 to {n}; the default is kept"))
                }
            }
        }
        if let Some((set, k)) = url.sv {
            if let Err(e) = self.select_singular_value(set, k) {
                bad.push(format!("`sv` in the link: {e}; the default is kept"));
            }
        }
        if !bad.is_empty() {
            self.error = Some(bad.join("\n"));
        }
        bad
    }

    /// A trial together with its model; on error nothing changes.
    fn load_trial_with_model(&mut self, model: Model, bytes: &[u8], name: &str) -> Result<(), String> {
        let result = Trial::from_bytes(bytes, name, &model)
            .and_then(|trial| Calibration::new(model, trial, *self.cal.options()));
        match result {
            Ok(cal) => {
                let truth = std::str::from_utf8(bytes).ok().and_then(|t| Trial::truth_of(t, cal.model()));
                self.install_model(cal, name.to_string(), truth);
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                self.error = Some(msg.clone());
                Err(msg)
            }
        }
    }

    /// Loads another chain (model JSON). The trial stays if its inputs are the
    /// model's; otherwise a curl trial of the model at its nominal values is
    /// simulated, so that there is something to see. On error nothing changes.
    pub fn load_model(&mut self, bytes: &[u8], name: &str) -> Result<(), String> {
        let mut simulated_here = false;
        let result = std::str::from_utf8(bytes)
            .map_err(|_| crate::Error::new("model file is not UTF-8 text").in_file(name))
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
        match result {
            Ok(cal) => {
                let label = cal.trial().name.clone();
                // A trial simulated here has the model's nominal values as its
                // truth; a kept trial's truth belonged to the old model.
                let truth = simulated_here.then(|| cal.model().nominal());
                self.install_model(cal, label, truth);
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                self.error = Some(msg.clone());
                Err(msg)
            }
        }
    }

    /// A file picked or dropped: a model JSON (it has `links`) or a trial.
    pub fn load_file(&mut self, bytes: &[u8], name: &str) -> Result<(), String> {
        if crate::io::looks_like_model(bytes) {
            self.load_model(bytes, name)
        } else {
            self.load_trial(bytes, name)
        }
    }

    /// Installs a calibration of another model: what belonged to the old one goes.
    fn install_model(&mut self, cal: Calibration, label: String, truth: Option<Vec<f64>>) {
        self.simulate.truth = cal.model().nominal();
        self.compare = None;
        self.selection = None;
        self.reduction = None;
        self.derived = RefCell::new(Derived::of(&cal));
        self.jacobian_parameter = None;
        self.explorer.selected = None;
        self.install(cal, label, truth);
    }

    /// A fresh simulated trial of the Table 4 finger; the initial estimate is the
    /// model's nominal values, perturbed by `init_error`.
    pub fn simulate(&mut self) {
        let s = self.simulate.clone();
        let mut model = self.model().clone();
        model.set_identified(self.cal.identified());
        if s.truth.len() != model.n_parameters() || s.truth.iter().any(|v| !v.is_finite()) {
            self.error = Some("the true finger needs a finite value for every parameter".into());
            return;
        }
        let curl = CurlOptions {
            poses: s.poses.max(1),
            cycles: s.cycles,
            rate_hz: s.rate_hz,
            coupled_dip: s.coupled_dip,
            abduction: if s.motion == Motion::CurlWithAbduction { s.abduction } else { 0.0 },
            ..CurlOptions::default()
        };
        let inputs = match s.motion {
            Motion::Random => random_poses(&model, curl.poses, s.seed ^ 0x7261_6e64),
            _ => curl_inputs(&model, &curl),
        };
        let mut trial = simulate(&model, &s.truth, &inputs, curl.rate_hz, s.noise, s.seed);
        let moved = add_outliers(&mut trial, s.outliers, OUTLIER_RANGE_MM, s.seed);
        // The user's initial values stay; only an asked-for error is added.
        let initial = perturb(self.cal.initial_parameters(), self.cal.identified(), s.init_error, s.seed ^ 0xdead_beef);
        match Calibration::with_initial(model, trial, *self.cal.options(), initial) {
            Ok(cal) => {
                let label = format!("Simulated: {} poses, {}, seed {}", s.poses, s.motion.label(), s.seed);
                let truth = Some(s.truth.clone());
                self.install(cal, label, truth);
                if !moved.is_empty() {
                    self.trial_label.push_str(&format!(", {} outliers", moved.len()));
                }
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// One iteration; returns false once the solver has stopped.
    pub fn step(&mut self) -> bool {
        self.cal.step().is_some()
    }

    /// Runs to convergence at once (the JS API; the UI animates instead).
    pub fn run_to_end(&mut self) {
        self.running = false;
        self.cal.solve();
    }

    pub fn reset(&mut self) {
        self.running = false;
        self.cal.reset();
    }

    pub fn set_options(&mut self, options: Options) {
        if options != *self.cal.options() {
            self.running = false;
            self.cal.set_options(options);
        }
    }

    /// Changes the initial estimate or the identified set and starts over.
    pub fn set_problem(&mut self, initial: Vec<f64>, identified: Vec<usize>) {
        self.running = false;
        match self.cal.set_problem(initial, identified) {
            Ok(()) => self.error = None,
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Table 3 in one go: reduce from the planar start set, identify what is
    /// left and select extremal scaling (the walkthrough's last row).
    pub fn reduce_model(&mut self) {
        let scaling = self.take_reduction().map_or(self.cal.options().scaling, |l| l.scaling_before);
        let r = self.compute_reduction();
        let all = r.steps.len() + 1;
        self.apply_reduction(r, all, scaling);
    }

    /// The walkthrough's next row: one more parameter removed (and identified
    /// no more), or at the end the extremal scaling. A first click, or one
    /// after the problem changed, starts from the planar start set.
    pub fn reduction_forward(&mut self) {
        let (r, shown, scaling) = match self.take_reduction() {
            Some(log) => (log.reduction, log.shown + 1, log.scaling_before),
            None => (self.compute_reduction(), 1, self.cal.options().scaling),
        };
        let shown = shown.min(r.steps.len() + 1);
        self.apply_reduction(r, shown, scaling);
    }

    /// Undoes the walkthrough's last row (the scaling row too).
    pub fn reduction_back(&mut self) {
        if let Some(log) = self.take_reduction() {
            let shown = log.shown.saturating_sub(1);
            self.apply_reduction(log.reduction, shown, log.scaling_before);
        }
    }

    /// The walkthrough: the reduction and how many rows are applied, while it
    /// still describes the current problem.
    pub fn reduction_walk(&self) -> Option<(&Reduction, usize)> {
        self.reduction
            .as_ref()
            .filter(|r| r.problem_revision == self.cal.problem_revision())
            .map(|r| (&r.reduction, r.shown))
    }

    fn take_reduction(&mut self) -> Option<ReductionLog> {
        self.reduction.take().filter(|r| r.problem_revision == self.cal.problem_revision())
    }

    fn compute_reduction(&self) -> Reduction {
        let model = self.model();
        let start = model.planar_parameters();
        model_reduction(
            model,
            self.cal.initial_parameters(),
            self.trial(),
            &start,
            WELL_CONDITIONED,
            self.reduction_rule,
        )
    }

    /// Identifies the start set less the first `shown` eliminations; past the
    /// last one, extremal scaling is selected too (Table 3's last row), and
    /// before it the scaling of before the walk. A row that cannot be
    /// applied (its set is refused) is not logged.
    fn apply_reduction(&mut self, r: Reduction, shown: usize, scaling_before: Scaling) {
        let removed: Vec<usize> = r.steps.iter().take(shown).map(|s| s.removed_index).collect();
        let identified: Vec<usize> = r.start.iter().copied().filter(|j| !removed.contains(j)).collect();
        let initial = self.cal.initial_parameters().to_vec();
        let before = self.cal.problem_revision();
        self.set_problem(initial, identified.clone());
        if self.cal.problem_revision() == before && self.cal.identified() != identified {
            return;
        }
        let scaling = if shown > r.steps.len() { Scaling::Extremal } else { scaling_before };
        self.set_options(Options { scaling, ..*self.cal.options() });
        self.reduction =
            Some(ReductionLog { reduction: r, problem_revision: self.cal.problem_revision(), shown, scaling_before });
    }

    pub fn report_json(&self) -> String {
        Report::new(&self.cal).to_json()
    }

    /// The SVD behind Table 2, for the singular-vector explorer and the JS API:
    /// `{"planar": {...}, "identified": {...}}`, each with `parameters`,
    /// `singular_values` (largest first) and `right_singular_vectors` (entry k
    /// is v_k in the order of `parameters`, unit norm, any sign). `planar` is
    /// the unscaled D of the planar parameters at the initial estimate;
    /// `identified` the D of the identified set at the current parameters,
    /// scaled as selected (`scaling`).
    pub fn analysis_json(&self) -> String {
        let names = |idx: &[usize]| idx.iter().map(|&j| self.model().parameters()[j].name.clone()).collect::<Vec<_>>();
        let section = |idx: &[usize], s: &crate::calibration::Spectrum| {
            serde_json::json!({
                "parameters": names(idx),
                "singular_values": s.singular_values,
                "right_singular_vectors": (0..s.v.ncols()).map(|k| s.v.column(k).iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>(),
                "rank": s.rank,
                "condition_number": s.condition_number,
            })
        };
        let derived = self.derived();
        let mut identified = section(self.cal.identified(), &derived.identified_scaled);
        identified["scaling"] = serde_json::json!(self.cal.options().scaling.name());
        serde_json::json!({ "planar": section(&derived.planar_parameters, &derived.planar), "identified": identified })
            .to_string()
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
