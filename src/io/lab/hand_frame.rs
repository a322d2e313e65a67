//! The hand's frame from markers on the back of the hand (DESIGN §4.11):
//! per frame, the least-squares rigid fit (Kabsch) of the markers' mean
//! shape to the markers seen, so that the fingertip can be expressed in a
//! frame that moves with the hand. Frame −1 is the hand at its reference
//! placement: the mean shape fitted to the markers' average positions over
//! the recording. A hand that never moves leaves every position as it was.

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::Serialize;

use super::track::MarkerTrack;
use crate::error::{Error, Result};

/// A marker whose rigid-fit residual RMS is above this, mm, is named in a
/// warning: skin moves a marker by a millimetre or two, a loose one more.
pub const SKIN_WARNING_MM: f64 = 2.0;
/// The mean shape's refinements (generalised Procrustes): the shape
/// settles in two, the third is margin.
const SHAPE_ROUNDS: usize = 3;
/// The smoothing's gain on white noise: √(Σ w²) / Σ w of `smoothed_hand`'s weights.
pub const SMOOTHING_NOISE_FACTOR: f64 = 0.443_15;
/// Three markers closer than this to a line give no rotation, mm.
const MIN_SPREAD_MM: f64 = 5.0;

/// One frame's hand placement: tracker = rotation · hand + translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Placement {
    /// A tracker point in the hand frame.
    pub fn to_hand(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.transpose() * (p - self.translation)
    }
    /// A hand-frame point in the tracker's frame.
    pub fn to_tracker(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }
}

/// The hand through a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct HandFrame {
    pub labels: Vec<String>,
    /// The markers' mean shape in the hand frame (frame −1), mm.
    pub shape: Vec<Vector3<f64>>,
    /// Per marker frame; `None` with fewer than three markers seen.
    pub placements: Vec<Option<Placement>>,
    /// Per marker frame: the rigid fit's residual RMS over the markers seen, mm.
    pub residual_mm: Vec<Option<f64>>,
    pub report: HandReport,
}

/// What the report says of the hand (`import --json`'s `hand`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HandReport {
    pub markers: Vec<String>,
    /// How far the hand frame's origin travels on each tracker axis (max − min), mm.
    pub travel_mm: [f64; 3],
    /// The largest rotation of the hand from its reference placement, degrees.
    pub turn_deg: f64,
    /// The rigid fit's residual over every marker seen in every frame, mm.
    pub residual_rms_mm: f64,
    pub per_marker: Vec<MarkerResidual>,
    /// Frames with fewer than three hand markers seen (gaps of the hand frame).
    pub frames_dropped: usize,
}

/// One hand marker's distance from the rigid shape (skin motion).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarkerResidual {
    pub label: String,
    pub rms_mm: f64,
    pub worst_mm: f64,
    /// Frames in which the marker was seen and the hand frame known.
    pub frames: usize,
}

/// The rigid placement that best maps `shape` onto `seen` (Kabsch): the
/// pairs are (shape point, seen point).
fn kabsch(pairs: &[(Vector3<f64>, Vector3<f64>)]) -> Placement {
    let n = pairs.len() as f64;
    let cs = pairs.iter().map(|p| p.0).sum::<Vector3<f64>>() / n;
    let cy = pairs.iter().map(|p| p.1).sum::<Vector3<f64>>() / n;
    let h: Matrix3<f64> = pairs.iter().map(|(s, y)| (s - cs) * (y - cy).transpose()).sum();
    let svd = h.svd(true, true);
    let rotation = match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => {
            let d = (v_t.transpose() * u.transpose()).determinant().signum();
            v_t.transpose() * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose()
        }
        _ => Matrix3::identity(),
    };
    Placement { rotation, translation: cy - rotation * cs }
}

impl HandFrame {
    /// The hand frame of `tracks` (one per hand marker, frames aligned: one
    /// file's), each smoothed first (`smoothed_hand`).
    pub fn fit(tracks: &[MarkerTrack]) -> Result<HandFrame> {
        let smooth: Vec<MarkerTrack> = tracks.iter().map(smoothed_hand).collect();
        HandFrame::fit_raw(&smooth)
    }

