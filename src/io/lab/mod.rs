//! From the lab (DESIGN §4.11): a marker recording (C3D, TRC, TSV/CSV) and a
//! glove log on its own clock made into one trial. `import` reads both,
//! finds the clock offset (or takes it), resamples the glove at the marker
//! frames and reports what it did; nothing is returned half-way.

mod align;
mod c3d;
mod curves;
mod glove;
mod hand_frame;
mod import_checks;
mod markers;
mod text;
mod track;

use serde::Serialize;

pub use align::{calibrated_rms, golden_min, resample, trial_of, FrameFate, Offset, Resampled, Signal};
pub use curves::{OffsetCost, SpeedTraces};
pub use glove::{parse_map, read_glove, GloveLog, GloveOptions};
pub use hand_frame::{HandFrame, HandReport, MarkerResidual, Placement, SKIN_WARNING_MM, SMOOTHING_NOISE_FACTOR};
pub use import_checks::LOW_CONFIDENCE;
pub use markers::{lab_file_kind, marker_labels, read_marker_set, read_markers, LabFile};
pub use track::MarkerTrack;

use crate::error::{Error, Result};
use crate::kinematics::Model;
use crate::limits::{MAX_LAB_BYTES, MAX_RECORDING_S};
use crate::trial::Trial;

/// Interpolation never spans a longer gap between two glove samples, s.
pub const DEFAULT_MAX_GAP_S: f64 = 0.05;

/// How to import.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportOptions {
    /// The fingertip marker's label.
    pub marker: String,
    pub glove: GloveOptions,
    /// marker time = glove time + offset, s; `None`: estimated.
    pub offset: Option<f64>,
    pub max_gap_s: f64,
    /// Apply the fitted drift (offset linear in time), not only report it.
    pub drift: bool,
    /// Markers on the back of the hand (three or more): the fingertip is
    /// expressed in the hand's frame (`hand_frame.rs`); empty: the tracker's.
    pub hand_markers: Vec<String>,
    /// Every warning of the import is an error.
    pub strict: bool,
    /// A glove calibration (`--sensors`): the log's readings become angles.
    pub sensors: Option<crate::io::SensorFile>,
}

impl ImportOptions {
    pub fn new(marker: &str) -> ImportOptions {
        ImportOptions {
            marker: marker.into(),
            glove: GloveOptions::default(),
            offset: None,
            max_gap_s: DEFAULT_MAX_GAP_S,
            drift: false,
            hand_markers: Vec::new(),
            strict: false,
            sensors: None,
        }
    }
}

/// The alignment report (`import --json`), DESIGN §4.11.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AlignmentReport {
    pub markers_file: String,
    pub glove_file: String,
    pub marker: String,
    pub marker_format: String,
    pub marker_units: String,
    pub marker_rate_hz: f64,
    pub glove_rate_hz: f64,
    pub glove_degrees: bool,
    /// marker time = glove time + offset, s (at t = 0 when drift is applied).
    pub offset_s: f64,
    pub offset_given: bool,
    pub coarse_offset_s: Option<f64>,
    pub correlation_peak: Option<f64>,
    pub second_peak: Option<f64>,
    pub second_peak_offset_s: Option<f64>,
    /// 1 - RMS at the offset / RMS at the next correlation peak's best
    /// offset (0: as good as another, 1: alone); null when given.
    pub confidence: Option<f64>,
    /// Calibrated RMS at the offset (default options, the search's sub-sample), mm.
    pub rms_mm: Option<f64>,
    pub drift: Option<Drift>,
    pub marker_frames: usize,
    pub glove_samples: usize,
    pub frames_kept: usize,
    pub dropped_marker_gap: usize,
    pub dropped_glove_gap: usize,
    pub dropped_outside: usize,
    /// Runs of consecutive frames without the marker.
    pub gap_count: usize,
    /// Frames where the tracker wrote the fingertip as exactly (0, 0, 0): gaps.
    pub zero_frames: usize,
    /// Frames with the fingertip but fewer than three hand markers.
    pub dropped_hand_gap: usize,
    /// The hand frame (`--hand-markers`); null: the tracker's frame.
    pub hand: Option<HandReport>,
    /// The RMS the paper's noise allows at the search's fit, mm (`import_checks.rs`).
    pub noise_floor_mm: Option<f64>,
    /// The glove calibration applied (`--sensors`): the trial it came from.
    pub sensors_from: Option<String>,
    pub max_gap_s: f64,
    pub warnings: Vec<String>,
}

