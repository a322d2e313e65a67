//! A simulated lab session (DESIGN §4.11): the index finger curling, its
//! tip seen by a 100 Hz marker tracker beside a still wrist marker and a
//! slowly moving MCP marker, and its glove angles logged at 50 Hz on a
//! clock of their own, as a lab records them. The import's round trips, the
//! alignment view's tests and the import benchmark build their recordings
//! here, so that they all read the same session.

use c3dio::prelude::*;

use super::motion::{curl_inputs, simulate, CurlOptions, Noise};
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
        let tip = (0..n / step)
            .map(|f| (!o.hidden.contains(&f)).then(|| t.measured[step * f]).map(|y| [y.x, y.y, y.z]))
            .collect();
        let at = |j: usize| ((o.offset_s + GLOVE_PERIOD_S * j as f64 / (1.0 + o.drift)) * FINE_HZ).round() as usize;
        let glove = (0..)
            .map(|j| (j, at(j)))
            .take_while(|&(_, i)| i + 500 < n)
            .map(|(j, i)| {
                let q = t.pose(i);
                (GLOVE_PERIOD_S * j as f64, [q[1], q[2], q[3]])
            })
            .collect();
        LabSession { tip, glove }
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
        c3d.points.labels = MARKER_LABELS.iter().map(|s| s.to_string()).collect();
        c3d.points.descriptions = vec![String::new(); MARKER_LABELS.len()];
        c3d.points.units = ['m', ' ', ' ', ' '];
        c3d.points.frame_rate = MARKER_HZ as f32;
        c3d.points.scale_factor = 1.0;
        c3d.points.first_frame = 1;
        c3d.points.last_frame = self.marker_frames().min(u16::MAX as usize) as u16;
        let point = |p: [f64; 3]| MarkerPoint::new(p[0] as f32 / 1000.0, p[1] as f32 / 1000.0, p[2] as f32 / 1000.0);
        for (f, tip) in self.tip.iter().enumerate() {
            let [w, m] = LabSession::other_markers(f);
            let tip = tip.map_or(MarkerPoint { residual: -1.0, ..MarkerPoint::new(0.0, 0.0, 0.0) }, point);
            c3d.points.points.push_row(vec![point(w), tip, point(m)]);
        }
        c3d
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
