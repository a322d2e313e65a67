//! Exercise mode's views: the question panel (pinned where the lesson
//! sits), the summary window for the teacher, and the keys that drive the
//! lesson and the exercises. The state is `session::ExerciseProgress`.

use super::layout::Layout;
use super::lesson::{paragraph, pinned, LessonInput};
use super::session::{AnswerKind, AppState, Exercise, ExerciseSet};
use super::{platform, FingercalApp};

/// The question panel: question, answer, Check, Hint, Reveal, Back, Next.
pub struct ExercisePanel;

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

impl ExercisePanel {
    pub fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) -> Option<ExerciseInput> {
        let set = ExerciseSet::builtin();
        let (k, ex) = match state.exercises.open.and_then(|k| set.exercises.get(k).map(|e| (k, e))) {
            Some(x) => x,
            None => return Some(ExerciseInput::Close),
        };
        let title = format!("Exercise {} of {}: {}", k + 1, set.exercises.len(), ex.title);
        ui.label(egui::RichText::new(title).strong().size(16.0));
        ui.add_space(4.0);
        for p in &ex.question {
            paragraph(ui, p);
            ui.add_space(4.0);
        }
        if !ex.manipulate.is_empty() {
            ui.label(egui::RichText::new(format!("You may change: {}.", ex.manipulate)).italics().small());
        }
        let input = if state.exercises.revealed { None } else { answer_ui(ui, state, ex) };
        feedback_ui(ui, state, ex);
        input
    }

    /// Check, Hint, Reveal, then Back, Next, the summary and Close: below
    /// the question, always in sight.
    pub fn buttons(&self, ui: &mut egui::Ui, state: &mut AppState) -> Option<ExerciseInput> {
        let (k, n) = (state.exercises.open?, ExerciseSet::builtin().exercises.len());
        let mut input = None;
        let can_check = state.draft_answer().is_some() && !state.exercises.revealed;
        let layout = &mut state.layout;
        ui.horizontal_wrapped(|ui| {
            let named = |layout: &mut Layout, name: &str, r: egui::Response| layout.named(name, r).clicked();
            if named(layout, "exercise_check", ui.add_enabled(can_check, egui::Button::new("Check (Enter)"))) {
                input = Some(ExerciseInput::Check);
            }
            if named(layout, "exercise_hint", ui.button("Hint")) {
                input = Some(ExerciseInput::Hint);
            }
            if named(layout, "exercise_reveal", ui.add_enabled(!state.exercises.revealed, egui::Button::new("Reveal")))
            {
                input = Some(ExerciseInput::Reveal);
            }
        });
        ui.horizontal_wrapped(|ui| {
            let named = |layout: &mut Layout, name: &str, r: egui::Response| layout.named(name, r).clicked();
            if named(layout, "exercise_back", ui.add_enabled(k > 0, egui::Button::new("< Back"))) {
                input = Some(ExerciseInput::Goto(k - 1));
            }
            if named(layout, "exercise_next", ui.add_enabled(k + 1 < n, egui::Button::new("Next >"))) {
                input = Some(ExerciseInput::Goto(k + 1));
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

/// The answer widget of the exercise's kind, bound to the draft.
fn answer_ui(ui: &mut egui::Ui, state: &mut AppState, ex: &Exercise) -> Option<ExerciseInput> {
    let mut input = None;
    ui.add_space(2.0);
    match ex.kind {
        AnswerKind::Parameters => {
            ui.label("Your answer: tick the parameters.");
            let names = state.model().all_parameter_names();
            let draft = &mut state.exercises.draft.parameters;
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
                let r = ui.radio(state.exercises.draft.option == Some(i), label);
                if state.layout.named(&format!("exercise_option_{i}"), r).clicked() {
                    state.exercises.draft.option = Some(i);
                }
            }
        }
        AnswerKind::Number => {
            ui.horizontal(|ui| {
                ui.label("Your answer:");
                let r = ui.add(egui::TextEdit::singleline(&mut state.exercises.draft.number).desired_width(90.0));
                let r = state.layout.named("exercise_number", r);
                if r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
                    input = Some(ExerciseInput::Check);
                }
            });
        }
        AnswerKind::Poses => poses_ui(ui, state),
        AnswerKind::Control => {
            ui.label("Set the controls in the app, then press Check.");
        }
    }
    input
}

fn poses_ui(ui: &mut egui::Ui, state: &mut AppState) {
    let p = state.pose;
    let picked = state.exercises.draft.poses.clone();
    let list = if picked.is_empty() {
        "none yet".to_string()
    } else {
        picked.iter().map(|p| p.to_string()).collect::<Vec<_>>().join(", ")
    };
    ui.label(format!("Your poses: {list}."));
    ui.horizontal_wrapped(|ui| {
        let add = ui.add_enabled(!picked.contains(&p), egui::Button::new(format!("Add pose {p}")));
        if state.layout.named("exercise_add_pose", add).clicked() {
            state.exercises.draft.poses.push(p);
        }
        if ui.add_enabled(!picked.is_empty(), egui::Button::new("Clear")).clicked() {
            state.exercises.draft.poses.clear();
        }
    });
    let how =
        "Click poses on the 3D trace or in Figs. 8-10 (a second click takes one out), or add the scrubber's pose.";
    ui.label(egui::RichText::new(how).small());
}

fn feedback_ui(ui: &mut egui::Ui, state: &AppState, ex: &Exercise) {
    let progress = &state.exercises;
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

impl FingercalApp {
    /// The open exercise, pinned at the top of the side panel as a lesson
    /// step is (at most 45 % of its height, scrolling inside).
    pub(super) fn exercise_section(&mut self, ui: &mut egui::Ui) {
        let (mut input, mut buttons) = (None, None);
        let rect = pinned(
            ui,
            "exercise_scroll",
            &mut self.state,
            |ui, state| input = ExercisePanel.ui(ui, state),
            |ui, state| buttons = ExercisePanel.buttons(ui, state),
        );
        let input = input.or(buttons);
        self.state.layout.record("exercise", rect);
        if let Some(i) = input {
            self.exercise_input(i);
        }
    }

    pub(super) fn exercise_input(&mut self, input: ExerciseInput) {
        let s = &mut self.state;
        let result = match input {
            ExerciseInput::Goto(k) => s.open_exercise_at(k),
            ExerciseInput::Check => match s.draft_answer() {
                Some(a) => s.check_exercise(&a).map(|_| ()),
                None => Ok(()),
            },
            ExerciseInput::Hint => {
                s.show_hint();
                Ok(())
            }
            ExerciseInput::Reveal => s.reveal_exercise(),
            ExerciseInput::Summary => {
                s.exercises.summary_open = true;
                Ok(())
            }
            ExerciseInput::Close => {
                s.exercises.open = None;
                Ok(())
            }
        };
        s.exercises.error = result.err();
        self.save_exercise_records();
        self.ctx.request_repaint();
    }

    /// Restores the student's records of the last session and keeps saving them.
    pub fn remember_exercises(&mut self) {
        if let Some(text) = super::settings::read("exercises") {
            self.state.exercises.load_records(&text);
        }
        self.persist_exercises = true;
    }

    pub(super) fn save_exercise_records(&mut self) {
        if self.persist_exercises && std::mem::take(&mut self.state.exercises.dirty) {
            super::settings::write("exercises", &self.state.exercises.records_json());
        }
    }

    /// The summary of the student's answers, to save for the teacher.
    pub(super) fn show_exercise_summary(&mut self, ctx: &egui::Context) {
        let mut open = self.state.exercises.summary_open;
        if !open {
            return;
        }
        let text = self.state.exercise_summary_text();
        let mut forget = false;
        let shown =
            egui::Window::new("My answers").open(&mut open).default_width(460.0).vscroll(true).show(ctx, |ui| {
                ui.horizontal(|ui| {
                    if ui.button("Save as text…").clicked() {
                        platform::save_text("fingercal-exercises.txt", text.clone());
                    }
                    if ui.button("Save as JSON…").clicked() {
                        platform::save_text("fingercal-exercises.json", self.state.exercise_summary_json());
                    }
                    forget = ui.button("Forget my answers").clicked();
                });
                ui.separator();
                ui.add(egui::Label::new(egui::RichText::new(&text).monospace()).wrap());
            });
        if let Some(r) = shown {
            self.state.layout.record("exercise_summary_window", r.response.rect);
        }
        if forget {
            self.state.exercises.records.clear();
            self.state.exercises.dirty = true;
            self.save_exercise_records();
        }
        self.state.exercises.summary_open = open;
    }

    /// Left and Right step through the open lesson or exercises, Enter
    /// presses *Try it* or *Check*, Escape closes (never while typing).
    pub(super) fn teaching_keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let keys = [egui::Key::ArrowLeft, egui::Key::ArrowRight, egui::Key::Enter, egui::Key::Escape];
        let Some(key) = ctx.input(|i| keys.into_iter().find(|k| i.key_pressed(*k))) else { return };
        if let Some(k) = self.state.exercises.open {
            let n = ExerciseSet::builtin().exercises.len();
            let input = match key {
                egui::Key::ArrowLeft if k > 0 => Some(ExerciseInput::Goto(k - 1)),
                egui::Key::ArrowRight if k + 1 < n => Some(ExerciseInput::Goto(k + 1)),
                egui::Key::Enter if !self.state.exercises.revealed => Some(ExerciseInput::Check),
                egui::Key::Escape => Some(ExerciseInput::Close),
                _ => None,
            };
            if let Some(i) = input {
                self.exercise_input(i);
            }
        } else if let Some(k) = self.state.lesson_step {
            let steps = &super::session::Lesson::builtin().steps;
            let input = match key {
                egui::Key::ArrowLeft if k > 0 => Some(LessonInput::Goto(k - 1)),
                egui::Key::ArrowRight if k + 1 < steps.len() => Some(LessonInput::Goto(k + 1)),
                egui::Key::Enter => steps.get(k).and_then(|s| s.action.as_ref()).map(|(a, _)| LessonInput::Try(*a)),
                egui::Key::Escape => Some(LessonInput::Close),
                _ => None,
            };
            if let Some(i) = input {
                self.lesson_input(i);
            }
        }
    }
}