/// The offset estimated in windows along the recording and a line through them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Drift {
    /// (window centre on the marker clock, s; offset there, s).
    pub windows: Vec<(f64, f64)>,
    /// s of offset per s of recording.
    pub slope_s_per_s: f64,
    pub applied: bool,
}

/// A trial made of a lab's two recordings, and how.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    pub trial: Trial,
    pub report: AlignmentReport,
    /// Both recordings as read, for the alignment view (`curves.rs`); the
    /// fingertip in the hand's frame when there is one.
    pub track: MarkerTrack,
    /// The fingertip in the tracker's frame, as read.
    pub tip: MarkerTrack,
    pub hand: Option<HandFrame>,
    pub glove: GloveLog,
    /// Each marker frame's fate.
    pub fates: Vec<FrameFate>,
    /// The model the trial is for: the one given, or, after a glove
    /// calibration file, the one that reads its inputs as angles.
    pub model: Model,
}

/// Reads a marker file and a glove log (within MAX_LAB_BYTES) and imports them.
pub fn import(
    markers: &std::path::Path,
    glove: &std::path::Path,
    model: &Model,
    opts: &ImportOptions,
) -> Result<Imported> {
    let m = crate::error::read_file(markers, MAX_LAB_BYTES, "MAX_LAB_BYTES")?;
    let g = crate::error::read_file(glove, MAX_LAB_BYTES, "MAX_LAB_BYTES")?;
    import_bytes((&m, &markers.display().to_string()), (&g, &glove.display().to_string()), model, opts)
}

/// As `import`, for bytes with their names.
pub fn import_bytes(
    markers: (&[u8], &str),
    glove: (&[u8], &str),
    model: &Model,
    opts: &ImportOptions,
) -> Result<Imported> {
    crate::error::check_size(markers.0, MAX_LAB_BYTES, "MAX_LAB_BYTES", markers.1)?;
    crate::error::check_size(glove.0, MAX_LAB_BYTES, "MAX_LAB_BYTES", glove.1)?;
    let (tip, hand) = read_tip_and_hand(markers, opts)?;
    let track = match &hand {
        Some(h) => h.express(&tip),
        None => tip.clone(),
    };
    if hand.is_some() && track.positions.iter().all(Option::is_none) {
        let msg = format!("the fingertip `{}` and three hand markers are never seen in one frame", tip.label);
        return Err(Error::new(msg).in_file(markers.1));
    }
    let mut log = read_glove(glove.0, glove.1, model, &opts.glove)?;
    let read_as_angles;
    let model = match &opts.sensors {
        Some(s) => {
            s.apply(model, &mut log.values);
            read_as_angles = s.model_for(model)?;
            &read_as_angles
        }
        None => model,
    };
    // Sensor parameters this glove's motion cannot identify stay fixed in
    // the offset search's fits (a rank-deficient fit can land anywhere).
    let (reduced, sensor_notes) = crate::calibration::fix_unidentifiable_sensors(model, &log.values);
    check_span(&track.times, markers.1)?;
    check_span(&log.times, glove.1)?;
    let pair = Pair { track: &track, glove: &log, model: &reduced, max_gap: opts.max_gap_s };
    let found = match opts.offset {
        Some(a) => Found::given(a),
        None => pair.estimate()?,
    };
    let mut offset = Offset::constant(found.offset);
    align::check_overlap(&track, &log, offset)?;
    let drift = pair.drift(found.offset);
    let mut report = pair.report(markers.1, glove.1, &found);
    report.sensors_from = opts.sensors.as_ref().map(|s| s.trial.clone());
    if let Some((windows, a, b)) = drift {
        if opts.drift {
            offset = Offset { a, b };
        }
        report.drift = Some(Drift { windows, slope_s_per_s: b, applied: opts.drift });
    }
    let r = resample(&track, &log, offset, opts.max_gap_s);
    if r.frames.len() < 2 {
        return Err(Error::new(format!(
            "the recordings share {} frames at offset {:.4} s: they do not overlap (markers {}, glove {})",
            r.frames.len(),
            offset.a,
            markers.1,
            glove.1
        )));
    }
    report.frames(&track, &r);
    report.zero_frames = tip.zero_frames;
    let mut fates = r.fates.clone();
    if let Some(h) = &hand {
        report.hand_frame(h, &tip, &mut fates);
    }
    let mut trial = trial_of(&track, &r, model);
    trial.name = short_name(markers.1);
    let mut imported = Imported { trial, report, fates, track, tip, hand, glove: log, model: model.clone() };
    imported.check(model, opts)?;
    // What the model cannot identify is a note, not a doubt about the import.
    imported.report.warnings.extend(sensor_notes);
    Ok(imported)
}

