//! Class mode's views: the Class menu, the window a teacher writes a class
//! link in, the one a student joins with a name, and the teacher view over
//! many students' records. The logic is the teaching wing's (`class.rs`,
//! `teacher.rs`); these only show it and pass the clicks on.

use std::collections::BTreeMap;

use super::teaching::class::{Class, ClassLink};
use super::teaching::teacher::TeacherView;
use super::teaching::{ExerciseRecord, ExerciseSet};
use super::{platform, settings, FingercalApp};

/// What the class windows hold between frames.
#[derive(Debug, Default)]
pub struct ClassWindows {
    pub writer: LinkWriter,
    /// The name typed in the join window, and why a join was refused.
    pub name: String,
    pub join_error: Option<String>,
}

/// The teacher's draft of a class link.
#[derive(Debug, Default)]
pub struct LinkWriter {
    pub open: bool,
    pub code: String,
    pub due: String,
    pub first_counts: bool,
    /// Exercise ids in the class's order.
    pub set: Vec<String>,
}

impl LinkWriter {
    /// The link as written, or why it is not one yet.
    pub fn link(&self) -> Result<ClassLink, String> {
        ClassLink::new(&self.code, &self.set, Some(&self.due), self.first_counts)
    }

    pub fn ui(&mut self, ui: &mut egui::Ui, layout: &mut super::layout::Layout) -> Option<ClassLink> {
        let mut try_here = None;
        egui::Grid::new("class_link_grid").num_columns(2).show(ui, |ui| {
            ui.label("Class code");
            layout.named("class_code", ui.text_edit_singleline(&mut self.code));
            ui.end_row();
            ui.label("Due (YYYY-MM-DD)");
            layout.named("class_due", ui.text_edit_singleline(&mut self.due));
            ui.end_row();
        });
        let r = ui.checkbox(&mut self.first_counts, "First answer counts");
        layout.named("class_first", r);
        ui.label(egui::RichText::new("Tick the exercises in the order the class should meet them.").small());
        let set = ExerciseSet::builtin();
        let list = egui::ScrollArea::vertical().max_height(220.0).id_salt("class_set").show(ui, |ui| {
            for (k, e) in set.exercises.iter().enumerate() {
                let at = self.set.iter().position(|id| *id == e.id);
                let mut on = at.is_some();
                let label = match at {
                    Some(a) => format!("{}. {}", a + 1, e.title),
                    None => e.title.clone(),
                };
                if layout.named(format!("class_pick_{}", k + 1), ui.checkbox(&mut on, label)).changed() {
                    match at {
                        Some(a) => drop(self.set.remove(a)),
                        None => self.set.push(e.id.clone()),
                    }
                }
            }
        });
        layout.record("class_set", list.inner_rect);
        ui.separator();
        match self.link() {
            Ok(link) => {
                let text = format!("{}#{}", platform::page_address(), link.to_hash());
                ui.add(egui::Label::new(egui::RichText::new(&text).monospace()).wrap());
                ui.horizontal(|ui| {
                    if layout.named("class_copy", ui.button("Copy link")).clicked() {
                        ui.ctx().copy_text(text.clone());
                    }
                    if layout.named("class_try", ui.button("Open it here")).clicked() {
                        try_here = Some(link.clone());
                    }
                });
            }
            Err(e) => {
                ui.colored_label(ui.visuals().warn_fg_color, e);
            }
        }
        try_here
    }
}

/// The teacher view: the files, the per-exercise and per-student tables.
pub struct TeacherPanel;

/// What the teacher asked for this frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TeacherInput {
    Open,
    ExportCsv,
    Clear,
}

