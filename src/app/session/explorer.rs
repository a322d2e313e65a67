//! The singular-vector explorer's model: pick sigma_k of Table 2 and watch the linkage
//! move along v_k while the predicted trace shows what the tracker sees. A
//! null vector moves the links and leaves the trace in place: that is what
//! "not identifiable" looks like (section 3.4).

use crate::calibration::{Fit, Spectrum};

/// Which D the selected singular value belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SvSet {
    /// The 12 planar parameters at the initial estimate, unscaled (Table 2, left).
    Planar,
    /// The identified parameters at the current estimate, scaled as selected.
    Identified,
}

impl SvSet {
    pub fn name(self) -> &'static str {
        match self {
            SvSet::Planar => "planar",
            SvSet::Identified => "identified",
        }
    }

    pub fn parse(s: &str) -> Result<SvSet, String> {
        match s {
            "planar" => Ok(SvSet::Planar),
            "identified" => Ok(SvSet::Identified),
            _ => Err(format!("unknown singular-value set `{s}`: use planar or identified")),
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            SvSet::Planar => "planar set, initial estimate, unscaled",
            SvSet::Identified => "identified set, current estimate, scaled",
        }
    }
}

/// One oscillation of the linkage takes this long.
pub const PERIOD_S: f64 = 2.0;
/// At amplitude 1 the largest component swings this far: a visible motion
/// whatever the vector's units.
const LENGTH_SWING_MM: f64 = 10.0;
const ANGLE_SWING_RAD: f64 = 0.35;
/// A singular value below this fraction of sigma_1 is numerically zero.
pub const NUMERICALLY_ZERO: f64 = 1e-12;

/// What the explorer shows and how it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Explorer {
    /// The selected set and k (0-based), if any.
    pub selected: Option<(SvSet, usize)>,
    /// 1 = the largest parameter change is 10 mm or 0.35 rad.
    pub amplitude: f64,
    pub paused: bool,
    /// The oscillation's phase (rad): p(t) = p + A sin(phase) T v_k.
    pub phase: f64,
}

impl Default for Explorer {
    fn default() -> Self {
        Explorer { selected: None, amplitude: 1.0, paused: false, phase: std::f64::consts::FRAC_PI_2 }
    }
}

impl Explorer {
    /// Advances the phase by `dt` seconds unless paused.
    pub fn advance(&mut self, dt: f64) {
        if self.selected.is_some() && !self.paused && dt.is_finite() {
            self.phase = (self.phase + dt.clamp(0.0, 0.25) * std::f64::consts::TAU / PERIOD_S) % std::f64::consts::TAU;
        }
    }
}

/// Column k of V, signed so that its largest component is positive (a
/// singular vector's sign is arbitrary; this makes the bar charts stable).
pub fn signed_column(spectrum: &Spectrum, k: usize) -> Vec<f64> {
    let mut v: Vec<f64> = spectrum.v.column(k).iter().copied().collect();
    let largest = v.iter().copied().fold(0.0f64, |a, x| if x.abs() > a.abs() { x } else { a });
    if largest < 0.0 {
        v.iter_mut().for_each(|x| *x = -*x);
    }
    v
}

/// A singular vector with what is needed to move the model along it.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularVector {
    pub set: SvSet,
    /// 0-based index into the descending spectrum.
    pub k: usize,
    pub sigma: f64,
    pub sigma_1: f64,
    /// Model parameter indices of the components, and their names and units.
    pub columns: Vec<usize>,
    pub names: Vec<String>,
    pub units: Vec<String>,
    /// v_k, unit norm, signed so that its largest component is positive.
    pub v: Vec<f64>,
    /// T: the column factors the spectrum was taken under (1 when unscaled).
    pub factors: Vec<f64>,
    /// The parameter vector the motion is about.
    pub base: Vec<f64>,
    /// A: the multiplier that makes amplitude 1 a 10 mm or 0.35 rad swing.
    reference: f64,
}

impl SingularVector {
    pub fn of(
        set: SvSet,
        k: usize,
        spectrum: &Spectrum,
        columns: &[usize],
        factors: &[f64],
        base: &[f64],
        model: &crate::kinematics::Model,
    ) -> Option<SingularVector> {
        if k >= spectrum.v.ncols() || columns.len() != spectrum.v.nrows() || factors.len() != columns.len() {
            return None;
        }
        let v = signed_column(spectrum, k);
        let params = model.parameters();
        let units: Vec<String> = columns.iter().map(|&j| params[j].unit.clone()).collect();
        // The swing of each component per unit A, against its reference swing.
        let relative = v
            .iter()
            .zip(factors)
            .zip(&units)
            .map(|((x, t), u)| (x * t).abs() / if u == "rad" { ANGLE_SWING_RAD } else { LENGTH_SWING_MM })
            .fold(0.0f64, f64::max);
        let reference = if relative > 0.0 && relative.is_finite() { 1.0 / relative } else { 0.0 };
        Some(SingularVector {
            set,
            k,
            sigma: spectrum.singular_values[k],
            sigma_1: spectrum.singular_values.first().copied().unwrap_or(0.0),
            columns: columns.to_vec(),
            names: model.parameter_names(columns),
            units,
            v,
            factors: factors.to_vec(),
            base: base.to_vec(),
            reference,
        })
    }