/// The fingertip and, with `--hand-markers`, the hand frame, read in one pass.
fn read_tip_and_hand(markers: (&[u8], &str), opts: &ImportOptions) -> Result<(MarkerTrack, Option<HandFrame>)> {
    let hand: Vec<&str> = opts.hand_markers.iter().map(|s| s.trim()).collect();
    if !hand.is_empty() {
        hand_frame::check_hand_labels(&hand)?;
    }
    if let Some(l) = hand.iter().find(|l| l.eq_ignore_ascii_case(opts.marker.trim())) {
        return Err(Error::new(format!("the fingertip `{l}` cannot also be a hand marker")));
    }
    for (i, l) in hand.iter().enumerate() {
        if hand[..i].iter().any(|o| o.eq_ignore_ascii_case(l)) {
            return Err(Error::new(format!("hand marker `{l}` is given twice")));
        }
    }
    let mut labels = vec![opts.marker.as_str()];
    labels.extend(&hand);
    let mut tracks = read_marker_set(markers.0, markers.1, &labels)?;
    let hand_tracks = tracks.split_off(1);
    let tip = tracks.pop().ok_or_else(|| Error::new("no fingertip read").in_file(markers.1))?;
    if tip.positions.iter().all(Option::is_none) {
        let msg = format!("marker `{}` has no position in any of its {} frames", tip.label, tip.positions.len());
        return Err(Error::new(msg).in_file(markers.1));
    }
    if let Some(t) = hand_tracks.iter().find(|t| t.positions.iter().all(Option::is_none)) {
        let msg = format!("hand marker `{}` has no position in any of its {} frames", t.label, t.positions.len());
        return Err(Error::new(msg).in_file(markers.1));
    }
    let hand = (!hand_tracks.is_empty()).then(|| HandFrame::fit(&hand_tracks)).transpose();
    Ok((tip, hand.map_err(|e| e.in_file(markers.1))?))
}

/// At least two frames, spanning at most MAX_RECORDING_S.
fn check_span(times: &[f64], name: &str) -> Result<()> {
    let span = match times {
        [first, .., last] => last - first,
        _ => return Err(Error::new(format!("{} frame(s); at least two are needed", times.len())).in_file(name)),
    };
    if span > MAX_RECORDING_S {
        let msg = format!("the recording spans {span} s; the limit is {MAX_RECORDING_S} s (MAX_RECORDING_S)");
        return Err(Error::new(msg).in_file(name));
    }
    Ok(())
}

/// A path's file name (the whole name when it has none).
pub fn short_name(name: &str) -> String {
    std::path::Path::new(name).file_name().map_or_else(|| name.to_string(), |s| s.to_string_lossy().into_owned())
}

