//! Exercise mode's state: the open exercise, the student's draft answer,
//! the last check, and a record per exercise (tries, right, hint, reveal)
//! that the app keeps in local storage and exports for the teacher.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::checks::{run_check, Found, Truth};
use super::exercises::{AnswerKind, Check, Exercise, ExerciseSet};
use super::scene::apply_setup;
use super::Teaching;
use crate::app::session::AppState;

/// One exercise's record.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ExerciseRecord {
    pub tries: u32,
    pub correct: bool,
    /// Tries before the first right answer (when there is one).
    pub tries_to_correct: Option<u32>,
    pub hinted: bool,
    /// Revealed before it was answered right.
    pub revealed_first: bool,
    pub last_answer: String,
    /// The first answer given (a teacher's "first answer counts").
    pub first_answer: String,
    /// Skipped when the lesson asked it.
    pub skipped: bool,
    /// Every wrong answer, in the order given (the teacher view ranks them).
    pub wrong_answers: Vec<String>,
}

/// A student's answer.
#[derive(Debug, Clone, PartialEq)]
pub enum Answer {
    Parameters(Vec<String>),
    /// An option's key.
    Option(String),
    Number(f64),
    Poses(Vec<usize>),
    /// A setup applied before the live state is judged (`None`: as it is).
    Control(Option<String>),
}

/// The answer being written in the question panel.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Draft {
    pub parameters: Vec<String>,
    pub option: Option<usize>,
    pub number: String,
    pub poses: Vec<usize>,
}

/// What the last Check or Reveal showed.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// `None` after a Reveal without a Check.
    pub correct: Option<bool>,
    /// The right answer, in words.
    pub answer: String,
    /// The reveal's paragraphs, filled in.
    pub reveal: Vec<String>,
}

#[derive(Debug, Default)]
pub struct ExerciseProgress {
    /// The open exercise (0-based).
    pub open: Option<usize>,
    pub draft: Draft,
    pub outcome: Option<Outcome>,
    pub hint_shown: bool,
    pub revealed: bool,
    /// Set when a check failed to run (shown in the panel).
    pub error: Option<String>,
    pub records: BTreeMap<String, ExerciseRecord>,
    /// Records changed since they were last saved.
    pub dirty: bool,
    pub summary_open: bool,
}

impl ExerciseProgress {
    pub fn exercise(&self) -> Option<&'static Exercise> {
        self.open.and_then(|k| ExerciseSet::builtin().exercises.get(k))
    }

    pub(super) fn record(&mut self, id: &str) -> &mut ExerciseRecord {
        self.dirty = true;
        self.records.entry(id.to_string()).or_default()
    }

    /// Stored records (`records_json`); anything unreadable is an empty record set.
    pub fn load_records(&mut self, json: &str) {
        self.records = serde_json::from_str(json).unwrap_or_default();
    }

    pub fn records_json(&self) -> String {
        serde_json::to_string(&self.records).unwrap_or_default()
    }
}

impl Answer {
    /// Reads an answer in the JS API's form for the kind: a list of
    /// parameter names, an option index (or key), a number, a list of pose
    /// indices, or for a control a setup string (or null).
    pub fn from_json(ex: &Exercise, json: &str) -> Result<Answer, String> {
        let v: serde_json::Value = serde_json::from_str(json).map_err(|e| format!("answer JSON: {e}"))?;
        let bad = |want: &str| format!("exercise `{}` wants {want} as its answer, not {v}", ex.id);
        match ex.kind {
            AnswerKind::Parameters => v
                .as_array()
                .and_then(|a| a.iter().map(|x| x.as_str().map(str::to_string)).collect::<Option<Vec<_>>>())
                .map(Answer::Parameters)
                .ok_or_else(|| bad("a list of parameter names")),
            AnswerKind::Option => {
                let key = match &v {
                    serde_json::Value::Number(n) => {
                        n.as_u64().and_then(|k| ex.options.get(k as usize)).map(|(key, _)| key.clone())
                    }
                    serde_json::Value::String(s) => ex.options.iter().find(|(k, _)| k == s).map(|(k, _)| k.clone()),
                    _ => None,
                };
                key.map(Answer::Option)
                    .ok_or_else(|| bad(&format!("an option index from 0 to {}", ex.options.len() - 1)))
            }
            AnswerKind::Number => {
                v.as_f64().filter(|x| x.is_finite()).map(Answer::Number).ok_or_else(|| bad("a number"))
            }
            AnswerKind::Poses => v
                .as_array()
                .and_then(|a| a.iter().map(|x| x.as_u64().map(|p| p as usize)).collect::<Option<Vec<_>>>())
                .map(Answer::Poses)
                .ok_or_else(|| bad("a list of pose indices")),
            AnswerKind::Control => match &v {
                serde_json::Value::Null => Ok(Answer::Control(None)),
                serde_json::Value::String(s) => Ok(Answer::Control(Some(s.clone()))),
                _ => Err(bad("null or a state such as \"scaling=extremal\"")),
            },
        }
    }

