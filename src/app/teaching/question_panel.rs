//! The question panel of exercise mode, pinned where the lesson sits:
//! question, answer, Check, Hint, Reveal, Back, Next. Its state is the
//! wing's `ExerciseProgress`; the exercise is judged on the session shown.

use super::exercises::{AnswerKind, Exercise, ExerciseSet};
use super::lesson_panel::paragraph;
use super::Teaching;
use crate::app::layout::Layout;
use crate::app::session::AppState;

/// The question panel: question, answer, Check, Hint, Reveal, Back, Next.
pub struct QuestionPanel;

/// What the student asked for in the question panel this frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExerciseInput {
    Goto(usize),
    Check,
    Hint,
    Reveal,
    Summary,
    Close,
}

impl QuestionPanel {
    pub fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState, teaching: &mut Teaching) -> Option<ExerciseInput> {
        let set = ExerciseSet::builtin();
        let (k, ex) = match teaching.exercises.open.and_then(|k| set.exercises.get(k).map(|e| (k, e))) {
            Some(x) => x,
            None => return Some(ExerciseInput::Close),
        };
        let order = teaching.exercise_order();
        let at = order.iter().position(|&x| x == k).map_or(k + 1, |a| a + 1);
        let title = format!("Exercise {at} of {}: {}", order.len(), ex.title);
        ui.label(egui::RichText::new(title).strong().size(16.0));
        ui.add_space(4.0);
        for p in &ex.question {
            paragraph(ui, p);
            ui.add_space(4.0);
        }
        if let Some(c) = &teaching.class {
            let note = format!(
                "Class {}: your simulated trials have seeds of your own (from the class code and your name), so your numbers are not your neighbour's.",
                c.link.code
            );
            ui.label(egui::RichText::new(note).small().weak());
        }
        if !ex.manipulate.is_empty() {
            ui.label(egui::RichText::new(format!("You may change: {}.", ex.manipulate)).italics().small());
        }
        let input = if teaching.exercises.revealed { None } else { answer_ui(ui, state, teaching, ex) };
        feedback_ui(ui, teaching, ex);
        input
    }

    /// Check, Hint, Reveal, then Back, Next, the summary and Close: below
    /// the question, always in sight.
    pub fn buttons(&self, ui: &mut egui::Ui, state: &mut AppState, teaching: &Teaching) -> Option<ExerciseInput> {
        let k = teaching.exercises.open?;
        let (back, next) = (teaching.neighbour(k, -1), teaching.neighbour(k, 1));
        let mut input = None;
        let can_check = teaching.draft_answer().is_some() && !teaching.exercises.revealed;
        let layout = &mut state.layout;
        ui.horizontal_wrapped(|ui| {
            let named = |layout: &mut Layout, name: &str, r: egui::Response| layout.named(name, r).clicked();
            if named(layout, "exercise_check", ui.add_enabled(can_check, egui::Button::new("Check (Enter)"))) {
                input = Some(ExerciseInput::Check);
            }
            if named(layout, "exercise_hint", ui.button("Hint")) {
                input = Some(ExerciseInput::Hint);
            }
            if named(
                layout,
                "exercise_reveal",
                ui.add_enabled(!teaching.exercises.revealed, egui::Button::new("Reveal")),
            ) {
                input = Some(ExerciseInput::Reveal);
            }
        });
        ui.horizontal_wrapped(|ui| {
            let named = |layout: &mut Layout, name: &str, r: egui::Response| layout.named(name, r).clicked();
            if named(layout, "exercise_back", ui.add_enabled(back.is_some(), egui::Button::new("< Back"))) {
                input = back.map(ExerciseInput::Goto);
            }
            if named(layout, "exercise_next", ui.add_enabled(next.is_some(), egui::Button::new("Next >"))) {
                input = next.map(ExerciseInput::Goto);
            }
            if named(layout, "exercise_summary", ui.button("My answers…")) {
                input = Some(ExerciseInput::Summary);
            }
            if ui.button("Close").clicked() {
                input = Some(ExerciseInput::Close);
            }
        });
        input
    }
}

/// What the student asked for while a lesson step asks its question.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AskInput {
    Commit,
    Skip,
    Back,
    Close,
}

