//! The app's side of the teaching wing: where the lesson and question
//! panels sit, the banner that says which session is on screen, the
//! Lesson and Exercises menus, the keys that drive them, a step's *Try
//! it*, and the views kept for the user while the lesson shows its own.

use super::teaching::lesson_panel::{pinned, LessonInput, LessonPanel};
use super::teaching::question_panel::{AskInput, ExerciseInput, QuestionPanel};
use super::teaching::teacher;
use super::teaching::{lesson_live, ExerciseSet, Lesson, LessonAction, Teaching};
use super::{platform, session::AppState, FingerView, FingercalApp, SvSet};
use crate::calibration::{Method, Scaling};

/// The user's view switches, kept while the teaching session is on screen.
pub struct UsersViews {
    view: FingerView,
    both_estimators: bool,
}

impl FingercalApp {
    /// The views the open lesson step or exercise names.
    pub(super) fn lesson_views(&self) -> Vec<String> {
        if !self.teaching.is_shown() {
            return Vec::new();
        }
        if let Some(ex) = self.teaching.exercises.exercise() {
            return ex.views.clone();
        }
        self.teaching.step.and_then(|k| Lesson::builtin().steps.get(k)).map_or(Vec::new(), |s| s.views.clone())
    }

    /// The pinned box at the top of the side panel: the banner, then the
    /// open step or exercise while the teaching session is on screen.
    pub(super) fn teaching_section(&mut self, ui: &mut egui::Ui) {
        self.banner(ui);
        if !self.teaching.is_shown() {
            return;
        }
        if self.teaching.step.is_some() {
            self.lesson_section(ui);
        } else if self.teaching.exercises.open.is_some() {
            self.exercise_section(ui);
        }
    }

    /// Whether a question on screen waits for its answer: the views and
    /// controls that would tell it are locked (`widgets::veil`).
    pub(super) fn predicting(&self) -> bool {
        self.teaching.awaits_prediction()
    }

    /// Which session is on screen, and one click to the other. Shown only
    /// when the user has work of their own beside the lesson.
    fn banner(&mut self, ui: &mut egui::Ui) {
        if !self.teaching.is_open() || !self.teaching.has_users_work(&self.state) {
            return;
        }
        let what = if self.teaching.step.is_some() { "The lesson" } else { "The exercises" };
        let (text, button) = if self.teaching.is_shown() {
            (format!("{what} runs on its own session; your work is kept as you left it."), "Show my work")
        } else {
            (
                "Your own work is on screen.".to_string(),
                if self.teaching.step.is_some() { "Back to the lesson" } else { "Back to the exercises" },
            )
        };
        let frame = egui::Frame::group(ui.style()).fill(ui.visuals().extreme_bg_color);
        let r = frame.show(ui, |ui| {
            ui.set_width(ui.available_width());
            ui.horizontal_wrapped(|ui| {
                ui.label(egui::RichText::new(text).strong());
                let r = ui.button(button);
                if self.state.layout.named("teaching_switch", r).clicked() {
                    self.teaching.switch(&mut self.state);
                    self.ctx.request_repaint();
                }
            });
        });
        self.state.layout.record("teaching_banner", r.response.rect);
    }

