//! The visualiser: an eframe app that lays out the panels and nothing else.
//! It owns one `AppState` (one `Calibration`); every panel reads it each frame.

mod calibration_panel;
mod data_panel;
mod finger_view;
mod help;
mod platform;
mod plots;
mod state;
mod timeline;

use std::sync::mpsc::{channel, Receiver};

pub use finger_view::FingerView;
pub use help::{HelpWindow, SHORTCUTS};
pub use state::{AppState, SimulateSettings};

use calibration_panel::CalibrationPanel;
use data_panel::DataPanel;
use platform::Picked;
use plots::PlotGrid;
use timeline::Timeline;

/// Frame times of the last frames, for the debug overlay and the JS API.
#[derive(Debug, Clone, Default)]
pub struct FrameStats {
    /// Wall time of `ui` (step + scene + plots), ms.
    pub last_ui_ms: f64,
    /// eframe's whole-frame CPU time of the previous frame, ms.
    pub last_frame_ms: f64,
    pub max_ui_ms: f64,
    pub frames: u64,
    /// `ui` time of each frame that took a calibration step (the last 1000).
    pub step_frames_ms: Vec<f64>,
    /// eframe's whole-frame CPU time (ui, tessellation, painting) of those frames.
    pub step_frames_cpu_ms: Vec<f64>,
}

fn push_capped(v: &mut Vec<f64>, x: f64) {
    if v.len() >= 1000 {
        v.remove(0);
    }
    v.push(x);
}

impl FrameStats {
    /// (median, 90th percentile, max) of the step frames, ms.
    pub fn step_frame_summary(&self) -> Option<(f64, f64, f64)> {
        let mut v = self.step_frames_ms.clone();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        Some((at(0.5), at(0.9), v[v.len() - 1]))
    }
}

