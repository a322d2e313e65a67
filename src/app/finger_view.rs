//! The central 3D view: builds a plain `Scene` from the calibration each frame
//! and hands it to our wgpu renderer through a paint callback.

use std::sync::Arc;

use nalgebra::Vector3;

use super::level_of_detail::{marked_poses, Marked, MAX_TRACE_POINTS};
use super::palette::{self, COMPARE, CORRECTED, ERROR, EXCLUDED, GHOST, MEASURED, OUTLIER, PREDICTED, SELECTED, TEST};
use super::panel::Panel;
use super::session::AppState;
use crate::render::{FingerViewCallback, OrbitCamera};

#[derive(Clone)]
pub struct FingerView {
    pub camera: OrbitCamera,
    /// Set when the camera must be fitted again (F, double-click).
    pub needs_fit: bool,
    /// The trial the camera was last fitted to (`AppState::trial_revision`).
    fitted_trial: Option<u64>,
    pub show_frames: bool,
    pub show_tracker_frame: bool,
    pub show_initial_trace: bool,
    /// Draw every identified parameter's column of C at the selected pose.
    pub show_jacobian: bool,
    /// Whether a wgpu render state was available to install the renderer.
    pub has_renderer: bool,
}

impl FingerView {
    pub fn new(has_renderer: bool) -> FingerView {
        FingerView {
            camera: OrbitCamera::default(),
            needs_fit: true,
            fitted_trial: None,
            show_frames: false,
            show_tracker_frame: false,
            show_initial_trace: false,
            show_jacobian: false,
            has_renderer,
        }
    }

    pub(super) fn v(p: &Vector3<f64>) -> Vector3<f32> {
        p.cast::<f32>()
    }

    /// Points the view to fit the trial (not the tracker origin 2.4 m away), and
    /// a basis that looks at the finger's plane of motion from the side.
    pub fn fit(&mut self, state: &AppState) {
        let frames = state.model().frames(state.cal.parameters(), state.trial().pose(state.playback.pose));
        let mut points: Vec<Vector3<f32>> = state.trial().measured.iter().map(Self::v).collect();
        points.extend(frames.iter().skip(2).map(|f| Self::v(&f.origin)));
        self.camera.fit(&points);
        if frames.len() >= 3 {
            let normal = Self::v(&frames[2].z()).normalize();
            let along = Self::v(&(frames[frames.len() - 1].origin - frames[2].origin));
            let mut right =
                (along - normal * along.dot(&normal)).try_normalize(1e-6).unwrap_or_else(|| Self::v(&frames[2].x()));
            if !right.iter().all(|x| x.is_finite()) {
                right = Vector3::x();
            }
            let up = normal.cross(&right).normalize();
            self.camera.basis = [right, up, normal];
        }
        self.camera.yaw = 0.45;
        self.camera.pitch = 0.30;
        self.needs_fit = false;
        self.fitted_trial = Some(state.loaded.revision);
    }

    /// Where a scene point is drawn in a view of `rect`; `None` behind the camera.
    pub fn project(&self, rect: egui::Rect, y: Vector3<f32>) -> Option<egui::Pos2> {
        let vp = self.camera.view_proj(rect.width() / rect.height().max(1.0));
        let c = vp * nalgebra::Vector4::new(y.x, y.y, y.z, 1.0);
        (c.w > 0.0).then(|| {
            egui::pos2(
                rect.left() + (c.x / c.w + 1.0) * 0.5 * rect.width(),
                rect.top() + (1.0 - c.y / c.w) * 0.5 * rect.height(),
            )
        })
    }

    /// The pose whose measured point is drawn nearest to `at` (within 12
    /// points), for clicks on the trace.
    pub fn pick(&self, state: &AppState, rect: egui::Rect, at: egui::Pos2) -> Option<usize> {
        let mut best: Option<(usize, f32)> = None;
        for p in 0..state.trial().len() {
            let Some(d) = self.screen_position(state, rect, p).map(|s| s.distance(at)) else { continue };
            if d <= 12.0 && best.is_none_or(|(_, b)| d < b) {
                best = Some((p, d));
            }
        }
        best.map(|(p, _)| p)
    }

