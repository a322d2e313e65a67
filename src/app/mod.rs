//! The visualiser: an eframe app that lays out the panels and nothing else.
//! It owns one `AppState` (one `Calibration`); every panel reads it each frame.

mod class_window;
mod classroom;
mod correlation_view;
mod driver;
mod explorer;
mod finger_scene;
mod finger_view;
mod fit_check;
mod fit_summary;
mod fonts;
#[cfg(not(target_arch = "wasm32"))]
mod headless;
mod help;
mod lab_window;
mod layout;
mod level_of_detail;
mod menu;
mod montecarlo_panel;
pub mod palette;
mod panel;
mod parameter_table;
mod platform;
mod plots;
mod reduction_log;
mod select_panel;
mod session;
mod settings;
mod simulate_panel;
mod solver_controls;
mod teaching;
mod timeline;
mod trial_loader;
mod widgets;

pub use driver::{summary, Driver, FrameStats};
pub use finger_scene::JacobianArrow;
pub use finger_view::FingerView;
#[cfg(not(target_arch = "wasm32"))]
pub use headless::{check_adapter, harness, render_screenshot, render_state_screenshot, Steps};
pub use help::{HelpWindow, SHORTCUTS};
pub use layout::{Layout, NamedRect};
pub use panel::Panel;
pub use platform::{now_ms, now_utc, PickFor};
pub use session::{
    AppState, CompareTrial, Derived, Explorer, Ghost, MonteCarloSettings, MonteCarloState, SimulateSettings,
    SimulatedMotion, SingularVector, SvSet, UrlState,
};
pub use teaching::{
    apply_setup, lesson_live, Answer, AnswerKind, Check, Exercise, ExerciseProgress, ExerciseRecord, ExerciseSet,
    Lesson, LessonAction, Outcome, Teaching,
};
pub use teaching::{class, teacher};

use correlation_view::CorrelationView;
use fit_check::{CompareWindow, FitCheck};
use fit_summary::FitSummary;
use parameter_table::ParameterTable;
use plots::PlotGrid;
use reduction_log::ReductionLog;
use select_panel::SelectPanel;
use simulate_panel::SimulatePanel;
use solver_controls::SolverControls;
use timeline::Timeline;
use trial_loader::TrialLoader;

/// The side panel's panels, top to bottom.
struct SidePanels {
    loader: TrialLoader,
    simulate: SimulatePanel,
    select: SelectPanel,
    solver: SolverControls,
    fit: FitSummary,
    check: FitCheck,
    reduction: ReductionLog,
    parameters: ParameterTable,
    correlation: CorrelationView,
}

impl SidePanels {
    fn new(tx: std::sync::mpsc::Sender<platform::Picked>) -> SidePanels {
        SidePanels {
            loader: TrialLoader { tx: tx.clone() },
            simulate: SimulatePanel,
            select: SelectPanel,
            solver: SolverControls::default(),
            fit: FitSummary::default(),
            check: FitCheck::new(tx.clone()),
            reduction: ReductionLog,
            parameters: ParameterTable::default(),
            correlation: CorrelationView,
        }
    }
}

impl Panel for SidePanels {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.heading("Data");
        self.loader.ui(ui, state);
        ui.collapsing("Simulate a trial", |ui| self.simulate.ui(ui, state));
        let r = ui.toggle_value(&mut state.montecarlo.open, "Monte Carlo…");
        state.layout.named("mc_open", r).on_hover_text("many simulated trials: how robust is the calibration?");
        let r = egui::CollapsingHeader::new("Select poses (experiment design)")
            .id_salt("select_poses")
            .show(ui, |ui| self.select.ui(ui, state));
        state.layout.record("select_header", r.header_response.rect);
        ui.separator();
        ui.heading("Calibration");
        self.solver.ui(ui, state);
        self.fit.ui(ui, state);
        ui.separator();
        // Collapsed by default so that Table 3 stays in view; the header says
        // what is inside.
        let r = egui::CollapsingHeader::new(egui::RichText::new(fit_check::headline(state)).strong())
            .id_salt("fit_check")
            .show(ui, |ui| self.check.ui(ui, state));
        state.layout.record("fit_check_header", r.header_response.rect);
        ui.separator();
        self.reduction.ui(ui, state);
        ui.separator();
        self.parameters.ui(ui, state);
        ui.collapsing("Correlation of the estimates", |ui| self.correlation.ui(ui, state));
    }
}

