//! What several subcommands share: the solver's options, the value parsers,
//! the engine's choices as clap values, reading a model and writing a file.

use std::path::Path;
use std::str::FromStr;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::Args;

use fingercal::calibration::{
    Estimator, Loss, Method, NoiseModel, Options, OutlierRule, Scaling, StdErrors, AUTO_SCALE_FACTOR, COST_TOLERANCE,
    MAX_HOLDOUT, MAX_REJECTED_TRIES, OUTLIER_FACTOR, PAPER_INPUT_NOISE_RAD, PAPER_POSITION_NOISE_MM,
    PARAMETER_TOLERANCE,
};
use fingercal::kinematics::Model;
use fingercal::names::Named;
use fingercal::{Error, Result};

/// How the solver decides it has converged, under each solver's `--help`.
static CONVERGENCE_HELP: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| {
    format!(
        "Convergence (MINPACK's scale-free test): a step converges when it changes the cost \
         F = 1/2 sum |e_p|^2 by at most --cost-tol times F, or when |W dphi| <= --param-tol (|W phi| + --param-tol), \
         W being the column norms of the unscaled D; W makes the test free of units (rad, mm), of the number of \
         poses and of the scaling. Levenberg-Marquardt stops as `stalled` after {MAX_REJECTED_TRIES} rejected \
         tries in one step; a stall is not convergence.\n\n\
         Robust loss (--loss huber|cauchy): each pose's 3-D error norm r_p goes through the loss, by iteratively \
         reweighted least squares inside the same steps: pose p's rows of D and e are weighted by sqrt(w_p), \
         w_p = rho'(r_p)/r_p. Without --loss-scale the scale k is re-estimated at every iteration as \
         {AUTO_SCALE_FACTOR} times the median error norm of the fitted poses. Outliers are the poses whose error \
         norm at the solution exceeds --outlier-factor (default {OUTLIER_FACTOR}) times that median (the median \
         rule); they are flagged under every loss, the linear one included.\n\n\
         Noisy angles (--estimator eiv): errors in variables. The true angles of every pose are unknowns too, and the \
         fit minimises sum_p |y_p - f(q^_p, phi)|^2 / st^2 + sum_p sum_i (q_pi - q^_pi)^2 / s_i^2, with \
         s_i = --input-noise (rad, default {PAPER_INPUT_NOISE_RAD} on each glove input, none on the base sensor) and \
         st = --position-noise (mm, default {PAPER_POSITION_NOISE_MM}): the paper's noise model of section 3.6. \
         Its standard errors come from that noise model; chi2_per_dof checks it (about 1 when it is right). \
         A robust loss acts on each pose's whitened residual, and --loss-scale is then read as mm at the tracker. \
         With a noise model (eiv, or ls given --input-noise or --position-noise) a pose is an outlier when its \
         error's Mahalanobis distance under its own covariance st^2 I + J_q S J_q^T exceeds the chi-square \
         quantile at a 1 % family-wise false-alarm rate over all poses; --outlier-rule median keeps the median rule."
    )
});