    pub fn is_numerically_zero(&self) -> bool {
        self.sigma <= self.sigma_1 * NUMERICALLY_ZERO
    }

    /// The change of each component, in its own unit: A sin(phase) T v_k.
    pub fn displacement(&self, amplitude: f64, phase: f64) -> Vec<f64> {
        let a = amplitude * self.reference * phase.sin();
        self.v.iter().zip(&self.factors).map(|(x, t)| a * t * x).collect()
    }

    /// The full parameter vector at that phase.
    pub fn displaced(&self, amplitude: f64, phase: f64) -> Vec<f64> {
        let mut p = self.base.clone();
        for (&j, d) in self.columns.iter().zip(self.displacement(amplitude, phase)) {
            p[j] += d;
        }
        p
    }

    /// The components that make up the vector: at least half the largest, largest first.
    pub fn dominant(&self) -> Vec<usize> {
        let top = self.v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let mut idx: Vec<usize> = (0..self.v.len()).filter(|&c| self.v[c].abs() >= 0.5 * top && top > 0.0).collect();
        idx.sort_by(|&a, &b| self.v[b].abs().total_cmp(&self.v[a].abs()));
        idx
    }

    /// How far the whole predicted trace and the linkage's joints move at the
    /// peak of the swing: what the tracker would see against what happens.
    pub fn motion_at_peak(
        &self,
        model: &crate::kinematics::Model,
        trial: &crate::Trial,
        amplitude: f64,
    ) -> TraceMotion {
        let peak = self.displaced(amplitude, std::f64::consts::FRAC_PI_2);
        let base = Fit::new(model, &self.base, trial);
        let moved = Fit::new(model, &peak, trial);
        let gaps: Vec<f64> = base.predicted.iter().zip(&moved.predicted).map(|(a, b)| (a - b).norm()).collect();
        let n = gaps.len().max(1) as f64;
        let trace_rms_mm = (gaps.iter().map(|g| g * g).sum::<f64>() / n).sqrt();
        let trace_max_mm = gaps.iter().copied().fold(0.0, f64::max);
        // The frame origins (all but the tracker's) at the trial's middle pose.
        let p = trial.len() / 2;
        let joints_max_mm = if trial.is_empty() {
            0.0
        } else {
            let a = model.frames(&self.base, trial.pose(p));
            let b = model.frames(&peak, trial.pose(p));
            a.iter().zip(&b).skip(1).map(|(f, g)| (f.origin - g.origin).norm()).fold(0.0, f64::max)
        };
        let finite = |x: f64| if x.is_finite() { x } else { f64::MAX };
        TraceMotion {
            trace_rms_mm: finite(trace_rms_mm),
            trace_max_mm: finite(trace_max_mm),
            joints_max_mm: finite(joints_max_mm),
        }
    }

    /// One sentence, from the numbers, on what this vector means. `poses` is
    /// m, for the first-order trace motion per unit step, sigma_k / sqrt(m).
    pub fn sentence(&self, motion: &TraceMotion, poses: usize) -> String {
        let dom = self.dominant();
        let parts: Vec<String> =
            dom.iter().take(3).map(|&c| format!("{:+.2} on {}", self.v[c], self.names[c])).collect();
        let k = self.k + 1;
        if self.is_numerically_zero() && motion.joints_max_mm < 1e-6 {
            format!(
                "σ{k} = 0: v{k} is {}. Along it nothing moves at all: in this trial these parameters change no link and no fingertip position.",
                parts.join(", ")
            )
        } else if self.is_numerically_zero() {
            format!(
                "σ{k} = 0: v{k} is {}. A swing of amplitude 1 along it shifts the joints by up to {:.1} mm, but the predicted trace by only {:.3} mm RMS (zero to first order): the tracker cannot see this combination.",
                parts.join(", "),
                motion.joints_max_mm,
                motion.trace_rms_mm
            )
        } else {
            format!(
                "σ{k} = {:.3e} ({:.1e} of σ1): v{k} is {}. A unit step along it moves the predicted trace σ{k}/√m = {:.3} mm RMS to first order; a swing of amplitude 1 moves the joints up to {:.1} mm and the trace {:.2} mm RMS.",
                self.sigma,
                self.sigma / self.sigma_1.max(f64::MIN_POSITIVE),
                parts.join(", "),
                self.sigma / (poses.max(1) as f64).sqrt(),
                motion.joints_max_mm,
                motion.trace_rms_mm
            )
        }
    }
}

/// Displacements at the peak of the swing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceMotion {
    pub trace_rms_mm: f64,
    pub trace_max_mm: f64,
    pub joints_max_mm: f64,
}
