use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

use crate::kinematics::Model;
use crate::trial::Trial;

/// A typical finger curling/uncurling motion (Fig. 8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurlOptions {
    pub poses: usize,
    pub cycles: f64,
    /// Sample rate, Hz (the UDHM and OPTOTRAK record at 25 Hz).
    pub rate_hz: f64,
    /// DIP follows 2/3 of PIP, as the tendons couple them.
    pub coupled_dip: bool,
    /// Full flexion of each joint, rad: MCP 0-90 deg, PIP 0-100 deg, DIP 0-80 deg.
    pub range: [f64; 3],
    /// Amplitude of a side-to-side (abduction) motion of the MCP, as the base
    /// sensor reads it, rad; 0 for the planar curl of the paper. Any
    /// abduction makes m, the base sensor's gain, identifiable.
    pub abduction: f64,
}

impl Default for CurlOptions {
    fn default() -> Self {
        CurlOptions {
            poses: 500,
            cycles: 5.0,
            rate_hz: 25.0,
            coupled_dip: false,
            range: [90f64.to_radians(), 100f64.to_radians(), 80f64.to_radians()],
            abduction: 0.0,
        }
    }
}

impl CurlOptions {
    /// The curl reaching `share` of each joint's full flexion (`JOINT_RANGE`).
    pub fn with_joint_range(self, share: f64) -> CurlOptions {
        let full = CurlOptions::default().range;
        CurlOptions { range: full.map(|r| r * share), ..self }
    }
}

/// Joint angles (theta2, theta3, theta4) of a curl/uncurl motion, one row a pose.
/// Each cycle curls to a slightly different depth, and the distal joints lag
/// the MCP a little, as in a real grasp.
pub fn curl_motion(opts: &CurlOptions) -> Vec<[f64; 3]> {
    const DEPTH: [f64; 5] = [1.0, 0.8, 0.95, 0.7, 0.9];
    let n = opts.poses.max(1);
    (0..opts.poses)
        .map(|i| {
            let phase = opts.cycles * i as f64 / n as f64; // cycles elapsed
            let cycle = phase.floor() as usize;
            let depth = DEPTH[cycle % DEPTH.len()];
            let curl = |lag: f64| 0.5 - 0.5 * (std::f64::consts::TAU * (phase - lag)).cos();
            let mcp = opts.range[0] * depth * curl(0.0);
            let pip = opts.range[1] * depth * curl(0.06);
            let dip = if opts.coupled_dip { pip * 2.0 / 3.0 } else { opts.range[2] * depth * curl(0.12) };
            [mcp.clamp(0.0, opts.range[0]), pip.clamp(0.0, opts.range[1]), dip.clamp(0.0, opts.range[2])]
        })
        .collect()
}

/// Poses drawn uniformly over each input's range, without constraints.
pub fn random_poses(model: &Model, n: usize, seed: u64) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n * model.n_inputs());
    for _ in 0..n {
        for input in model.inputs() {
            let [lo, hi] = input.range;
            out.push(if hi > lo { rng.random_range(lo..=hi) } else { lo });
        }
    }
    out
}

pub use crate::calibration::Noise;
use crate::settings::{above, at_least, DefaultValue as D, Range, Setting};

/// A simulation's settings: `fingercal simulate`'s flags, the simulate
/// panel, the JS `simulate_json` and an exercise's `sim=` setup.
pub static SIMULATION_SETTINGS: [&Setting; 11] = [
    &POSES,
    &SEED,
    &NOISE_ANGLE,
    &NOISE_POS,
    &CYCLES,
    &ABDUCTION,
    &RATE,
    &OUTLIERS,
    &GLOVE_NONLINEARITY,
    &SIM_INIT_ERROR,
    &JOINT_RANGE,
];

/// How far of each joint's full flexion the curl goes (section 3.4: the
/// real trial's κ of 61.9 against the simulated 19.3 is put down to joint
/// ranges "slightly less than full").
pub static JOINT_RANGE: Setting = Setting {
    key: "joint_range",
    flag: "joint-range",
    default: D::Number(1.0),
    range: Range::Number { min: 0.05, min_open: false, max: 1.0, max_open: false },
    unit: "",
    help: "Share of each joint's full flexion the curl reaches (1: MCP 0-90°, PIP 0-100°, DIP 0-80°).",
};

