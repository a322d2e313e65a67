//! The pose scrubber with play/pause.

use super::panel::Panel;
use super::session::AppState;

#[derive(Default)]
pub struct Timeline;

impl Panel for Timeline {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let n = state.trial().len();
        ui.horizontal(|ui| {
            let label = if state.playback.playing { "Pause" } else { "Play" };
            if ui.button(label).on_hover_text("P").clicked() {
                state.playback.playing = !state.playback.playing;
            }
            let mut pose = state.playback.pose;
            ui.spacing_mut().slider_width = (ui.available_width() - 160.0).max(80.0);
            ui.add(egui::Slider::new(&mut pose, 0..=n.saturating_sub(1)).text("pose"));
            state.playback.pose = pose.min(n.saturating_sub(1));
            let t = state.trial().time.get(state.playback.pose).copied().unwrap_or(0.0);
            ui.monospace(format!("{t:6.2} s"));
        });
        if state.playback.playing && n > 0 {
            state.playback.pose = (state.playback.pose + state.playback.speed) % n;
            ui.ctx().request_repaint();
        }
    }
}