#[derive(Args)]
#[command(after_long_help = CONVERGENCE_HELP.as_str())]
pub struct SolverArgs {
    /// Parameter scaling.
    #[arg(long, default_value_t = Scaling::Extremal, value_parser = choice::<Scaling>())]
    scaling: Scaling,
    /// gn: Gauss-Newton (the paper's); lm: Levenberg-Marquardt (more robust).
    #[arg(long, default_value_t = Method::LevenbergMarquardt, value_parser = choice::<Method>())]
    method: Method,
    /// Iteration cap.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    max_iter: u64,
    /// Converged when a step changes the cost by at most this fraction of it.
    #[arg(long, default_value_t = COST_TOLERANCE, value_parser = positive)]
    cost_tol: f64,
    /// Converged when |W dphi| <= TOL (|W phi| + TOL), W = column norms of the unscaled D.
    #[arg(long, default_value_t = PARAMETER_TOLERANCE, value_parser = positive)]
    param_tol: f64,
    /// Loss on each pose's error norm: linear (least squares, the paper's), huber or cauchy.
    #[arg(long, default_value_t = Loss::Linear, value_parser = choice::<Loss>())]
    loss: Loss,
    /// Scale k of the robust loss, mm (default: re-estimated each iteration from the median pose error).
    #[arg(long, value_name = "MM", value_parser = positive)]
    loss_scale: Option<f64>,
    /// Outliers: poses whose error norm exceeds this times the median pose error norm.
    #[arg(long, default_value_t = OUTLIER_FACTOR, value_parser = positive)]
    outlier_factor: f64,
    /// ls: least squares, the glove angles exact (the paper's); eiv: errors in variables, the angles noisy too.
    #[arg(long, default_value_t = Estimator::LeastSquares, value_parser = choice::<Estimator>())]
    estimator: Estimator,
    /// Glove noise, rad: one σ for every glove input, or a list (theta2=0.035,theta3=0.035,theta4=0.02;
    /// inputs not named are exact). Default with eiv: 0.035 on each glove input.
    #[arg(long, value_name = "RAD|NAME=RAD,...")]
    input_noise: Option<String>,
    /// Tracker noise on each coordinate, mm. Default with eiv: 0.5.
    #[arg(long, value_name = "MM", value_parser = positive)]
    position_noise: Option<f64>,
    /// Outlier rule (default: noise-model when there is a noise model, else median).
    #[arg(long, value_parser = choice::<OutlierRule>())]
    outlier_rule: Option<OutlierRule>,
    /// Least squares' standard errors: model (σ² (D^TD)⁻¹, Table 4's) or sandwich (pose-clustered, robust).
    #[arg(long, default_value_t = StdErrors::Model, value_parser = choice::<StdErrors>())]
    std_errors: StdErrors,
}

impl SolverArgs {
    pub fn options(&self) -> Options {
        Options {
            method: self.method,
            scaling: self.scaling,
            max_iterations: self.max_iter as usize,
            cost_tolerance: self.cost_tol,
            parameter_tolerance: self.param_tol,
            loss: self.loss,
            loss_scale: self.loss_scale,
            outlier_factor: self.outlier_factor,
            estimator: self.estimator,
            outlier_rule: self.outlier_rule,
            std_errors: self.std_errors,
            ..Options::default()
        }
    }

    /// The noise model of the fit: given by --input-noise / --position-noise
    /// (the other half the paper's), or the paper's for eiv; `None` for
    /// least squares given neither.
    pub fn noise_model(&self, model: &Model) -> Result<Option<NoiseModel>> {
        if self.input_noise.is_none() && self.position_noise.is_none() && self.estimator == Estimator::LeastSquares {
            return Ok(None);
        }
        let position = self.position_noise.unwrap_or(PAPER_POSITION_NOISE_MM);
        let noise = match self.input_noise.as_deref() {
            None => NoiseModel::uniform(model, PAPER_INPUT_NOISE_RAD, position),
            Some(spec) => match parse_input_noise(spec)? {
                InputNoise::Every(rad) => NoiseModel::uniform(model, rad, position),
                InputNoise::Named(list) => NoiseModel::named(model, &list, position)?,
            },
        };
        noise.check(model)?;
        Ok(Some(noise))
    }

    /// The scalars of --input-noise / --position-noise, for Monte Carlo
    /// (whose noise is one σ for every glove input); `None` for each not given.
    pub fn noise_scalars(&self) -> Result<(Option<f64>, Option<f64>)> {
        let input = match self.input_noise.as_deref().map(parse_input_noise).transpose()? {
            None => None,
            Some(InputNoise::Every(rad)) => Some(rad),
            Some(InputNoise::Named(_)) => return Err(Error::new(
                "--input-noise: Monte Carlo simulates one σ on every glove input, so it takes one number, not a list",
            )),
        };
        Ok((input, self.position_noise))
    }
}