/// The app's windows over the views, each holding one panel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum AppWindow {
    Compare,
    MonteCarlo,
    Lab,
}

impl AppWindow {
    /// Its layout name.
    fn name(self) -> &'static str {
        match self {
            AppWindow::Compare => "compare_window",
            AppWindow::MonteCarlo => "montecarlo_window",
            AppWindow::Lab => "lab_window",
        }
    }

    fn title(self, state: &AppState) -> String {
        match self {
            AppWindow::Compare => format!("Compare with {}", state.compare.as_ref().map_or("", |c| c.label.as_str())),
            AppWindow::MonteCarlo => "Monte Carlo (section 3.6)".into(),
            AppWindow::Lab => "From the lab: markers and glove aligned".into(),
        }
    }

    fn is_open(self, state: &AppState) -> bool {
        match self {
            AppWindow::Compare => state.compare.as_ref().is_some_and(|c| c.open),
            AppWindow::MonteCarlo => state.montecarlo.open,
            AppWindow::Lab => state.lab.open,
        }
    }

    fn set_open(self, state: &mut AppState, open: bool) {
        match self {
            AppWindow::Compare => {
                if let Some(c) = state.compare.as_mut() {
                    c.open = open;
                }
            }
            AppWindow::MonteCarlo => state.montecarlo.open = open,
            AppWindow::Lab => state.lab.open = open,
        }
    }

    /// Where it first opens: the comparison at the right, the others beside the side panel.
    fn position(self, screen: egui::Rect) -> [f32; 2] {
        match self {
            AppWindow::Compare => [screen.right() - 470.0, 40.0],
            _ => [screen.left() + 440.0, 40.0],
        }
    }

    fn width(self) -> f32 {
        match self {
            AppWindow::Compare => 440.0,
            AppWindow::MonteCarlo => 460.0,
            AppWindow::Lab => 520.0,
        }
    }
}

pub struct FingercalApp {
    /// The session on screen: the user's, or the teaching wing's while a
    /// lesson step or an exercise shows (the other one is parked in `teaching`).
    pub state: AppState,
    pub teaching: Teaching,
    pub view: FingerView,
    pub help: HelpWindow,
    pub driver: Driver,
    plots: PlotGrid,
    timeline: Timeline,
    compare_window: CompareWindow,
    montecarlo: montecarlo_panel::MonteCarloPanel,
    lab_window: lab_window::LabWindow,
    explorer: explorer::ExplorerPanel,
    side: SidePanels,
    pub dark: bool,
    pub debug_overlay: bool,
    pub ctx: egui::Context,
    /// The graphics backend in use ("vulkan", "gl", "webgpu", ...).
    pub backend: String,
    /// The settings last saved, when this app remembers them (not in tests).
    settings: Option<settings::Settings>,
    /// The page hash last seen or written (the browser).
    hash: Option<String>,
    /// `Teaching::opened` and which session was on screen when the views
    /// last followed the teaching wing.
    teaching_seen: (u64, bool),
    /// The user's view switches while the teaching session is on screen.
    users_views: Option<classroom::UsersViews>,
    /// A menu or popup was open at the end of the last pass: Escape then
    /// closes it, not the lesson.
    popup_was_open: bool,
    /// Exercise records are saved (a real session, not a test or a render).
    persist_exercises: bool,
    /// The class link writer and the join window's name.
    class_windows: class_window::ClassWindows,
}

impl FingercalApp {
    pub fn new(cc: &eframe::CreationContext<'_>) -> FingercalApp {
        let backend = cc
            .wgpu_render_state
            .as_ref()
            .map_or("none".to_string(), |rs| rs.adapter.get_info().backend.to_str().to_string());
        let has_renderer = match &cc.wgpu_render_state {
            Some(rs) => {
                crate::render::install(rs);
                true
            }
            None => false,
        };
        cc.egui_ctx.set_fonts(fonts::definitions());
        cc.egui_ctx.set_theme(egui::Theme::Dark);
        tolerate_slow_frames(&cc.egui_ctx);
        let driver = Driver::default();
        let side = SidePanels::new(driver.tx.clone());
        let lab_window = lab_window::LabWindow::new(driver.tx.clone());
        FingercalApp {
            state: AppState::new(),
            teaching: Teaching::default(),
            view: FingerView::new(has_renderer),
            help: HelpWindow { open: false },
            driver,
            plots: PlotGrid::default(),
            timeline: Timeline,
            compare_window: CompareWindow,
            montecarlo: montecarlo_panel::MonteCarloPanel,
            lab_window,
            explorer: explorer::ExplorerPanel::default(),
            side,
            dark: true,
            debug_overlay: false,
            ctx: cc.egui_ctx.clone(),
            backend,
            settings: None,
            hash: None,
            teaching_seen: (0, false),
            users_views: None,
            popup_was_open: false,
            persist_exercises: false,
            class_windows: class_window::ClassWindows::default(),
        }
    }

