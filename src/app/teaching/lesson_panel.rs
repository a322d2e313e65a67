//! The lesson panel: the open step's text, *Try it*, Back and Next, pinned
//! at the top of the side panel. The lesson itself (`assets/lesson.md`,
//! parsed) is `lesson.rs`.

use super::lesson::{Lesson, LessonAction};
use crate::app::layout::Layout;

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
/// parts get `with`. Returns its rectangle and that of its scrolling body.
pub fn pinned<T>(
    ui: &mut egui::Ui,
    salt: &str,
    with: &mut T,
    body: impl FnOnce(&mut egui::Ui, &mut T),
    footer: impl FnOnce(&mut egui::Ui, &mut T),
) -> (egui::Rect, egui::Rect) {
    let max_h = (ui.available_height() * 0.45).max(120.0);
    let mut scroll = egui::Rect::NOTHING;
    let frame = egui::Frame::group(ui.style())
        .fill(ui.visuals().faint_bg_color)
        .stroke(egui::Stroke::new(1.5, ui.visuals().selection.bg_fill));
    let r = frame.show(ui, |ui| {
        ui.set_width(ui.available_width());
        scroll = egui::ScrollArea::vertical().id_salt(salt).max_height(max_h).show(ui, |ui| body(ui, with)).inner_rect;
        ui.separator();
        footer(ui, with);
    });
    ui.add_space(4.0);
    (r.response.rect, scroll)
}

/// The lesson window: the open step's text, *Try it*, Back and Next.
pub struct LessonPanel;

/// What the user asked for in the lesson window this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LessonInput {
    Goto(usize),
    Try(LessonAction),
    /// A slider step's slider moved to this value.
    Slide(f64),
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
    /// `share` is the value a slider step shows (`LessonAction::slider`).
    pub fn nav(
        &mut self,
        ui: &mut egui::Ui,
        lesson: &Lesson,
        step: usize,
        layout: &mut Layout,
        share: f64,
    ) -> Option<LessonInput> {
        let n = lesson.steps.len();
        let mut input = None;
        let action = lesson.steps.get(step).and_then(|s| s.action.as_ref());
        if let Some((range, label)) = action.and_then(|(a, label)| a.slider().map(|r| (r, label))) {
            let mut v = share;
            let step_by = (range.end() - range.start()) / 140.0;
            let r = ui.add(egui::Slider::new(&mut v, range).step_by(step_by).text(format!("Try it: {label}")));
            if layout.named("lesson_slider", r).changed() {
                input = Some(LessonInput::Slide(v));
            }
        } else if let Some((action, label)) = action {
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
