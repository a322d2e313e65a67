//! The central 3D view: builds a plain `Scene` from the calibration each frame
//! and hands it to our wgpu renderer through a paint callback.

use std::sync::Arc;

use nalgebra::Vector3;

use super::explorer::SvSet;
use super::palette::{self, COMPARE, EXCLUDED, GHOST, OUTLIER, SELECTED, TEST};
use super::panel::Panel;
use super::state::AppState;
use crate::calibration::{Fit, PoseSet};
use crate::kinematics::Frame;
use crate::render::{FingerViewCallback, OrbitCamera, Scene, Segment, Sphere};

const MEASURED: [f32; 4] = [0.30, 0.80, 0.35, 1.0];
const PREDICTED: [f32; 4] = [0.98, 0.60, 0.15, 1.0];
const ERROR: [f32; 4] = [0.90, 0.15, 0.15, 1.0];
const INITIAL: [f32; 4] = [0.55, 0.55, 0.58, 1.0];
const BONE: [f32; 4] = [0.86, 0.80, 0.70, 1.0];
const JOINT: [f32; 4] = [0.45, 0.62, 0.90, 1.0];
const AXIS: [[f32; 4]; 3] = [[0.90, 0.20, 0.20, 1.0], [0.20, 0.80, 0.25, 1.0], [0.25, 0.40, 0.95, 1.0]];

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

    fn v(p: &Vector3<f64>) -> Vector3<f32> {
        p.cast::<f32>()
    }

    /// Points the view to fit the trial (not the tracker origin 2.4 m away), and
    /// a basis that looks at the finger's plane of motion from the side.
    pub fn fit(&mut self, state: &AppState) {
        let frames = state.model().frames(state.cal.parameters(), state.trial().pose(state.pose));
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
        self.fitted_trial = Some(state.trial_revision);
    }

    pub fn scene(&self, state: &AppState, dark: bool) -> Scene {
        let mut scene = Scene {
            camera: self.camera,
            background: if dark { [0.09, 0.10, 0.12, 1.0] } else { [0.93, 0.94, 0.96, 1.0] },
            light_dir: self.camera.basis[2] * 0.6 + self.camera.basis[1] * 0.7 + self.camera.basis[0] * 0.3,
            ..Scene::default()
        };
        let trial = state.trial();
        let model = state.model();
        let scale = (self.camera.distance / 400.0).clamp(0.2, 5.0);
        // The explorer moves the linkage along v_k: drawn at the displaced
        // parameters, with its whole predicted trace as a ghost beside the
        // trace at the parameters it moves about.
        let explored = state.singular_vector().map(|sv| {
            let displaced = sv.displaced(state.explorer.amplitude, state.explorer.phase);
            let ghost = Fit::new(model, &displaced, trial).predicted;
            (sv.set, displaced, ghost)
        });
        let params = explored.as_ref().map_or(state.cal.parameters(), |e| &e.1[..]);
        // Traces over the trial.
        let measured: Vec<Vector3<f32>> = trial.measured.iter().map(Self::v).collect();
        scene.polyline(&measured, 0.45 * scale, MEASURED, false);
        let about = match &explored {
            Some((SvSet::Planar, ..)) => state.cal.initial_fit(),
            _ => state.cal.fit(),
        };
        let predicted: Vec<Vector3<f32>> = about.predicted.iter().map(Self::v).collect();
        scene.polyline(&predicted, 0.45 * scale, PREDICTED, true);
        let moved: Option<Vec<Vector3<f32>>> = explored.as_ref().map(|e| e.2.iter().map(Self::v).collect());
        if let Some(ghost) = &moved {
            scene.polyline(ghost, 0.3 * scale, GHOST, false);
        }
        if self.show_initial_trace {
            let initial: Vec<Vector3<f32>> = state.cal.initial_fit().predicted.iter().map(Self::v).collect();
            scene.polyline(&initial, 0.3 * scale, INITIAL, true);
        }
        // The compared trial's parameters on this trial's motion.
        if let Some(c) = &state.compare {
            let other: Vec<Vector3<f32>> =
                Fit::new(model, c.cal.parameters(), trial).predicted.iter().map(Self::v).collect();
            scene.polyline(&other, 0.4 * scale, COMPARE, true);
        }
        // A pose selection, as rings of larger spheres on the measured trace.
        if let Some(sel) = state.pose_selection() {
            for &q in &sel.poses {
                if let Some(y) = measured.get(q) {
                    scene.spheres.push(Sphere { center: *y, radius: 3.0 * scale, color: SELECTED });
                }
            }
        }
        // Held-out, excluded and outlying poses on the measured trace.
        let res = state.cal.residuals();
        for (q, y) in measured.iter().enumerate() {
            let (radius, color) = match (res.sets[q], res.outlier[q]) {
                (_, true) => (2.2, OUTLIER),
                (PoseSet::Excluded, false) => (1.6, EXCLUDED),
                (PoseSet::Test, false) => (1.3, TEST),
                (PoseSet::Train, false) => continue,
            };
            scene.spheres.push(Sphere { center: *y, radius: radius * scale, color });
            if res.outlier[q] {
                let x = Self::v(&state.cal.fit().predicted[q]);
                scene.segments.push(Segment { a: *y, b: x, radius: 0.35 * scale, color: OUTLIER });
            }
        }
        // The linkage at the current pose.
        let p = state.pose.min(trial.len().saturating_sub(1));
        let frames = model.frames(params, trial.pose(p));
        let o: Vec<Vector3<f32>> = frames.iter().map(|f| Self::v(&f.origin)).collect();
        // Each link k runs from frame k to frame k+1. The first link, when
        // fixed, is the offset from the tracker (metres away): not drawn. A
        // link turned by an optional sensor (the base's abduction) is thin;
        // the others are bones with a joint at their start and its axis.
        let axis = |f: &Frame, at: Vector3<f32>, len: f32| Segment {
            a: at - Self::v(&f.z()) * len,
            b: at + Self::v(&f.z()) * len,
            radius: 0.8 * scale,
            color: [0.80, 0.75, 0.30, 1.0],
        };
        let mut first_axis_drawn = false;
        for (k, link) in model.links().iter().enumerate().take(o.len().saturating_sub(1)) {
            let (a, b) = (o[k], o[k + 1]);
            let joint = match link {
                crate::kinematics::Link::Dh { joint, .. } | crate::kinematics::Link::Hayati { joint, .. } => joint,
            };
            let optional_sensor = |input: &str| model.inputs().iter().any(|i| i.name == input && i.default.is_some());
            match joint {
                crate::kinematics::Joint::Fixed { .. } if k == 0 => {}
                crate::kinematics::Joint::Linear { input, .. } if optional_sensor(input) => {
                    scene.segments.push(Segment { a, b, radius: 1.2 * scale, color: INITIAL });
                    scene.spheres.push(Sphere { center: a, radius: 2.5 * scale, color: INITIAL });
                    // The axis where it passes nearest the link's far end.
                    let z = Self::v(&frames[k].z());
                    scene.segments.push(axis(&frames[k], a + z * (b - a).dot(&z), 22.0 * scale));
                }
                crate::kinematics::Joint::Fixed { .. } => {
                    scene.segments.push(Segment { a, b, radius: 3.5 * scale, color: BONE });
                }
                _ => {
                    scene.segments.push(Segment { a, b, radius: 3.5 * scale, color: BONE });
                    scene.spheres.push(Sphere { center: a, radius: 4.8 * scale, color: JOINT });
                    // The first joint's axis (the MCP's flexion axis).
                    if !first_axis_drawn {
                        scene.segments.push(axis(&frames[k], a, 18.0 * scale));
                        first_axis_drawn = true;
                    }
                }
            }
        }
        if self.show_frames {
            for f in frames.iter().skip(1) {
                for (k, color) in AXIS.iter().enumerate() {
                    let dir = Self::v(&f.rotation.column(k).into_owned());
                    let at = Self::v(&f.origin);
                    scene.segments.push(Segment {
                        a: at,
                        b: at + dir * 12.0 * scale,
                        radius: 0.6 * scale,
                        color: *color,
                    });
                }
            }
        }
        if self.show_tracker_frame {
            for (k, color) in AXIS.iter().enumerate() {
                let mut dir = Vector3::zeros();
                dir[k] = 1.0;
                scene.segments.push(Segment { a: Vector3::zeros(), b: dir * 150.0, radius: 3.0, color: *color });
            }
        }
        // Measured LED, predicted endpoint and the error between them.
        let endpoint = moved.as_ref().and_then(|g| g.get(p)).or(predicted.get(p));
        if let (Some(y), Some(x)) = (measured.get(p), endpoint) {
            scene.spheres.push(Sphere { center: *y, radius: 2.6 * scale, color: MEASURED });
            scene.spheres.push(Sphere { center: *x, radius: 2.6 * scale, color: PREDICTED });
            scene.segments.push(Segment { a: *y, b: *x, radius: 0.7 * scale, color: ERROR });
        }
        let (arrows, gain) = self.jacobian_arrows(state);
        for a in &arrows {
            let from = Self::v(&a.from);
            let to = from + Self::v(&(a.motion_mm * gain));
            scene.segments.push(Segment { a: from, b: to, radius: 0.8 * scale, color: a.color });
            scene.spheres.push(Sphere { center: to, radius: 1.8 * scale, color: a.color });
        }
        scene
    }

    /// The columns of C_p (section 3.1) drawn at the selected pose's predicted
    /// fingertip: the parameter picked in the table, or every identified one
    /// with `show_jacobian`. Each arrow is the fingertip's motion for +1 mm
    /// (lengths) or +0.01 rad (angles) of its parameter, times `gain`, so
    /// that the longest is about 30 mm. Empty when none is asked for.
    pub fn jacobian_arrows(&self, state: &AppState) -> (Vec<JacobianArrow>, f64) {
        let cal = &state.cal;
        let wanted: Vec<usize> = match state.jacobian_parameter {
            Some(j) if cal.identified().contains(&j) => vec![j],
            _ if self.show_jacobian => cal.identified().to_vec(),
            _ => return (Vec::new(), 1.0),
        };
        let p = state.pose.min(cal.trial().len().saturating_sub(1));
        let d = cal.jacobian();
        let Some(at) = cal.fit().predicted.get(p).copied() else { return (Vec::new(), 1.0) };
        let mut arrows: Vec<JacobianArrow> = wanted
            .iter()
            .filter_map(|&j| {
                let c = cal.identified().iter().position(|&i| i == j)?;
                let par = &cal.model().parameters()[j];
                let unit_step = if par.unit == "rad" { 0.01 } else { 1.0 };
                let v = Vector3::new(d[(3 * p, c)], d[(3 * p + 1, c)], d[(3 * p + 2, c)]) * unit_step;
                v.iter().all(|x| x.is_finite()).then(|| JacobianArrow {
                    parameter: j,
                    name: par.name.clone(),
                    per: if par.unit == "rad" { "0.01 rad".into() } else { format!("1 {}", par.unit) },
                    from: at,
                    motion_mm: v,
                    color: palette::series(c),
                })
            })
            .collect();
        let longest = arrows.iter().map(|a| a.motion_mm.norm()).fold(0.0, f64::max);
        let gain = if longest > 1e-9 { 30.0 / longest } else { 1.0 };
        arrows.retain(|a| a.motion_mm.norm() > 1e-9 * longest.max(1.0));
        (arrows, gain)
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

    /// The drawn joint axes (screw axes) with their names, for labels.
    fn axis_labels(&self, state: &AppState) -> Vec<(Vector3<f32>, String)> {
        let model = state.model();
        let p = state.pose.min(state.trial().len().saturating_sub(1));
        let params = state.cal.parameters();
        let frames = model.frames(params, state.trial().pose(p));
        let scale = (self.camera.distance / 400.0).clamp(0.2, 5.0);
        let mut out = Vec::new();
        let mut first = true;
        for (k, link) in model.links().iter().enumerate().take(frames.len().saturating_sub(1)) {
            let joint = match link {
                crate::kinematics::Link::Dh { joint, .. } | crate::kinematics::Link::Hayati { joint, .. } => joint,
            };
            let f = &frames[k];
            let z = Self::v(&f.z());
            let tip = Self::v(&f.origin) + z * 20.0 * scale;
            match joint {
                crate::kinematics::Joint::Linear { input, .. } => {
                    // Where the view draws this axis: nearest the link's far end.
                    let (a, b) = (Self::v(&f.origin), Self::v(&frames[k + 1].origin));
                    let at = a + z * (b - a).dot(&z) + z * 22.0 * scale;
                    out.push((at, format!("z{} ({input} axis)", k as i64 - 1)));
                }
                crate::kinematics::Joint::Measured { input } if first => {
                    out.push((tip, format!("z{} ({input} axis)", k as i64 - 1)));
                    first = false;
                }
                _ => {}
            }
        }
        out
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
        if self.needs_fit || fit_key || self.fitted_trial != Some(state.trial_revision) {
            self.fit(state);
        }
        let size = ui.available_size().max(egui::vec2(64.0, 64.0));
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        state.layout.record("finger_view", rect);
        if response.double_clicked() {
            self.fit(state);
        } else if response.clicked() {
            if let Some(p) = response.interact_pointer_pos().and_then(|at| self.pick(state, rect, at)) {
                state.pose = p;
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
        if state.explorer.selected.is_some() && !state.explorer.paused {
            state.explorer.advance(ui.input(|i| i.stable_dt) as f64);
            ui.ctx().request_repaint();
        }
        let dark = ui.visuals().dark_mode;
        if self.has_renderer {
            let ppp = ui.ctx().pixels_per_point();
            let size_px = [(rect.width() * ppp).round() as u32, (rect.height() * ppp).round() as u32];
            let cb = FingerViewCallback { scene: Arc::new(self.scene(state, dark)), size_px };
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
        // Labels: the screw axes drawn, and each Jacobian arrow's parameter.
        let painter = ui.painter_at(rect);
        let font = egui::FontId::proportional(12.0);
        for (at, text) in self.axis_labels(state) {
            if let Some(q) = self.project(rect, at) {
                painter.text(q, egui::Align2::LEFT_BOTTOM, text, font.clone(), egui::Color32::from_rgb(205, 190, 80));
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
                    state.pose,
                    a.motion_mm.norm(),
                    a.per,
                    gain
                )
            } else {
                format!(
                    "arrows: columns of C at pose {}: fingertip motion per +1 mm or +0.01 rad, drawn ×{gain:.0}",
                    state.pose
                )
            };
            let r = painter.text(
                egui::pos2(rect.left() + 10.0, rect.bottom() - 8.0),
                egui::Align2::LEFT_BOTTOM,
                legend,
                font.clone(),
                ui.visuals().text_color(),
            );
            state.layout.record("jacobian_legend", r);
        }
        // Legend.
        let mut y = rect.top() + 8.0;
        let mut legend = vec![("measured", MEASURED), ("predicted", PREDICTED), ("error", ERROR)];
        let res = state.cal.residuals();
        if res.outlier.contains(&true) {
            legend.push(("outlier", OUTLIER));
        }
        if res.sets.contains(&PoseSet::Test) {
            legend.push(("held out (test)", TEST));
        }
        if res.sets.contains(&PoseSet::Excluded) {
            legend.push(("excluded", EXCLUDED));
        }
        if state.compare.is_some() {
            legend.push(("compared trial's fit", COMPARE));
        }
        if state.pose_selection().is_some() {
            legend.push(("selected poses", SELECTED));
        }
        if state.explorer.selected.is_some() {
            legend.push(("moved along v_k (ghost)", GHOST));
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
}

/// One column of C_p as drawn: the fingertip's motion for a unit change.
#[derive(Debug, Clone, PartialEq)]
pub struct JacobianArrow {
    pub parameter: usize,
    pub name: String,
    /// The unit change, in words ("1 mm", "0.01 rad").
    pub per: String,
    pub from: nalgebra::Vector3<f64>,
    pub motion_mm: nalgebra::Vector3<f64>,
    pub color: [f32; 4],
}
