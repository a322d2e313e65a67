//! A simulated lab session (DESIGN §4.11): the index finger curling, its
//! tip seen by a 100 Hz marker tracker beside a still wrist marker and a
//! slowly moving MCP marker, and its glove angles logged at 50 Hz on a
//! clock of their own, as a lab records them. The import's round trips, the
//! alignment view's tests and the import benchmark build their recordings
//! here, so that they all read the same session.

use c3dio::prelude::*;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

use super::hand_path::{hand_motion, hand_shape, HAND_LABELS};
use super::motion::{curl_inputs, simulate, CurlOptions, Noise};
use crate::io::lab::{HandFrame, MarkerTrack};
use crate::kinematics::Model;

/// The true motion is simulated this finely, Hz; the tracker and the glove
/// sample it on their own clocks.
pub const FINE_HZ: f64 = 1000.0;
/// The tracker's frame rate, Hz.
pub const MARKER_HZ: f64 = 100.0;
/// The glove's sample period on its own clock, s (50 Hz).
pub const GLOVE_PERIOD_S: f64 = 0.02;
/// The marker labels, in the order the writers write them.
pub const MARKER_LABELS: [&str; 3] = ["WRIST", "FINGERTIP", "MCP"];

/// How a session is recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct LabSessionOptions {
    pub seconds: f64,
    pub seed: u64,
    /// Marker time = glove time + this, s: the glove starts later.
    pub offset_s: f64,
    /// The glove's clock runs fast by this, s/s: its sample j (glove time
    /// 0.02 j) is taken at marker time offset + 0.02 j / (1 + drift).
    pub drift: f64,
    /// The glove's noise on each angle, rad.
    pub glove_noise_rad: f64,
    /// The tracker's noise on each coordinate, mm.
    pub position_noise_mm: f64,
    /// Marker frames in which the fingertip is hidden.
    pub hidden: Vec<usize>,
    /// The hand moves (`hand_path.rs`), carrying the finger, and three hand
    /// markers are recorded; `HAND_LEFT` is hidden in frames 300 to 309.
    pub moving_hand: bool,
    /// More markers written after those (`EXTRA1`, …, riding on the
    /// fingertip), for a file as wide as a whole hand's.
    pub extra_markers: usize,
}

impl Default for LabSessionOptions {
    fn default() -> Self {
        LabSessionOptions {
            seconds: 24.0,
            seed: 1,
            offset_s: 0.37,
            drift: 0.0,
            glove_noise_rad: 0.01,
            position_noise_mm: Noise::PAPER.position_mm,
            hidden: Vec::new(),
            moving_hand: false,
            extra_markers: 0,
        }
    }
}

/// A recorded session: the tracker's fingertip per frame and the glove's log.
#[derive(Debug, Clone, PartialEq)]
pub struct LabSession {
    /// Per marker frame (100 Hz from 0): the fingertip, mm, `None` when hidden.
    pub tip: Vec<Option<[f64; 3]>>,
    /// Glove samples on its own clock from 0: time, s, and (theta2, theta3, theta4), rad.
    pub glove: Vec<(f64, [f64; 3])>,
    /// Per marker frame: the hand markers (`HAND_LABELS`), mm; empty for a still hand.
    pub hand: Vec<[Option<[f64; 3]>; 3]>,
    /// `LabSessionOptions::extra_markers`.
    pub extra_markers: usize,
}

impl LabSession {
    /// The finger `truth` of the index finger's model curling for
    /// `o.seconds` (a cycle every 4 s), recorded as `o` says.
    pub fn simulate(model: &Model, truth: &[f64], o: &LabSessionOptions) -> LabSession {
        let n = (o.seconds * FINE_HZ) as usize;
        let curl = CurlOptions { poses: n, cycles: o.seconds / 4.0, rate_hz: FINE_HZ, ..CurlOptions::default() };
        let inputs = curl_inputs(model, &curl);
        let noise = Noise { angle_rad: o.glove_noise_rad, position_mm: o.position_noise_mm };
        let t = simulate(model, truth, &inputs, FINE_HZ, noise, o.seed);
        let step = (FINE_HZ / MARKER_HZ) as usize;
        // A hand in motion curls at an uneven tempo too, so no two cycles
        // are alike (a still hand's sessions keep the even curl).
        let warp = |i: usize| -> usize {
            if !o.moving_hand {
                return i;
            }
            let t = i as f64 / FINE_HZ;
            let w = t + 0.35 * (std::f64::consts::TAU * t / 9.0).sin() / (std::f64::consts::TAU / 9.0) * 0.5;
            ((w * FINE_HZ).round().max(0.0) as usize).min(n.saturating_sub(1))
        };
        let mut tip: Vec<Option<[f64; 3]>> = (0..n / step)
            .map(|f| (!o.hidden.contains(&f)).then(|| t.measured[warp(step * f)]).map(|y| [y.x, y.y, y.z]))
            .collect();
        let hand = if o.moving_hand { moving_hand(&mut tip, &t.measured, o) } else { Vec::new() };
        let at = |j: usize| ((o.offset_s + GLOVE_PERIOD_S * j as f64 / (1.0 + o.drift)) * FINE_HZ).round() as usize;
        let glove = (0..)
            .map(|j| (j, at(j)))
            .take_while(|&(_, i)| i + 500 < n)
            .map(|(j, i)| {
                let q = t.pose(warp(i));
                (GLOVE_PERIOD_S * j as f64, [q[1], q[2], q[3]])
            })
            .collect();
        LabSession { tip, glove, hand, extra_markers: o.extra_markers }
    }

