//! What the finger view draws, as a plain `Scene` built from the session each
//! frame: the traces, the pose markers, the linkage at the selected pose, the
//! frames, the endpoint error and the Jacobian's arrows. The view
//! (`finger_view.rs`) handles input and the labels on top.

use nalgebra::Vector3;

use super::finger_view::FingerView;
use super::level_of_detail::{inputs_at, trace_poses, Marked};
use super::palette::{
    self, COMPARE, CORRECTED, ERROR, EXCLUDED, GHOST, HAND, MEASURED, OUTLIER, PREDICTED, SELECTED, TEST,
};
use super::session::{AppState, SvSet};
use crate::kinematics::{Frame, Joint, Link};
use crate::render::{Scene, Segment, Sphere};

const INITIAL: [f32; 4] = [0.55, 0.55, 0.58, 1.0];
const BONE: [f32; 4] = [0.86, 0.80, 0.70, 1.0];
const JOINT: [f32; 4] = [0.45, 0.62, 0.90, 1.0];
const AXIS_COLOR: [f32; 4] = [0.80, 0.75, 0.30, 1.0];
const AXIS_COLOR_LIGHT: [f32; 4] = [0.52, 0.44, 0.05, 1.0];
const AXIS: [[f32; 4]; 3] = [[0.90, 0.20, 0.20, 1.0], [0.20, 0.80, 0.25, 1.0], [0.25, 0.40, 0.95, 1.0]];

/// The linkage at one pose: its shapes, and a label at the end of each
/// screw axis it draws.
#[derive(Default)]
struct Linkage {
    segments: Vec<Segment>,
    spheres: Vec<Sphere>,
    labels: Vec<(Vector3<f32>, String)>,
}

/// Where the explorer has moved the linkage (drawn at the displaced
/// parameters) and the predicted trace there.
struct Explored {
    set: SvSet,
    parameters: Vec<f64>,
    trace: Vec<Vector3<f32>>,
}

impl FingerView {
    /// Shape sizes grow with the camera distance, so that they stay visible.
    fn shape_scale(&self) -> f32 {
        (self.camera.distance / 400.0).clamp(0.2, 5.0)
    }