impl TeacherPanel {
    pub fn ui(
        &self,
        ui: &mut egui::Ui,
        view: &TeacherView,
        layout: &mut super::layout::Layout,
    ) -> Option<TeacherInput> {
        let mut input = None;
        ui.horizontal(|ui| {
            if layout.named("teacher_open_files", ui.button("Open records…")).clicked() {
                input = Some(TeacherInput::Open);
            }
            let any = !view.loaded.is_empty();
            if layout.named("teacher_csv", ui.add_enabled(any, egui::Button::new("Export CSV…"))).clicked() {
                input = Some(TeacherInput::ExportCsv);
            }
            if ui.add_enabled(any || !view.errors.is_empty(), egui::Button::new("Clear")).clicked() {
                input = Some(TeacherInput::Clear);
            }
        });
        if view.loaded.is_empty() {
            ui.label("Drop students' class records here (the JSON files they export), or open them.");
        }
        for e in &view.errors {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        let students = view.student_rows();
        if !students.is_empty() {
            ui.add_space(6.0);
            ui.label(egui::RichText::new("Students").strong());
            egui::Grid::new("teacher_students").striped(true).num_columns(3).show(ui, |ui| {
                for s in &students {
                    ui.label(&s.student);
                    ui.label(format!("{} of {}", s.score, s.out_of));
                    if s.flags.is_empty() {
                        ui.label("");
                    } else {
                        ui.colored_label(ui.visuals().warn_fg_color, s.flags.join("; "));
                    }
                    ui.end_row();
                }
            });
        }
        let rows = view.exercise_rows();
        if !rows.is_empty() {
            ui.add_space(6.0);
            ui.label(egui::RichText::new("Exercises").strong());
            egui::Grid::new("teacher_exercises").striped(true).num_columns(5).show(ui, |ui| {
                for h in ["Exercise", "Right at first try", "Hints", "Revealed", "Wrong answers, most common first"] {
                    ui.label(egui::RichText::new(h).small());
                }
                ui.end_row();
                for r in &rows {
                    ui.label(&r.title);
                    ui.label(format!("{} of {} ({:.0} %)", r.first_try_right, r.answered, 100.0 * r.first_try_share));
                    ui.label(r.hinted.to_string());
                    ui.label(r.revealed_first.to_string());
                    let wrong: Vec<String> = r.wrong_answers.iter().take(3).map(|(a, n)| format!("{a} ×{n}")).collect();
                    ui.label(if wrong.is_empty() { "—".into() } else { wrong.join(", ") });
                    ui.end_row();
                }
            });
        }
        input
    }
}

/// The storage key of a class's records: one per class and student, so
/// that joining another class loses nothing.
fn store_key(class: &Class) -> String {
    format!("class-{}-{:016x}", class.link.code, class.seed)
}

impl FingercalApp {
    /// The Class menu: join, export, leave, write a link, the teacher view.
    pub(super) fn class_menu(&mut self, ui: &mut egui::Ui) {
        let title = match &self.teaching.class {
            Some(c) => format!("Class {}", c.link.code),
            None => "Class".to_string(),
        };
        let r = ui.menu_button(title, |ui| {
            if let Some(c) = self.teaching.class.clone() {
                let score = self.teaching.class_score().unwrap_or(0);
                ui.label(format!("{} · score {score} of {}", c.student, c.link.set.len()));
                if self.state.layout.named("class_export", ui.button("Export my record…")).clicked() {
                    if let Some(json) = self.teaching.class_record_json(&platform::now_utc()) {
                        platform::save_text(&c.file_name(), json);
                    }
                    ui.close();
                }
                if self.state.layout.named("class_leave", ui.button("Leave the class")).clicked() {
                    self.teaching.leave_class(&mut self.state);
                    settings::write("class", "");
                    ui.close();
                }
                ui.separator();
            }
            if self.state.layout.named("class_write", ui.button("Write a class link…")).clicked() {
                self.class_windows.writer.open = true;
                ui.close();
            }
            if self.state.layout.named("teacher_open", ui.button("Teacher view…")).clicked() {
                self.teaching.teacher.open = true;
                ui.close();
            }
        });
        self.state.layout.record("class_menu", r.response.rect);
    }

    /// Joins the class of the open invitation as the name typed; the
    /// class's first exercise opens.
    pub fn join_class(&mut self, name: &str) -> Result<(), String> {
        let link = self.teaching.class_invite.clone().ok_or("no class link is open")?;
        let kept = Class::join(link.clone(), name)
            .ok()
            .and_then(|c| settings::read(&store_key(&c)))
            .and_then(|t| serde_json::from_str::<BTreeMap<String, ExerciseRecord>>(&t).ok());
        self.save_exercise_records();
        self.teaching.join_class(&mut self.state, link, name, kept)?;
        self.save_exercise_records();
        if let Some(&k) = self.teaching.exercise_order().first() {
            self.exercise_input(super::teaching::question_panel::ExerciseInput::Goto(k));
        }
        Ok(())
    }