    /// The labels the writers write, in order.
    pub fn labels(&self) -> Vec<String> {
        let hand: &[&str] = if self.hand.is_empty() { &[] } else { &HAND_LABELS };
        let extra = (1..=self.extra_markers).map(|k| format!("EXTRA{k}"));
        MARKER_LABELS.iter().chain(hand).map(|s| s.to_string()).chain(extra).collect()
    }

    /// Every marker at a frame, in `labels` order; `None` where hidden.
    pub fn markers_at(&self, f: usize) -> Vec<Option<[f64; 3]>> {
        let [w, m] = LabSession::other_markers(f);
        let mut v = vec![Some(w), self.tip[f], Some(m)];
        if let Some(h) = self.hand.get(f) {
            v.extend_from_slice(h);
        }
        v.extend((1..=self.extra_markers).map(|k| self.tip[f].map(|p| [p[0] + 7.0 * k as f64, p[1], p[2] - 3.0])));
        v
    }

    pub fn marker_frames(&self) -> usize {
        self.tip.len()
    }

    /// The other two markers at a frame: the wrist, still, and the MCP, moving a little.
    pub fn other_markers(frame: usize) -> [[f64; 3]; 2] {
        let s = frame as f64 * 0.01;
        [[-80.0, 10.0, 5.0], [-20.0 + s.sin(), 0.0, 2.0]]
    }

    /// The session as a C3D in metres (`MARKER_LABELS`); a hidden fingertip
    /// has the residual −1 that C3D gives a point no camera saw.
    pub fn c3d(&self) -> C3d {
        let mut c3d = C3d::new();
        for g in ["POINT", "ANALOG", "FORCE_PLATFORM", "TRIAL", "EVENT", "EVENT_CONTEXT", "MANUFACTURER", "SEG"] {
            c3d.parameters.insert_group(g, String::new());
        }
        let labels = self.labels();
        c3d.points.labels = labels.iter().map(|s| s.to_string()).collect();
        c3d.points.descriptions = vec![String::new(); labels.len()];
        c3d.points.units = ['m', ' ', ' ', ' '];
        c3d.points.frame_rate = MARKER_HZ as f32;
        c3d.points.scale_factor = 1.0;
        c3d.points.first_frame = 1;
        c3d.points.last_frame = self.marker_frames().min(u16::MAX as usize) as u16;
        let point = |p: [f64; 3]| MarkerPoint::new(p[0] as f32 / 1000.0, p[1] as f32 / 1000.0, p[2] as f32 / 1000.0);
        let hidden = MarkerPoint { residual: -1.0, ..MarkerPoint::new(0.0, 0.0, 0.0) };
        for f in 0..self.marker_frames() {
            c3d.points.points.push_row(self.markers_at(f).into_iter().map(|p| p.map_or(hidden, point)).collect());
        }
        c3d
    }

    /// The session as Qualisys QTM exports a TSV (its header lines as QTM
    /// writes them, a `TIME_STAMP` with two values and a `TRAJECTORY_TYPES`
    /// row); a hidden marker is written as 0.000 in even frames and left
    /// empty in odd ones, as QTM does by its export option.
    pub fn qualisys_tsv(&self) -> String {
        let labels = self.labels();
        let mut out = format!(
            "NO_OF_FRAMES\t{}\nNO_OF_CAMERAS\t8\nNO_OF_MARKERS\t{}\nFREQUENCY\t{MARKER_HZ}\nNO_OF_ANALOG\t0\n\
             ANALOG_FREQUENCY\t0\nDESCRIPTION\t--\nTIME_STAMP\t2026-12-21, 10:42:07.315\t1183.40213050\n\
             DATA_INCLUDED\t3D\nMARKER_NAMES\t{}\nTRAJECTORY_TYPES\t{}\nFrame\tTime",
            self.marker_frames(),
            labels.len(),
            labels.join("\t"),
            labels.iter().map(|_| "Measured").collect::<Vec<_>>().join("\t"),
        );
        for l in &labels {
            out.push_str(&format!("\t{l} X\t{l} Y\t{l} Z"));
        }
        out.push('\n');
        for f in 0..self.marker_frames() {
            out.push_str(&format!("{}\t{:.5}", f + 1, f as f64 / MARKER_HZ));
            for p in self.markers_at(f) {
                match p {
                    Some(p) => out.push_str(&format!("\t{:.3}\t{:.3}\t{:.3}", p[0], p[1], p[2])),
                    None if f % 2 == 0 => out.push_str("\t0.000\t0.000\t0.000"),
                    None => out.push_str("\t\t\t"),
                }
            }
            out.push('\n');
        }
        out
    }