    /// The hand frame of `tracks` as they are.
    fn fit_raw(tracks: &[MarkerTrack]) -> Result<HandFrame> {
        let labels: Vec<String> = tracks.iter().map(|t| t.label.clone()).collect();
        check_hand_labels(&labels.iter().map(String::as_str).collect::<Vec<_>>())?;
        let frames = tracks[0].positions.len();
        let seen = |f: usize| tracks.iter().filter(|t| t.positions[f].is_some()).count();
        let all = (0..frames).find(|&f| seen(f) == tracks.len()).ok_or_else(|| {
            Error::new(format!("no frame shows all the hand markers ({}) at once", labels.join(", ")))
        })?;
        let mut shape: Vec<Vector3<f64>> = tracks.iter().map(|t| t.positions[all].unwrap_or_default()).collect();
        check_spread(&shape, &labels)?;
        for _ in 0..SHAPE_ROUNDS {
            shape = refined_shape(tracks, &shape);
        }
        // The reference placement: the shape fitted to the markers' average positions.
        let average: Vec<(Vector3<f64>, Vector3<f64>)> = tracks
            .iter()
            .zip(&shape)
            .filter_map(|(t, s)| {
                let seen: Vec<Vector3<f64>> = t.positions.iter().flatten().copied().collect();
                (!seen.is_empty()).then(|| (*s, seen.iter().sum::<Vector3<f64>>() / seen.len() as f64))
            })
            .collect();
        let reference = kabsch(&average);
        let shape: Vec<Vector3<f64>> = shape.iter().map(|s| reference.to_tracker(s)).collect();
        let placements: Vec<Option<Placement>> = (0..frames).map(|f| place(tracks, &shape, f)).collect();
        let mut hand = HandFrame { labels, shape, residual_mm: vec![None; frames], placements, report: empty_report() };
        hand.measure(tracks);
        Ok(hand)
    }

    /// Residuals per frame and per marker, travel and turn.
    fn measure(&mut self, tracks: &[MarkerTrack]) {
        let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
        // The hand's travel is its markers' centre's, not frame −1's origin's
        // (which may lie metres away, at the tracker).
        let centre = self.shape.iter().sum::<Vector3<f64>>() / self.shape.len() as f64;
        let mut turn: f64 = 0.0;
        let mut per: Vec<(f64, f64, usize)> = vec![(0.0, 0.0, 0); tracks.len()];
        let (mut total, mut count) = (0.0, 0usize);
        for (f, placement) in self.placements.iter().enumerate() {
            let Some(p) = placement else { continue };
            let c = p.to_tracker(&centre);
            lo = lo.inf(&c);
            hi = hi.sup(&c);
            turn = turn.max(Rotation3::from_matrix_unchecked(p.rotation).angle());
            let mut frame_sum = 0.0;
            let mut frame_n = 0;
            for (m, t) in tracks.iter().enumerate() {
                let Some(y) = t.positions[f] else { continue };
                let e = (p.to_tracker(&self.shape[m]) - y).norm();
                per[m] = (per[m].0 + e * e, per[m].1.max(e), per[m].2 + 1);
                frame_sum += e * e;
                frame_n += 1;
            }
            total += frame_sum;
            count += frame_n;
            self.residual_mm[f] = Some((frame_sum / frame_n as f64).sqrt());
        }
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        self.report = HandReport {
            markers: self.labels.clone(),
            travel_mm: [0, 1, 2].map(|k| finite(hi[k] - lo[k])),
            turn_deg: turn.to_degrees(),
            residual_rms_mm: if count > 0 { (total / count as f64).sqrt() } else { 0.0 },
            per_marker: per
                .iter()
                .zip(&self.labels)
                .map(|(&(ss, worst, n), label)| MarkerResidual {
                    label: label.clone(),
                    rms_mm: if n > 0 { (ss / n as f64).sqrt() } else { 0.0 },
                    worst_mm: worst,
                    frames: n,
                })
                .collect(),
            frames_dropped: self.placements.iter().filter(|p| p.is_none()).count(),
        };
    }

