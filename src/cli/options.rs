//! What several subcommands share: the solver's options, the value parsers,
//! the engine's choices as clap values, reading a model and writing a file.

use std::path::Path;
use std::str::FromStr;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::Args;

use fingercal::calibration::settings as S;
use fingercal::calibration::{
    Estimator, InputNoise, Loss, Method, NoiseModel, Options, OutlierRule, Scaling, StdErrors, AUTO_SCALE_FACTOR,
    MAX_REJECTED_TRIES, OUTLIER_FACTOR, PAPER_INPUT_NOISE_RAD, PAPER_POSITION_NOISE_MM,
};
use fingercal::kinematics::Model;
use fingercal::names::Named;
use fingercal::settings::Setting;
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
    #[arg(long = S::SCALING.flag, help = S::SCALING.help, default_value_t = Scaling::Extremal, value_parser = choice_of::<Scaling>(&S::SCALING))]
    scaling: Scaling,
    #[arg(long = S::METHOD.flag, help = S::METHOD.help, default_value_t = Method::LevenbergMarquardt, value_parser = choice_of::<Method>(&S::METHOD))]
    method: Method,
    #[arg(long = S::MAX_ITERATIONS.flag, help = S::MAX_ITERATIONS.help, default_value_t = S::MAX_ITERATIONS.count(), value_parser = count(&S::MAX_ITERATIONS))]
    max_iter: u64,
    #[arg(long = S::DAMPING.flag, help = S::DAMPING.help, default_value_t = S::DAMPING.number(), value_parser = number(&S::DAMPING))]
    damping: f64,
    #[arg(long = S::COST_TOLERANCE.flag, help = S::COST_TOLERANCE.help, default_value_t = S::COST_TOLERANCE.number(), value_parser = number(&S::COST_TOLERANCE))]
    cost_tol: f64,
    #[arg(long = S::PARAMETER_TOLERANCE.flag, help = S::PARAMETER_TOLERANCE.help, default_value_t = S::PARAMETER_TOLERANCE.number(), value_parser = number(&S::PARAMETER_TOLERANCE))]
    param_tol: f64,
    #[arg(long = S::LOSS.flag, help = S::LOSS.help, default_value_t = Loss::Linear, value_parser = choice_of::<Loss>(&S::LOSS))]
    loss: Loss,
    #[arg(long = S::LOSS_SCALE.flag, help = S::LOSS_SCALE.help, value_name = "MM", value_parser = number(&S::LOSS_SCALE))]
    loss_scale: Option<f64>,
    #[arg(long = S::OUTLIER_FACTOR.flag, help = S::OUTLIER_FACTOR.help, default_value_t = S::OUTLIER_FACTOR.number(), value_parser = number(&S::OUTLIER_FACTOR))]
    outlier_factor: f64,
    #[arg(long = S::ESTIMATOR.flag, help = S::ESTIMATOR.help, default_value_t = Estimator::LeastSquares, value_parser = choice_of::<Estimator>(&S::ESTIMATOR))]
    estimator: Estimator,
    #[arg(long = S::INPUT_NOISE.flag, help = S::INPUT_NOISE.help, value_name = "RAD|NAME=RAD,...", value_parser = input_noise_spec)]
    input_noise: Option<String>,
    #[arg(long = S::POSITION_NOISE.flag, help = S::POSITION_NOISE.help, value_name = "MM", value_parser = number(&S::POSITION_NOISE))]
    position_noise: Option<f64>,
    #[arg(long = S::OUTLIER_RULE.flag, help = S::OUTLIER_RULE.help, value_parser = choice_of::<OutlierRule>(&S::OUTLIER_RULE))]
    outlier_rule: Option<OutlierRule>,
    #[arg(long = S::STD_ERRORS.flag, help = S::STD_ERRORS.help, default_value_t = StdErrors::Model, value_parser = choice_of::<StdErrors>(&S::STD_ERRORS))]
    std_errors: StdErrors,
}