/// The offset and what the search saw.
struct Found {
    offset: f64,
    given: bool,
    coarse: Option<f64>,
    peak: Option<(f64, f64)>,
    second: Option<(f64, f64)>,
    rms: Option<f64>,
    confidence: Option<f64>,
    warnings: Vec<String>,
}

impl Found {
    fn given(a: f64) -> Found {
        Found {
            offset: a,
            given: true,
            coarse: None,
            peak: None,
            second: None,
            rms: None,
            confidence: None,
            warnings: Vec::new(),
        }
    }
}

/// The windows' (centre, offset) and the line a + b t through them.
type DriftLine = (Vec<(f64, f64)>, f64, f64);

/// Both recordings, for the search.
struct Pair<'a> {
    track: &'a MarkerTrack,
    glove: &'a GloveLog,
    model: &'a Model,
    max_gap: f64,
}

/// The coarse grid step, s: speeds differenced over 10 ms would be the
/// glove's noise (0.035 rad / 10 ms is more than a finger's joint speed).
const COARSE_STEP: f64 = 0.1;
/// The RMS search's reach each side of a correlation peak, s.
const SEARCH_HALF_WIDTH: f64 = 0.25;
/// Peaks of the correlation closer than this are one peak, s.
const PEAK_SEPARATION: f64 = 0.3;
/// Correlation peaks the RMS decides between (a repeated motion has several).
const CANDIDATES: usize = 3;

