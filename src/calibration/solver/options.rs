//! What the solver is told and what it answers (section 3.1, DESIGN §3): the
//! method, the options with their convergence tolerances, and why it stopped.

use serde::{Deserialize, Serialize};

use crate::calibration::residuals::OutlierRule;
use crate::calibration::robust::{Loss, OUTLIER_FACTOR};
use crate::calibration::scaling::Scaling;
use crate::settings::{above, names, DefaultValue as D, Range, Setting};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Method {
    /// Gauss-Newton, the paper's method.
    #[serde(rename = "gn")]
    GaussNewton,
    /// Levenberg-Marquardt: damped steps, a step that raises the RMS is rejected.
    #[default]
    #[serde(rename = "lm")]
    LevenbergMarquardt,
}

impl Method {
    pub const ALL: [Method; 2] = [Method::GaussNewton, Method::LevenbergMarquardt];
    pub fn name(self) -> &'static str {
        match self {
            Method::GaussNewton => "gn",
            Method::LevenbergMarquardt => "lm",
        }
    }
    pub fn label(self) -> &'static str {
        match self {
            Method::GaussNewton => "Gauss-Newton",
            Method::LevenbergMarquardt => "Levenberg-Marquardt",
        }
    }
}

crate::names::named!(Method, "method", label);

/// What the fit treats as noisy (DESIGN §5.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Estimator {
    /// Least squares: the glove angles are exact, the tracker noisy (the paper's method).
    #[default]
    #[serde(rename = "ls")]
    LeastSquares,
    /// Errors in variables: the true angles of every pose are unknowns too,
    /// weighed by the noise model (maximum likelihood with known noise).
    #[serde(rename = "eiv")]
    ErrorsInVariables,
}

impl Estimator {
    pub const ALL: [Estimator; 2] = [Estimator::LeastSquares, Estimator::ErrorsInVariables];
    pub fn name(self) -> &'static str {
        match self {
            Estimator::LeastSquares => "ls",
            Estimator::ErrorsInVariables => "eiv",
        }
    }
    pub fn label(self) -> &'static str {
        match self {
            Estimator::LeastSquares => "least squares",
            Estimator::ErrorsInVariables => "errors in variables",
        }
    }
}

crate::names::named!(Estimator, "estimator", label);

/// How least squares' standard errors are computed (EIV's always come from
/// the noise model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum StdErrors {
    /// σ² (D^TD)⁻¹: the errors independent, of one variance (Table 4's).
    #[default]
    #[serde(rename = "model")]
    Model,
    /// The pose-clustered sandwich (D^TD)⁻¹ (Σ_p D_p^T e_p e_p^T D_p) (D^TD)⁻¹,
    /// robust to errors whose size and direction vary from pose to pose.
    #[serde(rename = "sandwich")]
    Sandwich,
}

impl StdErrors {
    pub const ALL: [StdErrors; 2] = [StdErrors::Model, StdErrors::Sandwich];
    pub fn name(self) -> &'static str {
        match self {
            StdErrors::Model => "model",
            StdErrors::Sandwich => "sandwich",
        }
    }
    pub fn label(self) -> &'static str {
        match self {
            StdErrors::Model => "model",
            StdErrors::Sandwich => "sandwich (pose-clustered)",
        }
    }
}

crate::names::named!(StdErrors, "standard errors", label);

/// Default `max_rejected_tries`: Levenberg-Marquardt tries (lambda x10 each)
/// before a step stalls.
pub const MAX_REJECTED_TRIES: usize = 20;

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The relative change of the cost or of the parameters fell below its tolerance.
    Converged,
    /// Levenberg-Marquardt: no damped step lowered the cost in `max_rejected_tries`
    /// tries. The parameters are the best found, but the convergence test was not met.
    Stalled,
    /// `max_iterations` steps were taken.
    IterationCap,
    /// The scaled D lost rank: the parameters have no unique solution; reduce the model.
    RankDeficient,
    /// The RMS became huge or not finite; the last good parameters are kept.
    Diverged,
}

impl StopReason {
    pub fn describe(self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::Stalled => "stalled: no damped step lowered the cost (best parameters kept)",
            StopReason::IterationCap => "iteration cap reached",
            StopReason::RankDeficient => "rank deficient: reduce the model",
            StopReason::Diverged => "diverged",
        }
    }
    /// The name used in reports (`stop_reason`).
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::Stalled => "stalled",
            StopReason::IterationCap => "iteration_cap",
            StopReason::RankDeficient => "rank_deficient",
            StopReason::Diverged => "diverged",
        }
    }
}

/// Default `cost_tolerance`: Ceres' function_tolerance. At the paper's noise a
/// step that changes the cost by 1e-6 of itself changes the RMS in the 7th
/// digit and the parameters far inside their standard errors.
pub const COST_TOLERANCE: f64 = 1e-6;
/// Default `parameter_tolerance` (MINPACK's xtol is sqrt(eps) = 1.5e-8).
pub const PARAMETER_TOLERANCE: f64 = 1e-8;

/// The solver's settings, every front door's (DESIGN §3.5).
pub static SOLVER_SETTINGS: [&Setting; 10] = [
    &METHOD,
    &SCALING,
    &MAX_ITERATIONS,
    &DAMPING,
    &COST_TOLERANCE_SETTING,
    &PARAMETER_TOLERANCE_SETTING,
    &LOSS,
    &LOSS_SCALE,
    &ESTIMATOR,
    &STD_ERRORS,
];