    /// The glove log as raw sensor readings r = (θ − offset) / gain, one
    /// (gain, offset) per input (theta2, theta3, theta4), named as the inputs.
    pub fn glove_csv_raw(&self, sensors: [(f64, f64); 3]) -> String {
        let mut out = "t,theta2,theta3,theta4\n".to_string();
        for (t, q) in &self.glove {
            let r: Vec<String> = (0..3).map(|i| format!("{:.0}", (q[i] - sensors[i].1) / sensors[i].0)).collect();
            out.push_str(&format!("{t},{}\n", r.join(",")));
        }
        out
    }

    /// The glove log: radians named as the model's inputs, or degrees under a glove's own names.
    pub fn glove_csv(&self, degrees: bool) -> String {
        let mut out = if degrees {
            "time,MCP (deg),PIP (deg),DIP (deg)\n".to_string()
        } else {
            "t,theta2,theta3,theta4\n".to_string()
        };
        let k = if degrees { 180.0 / std::f64::consts::PI } else { 1.0 };
        for (t, q) in &self.glove {
            out.push_str(&format!("{t},{},{},{}\n", q[0] * k, q[1] * k, q[2] * k));
        }
        out
    }
}

/// Puts the finger on a moving hand: each recorded fingertip is carried by
/// the hand's placement at its frame (as the import will fit it from the
/// noise-free hand markers), and the hand markers are recorded with the
/// tracker's noise.
fn moving_hand(
    tip: &mut [Option<[f64; 3]>],
    fine: &[Vector3<f64>],
    o: &LabSessionOptions,
) -> Vec<[Option<[f64; 3]>; 3]> {
    let mean_tip = fine.iter().sum::<Vector3<f64>>() / fine.len().max(1) as f64;
    let shape = hand_shape(&mean_tip);
    let pivot = shape.iter().sum::<Vector3<f64>>() / 3.0;
    let frames = tip.len();
    let clean: Vec<[Vector3<f64>; 3]> =
        (0..frames).map(|f| shape.map(|s| hand_motion(f as f64 / MARKER_HZ, &pivot, &s))).collect();
    let tracks: Vec<MarkerTrack> = (0..3)
        .map(|m| MarkerTrack {
            label: HAND_LABELS[m].into(),
            rate_hz: MARKER_HZ,
            times: (0..frames).map(|f| f as f64 / MARKER_HZ).collect(),
            positions: clean.iter().map(|c| Some(c[m])).collect(),
            zero_frames: 0,
            frames_claimed: None,
            units: "mm".into(),
            format: "sim",
        })
        .collect();
    let Ok(hand) = HandFrame::fit(&tracks) else { return Vec::new() };
    for (y, p) in tip.iter_mut().zip(&hand.placements) {
        if let (Some(v), Some(p)) = (y.as_mut(), p) {
            let moved = p.to_tracker(&Vector3::new(v[0], v[1], v[2]));
            *v = [moved.x, moved.y, moved.z];
        }
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(o.seed ^ 0x4a4d);
    let noise = Normal::new(0.0, o.position_noise_mm.max(0.0)).ok();
    let mut jitter = || noise.as_ref().map_or(0.0, |d| d.sample(&mut rng));
    clean
        .iter()
        .enumerate()
        .map(|(f, c)| {
            [0, 1, 2].map(|m| {
                let v = [c[m].x + jitter(), c[m].y + jitter(), c[m].z + jitter()];
                (m != 1 || !(300..310).contains(&f)).then_some(v)
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_session_has_its_frames_its_gaps_and_a_later_glove() {
        let o = LabSessionOptions { seconds: 4.0, hidden: vec![5, 6], ..LabSessionOptions::default() };
        let s = LabSession::simulate(&Model::index_finger(), &Model::index_finger_truth(), &o);
        assert_eq!(s.marker_frames(), 400);
        assert!(s.tip[5].is_none() && s.tip[6].is_none() && s.tip[7].is_some());
        // The glove starts 0.37 s in, at 50 Hz, and stops half a second before the end.
        assert_eq!(s.glove.len(), ((4.0 - 0.37 - 0.5) / GLOVE_PERIOD_S) as usize + 1);
        assert_eq!(s.c3d().points.points.rows(), 400);
        assert!(s.glove_csv(true).starts_with("time,MCP (deg)"));
    }
}
