//! The lesson window: the open step's text, *Try it*, Back and Next. The
//! lesson itself (`assets/lesson.md`, parsed) is `session::lesson`.

use super::layout::Layout;
use super::session::{self, Lesson, LessonAction, SvSet};
use super::FingercalApp;
use crate::calibration::{Method, Scaling};

/// Draws a paragraph, with `**bold**` spans strong, wrapping at the width.
pub fn paragraph(ui: &mut egui::Ui, text: &str) {
    let mut job = egui::text::LayoutJob::default();
    let style = ui.style();
    let normal = egui::TextFormat {
        font_id: egui::TextStyle::Body.resolve(style),
        color: ui.visuals().text_color(),
        ..Default::default()
    };
    let strong = egui::TextFormat { color: ui.visuals().strong_text_color(), ..normal.clone() };
    for (k, part) in text.split("**").enumerate() {
        job.append(part, 0.0, if k % 2 == 1 { strong.clone() } else { normal.clone() });
    }
    job.wrap.max_width = ui.available_width();
    ui.label(job);
}

/// A framed box pinned at the top of the side panel, for the open lesson
/// step or exercise: its body scrolls inside at most 45 % of the panel's
/// height, and its footer (the buttons) stays in sight below it. Both
/// parts get `with`. Returns its rectangle.
pub fn pinned<T>(
    ui: &mut egui::Ui,
    salt: &str,
    with: &mut T,
    body: impl FnOnce(&mut egui::Ui, &mut T),
    footer: impl FnOnce(&mut egui::Ui, &mut T),
) -> egui::Rect {
    let max_h = (ui.available_height() * 0.45).max(120.0);
    let frame = egui::Frame::group(ui.style())
        .fill(ui.visuals().faint_bg_color)
        .stroke(egui::Stroke::new(1.5, ui.visuals().selection.bg_fill));
    let r = frame.show(ui, |ui| {
        ui.set_width(ui.available_width());
        egui::ScrollArea::vertical().id_salt(salt).max_height(max_h).show(ui, |ui| body(ui, with));
        ui.separator();
        footer(ui, with);
    });
    ui.add_space(4.0);
    r.response.rect
}

/// The lesson window: the open step's text, *Try it*, Back and Next.
pub struct LessonPanel;

/// What the user asked for in the lesson window this frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LessonInput {
    Goto(usize),
    Try(LessonAction),
    Close,
}

impl LessonPanel {
    /// `live` fills a paragraph's `{name}` placeholders with numbers computed
    /// from the app's state (`AppState::lesson_live`).
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        lesson: &Lesson,
        step: usize,
        live: &dyn Fn(&str) -> String,
    ) -> Option<LessonInput> {
        let Some(s) = lesson.steps.get(step) else { return Some(LessonInput::Close) };
        let n = lesson.steps.len();
        ui.label(egui::RichText::new(format!("Lesson, step {} of {n}: {}", step + 1, s.title)).strong().size(16.0));
        ui.add_space(4.0);
        for p in &s.paragraphs {
            paragraph(ui, &live(p));
            ui.add_space(4.0);
        }
        None
    }

    /// *Try it*, Back, Next and Close, below the step's text and always in sight.
    pub fn nav(&mut self, ui: &mut egui::Ui, lesson: &Lesson, step: usize, layout: &mut Layout) -> Option<LessonInput> {
        let n = lesson.steps.len();
        let mut input = None;
        if let Some((action, label)) = lesson.steps.get(step).and_then(|s| s.action.as_ref()) {
            let r = ui.button(egui::RichText::new(format!("Try it: {label}")).strong());
            if layout.named("lesson_try", r).clicked() {
                input = Some(LessonInput::Try(*action));
            }
        }
        ui.horizontal(|ui| {
            let r = ui.add_enabled(step > 0, egui::Button::new("< Back"));
            if layout.named("lesson_back", r).clicked() {
                input = Some(LessonInput::Goto(step - 1));
            }
            let r = ui.add_enabled(step + 1 < n, egui::Button::new("Next >"));
            if layout.named("lesson_next", r).clicked() {
                input = Some(LessonInput::Goto(step + 1));
            }
            if ui.button("Close").clicked() {
                input = Some(LessonInput::Close);
            }
        });
        input
    }
}

