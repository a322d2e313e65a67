//! The visualiser: an eframe app that lays out the panels and nothing else.
//! It owns one `AppState` (one `Calibration`); every panel reads it each frame.

mod correlation_view;
mod derived;
mod driver;
mod explorer;
mod finger_view;
mod fit_check;
mod fit_summary;
mod fonts;
mod help;
mod layout;
mod lesson;
mod montecarlo_panel;
mod palette;
mod panel;
mod parameter_table;
mod platform;
mod plots;
mod reduction_log;
mod select_panel;
mod settings;
mod simulate_panel;
mod solver_controls;
mod state;
mod timeline;
mod trial_loader;
mod url_state;

pub use derived::Derived;
pub use driver::{summary, Driver, FrameStats};
pub use explorer::{Explorer, SingularVector, SvSet};
pub use finger_view::{FingerView, JacobianArrow};
pub use help::{HelpWindow, SHORTCUTS};
pub use layout::{Layout, NamedRect};
pub use montecarlo_panel::{MonteCarloSettings, MonteCarloState};
pub use panel::Panel;
pub use platform::now_ms;
pub use state::{AppState, CompareTrial, Ghost, Motion, SimulateSettings};

use crate::calibration::{Method, Scaling};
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
            solver: SolverControls,
            fit: FitSummary,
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

