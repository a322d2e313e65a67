//! Two clocks made one (DESIGN §4.11): the glove's angles resampled at the
//! marker frames, and the offset between the clocks, coarse from the
//! cross-correlation of fingertip and joint-angle speeds, fine by the
//! calibrated RMS.

use nalgebra::Vector3;

use super::glove::GloveLog;
use super::track::MarkerTrack;
use crate::calibration::{Calibration, Fit, Options};
use crate::error::{Error, Result};
use crate::kinematics::Model;
use crate::trial::Trial;

/// marker time = glove time + offset(marker time): `a + b t` (b = 0 without drift).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Offset {
    pub a: f64,
    pub b: f64,
}

impl Offset {
    pub fn constant(a: f64) -> Offset {
        Offset { a, b: 0.0 }
    }
    /// The glove time of marker time t.
    fn glove_time(self, t: f64) -> f64 {
        t - self.a - self.b * t
    }
}

/// What became of one marker frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameFate {
    Kept,
    /// The marker was hidden.
    MarkerGap,
    /// The glove has a longer gap than the limit there.
    GloveGap,
    /// Outside the glove log (after the offset).
    Outside,
    /// The fingertip was seen, but fewer than three hand markers.
    HandGap,
}

/// The marker frames kept, with the glove's angles there, and why the others went.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Resampled {
    pub frames: Vec<usize>,
    /// Each marker frame's fate, in frame order.
    pub fates: Vec<FrameFate>,
    pub inputs: Vec<f64>,
    pub dropped_marker_gap: usize,
    pub dropped_glove_gap: usize,
    pub dropped_outside: usize,
}

/// The glove row at glove time `tau`, by linear interpolation between two
/// samples at most `max_gap` apart; `Err(true)` outside the log, `Err(false)` in a gap.
fn glove_at(glove: &GloveLog, tau: f64, max_gap: f64, out: &mut Vec<f64>) -> std::result::Result<(), bool> {
    let t = &glove.times;
    let k = glove.values.len() / t.len().max(1);
    let n = t.len();
    if n == 0 || !(tau >= t[0] && tau <= t[n - 1]) {
        return Err(true);
    }
    let i = t.partition_point(|&g| g <= tau).clamp(1, n - 1);
    let (t0, t1) = (t[i - 1], t[i]);
    if t1 - t0 > max_gap {
        return Err(false);
    }
    let w = ((tau - t0) / (t1 - t0)).clamp(0.0, 1.0);
    let (r0, r1) = (&glove.values[(i - 1) * k..i * k], &glove.values[i * k..(i + 1) * k]);
    out.extend(r0.iter().zip(r1).map(|(a, b)| a + w * (b - a)));
    Ok(())
}

/// The glove resampled at every marker frame that has a position.
pub fn resample(track: &MarkerTrack, glove: &GloveLog, offset: Offset, max_gap: f64) -> Resampled {
    let mut r = Resampled::default();
    for (f, (&t, p)) in track.times.iter().zip(&track.positions).enumerate() {
        if p.is_none() {
            r.dropped_marker_gap += 1;
            r.fates.push(FrameFate::MarkerGap);
            continue;
        }
        let fate = match glove_at(glove, offset.glove_time(t), max_gap, &mut r.inputs) {
            Ok(()) => {
                r.frames.push(f);
                FrameFate::Kept
            }
            Err(true) => {
                r.dropped_outside += 1;
                FrameFate::Outside
            }
            Err(false) => {
                r.dropped_glove_gap += 1;
                FrameFate::GloveGap
            }
        };
        r.fates.push(fate);
    }
    r
}

/// The trial of the kept frames (time on the marker clock).
pub fn trial_of(track: &MarkerTrack, r: &Resampled, model: &Model) -> Trial {
    Trial {
        name: track.label.clone(),
        input_names: model.inputs().iter().map(|i| i.name.clone()).collect(),
        inputs: r.inputs.clone(),
        measured: r.frames.iter().filter_map(|&f| track.positions[f]).collect(),
        time: r.frames.iter().map(|&f| track.times[f]).collect(),
    }
}

/// Most poses each RMS evaluation of the offset search calibrates: an even
/// sub-sample keeps one evaluation to milliseconds at any trial length.
const SEARCH_POSES: usize = 1500;

/// Every `step`-th pose, at most `SEARCH_POSES`.
pub fn thinned(trial: &Trial) -> Trial {
    let step = trial.len().div_ceil(SEARCH_POSES).max(1);
    trial.subset(&(0..trial.len()).step_by(step).collect::<Vec<_>>())
}