    /// In words, for the record and the reveal's `{student}`.
    pub fn describe(&self, ex: &Exercise) -> String {
        match self {
            Answer::Parameters(p) if p.is_empty() => "none".into(),
            Answer::Parameters(p) => p.join(", "),
            Answer::Option(k) => ex.option_label(k).unwrap_or(k).to_string(),
            Answer::Number(x) => format!("{x}"),
            Answer::Poses(p) => format!("poses {}", p.iter().map(|p| p.to_string()).collect::<Vec<_>>().join(", ")),
            Answer::Control(Some(s)) => s.clone(),
            Answer::Control(None) => "the state as set".into(),
        }
    }
}

/// Whether the student's answer is the check's.
fn judge(ex: &Exercise, student: &Answer, truth: &Truth) -> bool {
    match (student, truth) {
        (Answer::Parameters(a), Truth::Parameters(b)) => {
            let mut a: Vec<&str> = a.iter().map(|s| s.trim()).collect();
            let mut b: Vec<&str> = b.iter().map(String::as_str).collect();
            a.sort_unstable();
            a.dedup();
            b.sort_unstable();
            a == b
        }
        (Answer::Option(a), Truth::Option(b)) => a == b,
        (Answer::Number(a), Truth::Number(b)) => ex.tolerance.is_some_and(|t| t.accepts(*a, *b)),
        (_, Truth::Judged(ok)) => *ok,
        _ => false,
    }
}

/// The right answer in words.
fn truth_text(ex: &Exercise, truth: &Truth) -> String {
    match truth {
        Truth::Parameters(p) if p.is_empty() => "None".into(),
        Truth::Parameters(p) => p.join(", "),
        Truth::Option(k) => ex.option_label(k).map_or(k.clone(), upper_first),
        Truth::Number(x) => format!("{}", (x * 1e3).round() / 1e3),
        Truth::Judged(true) => "Your answer passes".into(),
        Truth::Judged(false) => "Your answer does not pass yet".into(),
    }
}

/// A label as the start of a sentence: an ordinary first word gets a
/// capital; a symbol or a name such as κ, d2 or sigma_min stays as written.
fn upper_first(s: &str) -> String {
    let word = s.split_whitespace().next().unwrap_or("").trim_end_matches([',', ':', ';', '.']);
    if !word.chars().all(|c| c.is_ascii_lowercase()) || word.starts_with("sigma") {
        return s.to_string();
    }
    let mut c = s.chars();
    c.next().map_or(String::new(), |f| f.to_ascii_uppercase().to_string() + c.as_str())
}

impl Teaching {
    /// Checks an answer to the open exercise against the live engine; a right
    /// one reveals. The try is recorded.
    pub fn check_exercise(&mut self, state: &mut AppState, answer: &Answer) -> Result<Outcome, String> {
        let ex = self.judged().ok_or("no exercise is open")?;
        if let Answer::Control(Some(setup)) = answer {
            apply_setup(state, setup)?;
        }
        let poses = if let Answer::Poses(p) = answer { p.clone() } else { Vec::new() };
        let found = run_check(state, &ex.check, &poses).map_err(|e| format!("exercise `{}`: {e}", ex.id))?;
        let correct = judge(ex, answer, &found.truth);
        let record = self.exercises.record(&ex.id);
        if record.tries == 0 {
            record.first_answer = answer.describe(ex);
        }
        record.tries += 1;
        record.last_answer = answer.describe(ex);
        if correct && !record.correct {
            record.correct = true;
            record.tries_to_correct = Some(record.tries);
        }
        if !correct {
            record.wrong_answers.push(answer.describe(ex));
        }
        let outcome = Outcome { correct: Some(correct), ..fill_reveal(ex, &found, Some(answer)) };
        if correct {
            self.show_reveal(state, ex)?;
        }
        self.exercises.outcome = Some(outcome.clone());
        Ok(outcome)
    }