impl QuestionPanel {
    /// A lesson step's question before its text: the exercise's question
    /// and answer widget; the step's explanation follows the answer.
    pub fn ask_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState, teaching: &mut Teaching) -> Option<AskInput> {
        let (Some(step), Some(ex)) = (teaching.step, teaching.lesson_question()) else { return None };
        let lesson = super::Lesson::builtin();
        let (n, title) = (lesson.steps.len(), lesson.steps.get(step).map_or("", |s| s.title.as_str()));
        ui.label(egui::RichText::new(format!("Lesson, step {} of {n}: {title}", step + 1)).strong().size(16.0));
        let asks = lesson.steps.get(step).map_or(1, |s| s.ask.len());
        let which = teaching.step_replies().len() + 1;
        let head = if asks > 1 { format!("Question {which} of {asks}: {}", ex.title) } else { ex.title.clone() };
        ui.label(egui::RichText::new(format!("First, predict. {head}")).strong());
        ui.add_space(4.0);
        // A prediction: no "You may change" line, the views are veiled.
        for p in &ex.question {
            paragraph(ui, p);
            ui.add_space(4.0);
        }
        let input = answer_ui(ui, state, teaching, ex).map(|_| AskInput::Commit);
        if let Some(e) = &teaching.exercises.error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        input
    }

    /// Commit, Skip, then Back and Close; Next and *Try it* wait for the answer.
    pub fn ask_buttons(&self, ui: &mut egui::Ui, state: &mut AppState, teaching: &Teaching) -> Option<AskInput> {
        let step = teaching.step?;
        let mut input = None;
        let can_commit = teaching.draft_answer().is_some();
        let layout = &mut state.layout;
        ui.horizontal_wrapped(|ui| {
            let r =
                ui.add_enabled(can_commit, egui::Button::new(egui::RichText::new("Commit answer (Enter)").strong()));
            if layout.named("lesson_commit", r).clicked() {
                input = Some(AskInput::Commit);
            }
            if layout.named("lesson_skip", ui.button("Skip")).clicked() {
                input = Some(AskInput::Skip);
            }
        });
        ui.horizontal_wrapped(|ui| {
            if layout.named("lesson_back", ui.add_enabled(step > 0, egui::Button::new("< Back"))).clicked() {
                input = Some(AskInput::Back);
            }
            // Locked until the answer is in: the next step would tell it.
            let next = ui.add_enabled(false, egui::Button::new("Next >"));
            layout.named("lesson_next", next.on_disabled_hover_text("answer or skip the question first"));
            if ui.button("Close").clicked() {
                input = Some(AskInput::Close);
            }
        });
        input
    }
}

/// The answer widget of the exercise's kind, bound to the draft.
fn answer_ui(ui: &mut egui::Ui, state: &mut AppState, teaching: &mut Teaching, ex: &Exercise) -> Option<ExerciseInput> {
    let mut input = None;
    ui.add_space(2.0);
    match ex.kind {
        AnswerKind::Parameters => {
            ui.label("Your answer: tick the parameters.");
            let names = state.model().all_parameter_names();
            let draft = &mut teaching.exercises.draft.parameters;
            let layout = &mut state.layout;
            ui.horizontal_wrapped(|ui| {
                for name in names {
                    let mut on = draft.contains(&name);
                    let r = ui.checkbox(&mut on, &name);
                    layout.record(format!("exercise_parameter_{name}"), r.rect);
                    if r.changed() {
                        draft.retain(|n| *n != name);
                        if on {
                            draft.push(name);
                        }
                    }
                }
            });
        }
        AnswerKind::Option => {
            ui.label("Your answer:");
            for (i, (_, label)) in ex.options.iter().enumerate() {
                let r = ui.radio(teaching.exercises.draft.option == Some(i), label);
                if state.layout.named(&format!("exercise_option_{i}"), r).clicked() {
                    teaching.exercises.draft.option = Some(i);
                }
            }
        }
        AnswerKind::Number => {
            ui.horizontal(|ui| {
                ui.label("Your answer:");
                let r = ui.add(egui::TextEdit::singleline(&mut teaching.exercises.draft.number).desired_width(90.0));
                let r = state.layout.named("exercise_number", r);
                if r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
                    input = Some(ExerciseInput::Check);
                }
            });
        }
        AnswerKind::Poses => poses_ui(ui, state, teaching),
        AnswerKind::Control => {
            ui.label("Set the controls in the app, then press Check.");
        }
    }
    input
}

fn poses_ui(ui: &mut egui::Ui, state: &mut AppState, teaching: &mut Teaching) {
    let p = state.playback.pose;
    let picked = teaching.exercises.draft.poses.clone();
    let list = if picked.is_empty() {
        "none yet".to_string()
    } else {
        picked.iter().map(|p| p.to_string()).collect::<Vec<_>>().join(", ")
    };
    ui.label(format!("Your poses: {list}."));
    ui.horizontal_wrapped(|ui| {
        let add = ui.add_enabled(!picked.contains(&p), egui::Button::new(format!("Add pose {p}")));
        if state.layout.named("exercise_add_pose", add).clicked() {
            teaching.exercises.draft.poses.push(p);
        }
        if ui.add_enabled(!picked.is_empty(), egui::Button::new("Clear")).clicked() {
            teaching.exercises.draft.poses.clear();
        }
    });
    let how =
        "Click poses on the 3D trace or in Figs. 8-10 (a second click takes one out), or add the scrubber's pose.";
    ui.label(egui::RichText::new(how).small());
}

fn feedback_ui(ui: &mut egui::Ui, teaching: &Teaching, ex: &Exercise) {
    let progress = &teaching.exercises;
    if let Some(e) = &progress.error {
        ui.colored_label(ui.visuals().error_fg_color, e);
    }
    let tries = progress.records.get(&ex.id).map_or(0, |r| r.tries);
    if let Some(correct) = progress.outcome.as_ref().and_then(|o| o.correct) {
        if correct {
            ui.label(egui::RichText::new(format!("Right (try {tries}).")).strong());
        } else if !progress.revealed {
            ui.label(format!("Not quite (try {tries}). Change your answer and check again, or ask for a hint."));
        }
    }
    if progress.hint_shown {
        ui.label(egui::RichText::new(format!("Hint: {}", ex.hint)).italics());
    }
    if let (true, Some(outcome)) = (progress.revealed, &progress.outcome) {
        ui.add_space(4.0);
        ui.label(egui::RichText::new("The answer").strong());
        for p in &outcome.reveal {
            paragraph(ui, p);
            ui.add_space(4.0);
        }
    }
}
