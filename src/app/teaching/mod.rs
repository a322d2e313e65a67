//! The teaching wing: the lesson (`assets/lesson.md`), the exercises
//! (`assets/exercises.md`), their setups and checks, the student's records,
//! their JS API and their two panels. It runs on a session of its own:
//! opening a lesson step or an exercise parks the user's session and shows
//! a fresh one, and closing brings the user's back exactly as it was
//! (DESIGN §8). The session knows nothing of it.

mod api;
mod asking;
mod blocks;
mod checks;
pub mod class;
mod exercises;
mod found;
mod lesson;
pub mod lesson_panel;
mod live;
mod progress;
pub mod question_panel;
mod scene;
mod setup;
pub mod teacher;
mod worked;

pub use asking::LessonQuestions;
pub use exercises::{AnswerKind, Check, Exercise, ExerciseSet};
pub use lesson::{Lesson, LessonAction};
pub use live::lesson_live;
pub use progress::{Answer, ExerciseProgress, ExerciseRecord, Outcome};
pub use scene::{apply_setup, set_initial_value};

use crate::app::session::{AppState, UrlState};

/// The lesson and the exercises: which is open, the student's progress,
/// and the session that is not on screen.
#[derive(Default)]
pub struct Teaching {
    /// The open lesson step (0-based).
    pub step: Option<usize>,
    /// Set when a step or an exercise opens: the side panel brings the
    /// views it names into sight once.
    pub focus: bool,
    /// Counts the steps and exercises opened and the switches between the
    /// two sessions: the app resets its views' own switches when it changes.
    pub opened: u64,
    /// The open exercise, the draft answer and the records.
    pub exercises: ExerciseProgress,
    /// The lesson's questions and the student's replies.
    pub questions: LessonQuestions,
    /// The class joined (class mode), and a class link opened but not yet joined.
    pub class: Option<class::Class>,
    pub class_invite: Option<class::ClassLink>,
    /// The student's own records while a class's are in use.
    personal_records: Option<std::collections::BTreeMap<String, ExerciseRecord>>,
    /// The teacher view: students' records read.
    pub teacher: teacher::TeacherView,
    /// The session off screen: the user's while the teaching session is
    /// shown, the teaching one while the user's is.
    parked: Option<Box<AppState>>,
    /// Whether the teaching session is the one on screen.
    shown: bool,
}

/// Swaps two sessions; the layout (the page's, not a session's) stays on screen.
fn swap_sessions(screen: &mut AppState, other: &mut AppState) {
    std::mem::swap(screen, other);
    std::mem::swap(&mut screen.layout, &mut other.layout);
}

impl Teaching {
    /// A lesson step or an exercise is open (on screen or not).
    pub fn is_open(&self) -> bool {
        self.step.is_some() || self.exercises.open.is_some()
    }

    /// The teaching session is the one on screen.
    pub fn is_shown(&self) -> bool {
        self.shown
    }

    /// The user's own session when it is parked (the teaching one is shown).
    pub fn users_session(&self) -> Option<&AppState> {
        self.parked.as_deref().filter(|_| self.shown)
    }

    /// Whether the banner has something to offer: the user has work of
    /// their own beside the teaching session (a fresh app has none).
    pub fn has_users_work(&self, state: &AppState) -> bool {
        match (&self.parked, self.shown) {
            (Some(user), true) => !user.is_fresh(),
            (Some(_), false) => !state.is_fresh(),
            (None, _) => false,
        }
    }

    /// A fresh teaching session on screen, the user's parked (kept as it is).
    fn fresh_session(&mut self, state: &mut AppState) {
        if self.shown {
            let layout = std::mem::take(&mut state.layout);
            *state = AppState::new();
            state.layout = layout;
        } else {
            let mut fresh = Box::new(AppState::new());
            swap_sessions(state, &mut fresh);
            // `fresh` now holds the user's session; a teaching session parked
            // beside it (the user's was on screen) is dropped.
            self.parked = Some(fresh);
            self.shown = true;
        }
        let records = std::mem::take(&mut self.exercises.records);
        let dirty = self.exercises.dirty;
        self.exercises = ExerciseProgress { records, dirty, ..ExerciseProgress::default() };
        self.step = None;
        self.opened += 1;
        self.focus = true;
    }

    /// Closes the lesson or the exercise: the user's session comes back on
    /// screen as it was left.
    pub fn close(&mut self, state: &mut AppState) {
        if let Some(mut other) = self.parked.take() {
            if self.shown {
                swap_sessions(state, &mut other);
            }
            self.opened += 1;
        }
        self.shown = false;
        self.step = None;
        self.exercises.open = None;
        self.exercises.summary_open = false;
    }

    /// The banner's one click: the other session on screen.
    pub fn switch(&mut self, state: &mut AppState) {
        if let Some(other) = self.parked.as_mut() {
            swap_sessions(state, other);
            self.shown = !self.shown;
            self.opened += 1;
            self.focus = self.shown;
        }
    }

