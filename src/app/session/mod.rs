//! The session: what the app owns, free of views. One `Calibration` plus the
//! state around it (the loaded trial's label and truth, a comparison, a pose
//! selection, a kept ghost, the reduction walk, the explorer's selection, the
//! Monte Carlo job) and the data derived from it. Panels read it each frame
//! and call into it; nothing mirrors engine state by hand. It imports no
//! panel, no plotting code and nothing of the teaching wing, which runs on
//! a session of its own.

mod api;
mod apply_link;
mod compare;
mod derived;
mod estimators;
mod explorer;
mod ghost;
mod lab;
mod link;
mod loading;
mod montecarlo;
mod reduction_walk;
mod selection;
mod sensors;

use std::cell::{Ref, RefCell};

pub use compare::CompareTrial;
pub use derived::Derived;
pub use estimators::OtherEstimator;
pub use explorer::{signed_column, Explorer, SingularVector, SvSet, TraceMotion};
pub use ghost::Ghost;
pub use lab::LabImport;
pub use link::{stem, UrlState};
pub use loading::{SimulateSettings, SimulatedMotion};
pub use montecarlo::{MonteCarloSettings, MonteCarloState};
pub use selection::{PoseSelection, SELECTION_SEED};

use super::layout::Layout;
use crate::calibration::{Calibration, Criterion, Holdout, Options, ReductionRule, Scaling};
use crate::kinematics::Model;
use crate::samples::SAMPLES;
use crate::trial::Trial;

pub struct AppState {
    pub cal: Calibration,
    /// What is loaded: its label, revision, truth and sample.
    pub loaded: Loaded,
    pub error: Option<String>,
    /// The selected pose and the trial's playback.
    pub playback: Playback,
    /// Run to convergence, one step per frame so the learner sees it happen.
    pub running: bool,
    /// Set by a run of a big trial in the frames between its iteration and
    /// the frame that brings the spectra and Fig. 7 up to date: they show
    /// the previous iteration's until then (the driver's `RunPhase`).
    pub derived_held: bool,
    pub simulate: SimulateSettings,
    /// *Reduce model*: its rule and the walk through Table 3.
    pub reduction: ReductionState,
    /// Named widget rectangles of the last frame (for tests and the lesson).
    pub layout: Layout,
    /// The trial compared with the loaded one, if any.
    pub compare: Option<CompareTrial>,
    /// *Select poses*: K, the criterion and the last selection.
    pub select: SelectState,
    /// The Monte Carlo window: its settings, a run in progress, the last result.
    pub montecarlo: MonteCarloState,
    /// A lab's two recordings and their alignment (the alignment view).
    pub lab: LabImport,
    /// The singular-vector explorer's selection and animation.
    pub explorer: Explorer,
    /// The kept run, if any.
    ghost: Option<Ghost>,
    /// The Jacobian columns the finger view draws.
    pub jacobian: JacobianShown,
    /// The furthest iteration of this run: the iteration scrubber's range.
    /// Keyed to the problem and options, as the solver is deterministic
    /// given them.
    scrub: (u64, crate::calibration::Options, Vec<bool>, usize),
    /// Poses clicked in the 3D view or a plot since the teaching wing last
    /// looked (a poses exercise takes them as its answer).
    pub clicked_poses: Vec<usize>,
    cache: Cache,
}

/// What is loaded, and what belongs to it alone.
pub struct Loaded {
    /// e.g. "Simulated trial A (paper noise, seed 1)" or the file's name.
    pub label: String,
    /// Changes with every trial loaded, unique across sessions (the finger
    /// view refits its camera, the plots' caches start over).
    pub revision: u64,
    /// The true parameter values of a simulated trial (from the app's
    /// simulation or a `# truth:` comment), with the trial revision they belong to.
    truth: Option<(u64, Vec<f64>)>,
    /// The built-in sample loaded (file stem), with the trial revision it
    /// was loaded at: a later load of anything else makes it stale.
    sample: Option<(u64, &'static str)>,
}

/// The selected pose and the trial's playback.
#[derive(Debug, Clone, PartialEq)]
pub struct Playback {
    pub pose: usize,
    pub playing: bool,
    /// Poses the view advances per frame while playing.
    pub speed: usize,
}

/// *Reduce model*: which rule it uses, and the walk so far.
#[derive(Default)]
pub struct ReductionState {
    pub rule: ReductionRule,
    walk: Option<reduction_walk::ReductionWalk>,
}

/// *Select poses*: K and the criterion, and the last selection.
pub struct SelectState {
    pub k: usize,
    pub criterion: Criterion,
    last: Option<PoseSelection>,
}

/// The Jacobian columns the finger view draws.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JacobianShown {
    /// The parameter whose column is drawn (model index).
    pub parameter: Option<usize>,
    /// Every identified parameter's column (an exercise's `jacobian=all`).
    pub all: bool,
}

/// What is computed from the calibration and kept until it changes.
struct Cache {
    derived: RefCell<Derived>,
    /// The other estimator's fit, for the side-by-side table (`other_estimator`).
    other_estimator: RefCell<Option<OtherEstimator>>,
}

