//! An import that says when it is wrong (DESIGN §4.11): an offset the
//! search could not tell from another, a fit at the offset far above what
//! the noise allows, a hand marker that slides on the skin. Each is a
//! warning with its numbers and what to try; `--strict` makes them errors.

use super::align::{thinned, FrameFate};
use super::hand_frame::HandFrame;
use super::track::MarkerTrack;
use super::{AlignmentReport, ImportOptions, Imported};
use crate::calibration::{Calibration, Options, FIT_FLOOR_RATIO};
use crate::error::{Error, Result};
use crate::kinematics::Model;

/// An estimated offset whose confidence is below this is a warning: the
/// next candidate fits nearly as well.
pub const LOW_CONFIDENCE: f64 = 0.2;

/// What to try when the offset or the fit is doubtful.
const TRY: &str = "try --offset S if the clocks' offset is known, --hand-markers A,B,C if the hand moves, \
                   or another --marker";

impl Imported {
    /// Adds the import's warnings; with `strict`, any of them is an error.
    pub(super) fn check(&mut self, model: &Model, opts: &ImportOptions) -> Result<()> {
        let r = &mut self.report;
        if let (false, Some(c)) = (r.offset_given, r.confidence) {
            if c < LOW_CONFIDENCE {
                let next = r.rms_mm.filter(|_| c < 1.0).map(|rms| rms / (1.0 - c));
                let rms = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
                r.warnings.push(format!(
                    "the clock offset {:.4} s is uncertain: confidence {c:.3} (calibrated RMS {} mm there, {} mm at \
                     the next candidate; correlation peak {}); {TRY}",
                    r.offset_s,
                    rms(r.rms_mm),
                    rms(next),
                    r.correlation_peak.map_or("-".to_string(), |p| format!("{p:.3}")),
                ));
            }
        }
        if let Some(claimed) = self.tip.frames_claimed {
            self.report.warnings.push(format!(
                "the marker file claims {claimed} frames but holds {}: those are read (a file cut short?)",
                self.tip.positions.len()
            ));
        }
        if let Some(w) = self.hand.as_ref().and_then(HandFrame::skin_warning) {
            self.report.warnings.push(w);
        }
        self.check_fit(model);
        if opts.strict && !self.report.warnings.is_empty() {
            let all = self.report.warnings.join("\n  ");
            return Err(Error::new(format!("--strict: the import warns:\n  {all}")));
        }
        Ok(())
    }

    /// The trial calibrated (default options, an even sub-sample) against
    /// the floor the paper's noise allows there.
    fn check_fit(&mut self, model: &Model) {
        let Ok(mut cal) = Calibration::new(model.clone(), thinned(&self.trial), Options::default()) else { return };
        cal.solve();
        let Some(q) = cal.fit_quality() else { return };
        // The hand frame's own noise, from its markers' residual, adds to the floor.
        let hand =
            self.hand.as_ref().map_or(0.0, |h| h.mean_point_variance_mm2(&cal.trial().measured, h.marker_sigma_mm()));
        let floor = (q.floor_mm.powi(2) + hand).sqrt();
        let ratio = cal.fit().rms_mm / floor;
        let r = &mut self.report;
        r.noise_floor_mm = floor.is_finite().then_some(floor);
        if ratio > FIT_FLOOR_RATIO {
            let hand = if r.hand.is_none() { "a moving hand (give --hand-markers), " } else { "" };
            r.warnings.push(format!(
                "the trial fits at {:.1} mm RMS, {:.1}x the {:.2} mm that the paper's noise allows: the trial is \
                 wrong; check {hand}the offset, --map and --marker",
                cal.fit().rms_mm,
                ratio,
                floor
            ));
        }
    }
}

impl AlignmentReport {
    /// The hand frame's part: its report, and the frames it lost.
    pub(super) fn hand_frame(&mut self, hand: &HandFrame, tip: &MarkerTrack, fates: &mut [FrameFate]) {
        self.hand = Some(hand.report.clone());
        let mut lost = 0;
        for (fate, (y, p)) in fates.iter_mut().zip(tip.positions.iter().zip(&hand.placements)) {
            if *fate == FrameFate::MarkerGap && y.is_some() && p.is_none() {
                *fate = FrameFate::HandGap;
                lost += 1;
            }
        }
        self.dropped_hand_gap = lost;
        self.dropped_marker_gap -= lost;
    }
}