pub struct FingercalApp {
    pub state: AppState,
    pub view: FingerView,
    pub help: HelpWindow,
    pub driver: Driver,
    plots: PlotGrid,
    timeline: Timeline,
    compare_window: CompareWindow,
    montecarlo: montecarlo_panel::MonteCarloPanel,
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
        FingercalApp {
            state: AppState::new(),
            view: FingerView::new(has_renderer),
            help: HelpWindow { open: false },
            driver,
            plots: PlotGrid::default(),
            timeline: Timeline,
            compare_window: CompareWindow,
            montecarlo: montecarlo_panel::MonteCarloPanel,
            explorer: explorer::ExplorerPanel::default(),
            side,
            dark: true,
            debug_overlay: false,
            ctx: cc.egui_ctx.clone(),
            backend,
            settings: None,
            hash: None,
        }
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
            self.state.apply_url_state_complete(&h);
        }
        let now = self.state.url_state().to_hash();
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

    fn menu(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open trial…").clicked() {
                    platform::pick_file(self.driver.tx.clone(), ui.ctx().clone(), platform::PickFor::Trial);
                    ui.close();
                }
                if ui.button("Open model JSON…").clicked() {
                    platform::pick_file(self.driver.tx.clone(), ui.ctx().clone(), platform::PickFor::Trial);
                    ui.close();
                }
                if ui.button("Export report JSON").clicked() {
                    platform::save_text("fingercal-report.json", self.state.report_json());
                    ui.close();
                }
                if ui.button("Export calibrated model JSON").clicked() {
                    platform::save_text("fingercal-model.json", self.state.calibrated_model_json());
                    ui.close();
                }
                if ui.button("Export residuals CSV").clicked() {
                    platform::save_text("fingercal-residuals.csv", self.state.residuals_csv());
                    ui.close();
                }
                if ui
                    .add_enabled(self.state.pose_selection().is_some(), egui::Button::new("Export pose selection JSON"))
                    .clicked()
                {
                    platform::save_text("fingercal-selection.json", self.state.selection_json());
                    ui.close();
                }
            });
            let view_menu = ui.menu_button("View", |ui| {
                let r = ui.checkbox(&mut self.dark, "Dark theme");
                if self.state.layout.named("dark_theme", r).changed() {
                    ui.ctx().set_theme(if self.dark { egui::Theme::Dark } else { egui::Theme::Light });
                }
                ui.horizontal(|ui| {
                    ui.label(format!("UI zoom {:.0} %", ui.ctx().zoom_factor() * 100.0));
                    if ui.button("−").on_hover_text("Ctrl −").clicked() {
                        egui::gui_zoom::zoom_out(ui.ctx());
                    }
                    let r = ui.button("+").on_hover_text("Ctrl +");
                    if self.state.layout.named("zoom_in", r).clicked() {
                        egui::gui_zoom::zoom_in(ui.ctx());
                    }
                    if ui.button("100 %").on_hover_text("Ctrl 0").clicked() {
                        ui.ctx().set_zoom_factor(1.0);
                    }
                });
                ui.checkbox(&mut self.view.show_frames, "Coordinate frames (Fig. 4)");
                ui.checkbox(&mut self.view.show_tracker_frame, "Tracker frame");
                let r = ui.checkbox(&mut self.view.show_jacobian, "Jacobian columns at the pose (section 3.1)");
                self.state.layout.record("jacobian_toggle", r.rect);
                ui.checkbox(&mut self.view.show_initial_trace, "Initial-estimate trace");
                let mut exploring = self.state.explorer.selected.is_some();
                if ui.checkbox(&mut exploring, "Singular-vector explorer").changed() {
                    self.state.explorer.selected = exploring.then(|| self.state.first_null_vector());
                }
                ui.checkbox(&mut self.debug_overlay, "Frame time overlay");
                if ui.button("Fit view (F)").clicked() {
                    self.view.needs_fit = true;
                    ui.close();
                }
            });
            self.state.layout.record("view_menu", view_menu.response.rect);
            let r = ui.selectable_label(self.state.lesson_step.is_some(), "Lesson");
            if self.state.layout.named("lesson_open", r).clicked() {
                self.state.lesson_step = if self.state.lesson_step.is_some() { None } else { Some(0) };
                self.state.lesson_focus = true;
            }
            if ui.button("Help").clicked() {
                self.help.open = !self.help.open;
            }
            ui.separator();
            ui.label(egui::RichText::new("fingercal — open-loop kinematic calibration of the index finger").weak());
        });
    }

    /// The whole UI for one frame: the driver's work, then layout.
    /// `cpu_ms` is eframe's time for the previous frame.
    pub fn frame(&mut self, ui: &mut egui::Ui, cpu_ms: Option<f64>) {
        let ctx = ui.ctx().clone();
        self.driver.begin_frame(&ctx, &mut self.state, cpu_ms);
        let iterations = self.state.cal.iterations();
        egui::Panel::top("menu").show(ui, |ui| self.menu(ui));
        let focus = self.lesson_views();
        egui::Panel::left("side").resizable(true).default_size(430.0).show(ui, |ui| {
            // The lesson sits above the panels it talks about, never over a view.
            if self.state.lesson_step.is_some() {
                self.lesson_section(ui);
            }
            // Both ways, so that wide content scrolls instead of widening the panel.
            egui::ScrollArea::both().id_salt("side_scroll").auto_shrink([false, true]).show(ui, |ui| {
                self.side.ui(ui, &mut self.state);
                // A lesson step brings the side panel's views it names into sight.
                if std::mem::take(&mut self.state.lesson_focus) {
                    let clip = ui.clip_rect();
                    for name in &focus {
                        if let Some(r) = self.state.layout.get(name) {
                            let rect = egui::Rect::from_min_size(egui::pos2(r.x, r.y), egui::vec2(r.w, r.h));
                            if clip.x_range().contains(rect.center().x) && !clip.contains_rect(rect) {
                                // Vertically only: the panel's horizontal scroll stays.
                                let target = egui::Rect::from_x_y_ranges(clip.x_range(), rect.y_range());
                                ui.scroll_to_rect(target, Some(egui::Align::Center));
                                break;
                            }
                        }
                    }
                }
            });
        });
        egui::Panel::bottom("plots").resizable(true).default_size(340.0).show(ui, |ui| {
            self.plots.ui(ui, &mut self.state);
        });
        egui::CentralPanel::default().show(ui, |ui| {
            if self.state.explorer.selected.is_some() {
                let r = egui::Panel::right("explorer").resizable(true).default_size(270.0).show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| self.explorer.ui(ui, &mut self.state));
                });
                self.state.layout.record("explorer", r.response.rect);
            }
            egui::Panel::bottom("timeline").show(ui, |ui| self.timeline.ui(ui, &mut self.state));
            egui::CentralPanel::default().show(ui, |ui| self.view.ui(ui, &mut self.state));
        });
        self.help.show(&ctx);
        self.lesson_outlines(&ctx);
        let mut open = self.state.compare.as_ref().is_some_and(|c| c.open);
        if open {
            let title = format!("Compare with {}", self.state.compare.as_ref().map_or("", |c| c.label.as_str()));
            let shown = egui::Window::new(title)
                .id(egui::Id::unique("compare_window"))
                .open(&mut open)
                .default_pos([ctx.content_rect().right() - 470.0, 40.0])
                .default_width(440.0)
                .resizable(false)
                .show(&ctx, |ui| self.compare_window.ui(ui, &mut self.state));
            if let Some(r) = shown {
                self.state.layout.record("compare_window", r.response.rect);
            }
            if let Some(c) = self.state.compare.as_mut() {
                c.open = open;
            }
        }
        if self.state.montecarlo.open {
            let mut open = true;
            let shown = egui::Window::new("Monte Carlo (section 3.6)")
                .id(egui::Id::unique("montecarlo_window"))
                .open(&mut open)
                .default_pos([ctx.content_rect().left() + 440.0, 40.0])
                .default_width(460.0)
                .default_height(ctx.content_rect().height() - 60.0)
                .vscroll(true)
                .show(&ctx, |ui| self.montecarlo.ui(ui, &mut self.state));
            if let Some(r) = shown {
                self.state.layout.record("montecarlo_window", r.response.rect);
            }
            self.state.montecarlo.open = open;
        }
        if self.state.montecarlo.poll() {
            ctx.request_repaint();
        }
        if self.debug_overlay {
            let s = &self.driver.stats;
            egui::Area::new(egui::Id::unique("frame_time")).anchor(egui::Align2::RIGHT_TOP, [-12.0, 36.0]).show(
                &ctx,
                |ui| {
                    ui.monospace(format!(
                        "ui {:.2} ms (max {:.2}) | frame {:.2} ms",
                        s.last_ui_ms, s.max_ui_ms, s.last_frame_ms
                    ));
                },
            );
        }
        if self.state.cal.iterations() != iterations {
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
        self.driver.end_frame(&self.state);
    }
}