pub struct FingercalApp {
    pub state: AppState,
    pub view: FingerView,
    pub help: HelpWindow,
    pub plots: PlotGrid,
    pub calibration: CalibrationPanel,
    pub timeline: Timeline,
    data: DataPanel,
    rx: Receiver<Picked>,
    pub dark: bool,
    pub debug_overlay: bool,
    pub stats: FrameStats,
    pub ctx: egui::Context,
    /// The graphics backend in use ("vulkan", "gl", "webgpu", ...).
    pub backend: String,
    /// Whether this frame (and the one before) took a calibration step.
    stepped: bool,
    previous_stepped: bool,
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
        let (tx, rx) = channel();
        cc.egui_ctx.set_theme(egui::Theme::Dark);
        FingercalApp {
            state: AppState::new(),
            view: FingerView::new(has_renderer),
            help: HelpWindow { open: false },
            plots: PlotGrid::default(),
            calibration: CalibrationPanel,
            timeline: Timeline,
            data: DataPanel { tx },
            rx,
            dark: true,
            debug_overlay: false,
            stats: FrameStats::default(),
            ctx: cc.egui_ctx.clone(),
            backend,
            stepped: false,
            previous_stepped: false,
        }
    }

    /// Loads trial text (the JS API and drops); on error the state is unchanged.
    pub fn load_trial(&mut self, bytes: &[u8], name: &str) -> Result<(), String> {
        let r = self.state.load_trial(bytes, name);
        if r.is_ok() {
            self.view.needs_fit = true;
        }
        self.ctx.request_repaint();
        r
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (space, r, back, f, p) = ctx.input(|i| {
            (
                i.key_pressed(egui::Key::Space),
                i.key_pressed(egui::Key::R),
                i.key_pressed(egui::Key::Backspace),
                i.key_pressed(egui::Key::F),
                i.key_pressed(egui::Key::P),
            )
        });
        if space && !self.state.running {
            self.stepped |= self.state.step();
        }
        if r && self.state.cal.stop_reason().is_none() {
            self.state.running = true;
        }
        if back {
            self.state.reset();
        }
        if f {
            self.view.needs_fit = true;
        }
        if p {
            self.state.playing = !self.state.playing;
        }
    }

    fn menu(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open trial…").clicked() {
                    platform::pick_file(self.data.tx.clone(), ui.ctx().clone());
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

    /// The whole UI for one frame. `cpu_ms` is eframe's time for the previous frame.
    pub fn frame(&mut self, ui: &mut egui::Ui, cpu_ms: Option<f64>) {
        let start = platform::now_ms();
        // eframe reports a frame's CPU time in the next one.
        if let (true, Some(ms)) = (self.previous_stepped, cpu_ms) {
            push_capped(&mut self.stats.step_frames_cpu_ms, ms);
        }
        let ctx = ui.ctx().clone();
        while let Ok((name, bytes)) = self.rx.try_recv() {
            let _ = self.load_trial(&bytes, &name);
        }
        platform::take_dropped(&ctx, &self.data.tx);
        self.shortcuts(&ctx);
        if self.state.running {
            if self.state.step() {
                self.stepped = true;
            } else {
                self.state.running = false;
            }
            ctx.request_repaint();
        }

        egui::Panel::top("menu").show(ui, |ui| self.menu(ui));
        egui::Panel::left("side").resizable(true).default_size(430.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                self.data.ui(ui, &mut self.state);
                ui.separator();
                self.calibration.ui(ui, &mut self.state);
            });
        });
        egui::Panel::bottom("plots").resizable(true).default_size(340.0).show(ui, |ui| {
            self.plots.ui(ui, &self.state);
        });
        egui::CentralPanel::default().show(ui, |ui| {
            egui::Panel::bottom("timeline").show(ui, |ui| self.timeline.ui(ui, &mut self.state));
            egui::CentralPanel::default().show(ui, |ui| self.view.ui(ui, &self.state));
        });
        self.help.show(&ctx);
        if self.debug_overlay {
            egui::Area::new(egui::Id::unique("frame_time")).anchor(egui::Align2::RIGHT_TOP, [-12.0, 36.0]).show(
                &ctx,
                |ui| {
                    ui.monospace(format!(
                        "ui {:.2} ms (max {:.2}) | frame {:.2} ms",
                        self.stats.last_ui_ms, self.stats.max_ui_ms, self.stats.last_frame_ms
                    ));
                },
            );
        }
        let ui_ms = platform::now_ms() - start;
        self.stats.last_ui_ms = ui_ms;
        self.stats.max_ui_ms = self.stats.max_ui_ms.max(ui_ms);
        self.stats.last_frame_ms = cpu_ms.unwrap_or(ui_ms);
        self.stats.frames += 1;
        self.previous_stepped = std::mem::take(&mut self.stepped);
        if self.previous_stepped {
            push_capped(&mut self.stats.step_frames_ms, ui_ms);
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
    let adapters = pollster_block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    if adapters.is_empty() {
        return Err(crate::Error::new(
            "no wgpu adapter found: install Mesa's software Vulkan driver (apt-get install -y mesa-vulkan-drivers)",
        ));
    }
    Ok(())
}

/// A minimal executor for wgpu's adapter futures (they complete at once natively).
#[cfg(not(target_arch = "wasm32"))]
fn pollster_block_on<F: std::future::Future>(f: F) -> F::Output {
    use std::task::{Context, Poll, RawWaker, RawWakerVTable, Waker};
    fn noop(_: *const ()) {}
    fn clone(p: *const ()) -> RawWaker {
        RawWaker::new(p, &VTABLE)
    }
    static VTABLE: RawWakerVTable = RawWakerVTable::new(clone, noop, noop, noop);
    let waker = unsafe { Waker::from_raw(RawWaker::new(std::ptr::null(), &VTABLE)) };
    let mut cx = Context::from_waker(&waker);
    let mut f = std::pin::pin!(f);
    loop {
        if let Poll::Ready(v) = f.as_mut().poll(&mut cx) {
            return v;
        }
        std::thread::yield_now();
    }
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
        match steps {
            Steps::Iterations(n) => {
                for _ in 0..n {
                    app.state.step();
                }
            }
            Steps::Converged => app.state.run_to_end(),
        }
    }
    h.run_steps(3);
    h.render().map_err(|e| crate::Error::new(format!("rendering failed: {e}")))
}