    /// Opens lesson step k (0-based) in the state its `state:` line
    /// declares, on a fresh teaching session: what the student did in
    /// another step is gone, so a step is the same however it is reached
    /// (Next, Back, the menu, a key or a link). The student's clicks inside
    /// the step stay until another step opens.
    pub fn open_lesson_step(&mut self, state: &mut AppState, k: usize) {
        let Some(step) = Lesson::builtin().steps.get(k) else { return };
        self.fresh_session(state);
        if let Err(e) = apply_setup(state, &step.state) {
            state.error = Some(format!("lesson step {}: state: {e}", k + 1));
        }
        self.step = Some(k);
        self.begin_question();
    }

    /// Opens exercise k (0-based) in its starting state, on a fresh
    /// teaching session as a lesson step does; the records stay.
    pub fn open_exercise_at(&mut self, state: &mut AppState, k: usize) -> Result<(), String> {
        let ex = ExerciseSet::builtin().exercises.get(k).ok_or(format!("no exercise {}", k + 1))?;
        self.fresh_session(state);
        let result =
            apply_setup(state, &self.setup_for(&ex.state)).map_err(|e| format!("exercise `{}`: state: {e}", ex.id));
        self.exercises.open = Some(k);
        if let Err(e) = &result {
            state.error = Some(e.clone());
        }
        result
    }

    /// The state a link reproduces (the page's hash): the session on
    /// screen, with the lesson step or exercise while the teaching session
    /// is that one.
    pub fn url_state(&self, state: &AppState) -> UrlState {
        let mut url = state.url_state();
        if self.shown {
            url.lesson = self.step.map(|s| s + 1);
            url.exercise = self.exercises.open.map(|k| k + 1);
        }
        url.class = self.class.as_ref().map(|c| &c.link).or(self.class_invite.as_ref()).map(|l| l.to_hash());
        url
    }

    /// Applies a link's state (see `UrlState`): a lesson step or exercise
    /// first opens in its own state, and the link's other keys apply on
    /// top. Bad values are shown as the app's error and returned.
    pub fn apply_url_state(&mut self, state: &mut AppState, text: &str) -> Vec<String> {
        self.apply_url(state, text, false)
    }

    /// As `apply_url_state`, for a whole link (the page's hash). While the
    /// teaching session is on screen, a link without a lesson step or
    /// exercise closes it and brings the user's session back, untouched by
    /// the link's other keys; while the user's own session is on screen,
    /// the link applies to it and a parked lesson stays, as the banner offers.
    pub fn apply_url_state_complete(&mut self, state: &mut AppState, text: &str) -> Vec<String> {
        self.apply_url(state, text, true)
    }

    fn apply_url(&mut self, state: &mut AppState, text: &str, complete: bool) -> Vec<String> {
        let (url, mut bad) = UrlState::parse(text);
        match class::ClassLink::parse(text) {
            Some(Ok(link)) if self.class.as_ref().map(|c| &c.link) != Some(&link) => self.class_invite = Some(link),
            Some(Err(e)) => bad.push(e),
            _ => {}
        }
        if complete && url.lesson.is_none() && url.exercise.is_none() && self.shown {
            self.close(state);
            show(state, &bad);
            return bad;
        }
        let steps = Lesson::builtin().steps.len();
        match url.lesson {
            Some(step) if (1..=steps).contains(&step) => self.open_lesson_step(state, step - 1),
            Some(step) => {
                bad.push(format!("`lesson={step}` in the link: the lesson has steps 1 to {steps}; the default is kept"))
            }
            None => {}
        }
        let exercises = ExerciseSet::builtin().exercises.len();
        match url.exercise {
            Some(k) if (1..=exercises).contains(&k) && !(self.shown && self.exercises.open == Some(k - 1)) => {
                if let Err(e) = self.open_exercise_at(state, k - 1) {
                    bad.push(e);
                }
            }
            Some(k) if !(1..=exercises).contains(&k) => bad
                .push(format!("`exercise={k}` in the link: there are exercises 1 to {exercises}; the default is kept")),
            _ => {}
        }
        bad.extend(state.apply_url(&url, complete));
        show(state, &bad);
        bad
    }

    /// Poses clicked on screen this frame: while a poses exercise waits for
    /// its answer each goes into the draft (a second click takes it out).
    pub fn take_clicked_poses(&mut self, state: &mut AppState) {
        let clicked = std::mem::take(&mut state.clicked_poses);
        let picking = self.shown && self.judged().is_some_and(|e| e.kind == AnswerKind::Poses);
        if !picking || self.exercises.revealed {
            return;
        }
        let draft = &mut self.exercises.draft.poses;
        for p in clicked {
            match draft.iter().position(|&q| q == p) {
                Some(i) => {
                    draft.remove(i);
                }
                None => draft.push(p),
            }
        }
    }
}

/// Bad values of a link are the app's error.
fn show(state: &mut AppState, bad: &[String]) {
    if !bad.is_empty() {
        state.error = Some(bad.join("\n"));
    }
}
