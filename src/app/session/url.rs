//! A shareable starting point, as the page's hash holds it and
//! `fingercal render --state` takes it:
//! `trial=trial2&method=gn&scaling=column&estimator=eiv&iter=3&lesson=4&sv=12`.
//! Unknown keys are ignored; a bad value is reported and its default kept.

use super::{AppState, SvSet};
use crate::calibration::{Estimator, Method, Scaling};
use crate::names::expected;
use crate::samples::SAMPLES;

/// The most iterations a URL may ask for (the solver stops earlier anyway).
pub const MAX_URL_ITERATIONS: usize = 1000;

#[derive(Debug, Clone, Default, PartialEq)]
pub struct UrlState {
    /// A built-in sample, by its file stem (`trial1`, `trial2`, ...).
    pub trial: Option<String>,
    pub method: Option<Method>,
    pub scaling: Option<Scaling>,
    /// Written only for errors in variables: a link without it is least squares.
    pub estimator: Option<Estimator>,
    pub iter: Option<usize>,
    /// A lesson step, 1-based.
    pub lesson: Option<usize>,
    /// A singular value, 1-based: `sv=12` (planar set) or `sv=identified:3`.
    pub sv: Option<(SvSet, usize)>,
    /// An exercise, 1-based.
    pub exercise: Option<usize>,
}

impl UrlState {
    /// The `key=value` pairs of a link's state, in order (a leading `#` or
    /// `?` is skipped; a key without `=` has an empty value).
    pub fn pairs(text: &str) -> impl Iterator<Item = (&str, &str)> {
        let text = text.trim().trim_start_matches(['#', '?']);
        text.split('&').filter(|p| !p.is_empty()).map(|pair| pair.split_once('=').unwrap_or((pair, "")))
    }

    /// Parses `key=value&...` (a leading `#` or `?` is skipped). Returns the
    /// state and one message per bad value.
    pub fn parse(text: &str) -> (UrlState, Vec<String>) {
        let mut s = UrlState::default();
        let mut bad = Vec::new();
        for (key, value) in UrlState::pairs(text) {
            let mut fail = |hint: &str| bad.push(format!("`{key}={value}` in the link: {hint}; the default is kept"));
            match key {
                "trial" => {
                    if SAMPLES.iter().any(|x| stem(x.file) == value) {
                        s.trial = Some(value.to_string());
                    } else {
                        let names: Vec<&str> = SAMPLES.iter().map(|x| stem(x.file)).collect();
                        fail(&format!("no built-in trial of that name (use {})", names.join(", ")));
                    }
                }
                "method" => match value.parse() {
                    Ok(m) => s.method = Some(m),
                    Err(_) => fail(&format!("use {}", expected::<Method>())),
                },
                "scaling" => match value.parse() {
                    Ok(k) => s.scaling = Some(k),
                    Err(_) => fail(&format!("use {}", expected::<Scaling>())),
                },
                "estimator" => match value.parse() {
                    Ok(e) => s.estimator = Some(e),
                    Err(_) => fail(&format!("use {}", expected::<Estimator>())),
                },
                "iter" => match value.parse::<usize>() {
                    Ok(n) if n <= MAX_URL_ITERATIONS => s.iter = Some(n),
                    _ => fail(&format!("use a whole number from 0 to {MAX_URL_ITERATIONS}")),
                },
                "lesson" => match value.parse::<usize>() {
                    Ok(n) if n >= 1 => s.lesson = Some(n),
                    _ => fail("use a step number from 1"),
                },
                "exercise" => match value.parse::<usize>() {
                    Ok(n) if n >= 1 => s.exercise = Some(n),
                    _ => fail("use an exercise number from 1"),
                },
                "sv" => {
                    let (set, k) = match value.split_once(':') {
                        Some((set, k)) => (SvSet::parse(set), k),
                        None => (Ok(SvSet::Planar), value),
                    };
                    match (set, k.parse::<usize>()) {
                        (Ok(set), Ok(k)) if k >= 1 => s.sv = Some((set, k)),
                        _ => fail("use k (planar set) or identified:k, with k from 1"),
                    }
                }
                _ => {} // unknown keys are ignored, so that links outlive versions
            }
        }
        (s, bad)
    }

    /// The hash text, keys in a fixed order.
    pub fn to_hash(&self) -> String {
        let mut parts = Vec::new();
        if let Some(t) = &self.trial {
            parts.push(format!("trial={t}"));
        }
        if let Some(m) = self.method {
            parts.push(format!("method={}", m.name()));
        }
        if let Some(s) = self.scaling {
            parts.push(format!("scaling={}", s.name()));
        }
        if let Some(e) = self.estimator {
            parts.push(format!("estimator={}", e.name()));
        }
        if let Some(n) = self.iter {
            parts.push(format!("iter={n}"));
        }
        if let Some(l) = self.lesson {
            parts.push(format!("lesson={l}"));
        }
        match self.sv {
            Some((SvSet::Planar, k)) => parts.push(format!("sv={k}")),
            Some((SvSet::Identified, k)) => parts.push(format!("sv=identified:{k}")),
            None => {}
        }
        if let Some(e) = self.exercise {
            parts.push(format!("exercise={e}"));
        }
        parts.join("&")
    }
}