impl SolverArgs {
    pub fn options(&self) -> Options {
        Options {
            method: self.method,
            scaling: self.scaling,
            max_iterations: self.max_iter as usize,
            damping: self.damping,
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

    /// The noise model of the fit (`NoiseModel::for_fit` decides what is
    /// taken when none is given).
    pub fn noise_model(&self, model: &Model) -> Result<Option<NoiseModel>> {
        let input = self.input_noise.as_deref().map(InputNoise::parse).transpose().map_err(Error::new)?;
        NoiseModel::for_fit(model, self.estimator == Estimator::ErrorsInVariables, input, self.position_noise)
    }

    /// As `noise_model`, but a trial whose header declares its noise
    /// (`# noise: glove … rad, tracker … mm`) gives it when neither noise
    /// option is: the outlier test and the noise floor then use it.
    pub fn noise_model_for(&self, model: &Model, trial: Option<&std::path::Path>) -> Result<Option<NoiseModel>> {
        let declared = trial.filter(|_| self.input_noise.is_none() && self.position_noise.is_none());
        match declared.and_then(fingercal::Trial::declared_noise_of) {
            Some(n) => Ok(Some(NoiseModel::uniform(model, n.angle_rad, n.position_mm))),
            None => self.noise_model(model),
        }
    }

    /// The scalars of --input-noise / --position-noise, for Monte Carlo
    /// (whose noise is one σ for every glove input); `None` for each not given.
    pub fn noise_scalars(&self) -> Result<(Option<f64>, Option<f64>)> {
        let input = match self.input_noise.as_deref().map(InputNoise::parse).transpose().map_err(Error::new)? {
            None => None,
            Some(InputNoise::Every(rad)) => Some(rad),
            Some(InputNoise::Named(_)) => return Err(Error::new(
                "--input-noise: Monte Carlo simulates one σ on every glove input, so it takes one number, not a list",
            )),
        };
        Ok((input, self.position_noise))
    }
}

/// `--input-noise`: one σ or a list of them, checked as the JS API checks it.
fn input_noise_spec(text: &str) -> std::result::Result<String, String> {
    InputNoise::parse(text).map(|_| text.to_string())
}

/// A setting's number as a clap value: its range and its refusal (`crate::settings`).
pub fn number(s: &'static Setting) -> impl TypedValueParser<Value = f64> {
    move |text: &str| s.parse(text)
}

/// A setting's whole number as a clap value.
pub fn count(s: &'static Setting) -> impl TypedValueParser<Value = u64> {
    move |text: &str| s.parse_count(text)
}

/// A setting's choice as a clap value: `--help` lists `T::all()`, and a
/// wrong value gets the setting's own refusal, as every other door does.
pub fn choice_of<T>(s: &'static Setting) -> impl TypedValueParser<Value = T>
where
    T: Named + FromStr<Err = String> + Clone + Send + Sync,
{
    ChoiceParser { setting: s, of: std::marker::PhantomData::<fn() -> T> }
}

#[derive(Clone)]
struct ChoiceParser<T> {
    setting: &'static Setting,
    of: std::marker::PhantomData<fn() -> T>,
}

impl<T> TypedValueParser for ChoiceParser<T>
where
    T: Named + FromStr<Err = String> + Clone + Send + Sync + 'static,
{
    type Value = T;

    fn parse_ref(
        &self,
        _cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> std::result::Result<T, clap::Error> {
        let text = value.to_string_lossy();
        self.setting.parse_choice::<T>(&text).map_err(|e| {
            let flag = arg.and_then(|a| a.get_long()).map_or(String::new(), |l| format!(" for '--{l}'"));
            clap::Error::raw(clap::error::ErrorKind::InvalidValue, format!("invalid value '{text}'{flag}: {e}\n"))
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(T::all().iter().map(|v| match v.name() {
            name if name.contains('_') => PossibleValue::new(name.replace('_', "-")).alias(name),
            name => PossibleValue::new(name),
        })))
    }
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
    let ([w0, h0], max) = (fingercal::limits::MIN_RENDER_SIZE, fingercal::limits::MAX_RENDER_SIDE);
    if !(w0..=max).contains(&w) || !(h0..=max).contains(&h) {
        return Err(format!("{w}x{h} is out of range: width {w0}-{max}, height {h0}-{max}"));
    }
    Ok((w, h))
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