/// The app's simulated trial starts from its initial estimate unless asked
/// (Monte Carlo's `init_error` perturbs by default).
pub static SIM_INIT_ERROR: Setting = Setting {
    key: "init_error",
    flag: "init-error",
    default: D::Number(0.0),
    range: Range::Number { min: 0.0, min_open: false, max: 1.0, max_open: true },
    unit: "",
    help: "Largest relative error put on the initial estimate of the simulated trial (0: as it is).",
};

pub static POSES: Setting = Setting {
    key: "poses",
    flag: "poses",
    default: D::Count(500),
    range: Range::Count { min: 1, max: crate::limits::MAX_POSES as u64 },
    unit: "",
    help: "Number of poses.",
};
pub static SEED: Setting = Setting {
    key: "seed",
    flag: "seed",
    default: D::Count(1),
    range: Range::Count { min: 0, max: u64::MAX },
    unit: "",
    help: "Noise seed.",
};
pub static NOISE_ANGLE: Setting = Setting {
    key: "noise_angle",
    flag: "noise-angle",
    default: D::Number(Noise::PAPER.angle_rad),
    range: at_least(0.0),
    unit: "rad",
    help: "Standard deviation of the glove angle noise, rad (the paper's UDHM: 0.035).",
};
pub static NOISE_POS: Setting = Setting {
    key: "noise_pos",
    flag: "noise-pos",
    default: D::Number(Noise::PAPER.position_mm),
    range: at_least(0.0),
    unit: "mm",
    help: "Standard deviation of the tracker noise, mm (the paper's OPTOTRAK: 0.5).",
};
pub static CYCLES: Setting = Setting {
    key: "cycles",
    flag: "cycles",
    default: D::Number(5.0),
    range: above(0.0),
    unit: "",
    help: "Curl/uncurl cycles over the trial.",
};
pub static ABDUCTION: Setting = Setting {
    key: "abduction",
    flag: "abduction",
    default: D::Number(0.15),
    range: at_least(0.0),
    unit: "rad",
    help: "Amplitude of a side-to-side MCP motion (the base sensor), rad: m becomes identifiable. \
           The command line adds none unless given; the app's curl with abduction uses 0.15.",
};
pub static RATE: Setting = Setting {
    key: "rate_hz",
    flag: "rate",
    default: D::Number(25.0),
    range: above(0.0),
    unit: "Hz",
    help: "Sample rate, Hz.",
};
pub static OUTLIERS: Setting = Setting {
    key: "outliers",
    flag: "outliers",
    default: D::Number(0.0),
    range: Range::Number { min: 0.0, min_open: false, max: 0.5, max_open: false },
    unit: "",
    help: "Displace this fraction of the tracker points by OUTLIER_RANGE_MM in random directions (outliers).",
};
pub static GLOVE_NONLINEARITY: Setting = Setting {
    key: "glove_nonlinearity",
    flag: "glove-nonlinearity",
    default: D::Number(0.0),
    range: at_least(0.0),
    unit: "rad",
    help: "Add a smooth angle-dependent error of this amplitude to each glove reading (rad; section 4.3's Hall \
           sensors: about 0.035 = 2°): A sin(2π u + 1.1 i), u the true angle's place in its range. No estimator \
           removes it; the `# truth:` header records it.",
};

/// A trial of the finger `truth` moving through `inputs` (row-major, model input
/// order). The glove readings and the tracker get seeded Gaussian noise; inputs
/// with a default (the base sensor of a planar trial) stay noise-free.
pub fn simulate(model: &Model, truth: &[f64], inputs: &[f64], rate_hz: f64, noise: Noise, seed: u64) -> Trial {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let k = model.n_inputs();
    let m = inputs.len() / k.max(1);
    let angle = Normal::new(0.0, noise.angle_rad.max(0.0)).ok();
    let pos = Normal::new(0.0, noise.position_mm.max(0.0)).ok();
    let mut measured_inputs = Vec::with_capacity(inputs.len());
    let mut measured = Vec::with_capacity(m);
    for p in 0..m {
        let q = &inputs[p * k..(p + 1) * k];
        let y = model.endpoint(truth, q);
        for (v, input) in q.iter().zip(model.inputs()) {
            let n = match (&angle, input.default) {
                (Some(d), None) if noise.angle_rad > 0.0 => d.sample(&mut rng),
                _ => 0.0,
            };
            measured_inputs.push(v + n);
        }
        let mut e = Vector3::zeros();
        if let Some(d) = &pos {
            if noise.position_mm > 0.0 {
                e = Vector3::new(d.sample(&mut rng), d.sample(&mut rng), d.sample(&mut rng));
            }
        }
        measured.push(y + e);
    }
    Trial {
        name: "simulated".into(),
        input_names: model.inputs().iter().map(|i| i.name.clone()).collect(),
        inputs: measured_inputs,
        measured,
        time: (0..m).map(|p| p as f64 / rate_hz).collect(),
    }
}