    /// The class joined last time, with its records (the page was reloaded).
    pub(super) fn remember_class(&mut self) {
        let Some(class) = settings::read("class").and_then(|t| serde_json::from_str::<Class>(&t).ok()) else {
            return;
        };
        let kept = settings::read(&store_key(&class)).and_then(|t| serde_json::from_str(&t).ok());
        let _ = self.teaching.join_class(&mut self.state, class.link, &class.student, kept);
    }

    /// Saves the class's records under their own key (`save_exercise_records`).
    pub(super) fn save_class_records(&mut self) {
        if let Some(c) = &self.teaching.class {
            settings::write("class", &serde_json::to_string(c).unwrap_or_default());
            settings::write(&store_key(c), &self.teaching.exercises.records_json());
        }
    }

    /// The class windows: the link writer, the join window, the teacher view.
    pub(super) fn show_class_windows(&mut self, ctx: &egui::Context) {
        let mut open = self.class_windows.writer.open;
        let mut try_here = None;
        let layout = &mut self.state.layout;
        let writer = &mut self.class_windows.writer;
        let shown = egui::Window::new("Write a class link")
            .open(&mut open)
            .default_width(420.0)
            .show(ctx, |ui| try_here = writer.ui(ui, layout));
        if let Some(r) = shown {
            self.state.layout.record("class_link_window", r.response.rect);
        }
        self.class_windows.writer.open = open;
        if let Some(link) = try_here {
            self.teaching.class_invite = Some(link);
        }
        self.show_join_window(ctx);
        self.show_teacher_view(ctx);
    }

    fn show_join_window(&mut self, ctx: &egui::Context) {
        let Some(link) = self.teaching.class_invite.clone() else { return };
        let (mut join, mut later) = (false, false);
        let w = &mut self.class_windows;
        let layout = &mut self.state.layout;
        let shown = egui::Window::new(format!("Join class {}", link.code))
            .collapsible(false)
            .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
            .show(ctx, |ui| {
                let mut about = format!("{} exercises", link.set.len());
                if let Some(d) = &link.due {
                    about.push_str(&format!(", due {d}"));
                }
                if link.first_counts {
                    about.push_str("; only your first answer to each counts");
                }
                ui.label(about + ".");
                ui.label("Your name gives you your own simulated trials: your numbers are not your neighbour's.");
                let r = layout.named("class_name", ui.text_edit_singleline(&mut w.name));
                join = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
                ui.horizontal(|ui| {
                    join |= layout.named("class_join", ui.button("Join")).clicked();
                    later = layout.named("class_later", ui.button("Not now")).clicked();
                });
                if let Some(e) = &w.join_error {
                    ui.colored_label(ui.visuals().error_fg_color, e);
                }
            });
        if let Some(r) = shown {
            self.state.layout.record("class_join_window", r.response.rect);
        }
        if join {
            let name = self.class_windows.name.clone();
            self.class_windows.join_error = self.join_class(&name).err();
        }
        if later {
            self.teaching.class_invite = None;
        }
    }

    fn show_teacher_view(&mut self, ctx: &egui::Context) {
        let mut open = self.teaching.teacher.open;
        if !open {
            return;
        }
        let mut input = None;
        let (view, layout) = (&self.teaching.teacher, &mut self.state.layout);
        let shown =
            egui::Window::new("Teacher view").open(&mut open).default_width(640.0).vscroll(true).show(ctx, |ui| {
                input = TeacherPanel.ui(ui, view, layout);
            });
        if let Some(r) = shown {
            self.state.layout.record("teacher_window", r.response.rect);
        }
        self.teaching.teacher.open = open;
        match input {
            Some(TeacherInput::Open) => {
                platform::pick_file(self.driver.tx.clone(), ctx.clone(), platform::PickFor::ClassRecords)
            }
            Some(TeacherInput::ExportCsv) => platform::save_text("fingercal-class.csv", self.teaching.teacher.to_csv()),
            Some(TeacherInput::Clear) => self.teaching.teacher.clear(),
            None => {}
        }
    }
}
