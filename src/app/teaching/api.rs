//! The teaching wing's JS API (the lesson and the exercises) and the
//! summary a student exports for the teacher.

use super::exercises::{AnswerKind, ExerciseSet};
use super::lesson::Lesson;
use super::progress::{solution_json, Answer};
use super::Teaching;
use crate::app::session::AppState;

fn tries(n: u32) -> String {
    if n == 1 {
        "1 try".into()
    } else {
        format!("{n} tries")
    }
}

fn find(id: &str) -> Result<usize, String> {
    let set = ExerciseSet::builtin();
    set.position(id).ok_or_else(|| {
        let ids: Vec<&str> = set.exercises.iter().map(|e| e.id.as_str()).collect();
        format!("no exercise `{id}` (there are {})", ids.join(", "))
    })
}

impl Teaching {
    /// `[{id, title, kind, reveal_state, options?}]`, in order (the JS API).
    pub fn exercises_json() -> String {
        let list: Vec<serde_json::Value> = ExerciseSet::builtin()
            .exercises
            .iter()
            .map(|e| {
                let mut v = serde_json::json!({
                    "id": e.id, "title": e.title, "kind": e.kind.name(), "reveal_state": e.reveal_state,
                });
                if e.kind == AnswerKind::Option {
                    v["options"] = e.options.iter().map(|(_, label)| label.clone()).collect();
                }
                v
            })
            .collect();
        serde_json::Value::Array(list).to_string()
    }

    /// Opens an exercise by id in its starting state (the JS API).
    pub fn open_exercise(&mut self, state: &mut AppState, id: &str) -> Result<(), String> {
        self.open_exercise_at(state, find(id)?)
    }

    /// Answers exercise `id` (opened first if it is not the open one) with
    /// `answer_json` in its kind's form (`Answer::from_json`); returns
    /// `{correct, reveal, answer}`: the reveal's text, filled in, and the
    /// right answer in words. A right answer reveals in the app.
    pub fn answer_exercise(&mut self, state: &mut AppState, id: &str, answer_json: &str) -> Result<String, String> {
        let k = find(id)?;
        if !(self.is_shown() && self.exercises.open == Some(k)) {
            self.open_exercise_at(state, k)?;
        }
        let ex = &ExerciseSet::builtin().exercises[k];
        let answer = Answer::from_json(ex, answer_json)?;
        let outcome = self.check_exercise(state, &answer)?;
        Ok(serde_json::json!({
            "correct": outcome.correct,
            "reveal": outcome.reveal.join("\n\n"),
            "answer": outcome.answer,
        })
        .to_string())
    }

    /// The engine's right answer to exercise `id` in the state it opens in,
    /// in `answer_exercise`'s form (for tests and teachers). Opens it.
    pub fn solve_exercise(&mut self, state: &mut AppState, id: &str) -> Result<String, String> {
        let k = find(id)?;
        self.open_exercise_at(state, k)?;
        solution_json(state, &ExerciseSet::builtin().exercises[k])
    }

    /// The open exercise: `{id, number, revealed, hint_shown, correct, now}`
    /// (null when none is open).
    pub fn exercise_json(&self, state: &AppState) -> String {
        let Some(ex) = self.exercises.exercise() else { return "null".into() };
        serde_json::json!({
            "id": ex.id,
            "number": self.exercises.open.map(|k| k + 1),
            "revealed": self.exercises.revealed,
            "hint_shown": self.exercises.hint_shown,
            "correct": self.exercises.outcome.as_ref().and_then(|o| o.correct),
            "now": self.url_state(state).to_hash(),
            "error": self.exercises.error,
            "on_screen": self.is_shown(),
        })
        .to_string()
    }

    /// The student's summary for the teacher: one entry per exercise.
    pub fn exercise_summary_json(&self) -> String {
        let set = ExerciseSet::builtin();
        let rows: Vec<serde_json::Value> = self
            .exercise_order()
            .into_iter()
            .map(|k| (k, &set.exercises[k]))
            .map(|(k, e)| {
                let r = self.exercises.records.get(&e.id).cloned().unwrap_or_default();
                serde_json::json!({
                    "number": k + 1, "id": e.id, "title": e.title, "tries": r.tries, "correct": r.correct,
                    "tries_to_correct": r.tries_to_correct, "hinted": r.hinted, "revealed_first": r.revealed_first,
                    "last_answer": r.last_answer,
                })
            })
            .collect();
        let right = rows.iter().filter(|r| r["correct"] == true).count();
        serde_json::json!({"app": "fingercal", "exercises": rows.len(), "correct": right, "records": rows}).to_string()
    }

