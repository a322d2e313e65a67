//! Colours that mean the same in every view: the measured and predicted
//! fingertip and the error between them, which poses are held out, which are
//! outliers, which are excluded, and the compared trial.
//!
//! The series stay apart for a reader with deuteranopia or protanopia: blue,
//! orange and pink for measured, predicted and error, bluish green and dark
//! blue for outliers and held-out poses, and vermillion, yellow and sky blue
//! for x, y and z (mostly Okabe and Ito's palette). The old green measured and
//! orange predicted were close for a protanope, the old magenta outliers and
//! cyan held-out poses closer still for a deuteranope, and the plots' red x
//! and green y one colour for both. `tests/it/colour_vision.rs` checks it on
//! a simulated screenshot.

/// The tracker's fingertip points.
pub const MEASURED: [f32; 4] = [0.23, 0.44, 1.00, 1.0];
/// The model's fingertip.
pub const PREDICTED: [f32; 4] = [0.90, 0.62, 0.00, 1.0];
/// The error between them.
pub const ERROR: [f32; 4] = [1.00, 0.56, 0.82, 1.0];

/// Held-out (test) poses.
pub const TEST: [f32; 4] = [0.00, 0.45, 0.70, 1.0];
/// Poses whose error exceeds the outlier threshold.
pub const OUTLIER: [f32; 4] = [0.00, 0.62, 0.45, 1.0];

/// The y coordinate on the light theme, where the yellow of `AXES` is too pale.
pub const AXES_Y_LIGHT: [f32; 4] = [0.72, 0.60, 0.00, 1.0];
/// The x, y and z coordinates in the plots against time (Figs. 9 and 10).
pub const AXES: [[f32; 4]; 3] = [[0.84, 0.37, 0.00, 1.0], [0.94, 0.89, 0.26, 1.0], [0.34, 0.71, 0.91, 1.0]];

/// The series a reader must tell apart, with their names (the colour-vision test).
pub const SERIES: [(&str, [f32; 4]); 5] =
    [("measured", MEASURED), ("predicted", PREDICTED), ("error", ERROR), ("outlier", OUTLIER), ("held out", TEST)];
/// Poses excluded from the fit by hand.
pub const EXCLUDED: [f32; 4] = [0.50, 0.50, 0.52, 1.0];
/// Poses of a pose selection (experiment design).
pub const SELECTED: [f32; 4] = [0.98, 0.84, 0.20, 1.0];
/// The compared trial's predicted trace.
pub const COMPARE: [f32; 4] = [0.62, 0.48, 0.98, 1.0];

/// The singular-vector explorer's displaced linkage and trace, and the
/// components of a vector that matter.
pub const GHOST: [f32; 4] = [0.35, 0.90, 0.85, 1.0];
/// Errors in variables: the linkage at the corrected angles (light grey-blue).
pub const CORRECTED: [f32; 4] = [0.70, 0.78, 0.95, 1.0];
/// The hand markers' shape of a hand-frame import (skin tone, apart from every trace's hue).
pub const HAND: [f32; 4] = [0.80, 0.55, 0.42, 1.0];

pub const fn color32(c: [f32; 4]) -> egui::Color32 {
    egui::Color32::from_rgb((c[0] * 255.0) as u8, (c[1] * 255.0) as u8, (c[2] * 255.0) as u8)
}

/// The k-th of a set of series (parameters): evenly spaced hues.
pub fn series(k: usize) -> [f32; 4] {
    let c = egui::Color32::from(egui::epaint::Hsva::new((k as f32 * 0.13) % 1.0, 0.65, 0.95, 1.0));
    [c.r() as f32 / 255.0, c.g() as f32 / 255.0, c.b() as f32 / 255.0, 1.0]
}
