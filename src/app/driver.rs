//! What happens each frame besides layout: files picked or dropped arrive,
//! keyboard shortcuts act, the animated run takes its step, and the frame is
//! timed. The app calls `begin_frame`, lays out, then calls `end_frame`.

use std::collections::VecDeque;
use std::sync::mpsc::{channel, Receiver, Sender};

use serde::Serialize;

use super::platform::{self, PickFor, Picked};
use super::session::AppState;

/// Frames kept for the step-frame statistics.
const FRAME_RING: usize = 1000;

/// From this many poses a run spreads each iteration over three frames
/// (`RunPhase`): at 100 000 poses the step, the statistics and the derived
/// spectra each take tens of ms in the browser, and together would block
/// the page for 200 ms and more.
pub const PHASED_RUN_POSES: usize = 10_000;

/// Where a run of a big trial is in its iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
enum RunPhase {
    /// The step and the new D, after the layout (which drew the last
    /// iteration's, cached).
    #[default]
    Step,
    /// The layout computes the new statistics and residuals; the spectra wait.
    Statistics,
    /// The spectra and Fig. 7 are brought up to date before the layout.
    Derived,
}

/// Frame times, for the debug overlay and the JS API (`frame_stats_json`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct FrameStats {
    /// Wall time of `ui` (step + scene + plots) of the last frame, ms.
    pub last_ui_ms: f64,
    /// eframe's whole-frame CPU time of the previous frame, ms.
    pub last_frame_ms: f64,
    pub max_ui_ms: f64,
    pub frames: u64,
    /// Clock time (`performance.now()` on the web) when the first frame began, ms.
    pub first_frame_at_ms: Option<f64>,
    /// `ui` time of each frame that took a calibration step (the last 1000).
    pub step_frames_ms: VecDeque<f64>,
    /// eframe's whole-frame CPU time (ui, tessellation, painting) of those frames.
    pub step_frames_cpu_ms: VecDeque<f64>,
    /// `ui` time and whole-frame CPU time of every frame (the last 1000):
    /// what an animation (the singular-vector explorer) costs.
    pub frames_ms: VecDeque<f64>,
    pub frames_cpu_ms: VecDeque<f64>,
    /// Whether an animated run is in progress.
    pub running: bool,
    /// `ui` time of every frame of an animated run (the last 1000), with
    /// whatever part of an iteration it did.
    pub run_frames_ms: VecDeque<f64>,
}

fn push_capped(v: &mut VecDeque<f64>, x: f64) {
    if v.len() >= FRAME_RING {
        v.pop_front();
    }
    v.push_back(x);
}

/// (median, 90th percentile, max) of a list of times.
pub fn summary(values: &VecDeque<f64>) -> Option<(f64, f64, f64)> {
    let mut v: Vec<f64> = values.iter().copied().collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    Some((at(0.5), at(0.9), v[v.len() - 1]))
}

impl FrameStats {
    /// (median, 90th percentile, max) of the step frames' `ui` time, ms.
    pub fn step_frame_summary(&self) -> Option<(f64, f64, f64)> {
        summary(&self.step_frames_ms)
    }
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|_| "{}".into())
    }
}

pub struct Driver {
    /// Where file pickers and drops send what they read.
    pub tx: Sender<Picked>,
    rx: Receiver<Picked>,
    pub stats: FrameStats,
    /// Whether this frame (and the one before) took a calibration step.
    stepped: bool,
    previous_stepped: bool,
    frame_start_ms: f64,
    phase: RunPhase,
    /// The solver's keys do nothing: a lesson question waits for its answer.
    pub shortcuts_locked: bool,
}

impl Default for Driver {
    fn default() -> Self {
        let (tx, rx) = channel();
        Driver {
            tx,
            rx,
            stats: FrameStats::default(),
            stepped: false,
            previous_stepped: false,
            frame_start_ms: 0.0,
            phase: RunPhase::default(),
            shortcuts_locked: false,
        }
    }
}

impl Driver {
    /// The files picked or dropped since the last frame, for `deliver`.
    pub fn arrived_files(&mut self) -> Vec<Picked> {
        std::iter::from_fn(|| self.rx.try_recv().ok()).collect()
    }

    /// Before layout: timing, shortcuts, the animated run's step.
    /// `cpu_ms` is eframe's CPU time of the previous frame.
    pub fn begin_frame(&mut self, ctx: &egui::Context, state: &mut AppState, cpu_ms: Option<f64>) {
        self.frame_start_ms = platform::now_ms();
        state.layout.clear();
        self.stats.first_frame_at_ms.get_or_insert(self.frame_start_ms);
        // eframe reports a frame's CPU time in the next one.
        if let Some(ms) = cpu_ms.filter(|_| self.stats.frames > 0) {
            push_capped(&mut self.stats.frames_cpu_ms, ms);
            if self.previous_stepped {
                push_capped(&mut self.stats.step_frames_cpu_ms, ms);
            }
        }
        self.stats.last_frame_ms = cpu_ms.unwrap_or(self.stats.last_ui_ms);
        state.refresh_compare();
        if state.advance_lab_cost() {
            ctx.request_repaint();
        }
        platform::take_dropped(ctx, &self.tx);
        self.shortcuts(ctx, state);
        if state.running {
            if state.trial().len() < PHASED_RUN_POSES {
                if state.step() {
                    self.stepped = true;
                } else {
                    state.running = false;
                }
            } else if self.phase == RunPhase::Derived {
                state.derived_held = false;
                state.refresh_derived();
            }
            ctx.request_repaint();
        }
        if !state.running {
            self.phase = RunPhase::Step;
            state.derived_held = false;
        }
    }