impl Pair<'_> {
    /// Coarse offsets from the speed cross-correlation, each refined on a
    /// finer grid and then by the calibrated RMS; the lowest RMS wins.
    fn estimate(&self) -> Result<Found> {
        // The coarse grid coarsens past 1000 s so the correlation stays
        // within about 10^4 x 2 10^4 products.
        let span = (self.track.times[self.track.times.len() - 1] - self.track.times[0])
            .max(self.glove.times[self.glove.len() - 1] - self.glove.times[0]);
        let h1 = (span / 10_000.0).max(COARSE_STEP);
        let (coarse_m, coarse_g) = self.speeds(h1);
        let lags = -(coarse_g.v.len() as i64)..=coarse_m.v.len() as i64;
        let curve = align::correlations(&coarse_m, &coarse_g, lags, min_pairs(&coarse_m, &coarse_g));
        let peaks = align::peaks(&curve, PEAK_SEPARATION.max(3.0 * h1));
        let Some(&peak) = peaks.first() else {
            return Err(Error::new(
                "cannot estimate the clock offset: the recordings overlap too little or do not move; give --offset",
            ));
        };
        let mid = (h1 > COARSE_STEP).then(|| self.speeds(COARSE_STEP));
        let smooth = align::smoothed(self.track);
        let mut tried: Vec<(f64, f64)> = Vec::new();
        for &(c, _) in peaks.iter().take(CANDIDATES) {
            let centre = mid.as_ref().map_or(c, |(m, g)| refine(m, g, c, 2.0 * h1));
            // The speed peak can sit tens of ms off (the joints lag each
            // other), and a finer grid of speeds would be glove noise, so the
            // RMS searches the whole peak.
            // Every fit of the search starts where the fit at the peak's
            // centre ended: from the nominal values, a model far from its
            // solution (a raw glove's gains) would land in a different
            // place at each offset, and the RMS would not be smooth in it.
            let (_, start) = align::calibrated_at(&smooth, self.glove, self.model, Offset::constant(centre), None);
            let rms =
                |o: f64| align::calibrated_at(&smooth, self.glove, self.model, Offset::constant(o), start.as_deref()).0;
            tried.push(golden_min(centre - SEARCH_HALF_WIDTH, centre + SEARCH_HALF_WIDTH, 1e-4, rms));
        }
        tried.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (offset, rms) = tried.first().copied().unwrap_or((peak.0, f64::NAN));
        // How much better the chosen offset fits than the next candidate's.
        let confidence = match tried.get(1) {
            Some(&(_, r2)) if r2.is_finite() && rms.is_finite() && r2 > 0.0 => (1.0 - rms / r2).clamp(0.0, 1.0),
            _ if rms.is_finite() => 1.0,
            _ => 0.0,
        };
        let second = peaks.get(1).copied();
        let mut warnings = Vec::new();
        // A low confidence has its own warning (`Imported::check`), with what to try.
        if let Some(s) = second.filter(|s| s.1 >= 0.9 * peak.1 && confidence >= LOW_CONFIDENCE) {
            warnings.push(format!(
                "a second correlation peak at {:.3} s is nearly as high ({:.3} vs {:.3}): a repeated motion; the calibrated RMS chose {offset:.4} s",
                s.0, s.1, peak.1
            ));
        }
        let rms = rms.is_finite().then_some(rms);
        Ok(Found {
            offset,
            given: false,
            coarse: Some(peak.0),
            peak: Some(peak),
            second,
            rms,
            confidence: Some(confidence),
            warnings,
        })
    }

    /// Both speed signals on a grid of step h.
    fn speeds(&self, h: f64) -> (align::Signal, align::Signal) {
        (align::marker_speed(self.track, h, self.max_gap), align::glove_speed(self.glove, h, self.max_gap))
    }

    /// The offset in windows along the recording at the parameters calibrated
    /// at `offset`, and the line a + b t through them; `None` when the
    /// windows would be too short.
    fn drift(&self, offset: f64) -> Option<DriftLine> {
        const WINDOWS: usize = 4;
        let smooth = align::smoothed(self.track);
        let trial = align::trial_at_glove_samples(&smooth, self.glove, self.model, Offset::constant(offset));
        if trial.len() < WINDOWS * 200 {
            return None;
        }
        let thin = align::thinned(&trial);
        let mut cal = crate::calibration::Calibration::new(self.model.clone(), thin, Default::default()).ok()?;
        cal.solve();
        let params = cal.parameters().to_vec();
        let (t0, t1) = (trial.time[0], trial.time[trial.len() - 1]);
        let width = (t1 - t0) / WINDOWS as f64;
        let windows: Vec<(f64, f64)> = (0..WINDOWS)
            .map(|w| {
                let span = (t0 + w as f64 * width, t0 + (w + 1) as f64 * width + 1e-9);
                let f = |o: f64| align::fixed_rms(&smooth, self.glove, self.model, &params, o, span);
                let (o, _) = golden_min(offset - 0.03, offset + 0.03, 1e-4, f);
                (0.5 * (span.0 + span.1), o)
            })
            .collect();
        let (a, b) = line_through(&windows);
        Some((windows, a, b))
    }

    fn report(&self, markers: &str, glove: &str, f: &Found) -> AlignmentReport {
        let t = self.track;
        AlignmentReport {
            markers_file: markers.into(),
            glove_file: glove.into(),
            marker: t.label.clone(),
            marker_format: t.format.into(),
            marker_units: t.units.clone(),
            marker_rate_hz: t.rate_hz,
            glove_rate_hz: self.glove.rate_hz,
            glove_degrees: self.glove.degrees,
            offset_s: f.offset,
            offset_given: f.given,
            coarse_offset_s: f.coarse,
            correlation_peak: f.peak.map(|p| p.1),
            second_peak: f.second.map(|p| p.1),
            second_peak_offset_s: f.second.map(|p| p.0),
            confidence: f.confidence,
            rms_mm: f.rms,
            drift: None,
            marker_frames: t.positions.len(),
            glove_samples: self.glove.len(),
            frames_kept: 0,
            dropped_marker_gap: 0,
            dropped_glove_gap: 0,
            dropped_outside: 0,
            gap_count: 0,
            zero_frames: 0,
            dropped_hand_gap: 0,
            hand: None,
            noise_floor_mm: None,
            sensors_from: None,
            max_gap_s: self.max_gap,
            warnings: f.warnings.clone(),
        }
    }
}