    /// The fingertip in the hand frame; a frame without the hand is a gap.
    pub fn express(&self, tip: &MarkerTrack) -> MarkerTrack {
        let positions = tip
            .positions
            .iter()
            .zip(&self.placements)
            .map(|(y, p)| match (y, p) {
                (Some(y), Some(p)) => Some(p.to_hand(y)),
                _ => None,
            })
            .collect();
        MarkerTrack { positions, ..tip.clone() }
    }

    /// The tracker's σ per coordinate as the rigid fit's residual tells it,
    /// mm: the residuals have 3n − 6 degrees of freedom among n markers.
    pub fn marker_sigma_mm(&self) -> f64 {
        let n = self.shape.len() as f64;
        self.report.residual_rms_mm * (n / (3.0 * n - 6.0)).sqrt()
    }

    /// The mean of `point_variance_mm2` over `points`: what the hand frame's
    /// noise adds to a fit's floor (the import's check, DESIGN §4.11).
    pub fn mean_point_variance_mm2(&self, points: &[Vector3<f64>], sigma_mm: f64) -> f64 {
        points.iter().map(|y| self.point_variance_mm2(y, sigma_mm)).sum::<f64>() / points.len().max(1) as f64
    }

    /// E|δp|² of a hand-frame point from the rigid fit's noise, mm²: the
    /// translation's 3σ²/n and the rotation's σ² (Σ |q|²I − q q^T)⁻¹ carried
    /// by the lever arm r = p − c (q the shape about its centre c).
    pub fn point_variance_mm2(&self, p: &Vector3<f64>, sigma_mm: f64) -> f64 {
        let n = self.shape.len() as f64;
        let c = self.shape.iter().sum::<Vector3<f64>>() / n;
        let inertia: Matrix3<f64> = self
            .shape
            .iter()
            .map(|s| (s - c).norm_squared() * Matrix3::identity() - (s - c) * (s - c).transpose())
            .sum();
        let Some(rotation) = inertia.try_inverse() else { return f64::INFINITY };
        let r = (p - c).cross_matrix();
        sigma_mm * sigma_mm * (3.0 / n + (r * rotation * r.transpose()).trace())
    }

    /// The warning for a marker that moves against the others, if one does.
    pub fn skin_warning(&self) -> Option<String> {
        let worst = self.report.per_marker.iter().max_by(|a, b| a.rms_mm.total_cmp(&b.rms_mm))?;
        (worst.rms_mm > SKIN_WARNING_MM).then(|| {
            format!(
                "hand marker `{}` moves against the others: its rigid-fit residual is {:.2} mm RMS, worst {:.2} mm \
                 (all markers {:.2} mm); skin motion or a loose marker bends the hand frame: leave it out of \
                 --hand-markers if three others remain",
                worst.label, worst.rms_mm, worst.worst_mm, self.report.residual_rms_mm
            )
        })
    }
}

/// Three or more hand markers (a rigid fit needs three points off a line).
pub fn check_hand_labels(labels: &[&str]) -> Result<()> {
    if labels.len() < 3 {
        return Err(Error::new(format!(
            "--hand-markers needs three or more labels, not {} ({})",
            labels.len(),
            labels.join(", ")
        )));
    }
    Ok(())
}