    /// After the layout: a big trial's run takes its step here, so that the
    /// frame's layout drew cached data and the next frames bring the rest up
    /// to date.
    pub fn after_layout(&mut self, state: &mut AppState) {
        if !state.running || state.trial().len() < PHASED_RUN_POSES {
            return;
        }
        match self.phase {
            RunPhase::Step => {
                state.derived_held = true;
                if state.step() {
                    // The new D, which the statistics need, while this frame is light.
                    let _ = state.cal.jacobian();
                    self.stepped = true;
                    self.phase = RunPhase::Statistics;
                } else {
                    state.running = false;
                    state.derived_held = false;
                }
            }
            RunPhase::Statistics => self.phase = RunPhase::Derived,
            RunPhase::Derived => self.phase = RunPhase::Step,
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context, state: &mut AppState) {
        if ctx.egui_wants_keyboard_input() || self.shortcuts_locked {
            return;
        }
        let (space, r, back, p) = ctx.input(|i| {
            (
                i.key_pressed(egui::Key::Space),
                i.key_pressed(egui::Key::R),
                i.key_pressed(egui::Key::Backspace),
                i.key_pressed(egui::Key::P),
            )
        });
        if space && !state.running {
            self.stepped |= state.step();
        }
        if r && state.cal.stop_reason().is_none() {
            state.running = true;
        }
        if back {
            state.reset();
        }
        if p {
            state.playback.playing = !state.playback.playing;
        }
    }

    /// Notes a step taken by a widget this frame (the Step button).
    pub fn note_step(&mut self) {
        self.stepped = true;
    }

    /// After layout: the frame's `ui` time.
    pub fn end_frame(&mut self, state: &AppState) {
        let ui_ms = platform::now_ms() - self.frame_start_ms;
        self.stats.last_ui_ms = ui_ms;
        self.stats.max_ui_ms = self.stats.max_ui_ms.max(ui_ms);
        self.stats.frames += 1;
        self.stats.running = state.running;
        self.previous_stepped = std::mem::take(&mut self.stepped);
        push_capped(&mut self.stats.frames_ms, ui_ms);
        if state.running || self.previous_stepped {
            push_capped(&mut self.stats.run_frames_ms, ui_ms);
        }
        if self.previous_stepped {
            push_capped(&mut self.stats.step_frames_ms, ui_ms);
        }
    }

    /// Clears the statistics before a measurement (the first frame's time is kept).
    pub fn reset_stats(&mut self) {
        let first = self.stats.first_frame_at_ms;
        self.stats = FrameStats { first_frame_at_ms: first, ..FrameStats::default() };
    }
}

/// Whether a picked file is the user's own work (a trial, a model, a lab
/// recording): it goes to the user's session, never to the teaching one.
pub fn is_users_file(picked: &Picked) -> bool {
    !matches!(picked.0, PickFor::Compare | PickFor::ClassRecords)
}

/// A picked or dropped file goes where it was picked for: *Open trial…* and
/// drops take a trial or a model, *Open model JSON…* only a model.
pub fn deliver(state: &mut AppState, (purpose, name, bytes): Picked) {
    let bytes = match bytes {
        Ok(bytes) => bytes,
        Err(e) => {
            state.error = Some(e);
            return;
        }
    };
    // A marker file or glove log, dropped or opened, goes to the alignment view.
    let lab = purpose == PickFor::Trial && crate::io::lab::lab_file_kind(&bytes).is_some();
    match purpose {
        PickFor::Lab => {
            let _ = state.add_lab_bytes(&name, bytes);
        }
        PickFor::Trial if lab => {
            let _ = state.add_lab_bytes(&name, bytes);
        }
        PickFor::Trial => {
            let _ = state.load_file(&bytes, &name);
        }
        PickFor::Model => {
            let _ = state.load_model(&bytes, &name);
        }
        PickFor::Compare => {
            let _ = state.compare_with(&bytes, &name, &name);
        }
        // The teaching wing takes these before they come here (`receive_files`).
        PickFor::ClassRecords => {
            state.error = Some(format!("{name}: a class record goes to the teacher view (Class → Teacher view…)"));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples::SAMPLES;

    #[test]
    fn a_file_picked_as_a_model_is_read_as_a_model() {
        let mut state = AppState::new();
        let trial = SAMPLES[1].text.as_bytes().to_vec();
        deliver(&mut state, (PickFor::Model, "trial2.csv".into(), Ok(trial.clone())));
        let e = state.error.clone().expect("a trial is no model");
        assert!(e.contains("trial2.csv"), "{e}");
        assert_eq!(state.trial().len(), AppState::new().trial().len(), "the loaded trial stays");
        deliver(&mut state, (PickFor::Trial, "trial2.csv".into(), Ok(trial)));
        assert_eq!((state.error.as_deref(), state.loaded.label.as_str()), (None, "trial2.csv"));
        let arm = SAMPLES.iter().find_map(|s| s.model).expect("a sample with its own model");
        deliver(&mut state, (PickFor::Model, "arm.json".into(), Ok(arm.as_bytes().to_vec())));
        assert_eq!(state.error, None);
        assert_eq!(state.model().name(), crate::kinematics::Model::from_json(arm).unwrap().name());
    }
}
