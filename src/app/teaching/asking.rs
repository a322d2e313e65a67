//! The lesson asks before it tells (issue 27): a step's `ask:` line names
//! exercises, and the step's explanation and *Try it* stay hidden until the
//! student commits an answer to each, or skips it. Each answer is judged by
//! the exercise's check on a session of its own, in the exercise's state,
//! and counts as a try in the student's record; a skip is recorded too. The last step asks five at
//! once: the self-check.

use std::collections::BTreeMap;

use super::exercises::{Exercise, ExerciseSet};
use super::lesson::Lesson;
use super::progress::{Answer, Outcome};
use super::scene::apply_setup;
use super::Teaching;
use crate::app::session::AppState;

/// The student's reply to one of the lesson's questions.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply {
    /// `None`: skipped.
    pub correct: Option<bool>,
    /// The student's answer, in words ("skipped" for a skip).
    pub answer: String,
    /// The engine's answer, in words (empty for a skip).
    pub truth: String,
}

/// The lesson's questions: which one is being asked, and the replies, by exercise id.
#[derive(Debug, Default)]
pub struct LessonQuestions {
    pub replies: BTreeMap<String, Reply>,
}

impl Teaching {
    /// The exercise the open lesson step asks now: its first one without a reply.
    pub fn lesson_question(&self) -> Option<&'static Exercise> {
        let step = Lesson::builtin().steps.get(self.step?)?;
        let id = step.ask.iter().find(|id| !self.questions.replies.contains_key(*id))?;
        ExerciseSet::builtin().exercises.iter().find(|e| e.id == *id)
    }

    /// Whether the views wait for an answer: a lesson step's question is
    /// open, or a prediction exercise (`Exercise::predicts_first`) that has
    /// neither an answer nor a reveal yet.
    pub fn awaits_prediction(&self) -> bool {
        if !self.is_shown() {
            return false;
        }
        if self.lesson_question().is_some() {
            return true;
        }
        let p = &self.exercises;
        p.exercise()
            .is_some_and(|ex| ex.predicts_first() && !p.revealed && p.records.get(&ex.id).is_none_or(|r| r.tries == 0))
    }

    /// What Check judges: the open exercise, or the question the lesson asks.
    pub(super) fn judged(&self) -> Option<&'static Exercise> {
        self.exercises.exercise().or_else(|| self.lesson_question())
    }

    /// Whether the open step shows its explanation and *Try it*: every
    /// question it asks has a reply (a step that asks none shows them at once).
    pub fn explanation_shown(&self) -> bool {
        self.step.is_some() && self.lesson_question().is_none()
    }

    /// The replies to the open step's questions, in the order asked.
    pub fn step_replies(&self) -> Vec<(&'static Exercise, &Reply)> {
        let Some(step) = self.step.and_then(|k| Lesson::builtin().steps.get(k)) else { return Vec::new() };
        let set = ExerciseSet::builtin();
        step.ask
            .iter()
            .filter_map(|id| Some((set.exercises.iter().find(|e| e.id == *id)?, self.questions.replies.get(id)?)))
            .collect()
    }

    /// The open step's score: answered right, skipped, and asked.
    pub fn step_score(&self) -> (usize, usize, usize) {
        let replies = self.step_replies();
        let right = replies.iter().filter(|(_, r)| r.correct == Some(true)).count();
        let skipped = replies.iter().filter(|(_, r)| r.correct.is_none()).count();
        let asked = self.step.and_then(|k| Lesson::builtin().steps.get(k)).map_or(0, |s| s.ask.len());
        (right, skipped, asked)
    }

    /// A fresh draft for the step's next question (called when a step
    /// opens and after each reply). The session shown stays in the step's
    /// own state: a question is judged on a session of its own.
    pub(super) fn begin_question(&mut self) {
        self.exercises.draft = Default::default();
        self.exercises.outcome = None;
        self.exercises.hint_shown = false;
        self.exercises.revealed = false;
    }

    /// The session a lesson question is judged on: a fresh one in the
    /// exercise's own state, so that the step on screen keeps its own (a
    /// step opens the same however it is reached) and what the student
    /// did in it does not change the answer.
    fn question_session(ex: &Exercise) -> Result<AppState, String> {
        let mut scratch = AppState::new();
        apply_setup(&mut scratch, &ex.state).map_err(|e| format!("exercise `{}`: state: {e}", ex.id))?;
        Ok(scratch)
    }

    /// The engine's answer to the step's question, in the JS API's answer form.
    pub fn lesson_solution(&self) -> Result<String, String> {
        let ex = self.lesson_question().ok_or("the open lesson step asks nothing now")?;
        super::progress::solution_json(&mut Self::question_session(ex)?, ex)
    }

    /// Commits an answer to the step's question: judged, recorded, and the
    /// next question (or the explanation) follows.
    pub fn answer_lesson(&mut self, answer: &Answer) -> Result<Outcome, String> {
        let ex = self.lesson_question().ok_or("the open lesson step asks nothing now")?;
        let outcome = self.check_exercise(&mut Self::question_session(ex)?, answer)?;
        let reply = Reply { correct: outcome.correct, answer: answer.describe(ex), truth: outcome.answer.clone() };
        self.questions.replies.insert(ex.id.clone(), reply);
        self.begin_question();
        Ok(outcome)
    }

    /// Skips the step's question: recorded as a skip, and the next follows.
    pub fn skip_lesson_question(&mut self) -> Result<(), String> {
        let ex = self.lesson_question().ok_or("the open lesson step asks nothing now")?;
        self.exercises.record(&ex.id).skipped = true;
        let reply = Reply { correct: None, answer: "skipped".into(), truth: String::new() };
        self.questions.replies.insert(ex.id.clone(), reply);
        self.begin_question();
        Ok(())
    }

    /// The lesson's questions as JSON for `lesson_json`: the step's ids,
    /// the one asked now, whether its explanation is shown, and the replies.
    pub(super) fn questions_json(&self) -> serde_json::Value {
        let asks = self.step.and_then(|k| Lesson::builtin().steps.get(k)).map_or(Vec::new(), |s| s.ask.clone());
        let replies: Vec<serde_json::Value> = self
            .step_replies()
            .iter()
            .map(|(e, r)| serde_json::json!({"id": e.id, "correct": r.correct, "answer": r.answer, "truth": r.truth}))
            .collect();
        let (right, skipped, asked) = self.step_score();
        serde_json::json!({
            "ask": asks,
            "score": {"right": right, "skipped": skipped, "asked": asked},
            "asking": self.lesson_question().map(|e| e.id.clone()),
            "explanation_shown": self.explanation_shown(),
            "replies": replies,
        })
    }
}