    /// The open lesson step, pinned at the top of the side panel (at most
    /// 45 % of its height, scrolling inside).
    fn lesson_section(&mut self, ui: &mut egui::Ui) {
        let Some(step) = self.teaching.step else { return };
        if self.teaching.lesson_question().is_some() {
            self.lesson_question_section(ui);
            return;
        }
        let mut replies: Vec<String> = self
            .teaching
            .step_replies()
            .iter()
            .map(|(e, r)| match r.correct {
                None => format!("{}: skipped.", e.title),
                Some(true) => format!("{}: you answered {}, right.", e.title, r.answer),
                Some(false) => format!("{}: you answered {}; the engine finds {}.", e.title, r.answer, r.truth),
            })
            .collect();
        let (right, skipped, asked) = self.teaching.step_score();
        if asked > 1 {
            let skips = if skipped > 0 { format!(" ({skipped} skipped)") } else { String::new() };
            replies.insert(0, format!("Your score: {right} of {asked} right{skips}."));
        }
        let lesson = Lesson::builtin();
        // The step's paragraphs with their live numbers, filled before the
        // window borrows the layout.
        let filled: Vec<(String, String)> = lesson
            .steps
            .get(step)
            .map_or_else(Vec::new, |s| s.paragraphs.iter().map(|p| (p.clone(), lesson_live(&self.state, p))).collect());
        let (mut input, mut nav) = (None, None);
        let share = self.slider_value(step);
        let (rect, scroll) = pinned(
            ui,
            "lesson_scroll",
            &mut self.state.layout,
            |ui, _| {
                input = LessonPanel.ui(ui, lesson, step, &|p| {
                    filled.iter().find(|(a, _)| a == p).map_or_else(|| p.to_string(), |(_, b)| b.clone())
                });
                if !replies.is_empty() {
                    ui.separator();
                    for r in &replies {
                        ui.label(egui::RichText::new(r).italics());
                    }
                }
            },
            |ui, layout| nav = LessonPanel.nav(ui, lesson, step, layout, share),
        );
        let input = input.or(nav);
        self.state.layout.record("lesson", rect);
        self.state.layout.record("lesson_scroll", scroll);
        if let Some(input) = input {
            self.lesson_input(input);
        }
    }

    /// The open step's question, before its text (`teaching/asking.rs`).
    fn lesson_question_section(&mut self, ui: &mut egui::Ui) {
        let (mut input, mut buttons) = (None, None);
        let mut both: (&mut AppState, &mut Teaching) = (&mut self.state, &mut self.teaching);
        let (rect, scroll) = pinned(
            ui,
            "lesson_scroll",
            &mut both,
            |ui, (state, teaching)| input = QuestionPanel.ask_ui(ui, state, teaching),
            |ui, (state, teaching)| buttons = QuestionPanel.ask_buttons(ui, state, teaching),
        );
        self.state.layout.record("lesson", rect);
        self.state.layout.record("lesson_scroll", scroll);
        if let Some(i) = input.or(buttons) {
            self.ask_input(i);
        }
    }

    pub(super) fn ask_input(&mut self, input: AskInput) {
        let (s, t) = (&mut self.state, &mut self.teaching);
        let result = match input {
            AskInput::Commit => match t.draft_answer() {
                Some(a) => t.answer_lesson(&a).map(|_| ()),
                None => Ok(()),
            },
            AskInput::Skip => t.skip_lesson_question(),
            AskInput::Back => {
                if let Some(k) = t.step.filter(|&k| k > 0) {
                    t.open_lesson_step(s, k - 1);
                }
                Ok(())
            }
            AskInput::Close => {
                t.close(s);
                Ok(())
            }
        };
        self.teaching.exercises.error = result.err();
        self.save_exercise_records();
        self.ctx.request_repaint();
    }

    /// What the lesson panel or the keys asked for.
    fn lesson_input(&mut self, input: LessonInput) {
        match input {
            LessonInput::Goto(k) => self.teaching.open_lesson_step(&mut self.state, k),
            LessonInput::Try(a) => self.perform(a),
            LessonInput::Slide(v) => self.slide(v),
            LessonInput::Close => self.teaching.close(&mut self.state),
        }
        self.ctx.request_repaint();
    }

    /// The sessions switched or a step opened since the last frame. The
    /// user's view switches are kept when the teaching session comes on
    /// screen and come back with the user's session; a step starts from
    /// the views' defaults, as its state does.
    pub(super) fn follow_teaching(&mut self) {
        let now = (self.teaching.opened, self.teaching.is_shown());
        if self.teaching_seen == now {
            return;
        }
        let was_shown = self.teaching_seen.1;
        self.teaching_seen = now;
        match (was_shown, now.1) {
            (false, true) => {
                self.users_views =
                    Some(UsersViews { view: self.view.clone(), both_estimators: self.side.parameters.both_estimators })
            }
            (true, false) => {
                if let Some(kept) = self.users_views.take() {
                    self.view = kept.view;
                    self.side.parameters.both_estimators = kept.both_estimators;
                }
                return;
            }
            _ if !now.1 => return,
            _ => {}
        }
        self.view.show_frames = false;
        self.view.show_tracker_frame = false;
        self.view.show_initial_trace = false;
        self.view.needs_fit = true;
        self.side.parameters.both_estimators = false;
    }