/// Abduction cycles per curl cycle: not a whole number, so that the finger
/// sweeps sideways at every depth of curl.
const ABDUCTION_RATE: f64 = 0.7;

/// Row-major inputs of `model` for a curl motion: flexion angles from
/// `curl_motion`; the inputs with a default (the base sensor) at their default
/// (planar), or with `abduction` swinging sinusoidally about it.
pub fn curl_inputs(model: &Model, opts: &CurlOptions) -> Vec<f64> {
    let motion = curl_motion(opts);
    let flexion: Vec<usize> = (0..model.n_inputs()).filter(|&i| model.inputs()[i].default.is_none()).collect();
    let n = opts.poses.max(1) as f64;
    let mut out = Vec::with_capacity(motion.len() * model.n_inputs());
    for (p, row) in motion.iter().enumerate() {
        let sway = opts.abduction * (std::f64::consts::TAU * ABDUCTION_RATE * opts.cycles * p as f64 / n).sin();
        for (i, input) in model.inputs().iter().enumerate() {
            let v = match (flexion.iter().position(|&f| f == i), input.default) {
                (Some(f), _) if f < 3 => row[f].clamp(input.range[0], input.range[1]),
                (_, Some(d)) => (d + sway).clamp(input.range[0], input.range[1]),
                (_, None) => 0.5 * (input.range[0] + input.range[1]),
            };
            out.push(v);
        }
    }
    out
}

/// The `# truth:` key of `simulate --glove-nonlinearity` (not a parameter).
pub const GLOVE_NONLINEARITY_KEY: &str = "glove_nonlinearity_rad";

/// Adds a smooth, angle-dependent error to each glove reading of `trial`
/// (simulated from the true inputs `inputs`): a Hall sensor's non-linearity
/// (section 4.3 puts the UDHM's at about ±2°). Reading i of a pose gains
/// A sin(2π u + 1.1 i), u the true angle's place in the input's range, so
/// the error is the same at every return to an angle: no estimator can tell
/// it from the kinematics. Inputs with a default (the base sensor) are left alone.
pub fn add_glove_nonlinearity(trial: &mut Trial, model: &Model, inputs: &[f64], amplitude_rad: f64) {
    let k = model.n_inputs();
    if amplitude_rad == 0.0 || k == 0 {
        return;
    }
    for (n, reading) in trial.inputs.iter_mut().enumerate() {
        let i = n % k;
        let input = &model.inputs()[i];
        let [lo, hi] = input.range;
        if input.default.is_some() || hi <= lo {
            continue;
        }
        let u = (inputs[n] - lo) / (hi - lo);
        *reading += amplitude_rad * (std::f64::consts::TAU * u + 1.1 * i as f64).sin();
    }
}

/// How far `--outliers` displaces a tracker point, mm (a reflection or a swapped marker).
pub const OUTLIER_RANGE_MM: (f64, f64) = (20.0, 60.0);

/// Displaces a `fraction` of the tracker points (seeded) by `min_mm` to
/// `max_mm` in random directions, as marker dropouts and reflections do.
/// Returns the displaced poses, ascending.
pub fn add_outliers(trial: &mut Trial, fraction: f64, (min_mm, max_mm): (f64, f64), seed: u64) -> Vec<usize> {
    let m = trial.len();
    let n = ((fraction.clamp(0.0, 1.0) * m as f64).round() as usize).min(m);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x0071_1e55);
    let mut moved = rand::seq::index::sample(&mut rng, m, n).into_vec();
    moved.sort_unstable();
    for &p in &moved {
        let dir = loop {
            let v = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let r = v.norm();
            if r > 0.1 && r <= 1.0 {
                break v / r;
            }
        };
        let size = if max_mm > min_mm { rng.random_range(min_mm..max_mm) } else { min_mm };
        trial.measured[p] += dir * size;
    }
    moved
}

/// The identified parameters of `values`, each off by a relative error drawn
/// uniformly in [-fraction, fraction].
pub fn perturb(values: &[f64], identified: &[usize], fraction: f64, seed: u64) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = values.to_vec();
    for &j in identified {
        let u: f64 = if fraction > 0.0 { rng.random_range(-fraction..=fraction) } else { 0.0 };
        out[j] *= 1.0 + u;
    }
    out
}