/// The pairs a correlation needs: a quarter of the shorter signal.
fn min_pairs(m: &align::Signal, g: &align::Signal) -> usize {
    (m.v.len().min(g.v.len()) / 4).max(10)
}

/// The offset of the highest correlation within `half_width` of `around`
/// (`around` itself when none has enough pairs).
fn refine(m: &align::Signal, g: &align::Signal, around: f64, half_width: f64) -> f64 {
    let lag0 = ((around - (m.t0 - g.t0)) / m.h).round() as i64;
    let span = (half_width / m.h).ceil() as i64;
    let curve = align::correlations(m, g, lag0 - span..=lag0 + span, min_pairs(m, g));
    curve.iter().max_by(|a, b| a.1.total_cmp(&b.1)).map_or(around, |p| p.0)
}

/// Least-squares line y = a + b x through the points.
fn line_through(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len() as f64;
    let (mx, my) = (points.iter().map(|p| p.0).sum::<f64>() / n, points.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (my - b * mx, b)
}

impl AlignmentReport {
    fn frames(&mut self, track: &MarkerTrack, r: &Resampled) {
        self.frames_kept = r.frames.len();
        self.dropped_marker_gap = r.dropped_marker_gap;
        self.dropped_glove_gap = r.dropped_glove_gap;
        self.dropped_outside = r.dropped_outside;
        let p = &track.positions;
        self.gap_count = (0..p.len()).filter(|&f| p[f].is_none() && (f == 0 || p[f - 1].is_some())).count();
    }

    /// Pretty JSON; non-finite numbers as null.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// The provenance lines of the written trial's header (`# ` is added by `Trial::to_csv`).
    pub fn provenance(&self) -> String {
        let mut s = format!(
            "fingercal import: markers {} ({}, {} Hz, units {}), marker {}; glove {} ({:.4} Hz{})\n",
            self.markers_file,
            self.marker_format,
            self.marker_rate_hz,
            self.marker_units,
            self.marker,
            self.glove_file,
            self.glove_rate_hz,
            if self.glove_degrees { ", degrees converted" } else { "" }
        );
        let how = if self.offset_given { "given".to_string() } else { self.estimate_note() };
        s.push_str(&format!("offset: marker time = glove time + {:.5} s ({how})\n", self.offset_s));
        if let Some(d) = &self.drift {
            let applied = if d.applied { "applied" } else { "not applied" };
            s.push_str(&format!("drift: {:.3e} s/s over {} windows ({applied})\n", d.slope_s_per_s, d.windows.len()));
        }
        if let Some(h) = &self.hand {
            s.push_str(&format!(
                "hand frame: markers {}; hand travel {:.0} x {:.0} x {:.0} mm, turn {:.1} deg; rigid-fit residual {:.2} mm RMS; {} frames without the hand\n",
                h.markers.join(", "),
                h.travel_mm[0],
                h.travel_mm[1],
                h.travel_mm[2],
                h.turn_deg,
                h.residual_rms_mm,
                h.frames_dropped
            ));
        }
        s.push_str(&format!(
            "frames: {} marker frames, {} kept; dropped {} in {} marker gaps, {} in glove gaps over {} s, {} outside the overlap",
            self.marker_frames, self.frames_kept, self.dropped_marker_gap, self.gap_count, self.dropped_glove_gap, self.max_gap_s, self.dropped_outside
        ));
        if self.dropped_hand_gap > 0 || self.zero_frames > 0 {
            s.push_str(&format!(
                "; {} without the hand frame; {} written as (0, 0, 0)",
                self.dropped_hand_gap, self.zero_frames
            ));
        }
        s
    }

    fn estimate_note(&self) -> String {
        let num = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
        format!(
            "estimated: correlation peak {} at {} s, second {}, confidence {}; calibrated RMS {} mm",
            num(self.correlation_peak),
            num(self.coarse_offset_s),
            num(self.second_peak),
            num(self.confidence),
            num(self.rms_mm)
        )
    }
}
