//! Which poses a calibration fits: the training poses, the held-out test
//! poses (`--holdout`) and the poses the user excluded by hand.

use rand::SeedableRng;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::settings::{names, DefaultValue as D, Range, Setting};

/// The hold-out settings: the fraction, how it is drawn, and its seed.
pub static HOLDOUT_SETTINGS: [&Setting; 3] = [&HOLDOUT, &HOLDOUT_BY, &HOLDOUT_SEED];

pub static HOLDOUT: Setting = Setting {
    key: "holdout",
    flag: "holdout",
    default: D::Unset,
    range: Range::Number { min: 0.0, min_open: true, max: MAX_HOLDOUT, max_open: false },
    unit: "",
    help: "Hold out this fraction of the poses (seeded), fit on the rest and report the test RMS.",
};
pub static HOLDOUT_SEED: Setting = Setting {
    key: "seed",
    flag: "seed",
    default: D::Count(1),
    range: Range::Count { min: 0, max: u64::MAX },
    unit: "",
    help: "Seed of the hold-out draw.",
};
pub static HOLDOUT_BY: Setting = Setting {
    key: "holdout_by",
    flag: "holdout-by",
    default: D::Name("block"),
    range: Range::Choice(names::<HoldoutBy>),
    unit: "",
    help: "block: contiguous runs of at least one curl cycle (a model error shows); random: single poses, \
           each with near-copies among its training neighbours.",
};

/// The largest fraction of a trial that may be held out.
pub const MAX_HOLDOUT: f64 = 0.9;

/// The role of one pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PoseSet {
    /// Fitted.
    Train,
    /// Held out: predicted at the fitted parameters, never fitted.
    Test,
    /// Excluded by hand: neither fitted nor tested.
    Excluded,
}

impl PoseSet {
    pub fn name(self) -> &'static str {
        match self {
            PoseSet::Train => "train",
            PoseSet::Test => "test",
            PoseSet::Excluded => "excluded",
        }
    }
}

/// How a hold-out picks its test poses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum HoldoutBy {
    /// Contiguous runs of poses, each at least one curl cycle long: a test
    /// pose has no near-copy in training, so a model error shows.
    #[default]
    Block,
    /// Poses drawn one by one. In a 25 Hz series every test pose then has
    /// near-identical neighbours in training, so its error equals theirs.
    Random,
}

impl HoldoutBy {
    pub const ALL: [HoldoutBy; 2] = [HoldoutBy::Block, HoldoutBy::Random];
    pub fn name(self) -> &'static str {
        match self {
            HoldoutBy::Block => "block",
            HoldoutBy::Random => "random",
        }
    }
}

crate::names::named!(HoldoutBy, "hold-out");

/// Blocks per trial when no curl cycle is found: at least this many.
const MIN_BLOCKS: usize = 10;

/// A seeded hold-out of a fraction of the poses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Holdout {
    pub fraction: f64,
    pub seed: u64,
    pub by: HoldoutBy,
}

impl Holdout {
    /// Checks the fraction: in (0, `MAX_HOLDOUT`]. By blocks.
    pub fn new(fraction: f64, seed: u64) -> Result<Holdout> {
        HOLDOUT.check(fraction).map_err(Error::new)?;
        Ok(Holdout { fraction, seed, by: HoldoutBy::Block })
    }

    /// The same hold-out, picking its poses `by` blocks or at random.
    pub fn by(self, by: HoldoutBy) -> Holdout {
        Holdout { by, ..self }
    }

    /// The 0-based indices of the test poses of a trial, ascending:
    /// round(fraction m) of them (at least one, and one pose is always left
    /// to fit), drawn with ChaCha8 from `seed`: whole blocks of
    /// `block_length` poses (the last one drawn cut to size), or single poses.
    pub fn test_poses(&self, trial: &crate::trial::Trial) -> Vec<usize> {
        let m = trial.len();
        match self.by {
            HoldoutBy::Random => self.random_poses(m),
            HoldoutBy::Block => self.block_poses(m, block_length(trial)),
        }
    }

    fn count(&self, m: usize) -> usize {
        ((self.fraction * m as f64).round() as usize).clamp(1, m - 1)
    }

    fn random_poses(&self, m: usize) -> Vec<usize> {
        if m < 2 {
            return Vec::new();
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.seed);
        let mut picked = rand::seq::index::sample(&mut rng, m, self.count(m)).into_vec();
        picked.sort_unstable();
        picked
    }