/// A hand marker smoothed by the binomial filter C(8, k)/256 over the
/// frames that have it (weights renormalised at a gap's edge). A hand moves
/// slowly: the filter's 14 ms spread shifts a hand accelerating at 0.05 m/s²
/// by 0.005 mm, while it cuts the tracker's noise to 0.44 of itself. That
/// matters: the fingertip sits 80–100 mm from the hand markers' centre, so
/// a rotation noise of 0.01 rad moves it by a millimetre, and rotation noise
/// also shrinks the fingertip's positions toward that centre (E[R̂] ≠ R),
/// which biases the link lengths.
fn smoothed_hand(track: &MarkerTrack) -> MarkerTrack {
    const W: [f64; 9] = [1.0, 8.0, 28.0, 56.0, 70.0, 56.0, 28.0, 8.0, 1.0];
    let p = &track.positions;
    let positions = (0..p.len())
        .map(|f| {
            p[f]?;
            let (mut sum, mut w) = (Vector3::zeros(), 0.0);
            for (k, wk) in W.iter().enumerate() {
                if let Some(y) = (f + k).checked_sub(4).and_then(|g| p.get(g)).copied().flatten() {
                    sum += y * *wk;
                    w += wk;
                }
            }
            Some(sum / w)
        })
        .collect();
    MarkerTrack { positions, ..track.clone() }
}

fn empty_report() -> HandReport {
    HandReport {
        markers: Vec::new(),
        travel_mm: [0.0; 3],
        turn_deg: 0.0,
        residual_rms_mm: 0.0,
        per_marker: Vec::new(),
        frames_dropped: 0,
    }
}

/// The shape fitted to frame f's seen markers; `None` with fewer than three.
fn place(tracks: &[MarkerTrack], shape: &[Vector3<f64>], f: usize) -> Option<Placement> {
    let pairs: Vec<(Vector3<f64>, Vector3<f64>)> =
        tracks.iter().zip(shape).filter_map(|(t, s)| t.positions[f].map(|y| (*s, y))).collect();
    (pairs.len() >= 3).then(|| kabsch(&pairs))
}

/// Each marker's average over the frames, brought back through each
/// frame's fit: one round of generalised Procrustes.
fn refined_shape(tracks: &[MarkerTrack], shape: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut sum = vec![Vector3::zeros(); tracks.len()];
    let mut n = vec![0usize; tracks.len()];
    for f in 0..tracks[0].positions.len() {
        let Some(p) = place(tracks, shape, f) else { continue };
        for (m, t) in tracks.iter().enumerate() {
            if let Some(y) = t.positions[f] {
                sum[m] += p.to_hand(&y);
                n[m] += 1;
            }
        }
    }
    sum.iter().zip(&n).zip(shape).map(|((s, &n), old)| if n > 0 { s / n as f64 } else { *old }).collect()
}

