//! A shareable starting point, as the page's hash holds it and
//! `fingercal render --state` takes it:
//! `trial=trial2&method=gn&scaling=column&estimator=eiv&iter=3&lesson=4&sv=12`.
//! Unknown keys are ignored; a bad value is reported and its default kept.
//! Only the format: `apply_link.rs` applies it to a session, and the
//! teaching wing opens the lesson step or exercise it names.

use super::SvSet;
use crate::calibration::settings as S;
use crate::calibration::{Estimator, Method, Scaling};
use crate::samples::SAMPLES;

use crate::limits::MAX_URL_ITERATIONS;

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
    /// A class link's keys (`class=…&set=…`), kept as written: the
    /// teaching wing reads them (`ClassLink`).
    pub class: Option<String>,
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
                "method" => match S::METHOD.parse_choice::<Method>(value) {
                    Ok(m) => s.method = Some(m),
                    Err(e) => fail(&e),
                },
                "scaling" => match S::SCALING.parse_choice::<Scaling>(value) {
                    Ok(k) => s.scaling = Some(k),
                    Err(e) => fail(&e),
                },
                "estimator" => match S::ESTIMATOR.parse_choice::<Estimator>(value) {
                    Ok(e) => s.estimator = Some(e),
                    Err(e) => fail(&e),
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
        parts.extend(self.class.clone());
        parts.join("&")
    }
}

/// A sample's file name without its extension.
pub fn stem(file: &str) -> &str {
    file.rsplit_once('.').map_or(file, |(s, _)| s)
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
