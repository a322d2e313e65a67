//! The visualiser: an eframe app that lays out the panels and nothing else.
//! It owns one `AppState` (one `Calibration`); every panel reads it each frame.

mod correlation_view;
mod derived;
mod driver;
mod finger_view;
mod fit_check;
mod fit_summary;
mod help;
mod layout;
mod montecarlo_panel;
mod palette;
mod panel;
mod parameter_table;
mod platform;
mod plots;
mod reduction_log;
mod select_panel;
mod simulate_panel;
mod solver_controls;
mod state;
mod timeline;
mod trial_loader;

pub use derived::Derived;
pub use driver::{summary, Driver, FrameStats};
pub use finger_view::FingerView;
pub use help::{HelpWindow, SHORTCUTS};
pub use layout::{Layout, NamedRect};
pub use montecarlo_panel::{MonteCarloSettings, MonteCarloState};
pub use panel::Panel;
pub use platform::now_ms;
pub use state::{AppState, CompareTrial, Motion, SimulateSettings};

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
            parameters: ParameterTable,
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
    side: SidePanels,
    pub dark: bool,
    pub debug_overlay: bool,
    pub ctx: egui::Context,
    /// The graphics backend in use ("vulkan", "gl", "webgpu", ...).
    pub backend: String,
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
        cc.egui_ctx.set_theme(egui::Theme::Dark);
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
            side,
            dark: true,
            debug_overlay: false,
            ctx: cc.egui_ctx.clone(),
            backend,
        }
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
            ui.menu_button("View", |ui| {
                if ui.checkbox(&mut self.dark, "Dark theme").changed() {
                    ui.ctx().set_theme(if self.dark { egui::Theme::Dark } else { egui::Theme::Light });
                }
                ui.checkbox(&mut self.view.show_frames, "Coordinate frames (Fig. 4)");
                ui.checkbox(&mut self.view.show_tracker_frame, "Tracker frame");
                ui.checkbox(&mut self.view.show_initial_trace, "Initial-estimate trace");
                ui.checkbox(&mut self.debug_overlay, "Frame time overlay");
                if ui.button("Fit view (F)").clicked() {
                    self.view.needs_fit = true;
                    ui.close();
                }
            });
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
        egui::Panel::left("side").resizable(true).default_size(430.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.side.ui(ui, &mut self.state));
        });
        egui::Panel::bottom("plots").resizable(true).default_size(340.0).show(ui, |ui| {
            self.plots.ui(ui, &mut self.state);
        });
        egui::CentralPanel::default().show(ui, |ui| {
            egui::Panel::bottom("timeline").show(ui, |ui| self.timeline.ui(ui, &mut self.state));
            egui::CentralPanel::default().show(ui, |ui| self.view.ui(ui, &mut self.state));
        });
        self.help.show(&ctx);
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
        self.driver.end_frame(&self.state);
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
    eframe::run_native("fingercal", options, Box::new(|cc| Ok(Box::new(FingercalApp::new(cc)))))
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
    let mut h = harness(size, dark)?;
    {
        let app = h.state_mut();
        app.load_trial(trial_bytes, trial_name).map_err(crate::Error::new)?;
        // Stops when the solver stops, however large n is.
        match steps {
            Steps::Iterations(n) => {
                app.state.cal.run(n);
            }
            Steps::Converged => app.state.run_to_end(),
        }
    }
    h.run_steps(3);
    h.render().map_err(|e| crate::Error::new(format!("rendering failed: {e}")))
}
