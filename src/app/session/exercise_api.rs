//! The exercises' JS API and the summary a student exports for the teacher.

use super::exercise_progress::Answer;
use super::exercises::{AnswerKind, ExerciseSet};
use super::AppState;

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

impl AppState {
    /// `[{id, title, kind, reveal_state, options?}]`, in order (the JS API).
    pub fn exercises_json(&self) -> String {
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
    pub fn open_exercise(&mut self, id: &str) -> Result<(), String> {
        self.open_exercise_at(find(id)?)
    }

    /// Answers exercise `id` (opened first if it is not the open one) with
    /// `answer_json` in its kind's form (`Answer::from_json`); returns
    /// `{correct, reveal, answer}`: the reveal's text, filled in, and the
    /// right answer in words. A right answer reveals in the app.
    pub fn answer_exercise(&mut self, id: &str, answer_json: &str) -> Result<String, String> {
        let k = find(id)?;
        if self.exercises.open != Some(k) {
            self.open_exercise_at(k)?;
        }
        let ex = &ExerciseSet::builtin().exercises[k];
        let answer = Answer::from_json(ex, answer_json)?;
        let outcome = self.check_exercise(&answer)?;
        Ok(serde_json::json!({
            "correct": outcome.correct,
            "reveal": outcome.reveal.join("\n\n"),
            "answer": outcome.answer,
        })
        .to_string())
    }

    /// The engine's right answer to exercise `id` in the state it opens in,
    /// in `answer_exercise`'s form (for tests and teachers). Opens it.
    pub fn solve_exercise(&mut self, id: &str) -> Result<String, String> {
        let k = find(id)?;
        self.open_exercise_at(k)?;
        self.solution_json(&ExerciseSet::builtin().exercises[k])
    }

    /// The open exercise: `{id, number, revealed, hint_shown, correct, now}`
    /// (null when none is open).
    pub fn exercise_json(&self) -> String {
        let Some(ex) = self.exercises.exercise() else { return "null".into() };
        serde_json::json!({
            "id": ex.id,
            "number": self.exercises.open.map(|k| k + 1),
            "revealed": self.exercises.revealed,
            "hint_shown": self.exercises.hint_shown,
            "correct": self.exercises.outcome.as_ref().and_then(|o| o.correct),
            "now": self.url_state().to_hash(),
            "error": self.exercises.error,
        })
        .to_string()
    }

    /// The student's summary for the teacher: one entry per exercise.
    pub fn exercise_summary_json(&self) -> String {
        let rows: Vec<serde_json::Value> = ExerciseSet::builtin()
            .exercises
            .iter()
            .enumerate()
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
        let right =
            set.exercises.iter().filter(|e| self.exercises.records.get(&e.id).is_some_and(|r| r.correct)).count();
        let mut out = format!("fingercal exercises: {right} of {} answered right\n\n", set.exercises.len());
        for (k, e) in set.exercises.iter().enumerate() {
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
}