    /// The finger view's camera, `{yaw, pitch, distance, target}`, and where
    /// 20 poses spread over the trial are drawn, `poses: [[p, x, y]]` in
    /// page points (the JS API, for the touch test).
    pub fn camera_json(&self) -> String {
        let c = &self.view.camera;
        let m = self.state.trial().len();
        let poses: Vec<[f32; 3]> = match self.state.layout.get("finger_view") {
            Some(r) => {
                let rect = egui::Rect::from_min_size(egui::pos2(r.x, r.y), egui::vec2(r.w, r.h));
                (0..20)
                    .map(|k| k * m / 20)
                    .filter_map(|p| self.view.screen_position(&self.state, rect, p).map(|q| [p as f32, q.x, q.y]))
                    .filter(|[_, x, y]| rect.contains(egui::pos2(*x, *y)))
                    .collect()
            }
            None => Vec::new(),
        };
        let target = [c.target.x, c.target.y, c.target.z];
        serde_json::json!({"yaw": c.yaw, "pitch": c.pitch, "distance": c.distance, "target": target, "poses": poses})
            .to_string()
    }

    /// The theme and UI zoom in force: {"dark", "zoom"} (the JS API).
    pub fn settings_json(&self) -> String {
        settings::Settings { dark: self.dark, zoom: self.ctx.zoom_factor() }.to_json()
    }

    /// Restores the theme and zoom of the last session and keeps saving them.
    pub fn remember_settings(&mut self) {
        let s = settings::Settings::load().unwrap_or_default();
        self.dark = s.dark;
        self.ctx.set_theme(if s.dark { egui::Theme::Dark } else { egui::Theme::Light });
        self.ctx.set_zoom_factor(s.zoom);
        self.settings = Some(s);
    }

    /// Keeps the page's hash and the state in step: a hash opened or edited
    /// by the user is applied, and every change of the state is written back
    /// (replaceState: no reload, no history entry).
    fn sync_hash(&mut self) {
        let Some(h) = platform::location_hash() else { return };
        if self.hash.as_deref() != Some(h.as_str()) && !h.is_empty() {
            // Opened or edited by the user: what the link leaves out is closed.
            self.teaching.apply_url_state_complete(&mut self.state, &h);
        }
        let now = self.teaching.url_state(&self.state).to_hash();
        if now != h {
            platform::replace_hash(&now);
        }
        // What the page holds now, not what was asked for: a refused
        // replaceState (browsers rate-limit it) must not read as an edit.
        self.hash = platform::location_hash();
    }

    /// Loads trial text (the JS API and drops); on error the state is unchanged.
    pub fn load_trial(&mut self, bytes: &[u8], name: &str) -> Result<(), String> {
        let r = self.state.load_trial(bytes, name);
        self.ctx.request_repaint();
        r
    }