    /// `marked`: the poses to mark (`level_of_detail::marked_poses`).
    pub fn scene(&self, state: &AppState, dark: bool, marked: &[Marked; 3]) -> Scene {
        let mut scene = Scene {
            camera: self.camera,
            background: if dark { [0.09, 0.10, 0.12, 1.0] } else { [0.93, 0.94, 0.96, 1.0] },
            light_dir: self.camera.basis[2] * 0.6 + self.camera.basis[1] * 0.7 + self.camera.basis[0] * 0.3,
            ..Scene::default()
        };
        let scale = self.shape_scale();
        // The explorer's predicted trace is the scene's alone: the labels
        // need only the displaced parameters.
        let drawn = trace_poses(state.trial().len());
        let explored = explored_parameters(state).map(|(set, parameters)| {
            let trace = state.model().endpoints(&parameters, &inputs_at(state, &drawn)).iter().map(Self::v).collect();
            Explored { set, parameters, trace }
        });
        self.traces(&mut scene, state, explored.as_ref(), &drawn, scale);
        pose_markers(&mut scene, state, marked, scale);
        let p = selected_pose(state);
        let params = explored.as_ref().map_or(state.cal.parameters(), |e| &e.parameters[..]);
        let frames = state.model().frames(params, state.trial().pose(p));
        // The pale axis yellow would all but vanish on the light background.
        let axis_color = if dark { AXIS_COLOR } else { AXIS_COLOR_LIGHT };
        let linkage = linkage(state, &frames, scale, axis_color);
        scene.segments.extend(linkage.segments);
        scene.spheres.extend(linkage.spheres);
        self.frame_axes(&mut scene, &frames, scale);
        hand_frame(&mut scene, state, scale);
        if explored.is_none() {
            corrected_linkage(&mut scene, state, p, scale);
        }
        // Measured LED, predicted endpoint and the error between them.
        let endpoint = match &explored {
            Some(e) => Some(Self::v(&state.model().endpoint(&e.parameters, state.trial().pose(p)))),
            None => state.cal.fit().predicted.get(p).map(Self::v),
        };
        if let (Some(y), Some(x)) = (state.trial().measured.get(p).map(Self::v), endpoint) {
            scene.spheres.push(Sphere { center: y, radius: 2.6 * scale, color: MEASURED });
            scene.spheres.push(Sphere { center: x, radius: 2.6 * scale, color: PREDICTED });
            scene.segments.push(Segment { a: y, b: x, radius: 0.7 * scale, color: ERROR });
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

    /// The drawn joint axes (screw axes) with their names, for labels: the
    /// same walk over the links as the scene's, so they follow the linkage
    /// wherever the explorer swings it.
    pub(super) fn axis_labels(&self, state: &AppState) -> Vec<(Vector3<f32>, String)> {
        let explored = explored_parameters(state);
        let params = explored.as_ref().map_or(state.cal.parameters(), |(_, q)| &q[..]);
        let frames = state.model().frames(params, state.trial().pose(selected_pose(state)));
        linkage(state, &frames, self.shape_scale(), AXIS_COLOR).labels
    }

    /// The measured and predicted traces through the `drawn` poses, and the
    /// explorer's, initial and compared ones.
    fn traces(&self, scene: &mut Scene, state: &AppState, explored: Option<&Explored>, drawn: &[usize], scale: f32) {
        let trial = state.trial();
        let at = |points: &[Vector3<f64>]| -> Vec<Vector3<f32>> {
            drawn.iter().filter_map(|&q| points.get(q)).map(Self::v).collect()
        };
        scene.polyline(&at(&trial.measured), 0.45 * scale, MEASURED, false);
        // A planar singular vector moves about the initial estimate.
        let about = match explored {
            Some(Explored { set: SvSet::Planar, .. }) => state.cal.initial_fit(),
            _ => state.cal.fit(),
        };
        scene.polyline(&at(&about.predicted), 0.45 * scale, PREDICTED, true);
        if let Some(e) = explored {
            scene.polyline(&e.trace, 0.3 * scale, GHOST, false);
        }
        if self.show_initial_trace {
            scene.polyline(&at(&state.cal.initial_fit().predicted), 0.3 * scale, INITIAL, true);
        }
        // The compared trial's parameters on this trial's motion.
        if let Some(c) = &state.compare {
            let other = state.model().endpoints(c.cal.parameters(), &inputs_at(state, drawn));
            scene.polyline(&other.iter().map(Self::v).collect::<Vec<_>>(), 0.4 * scale, COMPARE, true);
        }
    }

    /// Each frame's axes (`show_frames`) and the tracker's (`show_tracker_frame`).
    fn frame_axes(&self, scene: &mut Scene, frames: &[Frame], scale: f32) {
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
    }

    /// The columns of C_p (section 3.1) drawn at the selected pose's predicted
    /// fingertip: the parameter picked in the table, or every identified one
    /// with `show_jacobian`. Each arrow is the fingertip's motion for +1 mm
    /// (lengths) or +0.01 rad (angles) of its parameter, times `gain`, so
    /// that the longest is about 30 mm. Empty when none is asked for.
    pub fn jacobian_arrows(&self, state: &AppState) -> (Vec<JacobianArrow>, f64) {
        let cal = &state.cal;
        let wanted: Vec<usize> = match state.jacobian.parameter {
            Some(j) if cal.identified().contains(&j) => vec![j],
            _ if self.show_jacobian || state.jacobian.all => cal.identified().to_vec(),
            _ => return (Vec::new(), 1.0),
        };
        let p = selected_pose(state);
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
}

/// Where the explorer's swing has moved the parameters, when a singular
/// vector is selected: the linkage is drawn there.
/// The hand of a hand-frame import (DESIGN §4.11), while its trial is on
/// screen: the hand markers' mean shape in frame −1, and frame −1's axes at
/// the shape's centre (the frame moves with the hand, so the finger's base
/// stays put against it).
fn hand_frame(scene: &mut Scene, state: &AppState, scale: f32) {
    let lab = &state.lab;
    let Some(hand) = lab.imported.as_ref().and_then(|i| i.hand.as_ref()) else { return };
    if lab.installed != Some(state.loaded.revision) {
        return;
    }
    let shape: Vec<Vector3<f32>> = hand.shape.iter().map(FingerView::v).collect();
    let centre = shape.iter().sum::<Vector3<f32>>() / shape.len().max(1) as f32;
    for (k, a) in shape.iter().enumerate() {
        let b = shape[(k + 1) % shape.len()];
        scene.segments.push(Segment { a: *a, b, radius: 0.9 * scale, color: HAND });
        scene.spheres.push(Sphere { center: *a, radius: 3.0 * scale, color: HAND });
    }
    for (k, color) in AXIS.iter().enumerate() {
        let mut dir = Vector3::zeros();
        dir[k] = 1.0;
        scene.segments.push(Segment { a: centre, b: centre + dir * 30.0 * scale, radius: 0.9 * scale, color: *color });
    }
}

fn explored_parameters(state: &AppState) -> Option<(SvSet, Vec<f64>)> {
    state.singular_vector().map(|sv| (sv.set, sv.displaced(state.explorer.amplitude, state.explorer.phase)))
}

/// The pose whose linkage is drawn.
fn selected_pose(state: &AppState) -> usize {
    state.playback.pose.min(state.trial().len().saturating_sub(1))
}

/// A pose selection, as rings of larger spheres on the measured trace; then
/// outlying, excluded and held-out poses on it (within the marker budget).
fn pose_markers(scene: &mut Scene, state: &AppState, marked: &[Marked; 3], scale: f32) {
    let measured = &state.trial().measured;
    if let Some(sel) = state.pose_selection() {
        for &q in &sel.poses {
            if let Some(y) = measured.get(q) {
                scene.spheres.push(Sphere { center: FingerView::v(y), radius: 3.0 * scale, color: SELECTED });
            }
        }
    }
    let [outliers, excluded, test] = marked;
    for (marked, radius, color) in [(outliers, 2.2, OUTLIER), (excluded, 1.6, EXCLUDED), (test, 1.3, TEST)] {
        for &q in &marked.poses {
            let Some(y) = measured.get(q).map(FingerView::v) else { continue };
            scene.spheres.push(Sphere { center: y, radius: radius * scale, color });
        }
    }
    for &q in &outliers.poses {
        if let (Some(y), Some(x)) = (measured.get(q), state.cal.fit().predicted.get(q)) {
            let (a, b) = (FingerView::v(y), FingerView::v(x));
            scene.segments.push(Segment { a, b, radius: 0.35 * scale, color: OUTLIER });
        }
    }
}

/// Errors in variables: the linkage at the pose's corrected angles q^, thin,
/// ending at f(q^): where the fit says the finger was.
fn corrected_linkage(scene: &mut Scene, state: &AppState, p: usize, scale: f32) {
    let Some(q_hat) = state.cal.corrected_inputs() else { return };
    let k = state.model().n_inputs();
    let Some(q) = q_hat.get(p * k..(p + 1) * k) else { return };
    let frames = state.model().frames(state.cal.parameters(), q);
    let o: Vec<Vector3<f32>> = frames.iter().map(|f| FingerView::v(&f.origin)).collect();
    // From the first joint on: the fixed offset from the tracker is not drawn.
    for w in o.windows(2).skip(1) {
        scene.segments.push(Segment { a: w[0], b: w[1], radius: 1.0 * scale, color: CORRECTED });
    }
    if let Some(&tip) = o.last() {
        scene.spheres.push(Sphere { center: tip, radius: 2.2 * scale, color: CORRECTED });
    }
}

/// The linkage at one pose's frames. Each link k runs from frame k to frame
/// k+1. The first link, when fixed, is the offset from the tracker (metres
/// away): not drawn. A link turned by an optional sensor (the base's
/// abduction) is thin, with its axis where it passes nearest the link's far
/// end; the others are bones with a joint at their start, and the first
/// joint's axis (the MCP's flexion axis) is drawn.
fn linkage(state: &AppState, frames: &[Frame], scale: f32, axis_color: [f32; 4]) -> Linkage {
    let model = state.model();
    let o: Vec<Vector3<f32>> = frames.iter().map(|f| FingerView::v(&f.origin)).collect();
    let axis = |f: &Frame, at: Vector3<f32>, len: f32| Segment {
        a: at - FingerView::v(&f.z()) * len,
        b: at + FingerView::v(&f.z()) * len,
        radius: 0.8 * scale,
        color: axis_color,
    };
    let optional_sensor = |input: &str| model.inputs().iter().any(|i| i.name == input && i.default.is_some());
    let mut out = Linkage::default();
    let mut first_axis_drawn = false;
    for (k, link) in model.links().iter().enumerate().take(o.len().saturating_sub(1)) {
        let (a, b) = (o[k], o[k + 1]);
        let (Link::Dh { joint, .. } | Link::Hayati { joint, .. }) = link;
        let z = FingerView::v(&frames[k].z());
        let label = |input: &str| format!("z{} ({input} axis)", k as i64 - 1);
        match joint {
            Joint::Fixed { .. } if k == 0 => {}
            Joint::Linear { input, .. } | Joint::Coupled { inputs: [input, _], .. } if optional_sensor(input) => {
                out.segments.push(Segment { a, b, radius: 1.2 * scale, color: INITIAL });
                out.spheres.push(Sphere { center: a, radius: 2.5 * scale, color: INITIAL });
                let centre = a + z * (b - a).dot(&z);
                out.segments.push(axis(&frames[k], centre, 22.0 * scale));
                out.labels.push((centre + z * 22.0 * scale, label(input)));
            }
            Joint::Fixed { .. } => out.segments.push(Segment { a, b, radius: 3.5 * scale, color: BONE }),
            Joint::Linear { input, .. } | Joint::Measured { input } | Joint::Coupled { inputs: [input, _], .. } => {
                out.segments.push(Segment { a, b, radius: 3.5 * scale, color: BONE });
                out.spheres.push(Sphere { center: a, radius: 4.8 * scale, color: JOINT });
                if !first_axis_drawn {
                    out.segments.push(axis(&frames[k], a, 18.0 * scale));
                    out.labels.push((a + z * 20.0 * scale, label(input)));
                    first_axis_drawn = true;
                }
            }
        }
    }
    out
}

/// One column of C_p as drawn: the fingertip's motion for a unit change.
#[derive(Debug, Clone, PartialEq)]
pub struct JacobianArrow {
    pub parameter: usize,
    pub name: String,
    /// The unit change, in words ("1 mm", "0.01 rad").
    pub per: String,
    pub from: Vector3<f64>,
    pub motion_mm: Vector3<f64>,
    pub color: [f32; 4],
}