    /// An outline round each view the open lesson step names, over the
    /// panels but under any window.
    pub(super) fn lesson_outlines(&mut self, ctx: &egui::Context) {
        let accent = ctx.global_style().visuals.selection.bg_fill;
        let painter = ctx.layer_painter(egui::LayerId::background());
        let to_rect = |r: crate::app::NamedRect| egui::Rect::from_min_size(egui::pos2(r.x, r.y), egui::vec2(r.w, r.h));
        let side = self.state.layout.get("side_panel").map(to_rect);
        for name in self.lesson_views() {
            if let Some(r) = self.state.layout.get(&name) {
                let mut rect = to_rect(r).shrink(1.5);
                // A view inside the side panel (a wide table scrolls there) is outlined inside it.
                if let Some(side) = side.filter(|s| s.x_range().contains(rect.left())) {
                    rect = rect.intersect(side.shrink(2.0));
                }
                painter.rect_stroke(rect, 4.0, egui::Stroke::new(3.0, accent), egui::StrokeKind::Inside);
            }
        }
    }

    /// The action of lesson step `step` (0-based).
    fn step_action(step: usize) -> Option<LessonAction> {
        Lesson::builtin().steps.get(step).and_then(|s| s.action.as_ref()).map(|a| a.0)
    }

    /// The open step's slider value: the curl's share of full flexion, or beta2.
    fn slider_value(&self, step: usize) -> f64 {
        match Self::step_action(step) {
            Some(LessonAction::Tilt) => {
                self.state.model().parameter_index("beta2").map_or(0.0, |j| self.state.cal.parameters()[j])
            }
            _ => self.state.simulate.joint_range,
        }
    }

    /// A slider step's slider moved: the joint range simulates the step's
    /// curl again to that share of full flexion (the same seed and noise);
    /// the tilt sets beta2's initial value.
    pub fn slide(&mut self, v: f64) {
        match self.teaching.step.and_then(Self::step_action) {
            Some(LessonAction::Tilt) => {
                let _ = super::teaching::set_initial_value(&mut self.state, "beta2", v.clamp(-0.05, 0.05));
            }
            _ => {
                self.state.simulate.joint_range = v.clamp(0.05, 1.0);
                self.state.simulate();
            }
        }
        self.ctx.request_repaint();
    }

    /// A lesson step's *Try it*.
    pub fn perform(&mut self, action: LessonAction) {
        use LessonAction as A;
        let state = &mut self.state;
        match action {
            A::ShowFrames => self.view.show_frames = true,
            A::Play => state.playback.playing = true,
            A::ExploreIdentified1 => state.explorer.selected = Some((SvSet::Identified, 0)),
            A::ExploreNull => state.explorer.selected = Some(state.first_null_vector()),
            A::Reduce => state.reduction_forward(),
            A::ScalingNone | A::ScalingExtremal => {
                let mut o = *state.cal.options();
                o.scaling = if action == A::ScalingNone { Scaling::None } else { Scaling::Extremal };
                state.set_options(o);
            }
            // One more iteration each press (a switch of method starts over;
            // a converged run starts again from the initial estimate).
            A::GnStep => {
                let mut o = *state.cal.options();
                if o.method != Method::GaussNewton {
                    o.method = Method::GaussNewton;
                    state.set_options(o);
                }
                if state.cal.stop_reason().is_some() {
                    state.reset();
                }
                state.step();
            }
            A::Run => state.running = true,
            A::SelectPoses => state.select_poses(),
            A::MonteCarlo => state.montecarlo.open = true,
            A::CompareEstimators => {
                self.side.parameters.both_estimators = true;
                state.montecarlo.open = true;
            }
            // The slider's own input (`LessonInput::Slide`); Enter leaves it.
            A::JointRange | A::Tilt => {}
            A::FixSensors => {
                let (fixed, _) = crate::calibration::fix_unidentifiable_sensors(state.model(), &state.trial().inputs);
                let initial = state.cal.initial_parameters().to_vec();
                state.set_problem(initial, fixed.identified());
            }
        }
        self.ctx.request_repaint();
    }

