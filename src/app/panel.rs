//! The one signature every panel has, as egui's demo `View` trait: a panel is
//! a struct that draws itself into a `Ui` from the app state.

use super::session::AppState;

pub trait Panel {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState);
}
