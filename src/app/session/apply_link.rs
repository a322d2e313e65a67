//! A link's state applied to a session, and the session's state as a link.
//! The lesson step and the exercise a link names are the teaching wing's.

use super::link::{stem, UrlState};
use super::AppState;
use crate::calibration::Estimator;
use crate::samples::SAMPLES;

impl AppState {
    /// The state a link reproduces, less the lesson and the exercise.
    pub fn url_state(&self) -> UrlState {
        let options = self.cal.options();
        // Iterations and a singular value mean something only on a trial the
        // link can load: a built-in sample.
        let sample = self.sample_stem();
        UrlState {
            trial: sample.map(str::to_string),
            method: Some(options.method),
            scaling: Some(options.scaling),
            estimator: (options.estimator != Estimator::LeastSquares).then_some(options.estimator),
            iter: sample.map(|_| self.cal.iterations()),
            lesson: None,
            sv: self.explorer.selected.filter(|_| sample.is_some()).map(|(set, k)| (set, k + 1)),
            exercise: None,
            class: None,
        }
    }

    /// Applies a link's state (`trial=trial2&method=gn&iter=3&sv=12`, see
    /// `UrlState`): the sample, then the method and scaling, then that many
    /// iterations from the start, and the singular value. Bad values are
    /// shown as the app's error and returned; the rest applies.
    pub fn apply_url_state(&mut self, text: &str) -> Vec<String> {
        self.apply_url_text(text, false)
    }

    /// As `apply_url_state`, for a whole link (the page's hash): a singular
    /// value it leaves out is closed, and an estimator it leaves out is
    /// least squares.
    pub fn apply_url_state_complete(&mut self, text: &str) -> Vec<String> {
        self.apply_url_text(text, true)
    }

    fn apply_url_text(&mut self, text: &str, complete: bool) -> Vec<String> {
        let (url, mut bad) = UrlState::parse(text);
        bad.extend(self.apply_url(&url, complete));
        if !bad.is_empty() {
            self.error = Some(bad.join("\n"));
        }
        bad
    }

    /// Applies a parsed link; returns what could not be applied.
    pub fn apply_url(&mut self, url: &UrlState, complete: bool) -> Vec<String> {
        let mut bad = Vec::new();
        if complete && url.sv.is_none() {
            self.explorer.selected = None;
        }
        if let Some(wanted) = &url.trial {
            if let Some(k) = SAMPLES.iter().position(|s| stem(s.file) == wanted) {
                if self.sample_stem() != Some(stem(SAMPLES[k].file)) {
                    self.load_sample(k);
                }
            }
        }
        let mut options = *self.cal.options();
        options.method = url.method.unwrap_or(options.method);
        options.scaling = url.scaling.unwrap_or(options.scaling);
        // A whole link without an estimator is least squares (it is written
        // only for EIV), unless it opens a lesson step, whose state sets it.
        let absent = if complete && url.lesson.is_none() { Estimator::LeastSquares } else { options.estimator };
        options.estimator = url.estimator.unwrap_or(absent);
        self.set_options(options);
        if let Some(n) = url.iter {
            self.reset();
            self.cal.run(n);
        }
        if let Some((set, k)) = url.sv {
            if let Err(e) = self.select_singular_value(set, k) {
                bad.push(format!("`sv` in the link: {e}; the default is kept"));
            }
        }
        bad
    }
}
