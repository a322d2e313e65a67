//! What several subcommands share: the solver's options, the value parsers,
//! the engine's choices as clap values, reading a model and writing a file.

use std::path::Path;
use std::str::FromStr;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::Args;

use fingercal::calibration::{
    Loss, Method, Options, Scaling, AUTO_SCALE_FACTOR, COST_TOLERANCE, MAX_HOLDOUT, MAX_REJECTED_TRIES, OUTLIER_FACTOR,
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
         norm at the solution exceeds --outlier-factor (default {OUTLIER_FACTOR}) times that median; they are \
         flagged under every loss, the linear one included."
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
            ..Options::default()
        }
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
