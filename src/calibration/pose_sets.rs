//! Which poses a calibration fits: the training poses, the held-out test
//! poses (`--holdout`) and the poses the user excluded by hand.

use rand::SeedableRng;
use serde::Serialize;

use crate::error::{Error, Result};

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

/// A seeded random hold-out of a fraction of the poses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Holdout {
    pub fraction: f64,
    pub seed: u64,
}

impl Holdout {
    /// Checks the fraction: in (0, `MAX_HOLDOUT`].
    pub fn new(fraction: f64, seed: u64) -> Result<Holdout> {
        if !(fraction > 0.0 && fraction <= MAX_HOLDOUT) {
            return Err(Error::new(format!(
                "the hold-out fraction must lie in (0, {MAX_HOLDOUT}], e.g. 0.3; got {fraction}"
            )));
        }
        Ok(Holdout { fraction, seed })
    }

    /// The 0-based indices of the test poses of an m-pose trial, ascending:
    /// round(fraction m) of them (at least one, and one pose is always left
    /// to fit), drawn with ChaCha8 from `seed`.
    pub fn test_poses(&self, m: usize) -> Vec<usize> {
        if m < 2 {
            return Vec::new();
        }
        let n = ((self.fraction * m as f64).round() as usize).clamp(1, m - 1);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.seed);
        let mut picked = rand::seq::index::sample(&mut rng, m, n).into_vec();
        picked.sort_unstable();
        picked
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holdout_is_seeded_sized_and_checked() {
        let h = Holdout::new(0.3, 7).unwrap();
        let a = h.test_poses(500);
        assert_eq!(a.len(), 150);
        assert!(a.windows(2).all(|w| w[0] < w[1]) && *a.last().unwrap() < 500);
        assert_eq!(a, h.test_poses(500), "the same seed draws the same poses");
        assert_ne!(a, Holdout::new(0.3, 8).unwrap().test_poses(500));
        assert_eq!(Holdout::new(0.9, 1).unwrap().test_poses(3).len(), 2, "one pose is always left");
        for bad in [0.0, -0.1, 0.95, f64::NAN, f64::INFINITY] {
            let e = Holdout::new(bad, 1).unwrap_err().to_string();
            assert!(e.contains("(0, 0.9]"), "{e}");
        }
    }
}