/// A sample's file name without its extension.
pub fn stem(file: &str) -> &str {
    file.rsplit_once('.').map_or(file, |(s, _)| s)
}

impl AppState {
    /// Opens lesson step k (0-based) in the state its `state:` line declares,
    /// from a fresh app: what the page held before, and what the student did
    /// in another step, is gone, so a step is the same however it is reached
    /// (Next, Back, the menu or a link). The student's own clicks inside the
    /// step stay until another step opens.
    pub fn open_lesson_step(&mut self, k: usize) {
        let Some(step) = super::Lesson::builtin().steps.get(k) else { return };
        self.start_afresh();
        self.apply_url(&step.state, true);
        self.lesson_step = Some(k);
        self.lesson_focus = true;
    }

    /// A fresh app for a lesson step or an exercise to open in. What belongs
    /// to the page and the student stays: the layout, the exercise records
    /// (and whether they await saving); the views' own switches follow
    /// `lesson_opened`.
    pub(super) fn start_afresh(&mut self) {
        let layout = std::mem::take(&mut self.layout);
        let progress = std::mem::take(&mut self.exercises);
        let opened = self.lesson_opened + 1;
        *self = AppState::new();
        self.layout = layout;
        self.lesson_opened = opened;
        self.exercises.records = progress.records;
        self.exercises.dirty = progress.dirty;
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
            estimator: (options.estimator != Estimator::LeastSquares).then_some(options.estimator),
            iter: sample.map(|_| self.cal.iterations()),
            lesson: self.lesson_step.map(|s| s + 1),
            sv: self.explorer.selected.filter(|_| sample.is_some()).map(|(set, k)| (set, k + 1)),
            exercise: self.exercises.open.map(|k| k + 1),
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
            if url.exercise.is_none() {
                self.exercises.open = None;
            }
        }
        // A lesson step first opens in its own state; the link's other keys apply on top.
        let steps = super::Lesson::builtin().steps.len();
        match url.lesson {
            Some(step) if (1..=steps).contains(&step) => self.open_lesson_step(step - 1),
            Some(step) => {
                bad.push(format!("`lesson={step}` in the link: the lesson has steps 1 to {steps}; the default is kept"))
            }
            None => {}
        }
        // So does an exercise, in its own starting state.
        let exercises = super::ExerciseSet::builtin().exercises.len();
        match url.exercise {
            Some(k) if (1..=exercises).contains(&k) && self.exercises.open != Some(k - 1) => {
                if let Err(e) = self.open_exercise_at(k - 1) {
                    bad.push(e);
                }
            }
            Some(k) if !(1..=exercises).contains(&k) => bad
                .push(format!("`exercise={k}` in the link: there are exercises 1 to {exercises}; the default is kept")),
            _ => {}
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
        // A whole link without an estimator is least squares (it is written only for EIV).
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
        if !bad.is_empty() {
            self.error = Some(bad.join("\n"));
        }
        bad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_documented_example_and_writes_it_back() {
        let (s, bad) = UrlState::parse("#trial=trial2&method=gn&scaling=column&iter=3&lesson=4&sv=12");
        assert!(bad.is_empty(), "{bad:?}");
        assert_eq!(s.trial.as_deref(), Some("trial2"));
        assert_eq!(s.method, Some(Method::GaussNewton));
        assert_eq!(s.scaling, Some(Scaling::Column));
        assert_eq!((s.iter, s.lesson, s.sv), (Some(3), Some(4), Some((SvSet::Planar, 12))));
        assert_eq!(s.to_hash(), "trial=trial2&method=gn&scaling=column&iter=3&lesson=4&sv=12");
        assert_eq!(UrlState::parse(&s.to_hash()).0, s);
        let (e, bad) = UrlState::parse("trial=trial1&estimator=eiv&iter=2");
        assert!(bad.is_empty() && e.estimator == Some(Estimator::ErrorsInVariables), "{bad:?}");
        assert_eq!(e.to_hash(), "trial=trial1&estimator=eiv&iter=2");
        assert!(UrlState::parse("estimator=ml").1[0].contains("ls or eiv"));
    }

    #[test]
    fn unknown_keys_are_ignored_and_bad_values_reported() {
        let (s, bad) = UrlState::parse("colour=red&method=newton&iter=-1&sv=identified:x&trial=nope&scaling=column");
        assert_eq!(s, UrlState { scaling: Some(Scaling::Column), ..UrlState::default() });
        assert_eq!(bad.len(), 4, "{bad:?}");
        assert!(bad[0].contains("method=newton") && bad[0].contains("gn or lm"), "{}", bad[0]);
        assert!(bad.iter().all(|m| m.ends_with("the default is kept")));
        assert_eq!(UrlState::parse("").0, UrlState::default());
        assert_eq!(UrlState::parse("&&=&sv").1.len(), 1);
    }
}