pub static METHOD: Setting = Setting {
    key: "method",
    flag: "method",
    default: D::Name("lm"),
    range: Range::Choice(names::<Method>),
    unit: "",
    help: "gn: Gauss-Newton (the paper's); lm: Levenberg-Marquardt (more robust).",
};
pub static SCALING: Setting = Setting {
    key: "scaling",
    flag: "scaling",
    default: D::Name("extremal"),
    range: Range::Choice(names::<Scaling>),
    unit: "",
    help: "Parameter scaling (section 3.3): none, column norms, or extremal (each parameter moves the tip 1 mm).",
};
pub static MAX_ITERATIONS: Setting = Setting {
    key: "max_iterations",
    flag: "max-iter",
    default: D::Count(50),
    range: Range::Count { min: 1, max: crate::limits::MAX_ITERATIONS },
    unit: "",
    help: "Iteration cap.",
};
pub static DAMPING: Setting = Setting {
    key: "damping",
    flag: "damping",
    default: D::Number(1e-3),
    range: Range::Number { min: 0.0, min_open: false, max: 1e3, max_open: false },
    unit: "",
    help: "Levenberg-Marquardt: the initial lambda as a fraction of sigma_1^2.",
};
pub static COST_TOLERANCE_SETTING: Setting = Setting {
    key: "cost_tolerance",
    flag: "cost-tol",
    default: D::Number(COST_TOLERANCE),
    range: above(0.0),
    unit: "",
    help: "Converged when a step changes the cost by at most this fraction of it.",
};
pub static PARAMETER_TOLERANCE_SETTING: Setting = Setting {
    key: "parameter_tolerance",
    flag: "param-tol",
    default: D::Number(PARAMETER_TOLERANCE),
    range: above(0.0),
    unit: "",
    help: "Converged when |W dphi| <= TOL (|W phi| + TOL), W = column norms of the unscaled D.",
};
pub static LOSS: Setting = Setting {
    key: "loss",
    flag: "loss",
    default: D::Name("linear"),
    range: Range::Choice(names::<Loss>),
    unit: "",
    help: "Loss on each pose's error norm: linear (least squares, the paper's), huber or cauchy.",
};
pub static LOSS_SCALE: Setting = Setting {
    key: "loss_scale",
    flag: "loss-scale",
    default: D::Unset,
    range: above(0.0),
    unit: "mm",
    help: "Scale k of the robust loss, mm (default: re-estimated each iteration from the median pose error).",
};
pub static ESTIMATOR: Setting = Setting {
    key: "estimator",
    flag: "estimator",
    default: D::Name("ls"),
    range: Range::Choice(names::<Estimator>),
    unit: "",
    help: "ls: least squares, the glove angles exact (the paper's); eiv: errors in variables, the angles noisy too.",
};
pub static STD_ERRORS: Setting = Setting {
    key: "std_errors",
    flag: "std-errors",
    default: D::Name("model"),
    range: Range::Choice(names::<StdErrors>),
    unit: "",
    help: "Least squares' standard errors: model (σ² (D^TD)⁻¹, Table 4's) or sandwich (pose-clustered, robust).",
};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Options {
    pub method: Method,
    pub scaling: Scaling,
    pub max_iterations: usize,
    /// Levenberg-Marquardt: initial lambda as a fraction of sigma_1^2.
    pub damping: f64,
    /// Converged when a step changes the cost F = 1/2 ||e||^2 by at most this
    /// fraction of F: |F_k - F_k+1| <= tol F_k.
    pub cost_tolerance: f64,
    /// Converged when the step is small against the parameters:
    /// ||W dphi|| <= tol (||W phi|| + tol), with W the column norms of the
    /// unscaled D. W makes the test free of units (rad or mm), of the number
    /// of poses and of the chosen scaling, as MINPACK's `diag` does.
    pub parameter_tolerance: f64,
    /// Levenberg-Marquardt: rejected tries in one step before it stops as `Stalled`.
    pub max_rejected_tries: usize,
    /// The loss on each pose's error norm (IRLS; see `robust`).
    pub loss: Loss,
    /// The loss scale k, mm; `None`: re-estimated at each iteration as
    /// `AUTO_SCALE_FACTOR` times the median pose error norm.
    pub loss_scale: Option<f64>,
    /// Outliers under `OutlierRule::Median`: poses whose error norm exceeds
    /// this times the median one.
    pub outlier_factor: f64,
    #[serde(default)]
    pub estimator: Estimator,
    /// `None`: the noise-model rule when the fit has a noise model (EIV, or
    /// least squares given one), else the median rule.
    #[serde(default)]
    pub outlier_rule: Option<OutlierRule>,
    #[serde(default)]
    pub std_errors: StdErrors,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            method: Method::default(),
            scaling: Scaling::default(),
            max_iterations: MAX_ITERATIONS.count() as usize,
            damping: DAMPING.number(),
            cost_tolerance: COST_TOLERANCE,
            parameter_tolerance: PARAMETER_TOLERANCE,
            max_rejected_tries: MAX_REJECTED_TRIES,
            loss: Loss::Linear,
            loss_scale: None,
            outlier_factor: OUTLIER_FACTOR,
            estimator: Estimator::default(),
            outlier_rule: None,
            std_errors: StdErrors::default(),
        }
    }
}