/// What --input-noise says.
enum InputNoise {
    Every(f64),
    Named(Vec<(String, f64)>),
}

/// `0.035`, or `theta2=0.035,theta3=0.02`: each σ a finite number >= 0.
fn parse_input_noise(spec: &str) -> Result<InputNoise> {
    let sigma = |v: &str, what: &str| match v.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(Error::new(format!("--input-noise: {what} `{}` is not a finite number >= 0 rad", v.trim()))),
    };
    if !spec.contains('=') {
        return sigma(spec, "σ").map(InputNoise::Every);
    }
    let mut list = Vec::new();
    for item in spec.split(',') {
        let Some((name, value)) = item.split_once('=') else {
            return Err(Error::new(format!("--input-noise: `{item}` is not NAME=RAD (e.g. theta2=0.035)")));
        };
        list.push((name.trim().to_string(), sigma(value, &format!("the σ of {}", name.trim()))?));
    }
    Ok(InputNoise::Named(list))
}

/// One of the engine's choices (`Scaling`, `Method`, ...) as a clap value:
/// `--help` lists `T::all()` and a wrong value gets clap's error with that
/// list. The CLI spells a name with `-` where the engine has `_`
/// (`null-vector`, as clap's kebab-case did); the engine's `null_vector` is
/// accepted too, as a hidden alias.
pub fn choice<T>() -> impl TypedValueParser<Value = T>
where
    T: Named + FromStr<Err = String> + Clone + Send + Sync,
{
    let values = T::all().iter().map(|v| match v.name() {
        name if name.contains('_') => PossibleValue::new(name.replace('_', "-")).alias(name),
        name => PossibleValue::new(name),
    });
    PossibleValuesParser::new(values).try_map(|s: String| s.parse::<T>())
}

#[cfg(feature = "app")]
pub fn parse_size(s: &str) -> std::result::Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT, e.g. 1280x800"))?;
    let p = |v: &str| v.trim().parse::<u32>().map_err(|_| format!("`{v}` is not a whole number of pixels"));
    let (w, h) = (p(w)?, p(h)?);
    if !(320..=8192).contains(&w) || !(240..=8192).contains(&h) {
        return Err(format!("{w}x{h} is out of range: width 320-8192, height 240-8192"));
    }
    Ok((w, h))
}

pub fn non_negative(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a finite number >= 0")),
    }
}

pub fn fraction(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("`{s}` is not a fraction in [0, 1]")),
    }
}

pub fn holdout_fraction(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v <= MAX_HOLDOUT => Ok(v),
        _ => Err(format!("`{s}` is not a fraction in (0, {MAX_HOLDOUT}], e.g. 0.3")),
    }
}

pub fn positive(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a finite number > 0")),
    }
}

/// The model of `--model` (default: the built-in index finger).
pub fn load_model(path: Option<&Path>) -> Result<Model> {
    match path {
        Some(p) => Model::load(p),
        None => Ok(Model::index_finger()),
    }
}

/// The model of `--model`/`--truth` and the true parameters of a simulation:
/// the file's nominal values, or Table 4's calibrated index finger.
pub fn model_and_truth(path: Option<&Path>) -> Result<(Model, Vec<f64>)> {
    Ok(match path {
        Some(p) => {
            let m = Model::load(p)?;
            let t = m.nominal();
            (m, t)
        }
        None => (Model::index_finger(), Model::index_finger_truth()),
    })
}

/// Writes `text` to a file, or to standard output for `-` (ending quietly
/// when stdout is closed).
pub fn write_output(path: &Path, text: &str) -> Result<()> {
    if path == Path::new("-") {
        use std::io::Write;
        return match std::io::stdout().lock().write_all(text.as_bytes()) {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
            r => r.map_err(|e| Error::new(format!("cannot write to standard output: {e}"))),
        };
    }
    std::fs::write(path, text).map_err(|e| Error::new(format!("cannot write: {e}")).in_file(path.display().to_string()))
}
