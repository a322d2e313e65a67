//! Which poses a calibration fits: the role of each pose (train, held-out
//! test, excluded by hand), the hold-out and pose-selection setters, and
//! the test poses' RMS (DESIGN §3).

use nalgebra::Vector3;

use super::{Calibration, Fit};
use crate::calibration::measures::rms_error;
use crate::calibration::pose_sets::{Holdout, PoseSet};
use crate::error::{Error, Result};

impl Calibration {
    /// The role of pose p.
    pub fn pose_set(&self, p: usize) -> PoseSet {
        if self.excluded.get(p).copied().unwrap_or(false) {
            PoseSet::Excluded
        } else if self.test.get(p).copied().unwrap_or(false) {
            PoseSet::Test
        } else {
            PoseSet::Train
        }
    }
    /// Which poses are fitted (neither held out nor excluded).
    pub fn in_fit(&self) -> &[bool] {
        &self.in_fit
    }
    /// The number of fitted poses.
    pub fn fit_poses(&self) -> usize {
        self.in_fit.iter().filter(|&&f| f).count()
    }
    pub fn holdout(&self) -> Option<Holdout> {
        self.holdout
    }
    /// Indices of the poses with the given role, ascending.
    pub fn poses_in(&self, set: PoseSet) -> Vec<usize> {
        (0..self.trial.len()).filter(|&p| self.pose_set(p) == set).collect()
    }
    pub fn is_excluded(&self, p: usize) -> bool {
        self.excluded.get(p).copied().unwrap_or(false)
    }

    /// Holds out a seeded fraction of the poses, by blocks or at random (`None`: fit them all)
    /// and starts over. On error nothing changes.
    pub fn set_holdout(&mut self, holdout: Option<Holdout>) -> Result<()> {
        let m = self.trial.len();
        let mut test = vec![false; m];
        if let Some(h) = holdout {
            for p in h.test_poses(&self.trial) {
                test[p] = true;
            }
        }
        self.set_pose_sets(test, self.excluded.clone())?;
        self.holdout = holdout;
        self.selection = None;
        Ok(())
    }

    /// Fits only `poses` (a pose selection); the other poses are held out as
    /// test poses. `None` fits every pose again. On error nothing changes.
    pub fn set_selection(&mut self, poses: Option<&[usize]>) -> Result<()> {
        let m = self.trial.len();
        let mut test = vec![false; m];
        if let Some(poses) = poses {
            test = vec![true; m];
            for &p in poses {
                if p >= m {
                    return Err(Error::new(format!("the selection names pose {p}, but the trial has {m} poses")));
                }
                test[p] = false;
            }
        }
        self.set_pose_sets(test, self.excluded.clone())?;
        self.holdout = None;
        self.selection = poses.map(<[usize]>::to_vec);
        Ok(())
    }
    /// The selected poses being fitted (`set_selection`), if any.
    pub fn selection(&self) -> Option<&[usize]> {
        self.selection.as_deref()
    }

    /// Excludes pose p from the fit by hand (or brings it back) and starts
    /// over. On error nothing changes.
    pub fn set_excluded(&mut self, p: usize, excluded: bool) -> Result<()> {
        if p >= self.trial.len() {
            return Err(Error::new(format!("there is no pose {p}: the trial has {} poses", self.trial.len())));
        }
        let mut e = self.excluded.clone();
        e[p] = excluded;
        self.set_pose_sets(self.test.clone(), e)
    }

    /// Brings every excluded pose back and starts over.
    pub fn clear_excluded(&mut self) {
        let m = self.trial.len();
        // All poses back in can only add poses to the fit: it cannot fail.
        let _ = self.set_pose_sets(self.test.clone(), vec![false; m]);
    }

    fn set_pose_sets(&mut self, test: Vec<bool>, excluded: Vec<bool>) -> Result<()> {
        let in_fit: Vec<bool> = test.iter().zip(&excluded).map(|(t, e)| !t && !e).collect();
        let n_fit = in_fit.iter().filter(|&&f| f).count();
        let l = self.identified.len();
        if 3 * n_fit <= l {
            return Err(Error::new(format!(
                "too few poses left to fit: {n_fit} of {} (the rest held out or excluded); identifying {l} \
                 parameters needs 3m > {l}, i.e. at least {} fitted poses",
                self.trial.len(),
                l / 3 + 1
            ))
            .in_file(self.trial.name.clone()));
        }
        let predicted = std::mem::take(&mut self.initial_fit.predicted);
        self.initial_fit = Fit::from_predicted_in(&self.trial, predicted, Some(&in_fit));
        self.test = test;
        self.excluded = excluded;
        self.in_fit = in_fit;
        self.reset();
        Ok(())
    }

    /// The mask passed to `Fit::from_predicted_in`: `None` while every pose is fitted.
    pub(super) fn fit_mask(&self) -> Option<&[bool]> {
        (!self.in_fit.iter().all(|&f| f)).then_some(&self.in_fit[..])
    }

    /// The RMS over the held-out poses at a fit (e.g. `initial_fit()`); `None` without any.
    pub fn test_rms_mm(&self, fit: &Fit) -> Option<f64> {
        let e: Vec<Vector3<f64>> =
            (0..fit.errors.len()).filter(|&p| self.pose_set(p) == PoseSet::Test).map(|p| fit.errors[p]).collect();
        rms_error(&e)
    }
}