    /// Where pose p's measured point is drawn in a view of `rect`; `None` behind the camera.
    pub fn screen_position(&self, state: &AppState, rect: egui::Rect, p: usize) -> Option<egui::Pos2> {
        self.project(rect, Self::v(state.trial().measured.get(p)?))
    }
}

impl Panel for FingerView {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let fit_key = !ui.ctx().egui_wants_keyboard_input() && ui.input(|i| i.key_pressed(egui::Key::F));
        if self.needs_fit || fit_key || self.fitted_trial != Some(state.loaded.revision) {
            self.fit(state);
        }
        let size = ui.available_size().max(egui::vec2(64.0, 64.0));
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        state.layout.record("finger_view", rect);
        self.handle_input(ui, state, rect, &response);
        if state.explorer.selected.is_some() && !state.explorer.paused {
            state.explorer.advance(ui.input(|i| i.stable_dt) as f64);
            ui.ctx().request_repaint();
        }
        let dark = ui.visuals().dark_mode;
        // The poses marked in the view, found once for the scene and the legend.
        let marked = marked_poses(state);
        if self.has_renderer {
            let ppp = ui.ctx().pixels_per_point();
            let size_px = [(rect.width() * ppp).round() as u32, (rect.height() * ppp).round() as u32];
            let cb = FingerViewCallback { scene: Arc::new(self.scene(state, dark, &marked)), size_px };
            ui.painter().add(egui_wgpu::Callback::new_paint_callback(rect, cb));
        } else {
            ui.painter().rect_filled(rect, 0.0, ui.visuals().extreme_bg_color);
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "The 3D view needs wgpu",
                egui::FontId::proportional(16.0),
                ui.visuals().text_color(),
            );
        }
        self.labels(ui, state, rect);
        legend(ui, state, rect, &marked);
    }
}

impl FingerView {
    /// A double-click fits the camera, a click (a tap) picks a pose, a drag
    /// (one finger) rotates, pans with the right button, shift or two
    /// fingers; the wheel or a pinch zooms.
    fn handle_input(&mut self, ui: &egui::Ui, state: &mut AppState, rect: egui::Rect, response: &egui::Response) {
        // Two fingers on a touch screen pan, and their pinch zooms; the
        // first finger's emulated drag must not rotate meanwhile.
        if let Some(touch) = ui.input(|i| i.multi_touch()).filter(|t| rect.contains(t.start_pos)) {
            let d = touch.translation_delta;
            self.camera.pan(d.x, d.y, rect.height());
            if touch.zoom_delta > 0.0 && touch.zoom_delta.is_finite() {
                self.camera.zoom(1.0 / touch.zoom_delta);
            }
            return;
        }
        if response.double_clicked() {
            self.fit(state);
        } else if response.clicked() {
            if let Some(p) = response.interact_pointer_pos().and_then(|at| self.pick(state, rect, at)) {
                state.pick_pose(p);
            }
        } else if response.dragged() {
            let d = response.drag_delta();
            let pan = response.dragged_by(egui::PointerButton::Secondary)
                || (response.dragged_by(egui::PointerButton::Primary) && ui.input(|i| i.modifiers.shift));
            if pan {
                self.camera.pan(d.x, d.y, rect.height());
            } else if response.dragged_by(egui::PointerButton::Primary) {
                self.camera.rotate(d.x, d.y);
            }
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.zoom((-scroll * 0.002).exp());
            }
        }
    }

    /// Labels: the screw axes drawn, each Jacobian arrow's parameter, and
    /// what the arrows show.
    fn labels(&self, ui: &egui::Ui, state: &mut AppState, rect: egui::Rect) {
        let painter = ui.painter_at(rect);
        let font = egui::FontId::proportional(12.0);
        // The axis yellow, darker on a light background so that it reads.
        let yellow = if ui.visuals().dark_mode {
            egui::Color32::from_rgb(205, 190, 80)
        } else {
            egui::Color32::from_rgb(125, 105, 0)
        };
        // Labels that would overlap (the base and MCP axes meet near the
        // base) are moved down until they do not.
        let mut placed: Vec<egui::Rect> = Vec::new();
        for (at, text) in self.axis_labels(state) {
            if let Some(q) = self.project(rect, at) {
                let galley = painter.layout_no_wrap(text, font.clone(), yellow);
                let mut r = egui::Align2::LEFT_BOTTOM.anchor_size(q, galley.size());
                for _ in 0..8 {
                    match placed.iter().find(|p| p.expand(1.0).intersects(r)) {
                        Some(p) => r = r.translate(egui::vec2(0.0, p.bottom() + 2.0 - r.top())),
                        None => break,
                    }
                }
                placed.push(r);
                painter.galley(r.min, galley, yellow);
            }
        }
        let (arrows, gain) = self.jacobian_arrows(state);
        for a in &arrows {
            let tip = Self::v(&(a.from + a.motion_mm * gain));
            if let Some(q) = self.project(rect, tip) {
                painter.text(
                    q,
                    egui::Align2::LEFT_CENTER,
                    format!(" {}", a.name),
                    font.clone(),
                    palette::color32(a.color),
                );
            }
        }
        if let Some(a) = arrows.first() {
            let legend = if arrows.len() == 1 {
                format!(
                    "arrow: column of C for {} at pose {}: the fingertip moves {:.3} mm per +{}, drawn ×{:.0}",
                    a.name,
                    state.playback.pose,
                    a.motion_mm.norm(),
                    a.per,
                    gain
                )
            } else {
                format!(
                    "arrows: columns of C at pose {}: fingertip motion per +1 mm or +0.01 rad, drawn ×{gain:.0}",
                    state.playback.pose
                )
            };
            let r = painter.text(
                egui::pos2(rect.left() + 10.0, rect.bottom() - 8.0),
                egui::Align2::LEFT_BOTTOM,
                legend,
                font,
                ui.visuals().text_color(),
            );
            state.layout.record("jacobian_legend", r);
        }
    }
}