/// The fingertip at marker time t, interpolated between two adjacent frames
/// that both have it and lie at most `max_gap` apart.
fn marker_at(track: &MarkerTrack, t: f64, max_gap: f64) -> Option<Vector3<f64>> {
    let times = &track.times;
    let i = times.partition_point(|&g| g <= t).clamp(1, times.len() - 1);
    let (ta, tb) = (times[i - 1], times[i]);
    let (a, b) = (track.positions[i - 1]?, track.positions[i]?);
    (tb - ta <= max_gap && t >= ta - 1e-9 && t <= tb + 1e-9).then(|| a + (b - a) * ((t - ta) / (tb - ta)))
}

/// The trial of the glove's own samples with the fingertip interpolated at
/// them, for the offset search: interpolating the glove instead would
/// average its noise by an amount that depends on the offset, and pull the
/// RMS minimum off the true offset by up to a quarter of a glove sample.
pub fn trial_at_glove_samples(track: &MarkerTrack, glove: &GloveLog, model: &Model, offset: Offset) -> Trial {
    let k = model.n_inputs();
    let max_gap = 1.5 / track.rate_hz;
    let mut trial = Trial {
        name: track.label.clone(),
        input_names: model.inputs().iter().map(|i| i.name.clone()).collect(),
        inputs: Vec::new(),
        measured: Vec::new(),
        time: Vec::new(),
    };
    for (j, &tau) in glove.times.iter().enumerate() {
        let t = tau + offset.a + offset.b * tau;
        if let Some(y) = marker_at(track, t, max_gap) {
            trial.inputs.extend_from_slice(&glove.values[j * k..(j + 1) * k]);
            trial.measured.push(y);
            trial.time.push(t);
        }
    }
    trial
}

/// The track smoothed by the binomial filter C(8, k)/256 over frames that
/// all have the marker (others become gaps): interpolating between noisy
/// frames also averages their noise by an offset-dependent amount, and the
/// filter leaves little noise to average. Symmetric, so it shifts nothing.
pub fn smoothed(track: &MarkerTrack) -> MarkerTrack {
    const W: [f64; 9] = [1.0, 8.0, 28.0, 56.0, 70.0, 56.0, 28.0, 8.0, 1.0];
    let p = &track.positions;
    let positions = (0..p.len())
        .map(|f| {
            if f < 4 || f + 4 >= p.len() {
                return None;
            }
            (0..9).try_fold(Vector3::zeros(), |acc, k| p[f + k - 4].map(|y| acc + y * (W[k] / 256.0)))
        })
        .collect();
    MarkerTrack { positions, ..track.clone() }
}

/// The calibrated RMS (default options) at `offset` of the glove's samples
/// (`trial_at_glove_samples`, thinned); NaN when too few are left to calibrate.
pub fn calibrated_rms(track: &MarkerTrack, glove: &GloveLog, model: &Model, offset: Offset) -> f64 {
    calibrated_at(track, glove, model, offset, None).0
}

/// As `calibrated_rms`, starting from `initial` (the model's nominal values
/// when `None`), with the parameters it reached (`None` when it could not run).
pub fn calibrated_at(
    track: &MarkerTrack,
    glove: &GloveLog,
    model: &Model,
    offset: Offset,
    initial: Option<&[f64]>,
) -> (f64, Option<Vec<f64>>) {
    let trial = thinned(&trial_at_glove_samples(track, glove, model, offset));
    let cal = match initial {
        Some(p) => Calibration::with_initial(model.clone(), trial, Options::default(), p.to_vec()),
        None => Calibration::new(model.clone(), trial, Options::default()),
    };
    match cal {
        Ok(mut cal) => {
            cal.solve();
            (cal.fit().rms_mm, Some(cal.parameters().to_vec()))
        }
        Err(_) => (f64::NAN, None),
    }
}

/// Golden-section search of the minimum of `f` on [lo, hi] to `tol`; NaN
/// values count as worse than any number.
pub fn golden_min(mut lo: f64, mut hi: f64, tol: f64, mut f: impl FnMut(f64) -> f64) -> (f64, f64) {
    let key = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (key(f(x1)), key(f(x2)));
    while hi - lo > tol {
        if f1 <= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - g * (hi - lo);
            f1 = key(f(x1));
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + g * (hi - lo);
            f2 = key(f(x2));
        }
    }
    if f1 <= f2 {
        (x1, f1)
    } else {
        (x2, f2)
    }
}

/// A speed signal on a uniform grid: start time, step, values (NaN where unknown).
pub struct Signal {
    pub t0: f64,
    pub h: f64,
    pub v: Vec<f64>,
}

/// The fingertip's speed, mm/s, on a grid of step h (marker clock): central
/// differences of positions interpolated between frames at most `max_gap` apart.
pub fn marker_speed(track: &MarkerTrack, h: f64, max_gap: f64) -> Signal {
    let (t0, t1) = (track.times[0], track.times[track.times.len() - 1]);
    let n = ((t1 - t0) / h).floor() as usize + 1;
    let at = |t: f64| marker_at(track, t, max_gap);
    let v = (0..n)
        .map(|j| {
            let t = t0 + j as f64 * h;
            match (at(t - h / 2.0), at(t + h / 2.0)) {
                (Some(a), Some(b)) => (b - a).norm() / h,
                _ => f64::NAN,
            }
        })
        .collect();
    Signal { t0, h, v }
}

