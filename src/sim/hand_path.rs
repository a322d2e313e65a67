//! A hand that moves while the finger curls (DESIGN §4.11): three markers
//! on the back of the hand, the hand travelling about 200 × 140 × 200 mm
//! and turning by up to about 25°, as a lab's recording does. The finger's
//! truth is in the hand's frame −1 as the import defines it, so a fit in
//! that frame must find the truth again.

use nalgebra::{Rotation3, Vector3};

/// The hand markers' labels, after `MARKER_LABELS` in the files written.
pub const HAND_LABELS: [&str; 3] = ["HAND_TOP", "HAND_LEFT", "HAND_RIGHT"];

/// Where the hand markers sit relative to the mean fingertip, mm (frame −1):
/// behind the knuckles, about 60 mm apart.
const SHAPE_MM: [[f64; 3]; 3] = [[-25.0, 0.0, -125.0], [-10.0, 30.0, -70.0], [-10.0, -30.0, -70.0]];

/// The hand's rigid motion at time t, s, about `pivot`: a slow wander
/// (periods of 7 to 13 s, so it never repeats the finger's 4 s curl).
pub fn hand_motion(t: f64, pivot: &Vector3<f64>, p: &Vector3<f64>) -> Vector3<f64> {
    let w = |period: f64, phase: f64| (std::f64::consts::TAU * t / period + phase).sin();
    let rotation = Rotation3::from_euler_angles(0.30 * w(11.0, 0.3), 0.25 * w(9.0, 1.1), 0.40 * w(13.0, 2.0));
    let travel = Vector3::new(110.0 * w(10.0, 0.0), 70.0 * w(7.0, 1.0), 105.0 * w(12.0, 2.0));
    rotation * (p - pivot) + pivot + travel
}

/// The hand markers' positions in frame −1 for a finger whose tip averages `mean_tip`.
pub fn hand_shape(mean_tip: &Vector3<f64>) -> [Vector3<f64>; 3] {
    SHAPE_MM.map(|s| mean_tip + Vector3::new(s[0], s[1], s[2]))
}