/// The markers must span a plane: a line gives no rotation about itself.
fn check_spread(shape: &[Vector3<f64>], labels: &[String]) -> Result<()> {
    let c = shape.iter().sum::<Vector3<f64>>() / shape.len() as f64;
    let m: Matrix3<f64> = shape.iter().map(|s| (s - c) * (s - c).transpose()).sum();
    let mut sv: Vec<f64> = m.symmetric_eigenvalues().iter().map(|v| v.max(0.0).sqrt()).collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    if sv[1] < MIN_SPREAD_MM {
        return Err(Error::new(format!(
            "the hand markers ({}) lie within {:.1} mm of a line: a rigid frame needs three that span a plane",
            labels.join(", "),
            sv[1]
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(label: &str, positions: Vec<Option<Vector3<f64>>>) -> MarkerTrack {
        let times = (0..positions.len()).map(|f| f as f64 / 100.0).collect();
        MarkerTrack {
            label: label.into(),
            rate_hz: 100.0,
            times,
            positions,
            zero_frames: 0,
            frames_claimed: None,
            units: "mm".into(),
            format: "CSV",
        }
    }

    /// Four markers on a hand that turns and travels; frame 7 does not see A.
    fn moving() -> (Vec<MarkerTrack>, Vec<Placement>) {
        let shape = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(60.0, 5.0, 0.0),
            Vector3::new(20.0, 50.0, 3.0),
            Vector3::new(30.0, 20.0, 25.0),
        ];
        let truth: Vec<Placement> = (0..200)
            .map(|f| {
                let a = f as f64 * 0.01;
                let rotation = *Rotation3::from_euler_angles(0.3 * a.sin(), 0.2 * a, -0.4 * a.cos()).matrix();
                Placement { rotation, translation: Vector3::new(100.0 * a, 50.0 * a.sin(), -30.0 * a) }
            })
            .collect();
        let tracks = (0..4)
            .map(|m| {
                let p = truth.iter().enumerate().map(|(f, p)| (f != 7 || m != 0).then(|| p.to_tracker(&shape[m])));
                track(["A", "B", "C", "D"][m], p.collect())
            })
            .collect();
        (tracks, truth)
    }

    #[test]
    fn a_rigid_hand_is_followed_exactly_and_a_frame_with_two_markers_is_a_gap() {
        let (mut tracks, truth) = moving();
        tracks.pop();
        let hand = HandFrame::fit(&tracks).unwrap();
        assert!(hand.placements[7].is_none());
        assert_eq!(hand.report.frames_dropped, 1);
        // Smoothing a hand that turns 0.004 rad and travels 1 mm a frame
        // bends its markers by about 0.02 mm.
        assert!(hand.report.residual_rms_mm < 0.05, "{}", hand.report.residual_rms_mm);
        // Frame −1 differs from the truth's by one rigid transform: the
        // relative motion between any two frames is the truth's.
        // Tracker = H_f G: the motion from frame a to frame b, R_b R_a^T, is G-free.
        let rel = |p: &Placement, q: &Placement| q.rotation * p.rotation.transpose();
        let (a, b) = (hand.placements[10].unwrap(), hand.placements[150].unwrap());
        let e = (rel(&a, &b) - rel(&truth[10], &truth[150])).norm();
        assert!(e < 3e-3, "{e}: more than the smoothing of a hand turning this fast");
        assert!(hand.report.travel_mm[0] > 150.0 && hand.report.turn_deg > 10.0);
        assert!(hand.skin_warning().is_none());
    }

    #[test]
    fn a_still_hand_leaves_the_tracker_frame_as_it_was() {
        let p = |v: Vector3<f64>| (0..50).map(|_| Some(v)).collect::<Vec<_>>();
        let tracks = vec![
            track("A", p(Vector3::new(1.0, 2.0, 3.0))),
            track("B", p(Vector3::new(70.0, 2.0, 3.0))),
            track("C", p(Vector3::new(1.0, 60.0, 8.0))),
        ];
        let hand = HandFrame::fit(&tracks).unwrap();
        let tip = track("T", p(Vector3::new(30.0, -40.0, 12.0)));
        let there = hand.express(&tip).positions[10].unwrap();
        assert!((there - Vector3::new(30.0, -40.0, 12.0)).norm() < 1e-9);
        let w = [1.0, 8.0, 28.0, 56.0, 70.0, 56.0, 28.0, 8.0, 1.0f64];
        let gain = w.iter().map(|w| w * w).sum::<f64>().sqrt() / w.iter().sum::<f64>();
        assert!((gain - SMOOTHING_NOISE_FACTOR).abs() < 1e-5);
    }

    #[test]
    fn a_marker_that_slides_is_named() {
        let (mut tracks, _) = moving();
        for (f, p) in tracks[2].positions.iter_mut().enumerate() {
            if let Some(p) = p {
                p.x += 12.0 * (f as f64 * 0.1).sin();
            }
        }
        let hand = HandFrame::fit(&tracks).unwrap();
        let w = hand.skin_warning().expect("a warning");
        assert!(w.contains("`C`"), "{w}");
    }

    #[test]
    fn bad_hands_are_refused() {
        let (tracks, _) = moving();
        assert!(HandFrame::fit(&tracks[..2]).unwrap_err().to_string().contains("three or more"));
        let line: Vec<MarkerTrack> = (0..3)
            .map(|m| track("L", (0..20).map(|_| Some(Vector3::new(m as f64 * 30.0, 0.0, 0.0))).collect()))
            .collect();
        assert!(HandFrame::fit(&line).unwrap_err().to_string().contains("line"));
        let hidden: Vec<MarkerTrack> =
            tracks.iter().map(|t| MarkerTrack { positions: vec![None; t.positions.len()], ..t.clone() }).collect();
        assert!(HandFrame::fit(&hidden).unwrap_err().to_string().contains("no frame shows all"));
    }
}