impl FingercalApp {
    /// The views the open lesson step names.
    fn lesson_views(&self) -> Vec<String> {
        self.state
            .lesson_step
            .and_then(|k| lesson::Lesson::builtin().steps.get(k))
            .map_or(Vec::new(), |s| s.views.clone())
    }

    /// The open lesson step, pinned at the top of the side panel (at most
    /// 45 % of its height, scrolling inside).
    fn lesson_section(&mut self, ui: &mut egui::Ui) {
        let Some(step) = self.state.lesson_step else { return };
        let lesson = lesson::Lesson::builtin();
        let max_h = (ui.available_height() * 0.45).max(120.0);
        let mut input = None;
        let frame = egui::Frame::group(ui.style())
            .fill(ui.visuals().faint_bg_color)
            .stroke(egui::Stroke::new(1.5, ui.visuals().selection.bg_fill));
        let r = frame.show(ui, |ui| {
            ui.set_width(ui.available_width());
            egui::ScrollArea::vertical().id_salt("lesson_scroll").max_height(max_h).show(ui, |ui| {
                input = lesson::LessonPanel.ui(ui, lesson, step, &mut self.state.layout);
            });
        });
        self.state.layout.record("lesson", r.response.rect);
        ui.add_space(4.0);
        match input {
            Some(lesson::LessonInput::Goto(k)) => {
                self.state.lesson_step = Some(k);
                self.state.lesson_focus = true;
            }
            Some(lesson::LessonInput::Try(a)) => self.perform(a),
            Some(lesson::LessonInput::Close) => self.state.lesson_step = None,
            None => {}
        }
    }

    /// An outline round each view the open lesson step names, over the
    /// panels but under any window.
    fn lesson_outlines(&mut self, ctx: &egui::Context) {
        if self.state.lesson_step.is_none() {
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
    pub fn perform(&mut self, action: lesson::LessonAction) {
        use lesson::LessonAction as A;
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
            A::GnStep => {
                let mut o = *state.cal.options();
                o.method = Method::GaussNewton;
                state.set_options(o);
                state.reset();
                state.step();
            }
            A::Run => state.running = true,
            A::SelectPoses => state.select_poses(),
            A::MonteCarlo => state.montecarlo.open = true,
        }
        self.ctx.request_repaint();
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
            Ok(Box::new(app))
        }),
    )
}