    /// The summary as plain text, one line per exercise.
    pub fn exercise_summary_text(&self) -> String {
        let set = ExerciseSet::builtin();
        let order = self.exercise_order();
        let right = order
            .iter()
            .filter(|&&k| self.exercises.records.get(&set.exercises[k].id).is_some_and(|r| r.correct))
            .count();
        let mut out = format!("fingercal exercises: {right} of {} answered right\n\n", order.len());
        for (k, e) in order.iter().map(|&k| (k, &set.exercises[k])) {
            let r = self.exercises.records.get(&e.id).cloned().unwrap_or_default();
            let status = match (r.correct, r.tries) {
                (true, _) => format!("right after {}", tries(r.tries_to_correct.unwrap_or(r.tries))),
                (false, 0) => "not tried".to_string(),
                (false, n) => format!("not yet right after {}", tries(n)),
            };
            let extra = [(r.hinted, "hint used"), (r.revealed_first, "revealed before answering right")]
                .iter()
                .filter(|(on, _)| *on)
                .map(|(_, s)| *s)
                .collect::<Vec<_>>();
            let extra = if extra.is_empty() { String::new() } else { format!(" ({})", extra.join(", ")) };
            out.push_str(&format!("{:>2}. {}: {status}{extra}\n", k + 1, e.title));
            if !r.last_answer.is_empty() {
                out.push_str(&format!("    last answer: {}\n", r.last_answer));
            }
        }
        out
    }

    /// The lesson (the JS API): the open step (1-based; null when closed),
    /// how many there are, the state the step declares, whether the
    /// teaching session is on screen, and the state on screen now as a
    /// link, with the identified parameters and why the solver stopped.
    pub fn lesson_json(&self, state: &AppState) -> String {
        let steps = &Lesson::builtin().steps;
        let names = state.model().parameter_names(state.cal.identified());
        serde_json::json!({
            "step": self.step.map(|k| k + 1),
            "steps": steps.len(),
            "state": self.step.and_then(|k| steps.get(k)).map(|s| s.state.clone()),
            "on_screen": self.is_shown(),
            "now": self.url_state(state).to_hash(),
            "identified": names,
            "stop_reason": state.cal.stop_reason().map(|r| r.describe()),
            "questions": self.questions_json(),
        })
        .to_string()
    }

    /// The engine's answer to the open lesson step's question on the
    /// session shown, in `answer_exercise`'s form.
    pub fn solve_lesson_json(&self) -> Result<String, String> {
        self.lesson_solution()
    }

    /// Commits an answer to the open lesson step's question (the JS API),
    /// in `answer_exercise`'s form; returns `{correct, answer}`.
    pub fn answer_lesson_json(&mut self, answer_json: &str) -> Result<String, String> {
        let ex = self.lesson_question().ok_or("the open lesson step asks nothing now")?;
        let answer = Answer::from_json(ex, answer_json)?;
        let outcome = self.answer_lesson(&answer)?;
        Ok(serde_json::json!({"correct": outcome.correct, "answer": outcome.answer}).to_string())
    }

    /// Opens lesson step k, 1-based, in its declared state (the JS API); 0
    /// closes the lesson and brings the user's session back.
    pub fn open_lesson(&mut self, state: &mut AppState, k: usize) -> Result<(), String> {
        let n = Lesson::builtin().steps.len();
        match k {
            0 => self.close(state),
            k if k <= n => self.open_lesson_step(state, k - 1),
            k => return Err(format!("the lesson has steps 1 to {n}, not {k}")),
        }
        Ok(())
    }

    /// Which session is on screen: `{open, on_screen, users_work, switchable}`
    /// (the JS API and the banner's test).
    pub fn teaching_json(&self, state: &AppState) -> String {
        serde_json::json!({
            "open": self.is_open(),
            "on_screen": if self.is_shown() { "teaching" } else { "user" },
            "users_work": self.has_users_work(state),
        })
        .to_string()
    }
}
