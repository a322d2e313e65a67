//! What the alignment view draws (DESIGN §4.11): both speeds before and
//! after the offset, the calibrated RMS against offsets around the one
//! found (computed a point at a time, so the app can spread it over
//! frames), and each marker frame's fate.

use super::align::{calibrated_rms, glove_speed, marker_speed, smoothed, Offset, Signal};
use super::track::MarkerTrack;
use super::Imported;
use crate::kinematics::Model;

/// Most samples of a speed trace: a long recording gets a coarser grid.
const MAX_SPEED_SAMPLES: usize = 20_000;
/// The speed grid's finest step, s (the offset search's coarse grid is 0.1 s).
const SPEED_STEP: f64 = 0.02;

/// The fingertip's speed (mm/s, marker clock) and the joint angles' (rad/s,
/// glove clock), and the offset that brings the glove onto the marker clock.
pub struct SpeedTraces {
    pub marker: Signal,
    pub glove: Signal,
    pub offset_s: f64,
}

impl Imported {
    /// Both speeds on a grid of 20 ms (coarser past 400 s).
    pub fn speed_traces(&self) -> SpeedTraces {
        let span = |t: &[f64]| t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
        let longest = span(&self.track.times).max(span(&self.glove.times));
        let h = (longest / MAX_SPEED_SAMPLES as f64).max(SPEED_STEP);
        let gap = self.report.max_gap_s.max(2.0 * h);
        SpeedTraces {
            marker: marker_speed(&self.track, h, gap),
            glove: glove_speed(&self.glove, h, gap),
            offset_s: self.report.offset_s,
        }
    }
}

/// The calibrated RMS (the offset search's measure) at evenly spaced offsets
/// around the one found.
pub struct OffsetCost {
    smooth: MarkerTrack,
    pub offsets: Vec<f64>,
    /// mm; `None` until computed, or where too few frames overlap.
    pub rms: Vec<Option<f64>>,
    next: usize,
}

impl OffsetCost {
    /// `points` offsets over the found offset ± `half_width` s.
    pub fn new(imported: &Imported, points: usize, half_width: f64) -> OffsetCost {
        let points = points.max(2);
        let a = imported.report.offset_s;
        let offsets = (0..points).map(|k| a - half_width + 2.0 * half_width * k as f64 / (points - 1) as f64).collect();
        OffsetCost { smooth: smoothed(&imported.track), offsets, rms: vec![None; points], next: 0 }
    }

    /// Computes the next point; false once all are.
    pub fn step(&mut self, imported: &Imported, model: &Model) -> bool {
        let Some(&o) = self.offsets.get(self.next) else { return false };
        let rms = calibrated_rms(&self.smooth, &imported.glove, model, Offset::constant(o));
        self.rms[self.next] = rms.is_finite().then_some(rms);
        self.next += 1;
        true
    }

    pub fn done(&self) -> bool {
        self.next >= self.offsets.len()
    }

    /// The computed points' (offset, RMS).
    pub fn points(&self) -> Vec<[f64; 2]> {
        self.offsets.iter().zip(&self.rms).filter_map(|(&o, r)| r.map(|r| [o, r])).collect()
    }
}