/// How far to calibrate before a screenshot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Steps {
    Iterations(usize),
    Converged,
}

/// A headless harness of the real app (egui_kittest + wgpu, e.g. lavapipe).
#[cfg(not(target_arch = "wasm32"))]
pub fn harness(size: (u32, u32), dark: bool) -> crate::Result<egui_kittest::Harness<'static, FingercalApp>> {
    check_adapter()?;
    let harness = egui_kittest::Harness::builder()
        .with_size([size.0 as f32, size.1 as f32])
        .with_pixels_per_point(1.0)
        .with_theme(if dark { egui::Theme::Dark } else { egui::Theme::Light })
        .with_render_cursor(false)
        .with_accessibility_check(false)
        .with_max_steps(8)
        .wgpu()
        .build_eframe(|cc| {
            let mut app = FingercalApp::new(cc);
            app.dark = dark;
            cc.egui_ctx.set_theme(if dark { egui::Theme::Dark } else { egui::Theme::Light });
            app
        });
    Ok(harness)
}

/// Fails with an install hint when no wgpu adapter exists (instead of kittest's panic).
#[cfg(not(target_arch = "wasm32"))]
pub fn check_adapter() -> crate::Result<()> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    if adapters.is_empty() {
        return Err(crate::Error::new(
            "no wgpu adapter found: install Mesa's software Vulkan driver (apt-get install -y mesa-vulkan-drivers)",
        ));
    }
    Ok(())
}

/// Renders the whole app for a trial file's bytes headlessly (`fingercal render`).
#[cfg(not(target_arch = "wasm32"))]
pub fn render_screenshot(
    trial_bytes: &[u8],
    trial_name: &str,
    size: (u32, u32),
    steps: Steps,
    dark: bool,
) -> crate::Result<image::RgbaImage> {
    render_app(size, dark, |app| {
        app.load_trial(trial_bytes, trial_name).map_err(crate::Error::new)?;
        take_steps(app, steps);
        Ok(())
    })
}

/// Stops when the solver stops, however large n is.
#[cfg(not(target_arch = "wasm32"))]
fn take_steps(app: &mut FingercalApp, steps: Steps) {
    match steps {
        Steps::Iterations(n) => {
            app.state.cal.run(n);
        }
        Steps::Converged => app.state.run_to_end(),
    }
}

/// Renders the app in a link's state (`fingercal render --state`), the
/// explorer held at the peak of its swing. A bad value is an error here: a
/// script must not get a figure of some other state.
#[cfg(not(target_arch = "wasm32"))]
pub fn render_state_screenshot(
    trial: Option<(&[u8], &str)>,
    url_state: &str,
    size: (u32, u32),
    steps: Option<Steps>,
    dark: bool,
) -> crate::Result<image::RgbaImage> {
    render_app(size, dark, |app| {
        if let Some((bytes, name)) = trial {
            app.load_trial(bytes, name).map_err(crate::Error::new)?;
        }
        let bad = app.state.apply_url_state(url_state);
        if !bad.is_empty() {
            return Err(crate::Error::new(format!("--state: {}", bad.join("; "))));
        }
        if let Some(steps) = steps {
            take_steps(app, steps);
        }
        app.state.explorer.paused = true;
        app.state.explorer.phase = std::f64::consts::FRAC_PI_2;
        Ok(())
    })
}

#[cfg(not(target_arch = "wasm32"))]
fn render_app(
    size: (u32, u32),
    dark: bool,
    prepare: impl FnOnce(&mut FingercalApp) -> crate::Result<()>,
) -> crate::Result<image::RgbaImage> {
    let mut h = harness(size, dark)?;
    prepare(h.state_mut())?;
    h.run_steps(3);
    h.render().map_err(|e| crate::Error::new(format!("rendering failed: {e}")))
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