    /// The open exercise, pinned at the top of the side panel as a lesson
    /// step is (at most 45 % of its height, scrolling inside).
    fn exercise_section(&mut self, ui: &mut egui::Ui) {
        let (mut input, mut buttons) = (None, None);
        let mut both: (&mut AppState, &mut Teaching) = (&mut self.state, &mut self.teaching);
        let (rect, scroll) = pinned(
            ui,
            "exercise_scroll",
            &mut both,
            |ui, (state, teaching)| input = QuestionPanel.ui(ui, state, teaching),
            |ui, (state, teaching)| buttons = QuestionPanel.buttons(ui, state, teaching),
        );
        let input = input.or(buttons);
        self.state.layout.record("exercise", rect);
        self.state.layout.record("exercise_scroll", scroll);
        if let Some(i) = input {
            self.exercise_input(i);
        }
    }

    pub(super) fn exercise_input(&mut self, input: ExerciseInput) {
        let (s, t) = (&mut self.state, &mut self.teaching);
        let result = match input {
            ExerciseInput::Goto(k) => t.open_exercise_at(s, k),
            ExerciseInput::Check => match t.draft_answer() {
                Some(a) => t.check_exercise(s, &a).map(|_| ()),
                None => Ok(()),
            },
            ExerciseInput::Hint => {
                t.show_hint();
                Ok(())
            }
            ExerciseInput::Reveal => t.reveal_exercise(s),
            ExerciseInput::Summary => {
                t.exercises.summary_open = true;
                Ok(())
            }
            ExerciseInput::Close => {
                t.close(s);
                Ok(())
            }
        };
        self.teaching.exercises.error = result.err();
        self.save_exercise_records();
        self.ctx.request_repaint();
    }

    /// Restores the student's records of the last session and keeps saving them.
    pub fn remember_exercises(&mut self) {
        if let Some(text) = super::settings::read("exercises") {
            self.teaching.exercises.load_records(&text);
        }
        self.persist_exercises = true;
        self.remember_class();
    }

    /// Saves the records that changed: a class's under its own key, the
    /// student's own under `exercises`.
    pub(super) fn save_exercise_records(&mut self) {
        if self.persist_exercises && std::mem::take(&mut self.teaching.exercises.dirty) {
            if self.teaching.class.is_some() {
                self.save_class_records();
            } else {
                super::settings::write("exercises", &self.teaching.exercises.records_json());
            }
        }
    }