    /// Reveal: the check's answer and explanation, and the reveal's state.
    pub fn reveal_exercise(&mut self, state: &mut AppState) -> Result<(), String> {
        let ex = self.exercises.exercise().ok_or("no exercise is open")?;
        let kept = self.exercises.outcome.take();
        let outcome = match kept {
            Some(o) => o,
            None => {
                let poses = self.exercises.draft.poses.clone();
                let found = run_check(state, &ex.check, &poses).map_err(|e| format!("exercise `{}`: {e}", ex.id))?;
                fill_reveal(ex, &found, None)
            }
        };
        let record = self.exercises.record(&ex.id);
        record.revealed_first |= !record.correct;
        self.exercises.outcome = Some(outcome);
        self.show_reveal(state, ex)
    }

    fn show_reveal(&mut self, state: &mut AppState, ex: &Exercise) -> Result<(), String> {
        if self.exercises.revealed {
            return Ok(());
        }
        self.exercises.revealed = true;
        match &ex.reveal_state {
            Some(s) => {
                apply_setup(state, &self.setup_for(s)).map_err(|e| format!("exercise `{}`: reveal_state: {e}", ex.id))
            }
            None => Ok(()),
        }
    }

    pub fn show_hint(&mut self) {
        if let Some(ex) = self.exercises.exercise() {
            self.exercises.hint_shown = true;
            self.exercises.record(&ex.id).hinted = true;
        }
    }

    /// The draft answer of the panel, as an answer of the open exercise's kind.
    pub fn draft_answer(&self) -> Option<Answer> {
        let ex = self.judged()?;
        let d = &self.exercises.draft;
        Some(match ex.kind {
            AnswerKind::Parameters => Answer::Parameters(d.parameters.clone()),
            AnswerKind::Option => Answer::Option(ex.options.get(d.option?)?.0.clone()),
            AnswerKind::Number => Answer::Number(d.number.trim().parse().ok().filter(|x: &f64| x.is_finite())?),
            AnswerKind::Poses => Answer::Poses(d.poses.clone()),
            AnswerKind::Control => Answer::Control(None),
        })
    }
}

fn fill_reveal(ex: &Exercise, found: &Found, student: Option<&Answer>) -> Outcome {
    let answer = truth_text(ex, &found.truth);
    let student = student.map_or("-".into(), |a| a.describe(ex));
    let reveal = ex
        .reveal
        .iter()
        .map(|p| p.replace("{answer}", &answer).replace("{detail}", &found.detail).replace("{student}", &student))
        .collect();
    Outcome { correct: None, answer, reveal }
}

/// The engine's right answer to exercise `ex` in the live state, in the
/// JS API's answer form (for tests and teachers): what Check accepts.
pub fn solution_json(state: &mut AppState, ex: &Exercise) -> Result<String, String> {
    // The Monte Carlo checks leave their run in the window: not this one.
    let kept = state.montecarlo.result.take();
    let found = run_check(state, &ex.check, &[]);
    state.montecarlo.result = kept;
    let found = found?;
    let v = match (&ex.check, found.truth) {
        (_, Truth::Parameters(p)) => serde_json::json!(p),
        (_, Truth::Option(k)) => serde_json::json!(ex.options.iter().position(|(o, _)| *o == k)),
        (_, Truth::Number(x)) => serde_json::json!(x),
        (Check::O1BeatsRandom, _) => {
            let k = crate::calibration::min_poses(state.cal.identified().len()).max(5);
            let s = state.selection_of(k, crate::calibration::Criterion::O1).map_err(|e| e.to_string())?;
            serde_json::json!(s.poses)
        }
        (Check::IdentifiedFullRank, _) => {
            let r = state.compute_reduction();
            serde_json::json!(format!("identify={}", state.model().parameter_names(&r.remaining).join(",")))
        }
        (Check::KappaBelow(k), _) => {
            // The last scaling (extremal first) whose κ passes, from the spectra the Table 2 cell shows.
            let spectra = state.spectra_by_scaling();
            let below = spectra.iter().rev().find(|(_, sp)| sp.condition_number.is_some_and(|x| x < *k));
            serde_json::json!(below.map(|(s, _)| format!("scaling={}", s.name())))
        }
        _ => serde_json::Value::Null,
    };
    Ok(v.to_string())
}