    /// The whole UI for one frame: the driver's work, the layout, then the
    /// chores that follow what the frame did.
    /// `cpu_ms` is eframe's time for the previous frame.
    pub fn frame(&mut self, ui: &mut egui::Ui, cpu_ms: Option<f64>) {
        let ctx = ui.ctx().clone();
        self.receive_files();
        self.driver.begin_frame(&ctx, &mut self.state, cpu_ms);
        self.follow_teaching();
        self.teaching_keys(&ctx);
        // A lesson question locks what would show its answer (widgets::veil).
        let predicting = self.predicting();
        self.driver.shortcuts_locked = predicting;
        let iterations = self.state.cal.iterations();
        egui::Panel::top("menu").show(ui, |ui| self.menu(ui));
        self.side_panel(ui);
        // A portrait screen gives the plots more of its height.
        let screen = ctx.content_rect();
        let plots_h = if screen.height() > screen.width() { 0.42 * screen.height() } else { 340.0 };
        egui::Panel::bottom("plots").resizable(true).default_size(plots_h).show(ui, |ui| {
            if predicting {
                let r = widgets::veil(ui);
                self.state.layout.record("veil_plots", r);
            } else {
                self.plots.ui(ui, &mut self.state);
            }
        });
        egui::CentralPanel::default().show(ui, |ui| {
            if self.state.explorer.selected.is_some() && !predicting {
                let r = egui::Panel::right("explorer").resizable(true).default_size(270.0).show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| self.explorer.ui(ui, &mut self.state));
                });
                self.state.layout.record("explorer", r.response.rect);
            }
            egui::Panel::bottom("timeline").show(ui, |ui| {
                ui.add_enabled_ui(!predicting, |ui| self.timeline.ui(ui, &mut self.state));
            });
            egui::CentralPanel::default().show(ui, |ui| self.view.ui(ui, &mut self.state));
        });
        self.help.show(&ctx);
        self.lesson_outlines(&ctx);
        for w in [AppWindow::Compare, AppWindow::MonteCarlo, AppWindow::Lab].into_iter().filter(|_| !predicting) {
            self.show_window(&ctx, w);
        }
        self.show_exercise_summary(&ctx);
        self.show_class_windows(&ctx);
        self.frame_time_overlay(&ctx);
        self.end_frame(&ctx, iterations);
        self.teaching_end_frame();
    }

    /// The side panel: the open lesson step above the data and calibration panels.
    fn side_panel(&mut self, ui: &mut egui::Ui) {
        let focus = self.lesson_views();
        // 430 points, less on a narrow screen (also after a resize, a
        // tablet turned to portrait), so that the views keep room.
        let screen = ui.ctx().content_rect().width();
        // A portrait tablet's 768 points get 42 %, so that the parameter
        // table's standard errors stay whole (the finger view keeps 440).
        let share = if screen < 800.0 { 0.42 } else { 0.4 };
        let width = (share * screen).clamp(300.0, 430.0);
        let max = (0.42 * screen).max(300.0);
        let side = egui::Panel::left("side").resizable(true).default_size(width).max_size(max);
        let shown = side.show(ui, |ui| {
            // The lesson sits above the panels it talks about, never over a view.
            self.teaching_section(ui);
            if self.predicting() {
                let r = widgets::veil(ui);
                self.state.layout.record("veil_side", r);
                return;
            }
            // Both ways, so that wide content scrolls instead of widening the panel.
            egui::ScrollArea::both().id_salt("side_scroll").auto_shrink([false, true]).show(ui, |ui| {
                self.side.ui(ui, &mut self.state);
                // A lesson step brings the side panel's views it names into sight.
                if std::mem::take(&mut self.teaching.focus) {
                    scroll_to_first_hidden(ui, &self.state.layout, &focus);
                }
            });
        });
        self.state.layout.record("side_panel", shown.response.rect);
    }

    /// One of the app's windows, if it is open: the panel inside, its
    /// rectangle recorded, its close button honoured.
    fn show_window(&mut self, ctx: &egui::Context, w: AppWindow) {
        let mut open = w.is_open(&self.state);
        if !open {
            return;
        }
        let screen = ctx.content_rect();
        let window = egui::Window::new(w.title(&self.state))
            .id(egui::Id::unique(w.name()))
            .open(&mut open)
            .default_pos(w.position(screen))
            .default_width(w.width());
        let window = match w {
            AppWindow::Compare => window.resizable(false),
            _ => window.default_height(screen.height() - 60.0).vscroll(true),
        };
        let shown = window.show(ctx, |ui| match w {
            AppWindow::Compare => self.compare_window.ui(ui, &mut self.state),
            AppWindow::MonteCarlo => self.montecarlo.ui(ui, &mut self.state),
            AppWindow::Lab => self.lab_window.ui(ui, &mut self.state),
        });
        if let Some(r) = shown {
            self.state.layout.record(w.name(), r.response.rect);
        }
        w.set_open(&mut self.state, open);
    }

    fn frame_time_overlay(&self, ctx: &egui::Context) {
        if !self.debug_overlay {
            return;
        }
        let s = &self.driver.stats;
        egui::Area::new(egui::Id::unique("frame_time")).anchor(egui::Align2::RIGHT_TOP, [-12.0, 36.0]).show(
            ctx,
            |ui| {
                ui.monospace(format!(
                    "ui {:.2} ms (max {:.2}) | frame {:.2} ms",
                    s.last_ui_ms, s.max_ui_ms, s.last_frame_ms
                ));
            },
        );
    }

    /// After the layout: the Monte Carlo job's next chunk, the frame
    /// statistics, the remembered settings and the page's hash.
    fn end_frame(&mut self, ctx: &egui::Context, iterations_before: usize) {
        if self.state.montecarlo.poll() {
            ctx.request_repaint();
        }
        if self.state.cal.iterations() != iterations_before {
            self.driver.note_step();
        }
        if let Some(saved) = self.settings {
            let now = settings::Settings { dark: self.dark, zoom: ctx.zoom_factor() };
            if now != saved {
                now.save();
                self.settings = Some(now);
            }
        }
        self.sync_hash();
        self.driver.after_layout(&mut self.state);
        self.driver.end_frame(&self.state);
    }
}

