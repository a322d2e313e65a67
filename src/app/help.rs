//! The help window: keyboard shortcuts and what the view shows.

pub struct HelpWindow {
    pub open: bool,
}

pub const SHORTCUTS: [(&str, &str); 5] = [
    ("Space", "one calibration step"),
    ("R", "run to convergence"),
    ("Backspace", "reset to the initial estimate"),
    ("F", "fit the view to the finger"),
    ("P", "play / pause the trial"),
];

impl HelpWindow {
    pub fn show(&mut self, ctx: &egui::Context) {
        let mut open = self.open;
        egui::Window::new("Help").open(&mut open).resizable(false).show(ctx, |ui| self.ui(ui));
        self.open = open;
    }

    pub fn ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Keyboard shortcuts");
        egui::Grid::new("shortcuts").num_columns(2).striped(true).show(ui, |ui| {
            for (key, what) in SHORTCUTS {
                ui.monospace(key);
                ui.label(what);
                ui.end_row();
            }
        });
        ui.separator();
        ui.heading("Finger view");
        ui.label("Drag to rotate, right-drag or shift-drag to pan, scroll to zoom, double-click to reset.");
        ui.label("On a touch screen: one finger rotates, two fingers pan, a pinch zooms, a tap picks a pose; in the plots a drag pans and a pinch zooms.");
        ui.label("Bones and joints are the current estimate at the current pose. Blue: measured LED; orange: predicted endpoint; pink: their error (colours chosen to stay apart with red-green colour blindness).");
        ui.label("Traces: measured (solid blue), predicted (dashed orange), initial estimate (grey, optional).");
        ui.separator();
        ui.label("Open a CSV or JSON trial with File > Open or by dropping it on the window.");
    }
}