    /// The summary of the student's answers, to save for the teacher.
    pub(super) fn show_exercise_summary(&mut self, ctx: &egui::Context) {
        let mut open = self.teaching.exercises.summary_open;
        if !open {
            return;
        }
        let text = self.teaching.exercise_summary_text();
        let mut forget = false;
        let shown =
            egui::Window::new("My answers").open(&mut open).default_width(460.0).vscroll(true).show(ctx, |ui| {
                ui.horizontal(|ui| {
                    if ui.button("Save as text…").clicked() {
                        platform::save_text("fingercal-exercises.txt", text.clone());
                    }
                    if ui.button("Save as JSON…").clicked() {
                        platform::save_text("fingercal-exercises.json", self.teaching.exercise_summary_json());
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
            self.teaching.exercises.records.clear();
            self.teaching.exercises.dirty = true;
            self.save_exercise_records();
        }
        self.teaching.exercises.summary_open = open;
    }

    /// Left and Right step through the open lesson or exercises, Enter
    /// presses *Try it* or *Check*, Escape closes (never while typing, and
    /// only while the teaching session is on screen).
    pub(super) fn teaching_keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() || !self.teaching.is_shown() {
            return;
        }
        let keys = [egui::Key::ArrowLeft, egui::Key::ArrowRight, egui::Key::Enter, egui::Key::Escape];
        let Some(key) = ctx.input(|i| keys.into_iter().find(|k| i.key_pressed(*k))) else { return };
        // Escape with a menu open closes the menu, not the lesson: closing
        // would drop the teaching session and what the student did in it.
        if key == egui::Key::Escape && self.popup_was_open {
            return;
        }
        if let Some(k) = self.teaching.exercises.open {
            let (back, next) = (self.teaching.neighbour(k, -1), self.teaching.neighbour(k, 1));
            let input = match key {
                egui::Key::ArrowLeft => back.map(ExerciseInput::Goto),
                egui::Key::ArrowRight => next.map(ExerciseInput::Goto),
                egui::Key::Enter if !self.teaching.exercises.revealed => Some(ExerciseInput::Check),
                egui::Key::Escape => Some(ExerciseInput::Close),
                _ => None,
            };
            if let Some(i) = input {
                self.exercise_input(i);
            }
        } else if self.teaching.lesson_question().is_some() {
            let input = match key {
                egui::Key::Enter => Some(AskInput::Commit),
                egui::Key::ArrowLeft => Some(AskInput::Back),
                egui::Key::Escape => Some(AskInput::Close),
                _ => None,
            };
            if let Some(i) = input {
                self.ask_input(i);
            }
        } else if let Some(k) = self.teaching.step {
            let steps = &Lesson::builtin().steps;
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

    /// Lesson and Exercises in the menu bar: each opens its mode, closes it
    /// when it is on screen, and brings it back when the user's work is.
    pub(super) fn teaching_menu(&mut self, ui: &mut egui::Ui) {
        let (lesson_open, shown) = (self.teaching.step.is_some(), self.teaching.is_shown());
        let r = ui.selectable_label(lesson_open && shown, "Lesson");
        if self.state.layout.named("lesson_open", r).clicked() {
            if lesson_open && shown {
                self.teaching.close(&mut self.state);
            } else if lesson_open {
                self.teaching.switch(&mut self.state);
            } else {
                self.teaching.open_lesson_step(&mut self.state, 0);
            }
        }
        let exercise_open = self.teaching.exercises.open.is_some();
        let r = ui.selectable_label(exercise_open && shown, "Exercises");
        if self.state.layout.named("exercises_open", r).clicked() {
            if exercise_open && shown {
                self.teaching.close(&mut self.state);
            } else if exercise_open {
                self.teaching.switch(&mut self.state);
            } else {
                // The first one not yet answered right (of the class's set in a class).
                let set = &ExerciseSet::builtin().exercises;
                let (order, records) = (self.teaching.exercise_order(), &self.teaching.exercises.records);
                let right = |k: &usize| records.get(&set[*k].id).is_some_and(|r| r.correct);
                let k = order.iter().find(|k| !right(k)).or(order.first()).copied().unwrap_or(0);
                self.exercise_input(ExerciseInput::Goto(k));
            }
        }
    }

    /// Files picked or dropped: a trial, a model or a lab recording is the
    /// user's own work, so it goes to the user's session, brought on screen
    /// (the lesson stays, one click away): closing the lesson never drops it.
    pub(super) fn receive_files(&mut self) {
        for picked in self.driver.arrived_files() {
            // Students' class records, picked or dropped, go to the teacher view.
            let record = picked.2.as_ref().is_ok_and(|b| teacher::is_class_record(b));
            if record || picked.0 == super::platform::PickFor::ClassRecords {
                match picked.2 {
                    // A bad file is listed in the view by `add`; the others stay.
                    Ok(bytes) => drop(self.teaching.teacher.add(&picked.1, &bytes)),
                    Err(e) => self.teaching.teacher.errors.push(e),
                }
                self.teaching.teacher.open = true;
                continue;
            }
            if self.teaching.is_shown() && super::driver::is_users_file(&picked) {
                self.teaching.switch(&mut self.state);
            }
            super::driver::deliver(&mut self.state, picked);
        }
    }

    /// What a frame leaves for the wing: poses clicked (a poses
    /// exercise's answer) and records to save.
    pub(super) fn teaching_end_frame(&mut self) {
        self.popup_was_open = self.ctx.any_popup_open() || egui::Popup::is_any_open(&self.ctx);
        self.teaching.take_clicked_poses(&mut self.state);
        self.save_exercise_records();
    }
}
