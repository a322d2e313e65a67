//! Calibration: scaling, SVD analysis, model reduction and the steppable solver.

mod analysis;
mod compare;
mod fit_quality;
mod jacobian;
mod linalg;
mod measures;
mod noise_model;
mod pose_selection;
mod pose_sets;
mod residuals;
mod robust;
mod scaling;
mod sensor_rank;
mod solver;

pub use analysis::{
    analyze, conditioning_by_pose_count, even_subsample, model_reduction, null_participation, planar_spectrum,
    pose_count_point, pose_counts, Analysis, PoseCountPoint, Reduction, ReductionRule, ReductionStep, Spectrum,
    MAX_SUBSETS, WELL_CONDITIONED,
};
pub use compare::{compare, CompareSide, Comparison, ParameterComparison, SIGNIFICANT_SE};
pub use fit_quality::{noise_floor_mm, FitQuality, FIT_FLOOR_RATIO, NOISY_GLOVE_SHARE};
pub use jacobian::{jacobian_of, scaled_jacobian, ScaledJacobian};
pub use linalg::{condition_number, LeastSquares};
pub use measures::{
    endpoint_spread_mm, observability, observability_index, rms_error, spread_from_vaf, vaf, vaf_from_spread,
    Observability, VAF_UNDEFINED,
};
pub use noise_model::{
    chi2_3_quantile_upper, chi2_3_survival, outlier_threshold_squared, InputNoise, Noise, NoiseModel,
    OUTLIER_FALSE_ALARM, PAPER_INPUT_NOISE_RAD, PAPER_POSITION_NOISE_MM,
};
pub use pose_selection::{
    criterion_of, improving_swap, min_poses, random_criteria, select_for_trial, select_poses, Criterion, Selection,
    RANDOM_SUBSETS,
};
pub use pose_sets::{block_length, cycle_length, Holdout, HoldoutBy, PoseSet, MAX_HOLDOUT};
pub use residuals::{OutlierRule, OutlierTest, Residuals, SetFit};
pub use robust::{loss_scale, median, Loss, AUTO_SCALE_FACTOR, OUTLIER_FACTOR};
pub use scaling::{
    extremal_scaling, extremal_scaling_of, largest_tip_motion, scale_columns, scale_factors, Scaling, EXTREMAL_POSES,
};
pub use sensor_rank::{fix_unidentifiable_sensors, SENSOR_RANK_KAPPA};
pub use solver::{
    check_problem, Calibration, Estimator, Fit, IterationRecord, Method, Options, Statistics, StdErrors, StopReason,
    CHI2_PER_DOF_PLAUSIBLE, COST_TOLERANCE, MAX_REJECTED_TRIES, PARAMETER_TOLERANCE, STD_ERRORS_NO_DOF,
    STD_ERRORS_RANK_DEFICIENT,
};

/// The calibration's settings tables (`crate::settings`), each next to its
/// engine type: the solver's options, the noise model, the hold-out and the outliers.
pub mod settings {
    pub use super::noise_model::{INPUT_NOISE, NOISE_SETTINGS, POSITION_NOISE};
    pub use super::pose_sets::{HOLDOUT, HOLDOUT_BY, HOLDOUT_SEED, HOLDOUT_SETTINGS};
    pub use super::residuals::{OUTLIER_FACTOR_SETTING as OUTLIER_FACTOR, OUTLIER_RULE, OUTLIER_SETTINGS};
    pub use super::solver::settings::*;
}