impl FingercalApp {
    /// The views the open lesson step names.
    pub(super) fn lesson_views(&self) -> Vec<String> {
        if let Some(ex) = self.state.exercises.exercise() {
            return ex.views.clone();
        }
        self.state
            .lesson_step
            .and_then(|k| session::Lesson::builtin().steps.get(k))
            .map_or(Vec::new(), |s| s.views.clone())
    }

    /// The open lesson step, pinned at the top of the side panel (at most
    /// 45 % of its height, scrolling inside).
    pub(super) fn lesson_section(&mut self, ui: &mut egui::Ui) {
        let Some(step) = self.state.lesson_step else { return };
        let lesson = session::Lesson::builtin();
        // The step's paragraphs with their live numbers, filled before the
        // window borrows the layout.
        let filled: Vec<(String, String)> = lesson
            .steps
            .get(step)
            .map_or_else(Vec::new, |s| s.paragraphs.iter().map(|p| (p.clone(), self.state.lesson_live(p))).collect());
        let (mut input, mut nav) = (None, None);
        let rect = pinned(
            ui,
            "lesson_scroll",
            &mut self.state.layout,
            |ui, _| {
                input = LessonPanel.ui(ui, lesson, step, &|p| {
                    filled.iter().find(|(a, _)| a == p).map_or_else(|| p.to_string(), |(_, b)| b.clone())
                });
            },
            |ui, layout| nav = LessonPanel.nav(ui, lesson, step, layout),
        );
        let input = input.or(nav);
        self.state.layout.record("lesson", rect);
        if let Some(input) = input {
            self.lesson_input(input);
        }
    }

    /// What the lesson window or the keys asked for.
    pub(super) fn lesson_input(&mut self, input: LessonInput) {
        match input {
            LessonInput::Goto(k) => self.state.open_lesson_step(k),
            LessonInput::Try(a) => self.perform(a),
            LessonInput::Close => self.state.lesson_step = None,
        }
    }

    /// A lesson step opened since the last frame: the views' own switches
    /// go back to their defaults, as the step's state did.
    pub(super) fn reset_views_for_lesson(&mut self) {
        if self.lesson_seen == self.state.lesson_opened {
            return;
        }
        self.lesson_seen = self.state.lesson_opened;
        self.view.show_frames = false;
        self.view.show_tracker_frame = false;
        self.view.show_initial_trace = false;
        self.view.needs_fit = true;
        self.side.parameters.both_estimators = false;
    }

    /// An outline round each view the open lesson step names, over the
    /// panels but under any window.
    pub(super) fn lesson_outlines(&mut self, ctx: &egui::Context) {
        if self.state.lesson_step.is_none() && self.state.exercises.open.is_none() {
            return;
        }
        let accent = ctx.global_style().visuals.selection.bg_fill;
        let painter = ctx.layer_painter(egui::LayerId::background());
        for name in self.lesson_views() {
            if let Some(r) = self.state.layout.get(&name) {
                let rect = egui::Rect::from_min_size(egui::pos2(r.x, r.y), egui::vec2(r.w, r.h)).shrink(1.5);
                painter.rect_stroke(rect, 4.0, egui::Stroke::new(3.0, accent), egui::StrokeKind::Inside);
            }
        }
    }

    /// A lesson step's *Try it*.
    pub fn perform(&mut self, action: session::LessonAction) {
        use session::LessonAction as A;
        let state = &mut self.state;
        match action {
            A::ShowFrames => self.view.show_frames = true,
            A::Play => state.playing = true,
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
        }
        self.ctx.request_repaint();
    }
}