impl AppState {
    pub fn new() -> AppState {
        let model = Model::index_finger();
        let sample = &SAMPLES[0];
        let trial =
            Trial::from_bytes(sample.text.as_bytes(), sample.file, &model).expect("the shipped sample trial parses");
        let cal = Calibration::new(model, trial, Options::default()).expect("the shipped sample trial calibrates");
        let revision = next_trial_revision();
        AppState {
            cache: Cache { derived: RefCell::new(Derived::of(&cal)), other_estimator: RefCell::new(None) },
            loaded: Loaded {
                label: sample.name.to_string(),
                revision,
                truth: Trial::truth_of(sample.text, cal.model()).map(|t| (revision, t)),
                sample: Some((revision, stem(sample.file))),
            },
            cal,
            error: None,
            playback: Playback { pose: 0, playing: false, speed: 1 },
            running: false,
            derived_held: false,
            simulate: SimulateSettings::default(),
            reduction: ReductionState::default(),
            layout: Layout::default(),
            compare: None,
            select: SelectState { k: 30, criterion: Criterion::O1, last: None },
            montecarlo: Default::default(),
            lab: LabImport::default(),
            explorer: Explorer::default(),
            ghost: None,
            jacobian: JacobianShown::default(),
            scrub: (0, Options::default(), Vec::new(), 0),
            clicked_poses: Vec::new(),
        }
    }

    /// Whether the session is as a fresh app starts: the first sample,
    /// not run, with the default options, problem and views, and nothing
    /// kept, compared, selected or imported beside it.
    pub fn is_fresh(&self) -> bool {
        self.sample_stem() == Some(stem(SAMPLES[0].file))
            && self.cal.iterations() == 0
            && *self.cal.options() == Options::default()
            && (self.cal.identified(), self.cal.initial_parameters()) == fresh_problem()
            && self.cal.in_fit().iter().all(|&f| f)
            && self.cal.given_noise_model().is_none()
            && self.ghost.is_none()
            && self.compare.is_none()
            && self.select.last.is_none()
            && self.montecarlo.result.is_none()
            && !self.montecarlo.running()
            && self.lab.is_empty()
            && self.explorer.selected.is_none()
    }

    /// A pose clicked in the 3D view or a plot: it becomes the selected
    /// pose, and is kept for the teaching wing (`clicked_poses`).
    pub fn pick_pose(&mut self, p: usize) {
        self.playback.pose = p;
        self.clicked_poses.push(p);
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
        if !self.derived_held {
            self.refresh_derived();
        }
        self.cache.derived.borrow()
    }

    /// Brings the derived data up to date (also while held).
    pub fn refresh_derived(&self) {
        if let Ok(mut d) = self.cache.derived.try_borrow_mut() {
            d.update(&self.cal);
        }
    }

    /// Whether the model is the paper's finger: its tables (`crate::paper`)
    /// are then shown, faint, beside ours.
    pub fn is_the_papers_finger(&self) -> bool {
        static NAME: std::sync::OnceLock<String> = std::sync::OnceLock::new();
        self.model().name() == NAME.get_or_init(|| Model::index_finger().name().to_string())
    }

    /// The true values of the shown trial's parameters, when it was simulated.
    pub fn truth(&self) -> Option<&[f64]> {
        self.loaded.truth.as_ref().filter(|(rev, _)| *rev == self.loaded.revision).map(|(_, t)| &t[..])
    }

    /// The loaded built-in sample's file stem, while it is still the trial shown.
    pub fn sample_stem(&self) -> Option<&'static str> {
        self.loaded.sample.filter(|(rev, _)| *rev == self.loaded.revision).map(|(_, s)| s)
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

    /// The one place an action's outcome is kept: an error is shown (and
    /// handed back as text), a success clears the error shown.
    fn keep_error<T>(&mut self, result: crate::Result<T>) -> Result<T, String> {
        match result {
            Ok(v) => {
                self.error = None;
                Ok(v)
            }
            Err(e) => {
                let msg = e.to_string();
                self.error = Some(msg.clone());
                Err(msg)
            }
        }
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
        let result = self.cal.set_problem(initial, identified);
        let _ = self.keep_error(result);
    }

    /// Holds out a fraction of the poses (`None`: fit them all) and starts over.
    pub fn set_holdout(&mut self, holdout: Option<Holdout>) {
        self.running = false;
        let result = self.cal.set_holdout(holdout);
        let _ = self.keep_error(result);
    }

    /// Excludes pose p from the fit by hand (or brings it back) and refits at once.
    pub fn set_excluded(&mut self, p: usize, excluded: bool) {
        self.running = false;
        let result = self.cal.set_excluded(p, excluded);
        if self.keep_error(result).is_ok() {
            self.cal.solve();
        }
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

    /// The identified set's spectrum under none, column and extremal scaling
    /// (computed when first asked for, then kept until the parameters change).
    pub fn spectra_by_scaling(&self) -> Vec<(Scaling, crate::calibration::Spectrum)> {
        drop(self.derived());
        let mut d = self.cache.derived.borrow_mut();
        d.by_scaling.get_or_insert_with(|| Derived::spectra_by_scaling(&self.cal)).clone()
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
}

/// The identified set and initial estimate a fresh app starts with.
fn fresh_problem() -> (&'static [usize], &'static [f64]) {
    static FRESH: std::sync::OnceLock<(Vec<usize>, Vec<f64>)> = std::sync::OnceLock::new();
    let (identified, initial) = FRESH.get_or_init(|| {
        let model = Model::index_finger();
        let s = &SAMPLES[0];
        let cal = Trial::from_bytes(s.text.as_bytes(), s.file, &model)
            .and_then(|trial| Calibration::new(model, trial, Options::default()));
        cal.map_or_else(|_| Default::default(), |c| (c.identified().to_vec(), c.initial_parameters().to_vec()))
    });
    (identified, initial)
}

/// Trial revisions are unique across sessions, so that a view's cache
/// keyed on one never mistakes another session's trial for its own.
pub(super) fn next_trial_revision() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

impl Default for AppState {
    fn default() -> Self {
        AppState::new()
    }
}