/// The joint angles' speed, rad/s (the norm of their rates), on a grid of step h (glove clock).
pub fn glove_speed(glove: &GloveLog, h: f64, max_gap: f64) -> Signal {
    let (t0, t1) = (glove.times[0], glove.times[glove.times.len() - 1]);
    let n = ((t1 - t0) / h).floor() as usize + 1;
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let v = (0..n)
        .map(|j| {
            let t = t0 + j as f64 * h;
            a.clear();
            b.clear();
            match (glove_at(glove, t - h / 2.0, max_gap, &mut a), glove_at(glove, t + h / 2.0, max_gap, &mut b)) {
                (Ok(()), Ok(())) => a.iter().zip(&b).map(|(x, y)| (y - x) * (y - x)).sum::<f64>().sqrt() / h,
                _ => f64::NAN,
            }
        })
        .collect();
    Signal { t0, h, v }
}

/// Pearson correlation of the marker signal with the glove signal shifted
/// by `lag` grid steps (marker index j with glove index j - lag), over the
/// pairs where both are known; `None` with fewer than `min_pairs`.
fn correlation(m: &Signal, g: &Signal, lag: i64, min_pairs: usize) -> Option<f64> {
    let (mut n, mut sx, mut sy, mut sxx, mut syy, mut sxy) = (0usize, 0.0, 0.0, 0.0, 0.0, 0.0);
    let lo = lag.max(0) as usize;
    let hi = (g.v.len() as i64 + lag).clamp(0, m.v.len() as i64) as usize;
    for j in lo..hi {
        let (x, y) = (m.v[j], g.v[(j as i64 - lag) as usize]);
        if x.is_finite() && y.is_finite() {
            n += 1;
            sx += x;
            sy += y;
            sxx += x * x;
            syy += y * y;
            sxy += x * y;
        }
    }
    if n < min_pairs.max(3) {
        return None;
    }
    let nf = n as f64;
    let cov = sxy - sx * sy / nf;
    let var = (sxx - sx * sx / nf) * (syy - sy * sy / nf);
    (var > 0.0).then(|| cov / var.sqrt())
}

/// The correlation at every lag in `lags` as (offset s, r).
pub fn correlations(m: &Signal, g: &Signal, lags: std::ops::RangeInclusive<i64>, min_pairs: usize) -> Vec<(f64, f64)> {
    lags.filter_map(|lag| {
        let offset = m.t0 - g.t0 + lag as f64 * m.h;
        correlation(m, g, lag, min_pairs).map(|r| (offset, r))
    })
    .collect()
}

/// The local maxima of a correlation curve, highest first, each at least
/// `separation` s from every higher one.
pub fn peaks(curve: &[(f64, f64)], separation: f64) -> Vec<(f64, f64)> {
    let mut local: Vec<(f64, f64)> = (0..curve.len())
        .filter(|&i| {
            let r = curve[i].1;
            (i == 0 || curve[i - 1].1 <= r) && (i + 1 == curve.len() || curve[i + 1].1 <= r)
        })
        .map(|i| curve[i])
        .collect();
    local.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for p in local {
        if out.iter().all(|q| (q.0 - p.0).abs() >= separation) {
            out.push(p);
        }
    }
    out
}

/// The glove and the markers must share some time at `offset`.
pub fn check_overlap(track: &MarkerTrack, glove: &GloveLog, offset: Offset) -> Result<()> {
    let (m0, m1) = (track.times[0], track.times[track.times.len() - 1]);
    let (g0, g1) = (glove.times[0] + offset.a, glove.times[glove.times.len() - 1] + offset.a);
    if g1 < m0 || g0 > m1 {
        return Err(Error::new(format!(
            "the recordings do not overlap: markers {m0:.3}-{m1:.3} s, glove {g0:.3}-{g1:.3} s on the marker clock (offset {:.4} s)",
            offset.a
        )));
    }
    Ok(())
}

/// Fixed-parameter RMS at `offset` of the glove samples whose marker time lies in `span`.
pub fn fixed_rms(
    track: &MarkerTrack,
    glove: &GloveLog,
    model: &Model,
    params: &[f64],
    offset: f64,
    span: (f64, f64),
) -> f64 {
    let trial = trial_at_glove_samples(track, glove, model, Offset::constant(offset));
    let idx: Vec<usize> = (0..trial.len()).filter(|&p| trial.time[p] >= span.0 && trial.time[p] < span.1).collect();
    if idx.len() < 10 {
        return f64::NAN;
    }
    Fit::new(model, params, &trial.subset(&idx)).rms_mm
}
