//! The pose scrubber with play/pause.

use super::panel::Panel;
use super::session::AppState;

#[derive(Default)]
pub struct Timeline;

impl Panel for Timeline {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let n = state.trial().len();
        ui.horizontal(|ui| {
            let label = if state.playing { "Pause" } else { "Play" };
            if ui.button(label).on_hover_text("P").clicked() {
                state.playing = !state.playing;
            }
            let mut pose = state.pose;
            ui.spacing_mut().slider_width = (ui.available_width() - 160.0).max(80.0);
            ui.add(egui::Slider::new(&mut pose, 0..=n.saturating_sub(1)).text("pose"));
            state.pose = pose.min(n.saturating_sub(1));
            let t = state.trial().time.get(state.pose).copied().unwrap_or(0.0);
            ui.monospace(format!("{t:6.2} s"));
        });
        if state.playing && n > 0 {
            state.pose = (state.pose + state.play_speed) % n;
            ui.ctx().request_repaint();
        }
    }
}