/// The colour key of what is drawn, top left.
fn legend(ui: &egui::Ui, state: &AppState, rect: egui::Rect, marked: &[Marked; 3]) {
    let painter = ui.painter_at(rect);
    let mut y = rect.top() + 8.0;
    let n = state.trial().len();
    let step = n.div_ceil(MAX_TRACE_POINTS).max(1);
    let measured = if step > 1 { format!("measured (1 pose in {step} of {n} drawn)") } else { "measured".into() };
    let mut legend: Vec<(String, [f32; 4])> =
        vec![(measured, MEASURED), ("predicted".into(), PREDICTED), ("error".into(), ERROR)];
    // Past the marker budget, the label says how many of them are drawn.
    let [outliers, excluded, test] = marked;
    for (marked, name, color) in
        [(outliers, "outlier", OUTLIER), (test, "held out (test)", TEST), (excluded, "excluded", EXCLUDED)]
    {
        match marked.total {
            0 => {}
            t if t > marked.poses.len() => legend.push((format!("{name}: {} of {t} drawn", marked.poses.len()), color)),
            _ => legend.push((name.into(), color)),
        }
    }
    if state.compare.is_some() {
        legend.push(("compared trial's fit".into(), COMPARE));
    }
    if state.pose_selection().is_some() {
        legend.push(("selected poses".into(), SELECTED));
    }
    if state.explorer.selected.is_some() {
        legend.push(("moved along v_k (ghost)".into(), GHOST));
    } else if state.cal.corrected_inputs().is_some() {
        legend.push(("at the corrected angles (EIV)".into(), CORRECTED));
    }
    for (label, c) in legend {
        let color = palette::color32(c);
        painter.circle_filled(egui::pos2(rect.left() + 14.0, y + 7.0), 5.0, color);
        painter.text(
            egui::pos2(rect.left() + 24.0, y),
            egui::Align2::LEFT_TOP,
            label,
            egui::FontId::proportional(13.0),
            ui.visuals().text_color(),
        );
        y += 18.0;
    }
}