    fn block_poses(&self, m: usize, block: usize) -> Vec<usize> {
        if m < 2 {
            return Vec::new();
        }
        let n = self.count(m);
        let block = block.clamp(1, m);
        let blocks = m.div_ceil(block);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.seed);
        let order = rand::seq::index::sample(&mut rng, blocks, blocks).into_vec();
        let mut picked = Vec::with_capacity(n);
        for b in order {
            let room = n - picked.len();
            if room == 0 {
                break;
            }
            let start = b * block;
            let end = (start + block).min(m);
            picked.extend(start..end.min(start + room));
        }
        picked.sort_unstable();
        picked
    }
}

/// A hold-out block's length: one curl cycle (`cycle_length`), or a tenth
/// of the trial when no cycle is found.
pub fn block_length(trial: &crate::trial::Trial) -> usize {
    cycle_length(trial).unwrap_or_else(|| trial.len().div_ceil(MIN_BLOCKS)).max(1)
}

/// The period of the trial's motion, in poses: the first peak of the
/// autocorrelation of its most varying input after the autocorrelation
/// first turns negative. `None` for a motion that does not repeat.
pub fn cycle_length(trial: &crate::trial::Trial) -> Option<usize> {
    let m = trial.len();
    let k = trial.input_names.len();
    if m < 8 || k == 0 {
        return None;
    }
    let column = |i: usize| -> Vec<f64> { (0..m).map(|p| trial.inputs[p * k + i]).collect() };
    let variance = |x: &[f64]| {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        x.iter().map(|v| (v - mean).powi(2)).sum::<f64>()
    };
    let x = (0..k).map(column).max_by(|a, b| variance(a).total_cmp(&variance(b)))?;
    let mean = x.iter().sum::<f64>() / m as f64;
    let x: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let c0 = variance(&x);
    if c0 <= 0.0 {
        return None;
    }
    let acf = |lag: usize| x.iter().zip(&x[lag..]).map(|(a, b)| a * b).sum::<f64>() / c0;
    let negative = (1..m / 2).find(|&lag| acf(lag) < 0.0)?;
    let (lag, peak) = (negative..m / 2).map(|lag| (lag, acf(lag))).max_by(|a, b| a.1.total_cmp(&b.1))?;
    (peak > 0.0).then_some(lag)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_curl_cycle_is_found_and_sets_the_block() {
        let model = crate::kinematics::Model::index_finger();
        let curl = crate::sim::CurlOptions { poses: 500, cycles: 5.0, ..Default::default() };
        let inputs = crate::sim::curl_inputs(&model, &curl);
        let truth = crate::kinematics::Model::index_finger_truth();
        let trial = crate::sim::simulate(&model, &truth, &inputs, 25.0, crate::sim::Noise::PAPER, 1);
        let c = cycle_length(&trial).unwrap();
        assert!((95..=105).contains(&c), "5 cycles in 500 poses: {c}");
        assert_eq!(block_length(&trial), c);
    }

    #[test]
    fn holdout_is_seeded_sized_and_checked() {
        let h = Holdout::new(0.3, 7).unwrap().by(HoldoutBy::Random);
        let a = h.random_poses(500);
        assert_eq!(a.len(), 150);
        assert!(a.windows(2).all(|w| w[0] < w[1]) && *a.last().unwrap() < 500);
        assert_eq!(a, h.random_poses(500), "the same seed draws the same poses");
        assert_ne!(a, Holdout::new(0.3, 8).unwrap().random_poses(500));
        assert_eq!(Holdout::new(0.9, 1).unwrap().random_poses(3).len(), 2, "one pose is always left");
        for m in [3, 10, 500, 1001] {
            let b = Holdout::new(0.3, 7).unwrap().block_poses(m, 100);
            assert_eq!(b.len(), ((0.3 * m as f64).round() as usize).clamp(1, m - 1), "m {m}");
            assert!(b.windows(2).all(|w| w[0] < w[1]) && b.iter().all(|&p| p < m));
        }
        // Whole blocks: 150 of 500 in blocks of 100 are one whole block and half of another.
        let b = Holdout::new(0.3, 7).unwrap().block_poses(500, 100);
        let runs = b.windows(2).filter(|w| w[1] != w[0] + 1).count() + 1;
        assert!(runs <= 2, "{runs} runs");
        for bad in [0.0, -0.1, 0.95, f64::NAN, f64::INFINITY] {
            let e = Holdout::new(bad, 1).unwrap_err().to_string();
            assert!(e.contains("(0, 0.9]"), "{e}");
        }
    }
}