/// Scrolls the side panel (vertically only: its horizontal scroll stays) to
/// the first of the named views that is not wholly in sight.
fn scroll_to_first_hidden(ui: &egui::Ui, layout: &Layout, names: &[String]) {
    let clip = ui.clip_rect();
    for name in names {
        if let Some(r) = layout.get(name) {
            let rect = egui::Rect::from_min_size(egui::pos2(r.x, r.y), egui::vec2(r.w, r.h));
            if clip.x_range().contains(rect.center().x) && !clip.contains_rect(rect) {
                let target = egui::Rect::from_x_y_ranges(clip.x_range(), rect.y_range());
                ui.scroll_to_rect(target, Some(egui::Align::Center));
                break;
            }
        }
    }
}

impl eframe::App for FingercalApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let cpu = frame.info().cpu_usage.map(|s| s as f64 * 1e3);
        self.frame(ui, cpu);
    }

    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}

/// egui times a press from the logic run on pointerdown to the one on
/// pointerup. In a software-rendered browser on a busy machine a paint between
/// the two can take over a second, and egui's default limit of 0.8 s turned
/// real clicks into long presses (a CI run lost a click this way). We have no
/// long-press gestures, so the limit is raised.
pub const MAX_CLICK_SECONDS: f64 = 3.0;

fn tolerate_slow_frames(ctx: &egui::Context) {
    ctx.options_mut(|o| o.input_options.max_click_duration = MAX_CLICK_SECONDS);
}

/// Opens the native window with the first sample trial loaded.
#[cfg(not(target_arch = "wasm32"))]
pub fn run_native() -> eframe::Result {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 800.0])
            .with_title("fingercal")
            .with_drag_and_drop(true),
        ..Default::default()
    };
    eframe::run_native(
        "fingercal",
        options,
        Box::new(|cc| {
            let mut app = FingercalApp::new(cc);
            app.remember_settings();
            app.remember_exercises();
            Ok(Box::new(app))
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One button, pressed in one frame and released in a frame `held` seconds
    /// later, in a fresh context with our input options or egui's default.
    fn clicked_after(ours: bool, held: f64) -> bool {
        let ctx = egui::Context::default();
        if ours {
            tolerate_slow_frames(&ctx);
        }
        let at = egui::pos2(40.0, 20.0);
        let mut clicked = false;
        let mut frame = |t: f64, events: Vec<egui::Event>| {
            let input = egui::RawInput {
                time: Some(t),
                screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(200.0, 100.0))),
                events,
                ..Default::default()
            };
            ctx.run_ui(input, |ui| clicked |= ui.button("Select poses").clicked()).textures_delta.clear();
        };
        let button = |pressed| egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: Default::default(),
        };
        frame(0.0, vec![egui::Event::PointerMoved(at)]);
        frame(0.1, vec![button(true)]);
        frame(0.1 + held, vec![button(false)]);
        clicked
    }

    #[test]
    fn a_click_survives_a_slow_frame() {
        assert!(clicked_after(true, 0.05));
        assert!(clicked_after(true, 1.5), "a click across a 1.5 s frame was lost");
        assert!(!clicked_after(true, MAX_CLICK_SECONDS + 0.5), "a long press still is not a click");
        // egui's default, which lost the click in CI.
        assert!(clicked_after(false, 0.05));
        assert!(!clicked_after(false, 1.5));
    }
}
