//! `fingercal`: the batch CLI over the engine; with no subcommand it opens the app.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};

use fingercal::calibration::{
    analyze, compare, min_poses, select_for_trial, Calibration, Comparison, Criterion, Holdout, Loss, Method, Options,
    ReductionRule, Scaling, AUTO_SCALE_FACTOR, COST_TOLERANCE, MAX_HOLDOUT, MAX_REJECTED_TRIES, OUTLIER_FACTOR,
    PARAMETER_TOLERANCE, RANDOM_SUBSETS,
};
use fingercal::io::{read_selection, residuals_csv, AnalyzeReport, Report, Timing};
use fingercal::kinematics::Model;
use fingercal::sim::{self, CurlOptions, MonteCarloOptions, Noise};
use fingercal::Trial;
use fingercal::{Error, Result};

/// `println!` that ends the process quietly when stdout is closed (e.g. piped
/// into `head`) instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write;
        if let Err(e) = writeln!(std::io::stdout().lock(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
            eprintln!("error: cannot write to standard output: {e}");
            std::process::exit(1);
        }
    }};
}

#[derive(Parser)]
#[command(
    name = "fingercal",
    version,
    about = "Open-loop kinematic calibration of the human index finger.",
    long_about = "Open-loop kinematic calibration of the human index finger.\n\nWith no subcommand, opens the visualiser with a sample trial loaded.",
    after_long_help = LIMITS_HELP.as_str()
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a curl/uncurl trial of a finger and write it as CSV.
    Simulate(SimulateArgs),
    /// Calibrate a trial: identify the link parameters and print the report.
    Calibrate(CalibrateArgs),
    /// SVD analysis: rank, model reduction (Table 3), conditioning against poses (Fig. 7).
    Analyze(AnalyzeArgs),
    /// Monte Carlo robustness: many simulated trials from perturbed initial estimates.
    Montecarlo(MonteCarloArgs),
    /// Repeatability: calibrate two trials with one model and compare the parameters (Table 4).
    Compare(CompareArgs),
    /// Experiment design: pick K poses that maximise an observability index of the scaled D.
    Select(SelectArgs),
    /// Write a screenshot of the whole app for a trial, headlessly.
    #[cfg(feature = "app")]
    Render(RenderArgs),
}

#[derive(Args)]
struct SimulateArgs {
    /// Number of poses.
    #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    poses: u64,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Standard deviation of the glove angle noise, rad.
    #[arg(long, default_value_t = 0.035, value_parser = non_negative)]
    noise_angle: f64,
    /// Standard deviation of the tracker noise, mm.
    #[arg(long, default_value_t = 0.5, value_parser = non_negative)]
    noise_pos: f64,
    /// Model JSON whose nominal values are the true finger (default: Table 4's calibrated values).
    #[arg(long, value_name = "MODEL.json")]
    truth: Option<PathBuf>,
    /// Curl/uncurl cycles over the trial.
    #[arg(long, default_value_t = 5.0, value_parser = positive)]
    cycles: f64,
    /// Couple the DIP to 2/3 of the PIP.
    #[arg(long)]
    coupled_dip: bool,
    /// Random unconstrained poses instead of a curl motion.
    #[arg(long, conflicts_with = "abduction")]
    random: bool,
    /// Add a side-to-side MCP motion of this amplitude (base sensor, rad; e.g. 0.15): m becomes identifiable.
    #[arg(long, default_value_t = 0.0, value_parser = non_negative, value_name = "RAD")]
    abduction: f64,
    /// Sample rate, Hz.
    #[arg(long, default_value_t = 25.0, value_parser = positive)]
    rate: f64,
    /// Displace this fraction of the tracker points by 20-60 mm in random directions (outliers).
    #[arg(long, default_value_t = 0.0, value_parser = fraction, value_name = "FRAC")]
    outliers: f64,
    /// Output CSV ('-' for standard output).
    #[arg(short, long, value_name = "TRIAL.csv")]
    output: PathBuf,
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    Gn,
    Lm,
}

#[derive(Clone, Copy, ValueEnum)]
enum CriterionArg {
    O1,
    O2,
    O3,
    O4,
    O5,
}

#[derive(Args)]
#[command(after_long_help = SELECT_HELP)]
struct SelectArgs {
    /// Trial file (CSV or JSON) whose poses are the candidates.
    trial: PathBuf,
    /// How many poses to select (K, at least ceil(L/3) for L identified parameters).
    #[arg(long, value_name = "K")]
    poses: usize,
    /// The index to maximise: o1 (D-optimal), o2 (1/kappa), o3 (sigma_L), o4 (sigma_L^2/sigma_1), o5.
    #[arg(long, value_enum, default_value_t = CriterionArg::O1)]
    criterion: CriterionArg,
    /// Scaling of D's columns (O1's selection does not depend on it).
    #[arg(long, value_enum, default_value_t = ScalingArg::Extremal)]
    scaling: ScalingArg,
    /// Model JSON (default: the built-in index finger); D is taken at its nominal values.
    #[arg(long, value_name = "MODEL.json")]
    model: Option<PathBuf>,
    /// Seed of the random K-subsets the selection is compared with.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Also write the JSON to this file (for `calibrate --poses-from`).
    #[arg(short, long, value_name = "SELECTION.json")]
    output: Option<PathBuf>,
}

const SELECT_HELP: &str = "D is the identification Jacobian of the identified parameters at the model's nominal \
values (the initial estimate), so selection works before any calibration. O1 is maximised by a DETMAX-style \
exchange: a greedy start adds the pose that multiplies det(D^T D) most, then a selected pose is swapped for an \
outside one while a swap raises it (rank-3 updates of the inverse information matrix, no SVD per candidate). \
O2-O5 start from that selection and swap on their own index. The JSON holds criterion, poses (0-based, \
ascending), value, value_all_poses and random_median (the median over 100 seeded random K-subsets).";

#[derive(Clone, Copy, ValueEnum)]
enum LossArg {
    Linear,
    Huber,
    Cauchy,
}

#[derive(Clone, Copy, ValueEnum)]
enum ScalingArg {
    None,
    Column,
    Extremal,
}

/// The hard limits, listed under `fingercal --help`.
static LIMITS_HELP: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| {
    let mut s = String::from("Limits (each exceeded limit is a one-line error naming it):\n");
    for (name, value, what) in fingercal::limits::table() {
        s.push_str(&format!("  {name:<22} {value:>12}  {what}\n"));
    }
    s
});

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
struct SolverArgs {
    /// Parameter scaling.
    #[arg(long, value_enum, default_value_t = ScalingArg::Extremal)]
    scaling: ScalingArg,
    /// gn: Gauss-Newton (the paper's); lm: Levenberg-Marquardt (more robust).
    #[arg(long, value_enum, default_value_t = MethodArg::Lm)]
    method: MethodArg,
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
    #[arg(long, value_enum, default_value_t = LossArg::Linear)]
    loss: LossArg,
    /// Scale k of the robust loss, mm (default: re-estimated each iteration from the median pose error).
    #[arg(long, value_name = "MM", value_parser = positive)]
    loss_scale: Option<f64>,
    /// Outliers: poses whose error norm exceeds this times the median pose error norm.
    #[arg(long, default_value_t = OUTLIER_FACTOR, value_parser = positive)]
    outlier_factor: f64,
}

impl SolverArgs {
    fn options(&self) -> Options {
        Options {
            method: match self.method {
                MethodArg::Gn => Method::GaussNewton,
                MethodArg::Lm => Method::LevenbergMarquardt,
            },
            scaling: match self.scaling {
                ScalingArg::None => Scaling::None,
                ScalingArg::Column => Scaling::Column,
                ScalingArg::Extremal => Scaling::Extremal,
            },
            max_iterations: self.max_iter as usize,
            cost_tolerance: self.cost_tol,
            parameter_tolerance: self.param_tol,
            loss: match self.loss {
                LossArg::Linear => Loss::Linear,
                LossArg::Huber => Loss::Huber,
                LossArg::Cauchy => Loss::Cauchy,
            },
            loss_scale: self.loss_scale,
            outlier_factor: self.outlier_factor,
            ..Options::default()
        }
    }
}

#[derive(Args)]
struct CalibrateArgs {
    /// Trial file (CSV or JSON).
    trial: PathBuf,
    /// Model JSON (default: the built-in index finger, Table 4 initial estimates).
    #[arg(long, value_name = "MODEL.json")]
    model: Option<PathBuf>,
    #[command(flatten)]
    solver: SolverArgs,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// Time the solve N times and add best and median times to the report.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=100_000))]
    repeat: Option<u64>,
    /// Write the calibrated model (identified values as nominal) to this JSON file.
    #[arg(long, value_name = "MODEL.json")]
    save_model: Option<PathBuf>,
    /// Hold out this fraction of the poses (seeded, random), fit on the rest and report the test RMS.
    #[arg(long, value_name = "FRAC", value_parser = holdout_fraction)]
    holdout: Option<f64>,
    /// Seed of the hold-out draw.
    #[arg(long, default_value_t = 1, requires = "holdout")]
    seed: u64,
    /// Also report this trial's RMS and VAF at the calibrated parameters (may be repeated).
    #[arg(long, value_name = "TRIAL.csv")]
    validate: Vec<PathBuf>,
    /// Write the per-pose residuals (pose,t,ex,ey,ez,norm,weight,outlier,set) to this CSV ('-' for stdout).
    #[arg(long, value_name = "OUT.csv")]
    residuals: Option<PathBuf>,
    /// Fit only the poses of this selection (`fingercal select -o`); the rest are test poses.
    #[arg(long, value_name = "SELECTION.json", conflicts_with = "holdout")]
    poses_from: Option<PathBuf>,
}

#[derive(Args)]
struct CompareArgs {
    /// First trial (CSV or JSON).
    a: PathBuf,
    /// Second trial, calibrated with the same model and options.
    b: PathBuf,
    /// Model JSON for both (default: the built-in index finger).
    #[arg(long, value_name = "MODEL.json")]
    model: Option<PathBuf>,
    #[command(flatten)]
    solver: SolverArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct AnalyzeArgs {
    /// Trial file (CSV or JSON).
    trial: PathBuf,
    /// Model JSON (default: the built-in index finger).
    #[arg(long, value_name = "MODEL.json")]
    model: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// How model reduction picks what to remove while D is rank deficient:
    /// subset (lowest kappa over the null space's parameter sets) or
    /// null-vector (largest component of the last column of V).
    #[arg(long, value_enum, default_value_t = RuleArg::Subset)]
    reduction: RuleArg,
}

#[derive(Clone, Copy, ValueEnum)]
enum RuleArg {
    Subset,
    NullVector,
}

#[derive(Args)]
struct MonteCarloArgs {
    /// Model JSON whose nominal values are the true chain (default: the index finger, Table 4's values).
    #[arg(long, value_name = "MODEL.json")]
    model: Option<PathBuf>,
    /// Number of simulated trials.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    trials: u64,
    /// Largest relative error of the initial estimate (0.8 = 80 %).
    #[arg(long, default_value_t = 0.8, value_parser = non_negative)]
    init_error: f64,
    #[arg(long, default_value_t = 0.035, value_parser = non_negative)]
    noise_angle: f64,
    #[arg(long, default_value_t = 0.5, value_parser = non_negative)]
    noise_pos: f64,
    #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    poses: u64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    solver: SolverArgs,
    #[arg(long)]
    json: bool,
    /// With --json: every trial's outcome (errors, reported standard errors, iterations, stop reason).
    #[arg(long, requires = "json")]
    raw: bool,
}

#[cfg(feature = "app")]
#[derive(Args)]
struct RenderArgs {
    /// Trial file (CSV or JSON); may be left out when --state names a built-in trial.
    #[arg(required_unless_present = "state")]
    trial: Option<PathBuf>,
    /// A link's state, as the web app's hash holds it:
    /// "trial=trial2&method=gn&scaling=column&iter=3&lesson=4&sv=12".
    /// trial= names a built-in sample (trial1, trial2, noise_free,
    /// planar_arm_trial); sv=k opens the singular-vector explorer on the
    /// planar set's sigma_k (sv=identified:k for the identified set), held at
    /// the peak of its swing. A bad value is an error.
    #[arg(long, value_name = "STATE")]
    state: Option<String>,
    /// Output PNG.
    #[arg(long, value_name = "SHOT.png")]
    out: PathBuf,
    /// Image size in pixels.
    #[arg(long, default_value = "1280x800", value_parser = parse_size)]
    size: (u32, u32),
    /// Take N calibration steps before the shot (with --state, use iter=N).
    #[arg(long, conflicts_with_all = ["converged", "state"])]
    iterations: Option<usize>,
    /// Run to convergence before the shot.
    #[arg(long)]
    converged: bool,
    /// Light theme instead of dark.
    #[arg(long)]
    light: bool,
}

#[cfg(feature = "app")]
fn parse_size(s: &str) -> std::result::Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT, e.g. 1280x800"))?;
    let p = |v: &str| v.trim().parse::<u32>().map_err(|_| format!("`{v}` is not a whole number of pixels"));
    let (w, h) = (p(w)?, p(h)?);
    if !(320..=8192).contains(&w) || !(240..=8192).contains(&h) {
        return Err(format!("{w}x{h} is out of range: width 320-8192, height 240-8192"));
    }
    Ok((w, h))
}

fn non_negative(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a finite number >= 0")),
    }
}

fn fraction(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("`{s}` is not a fraction in [0, 1]")),
    }
}

fn holdout_fraction(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v <= MAX_HOLDOUT => Ok(v),
        _ => Err(format!("`{s}` is not a fraction in (0, {MAX_HOLDOUT}], e.g. 0.3")),
    }
}

fn positive(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a finite number > 0")),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Simulate(a)) => simulate(a),
        Some(Command::Calibrate(a)) => calibrate(a),
        Some(Command::Analyze(a)) => analyze_cmd(a),
        Some(Command::Montecarlo(a)) => montecarlo(a),
        Some(Command::Compare(a)) => compare_cmd(a),
        Some(Command::Select(a)) => select_cmd(a),
        #[cfg(feature = "app")]
        Some(Command::Render(a)) => render(a),
        None => open_app(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(feature = "app")]
fn open_app() -> Result<()> {
    fingercal::app::run_native().map_err(|e| Error::new(format!("could not open the window: {e}")))
}

#[cfg(not(feature = "app"))]
fn open_app() -> Result<()> {
    Err(Error::new("built without the `app` feature: give a subcommand (see `fingercal --help`)"))
}

fn load_model(path: Option<&Path>) -> Result<Model> {
    match path {
        Some(p) => Model::load(p),
        None => Ok(Model::index_finger()),
    }
}

fn write_output(path: &Path, text: &str) -> Result<()> {
    if path == Path::new("-") {
        use std::io::Write;
        return match std::io::stdout().lock().write_all(text.as_bytes()) {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
            r => r.map_err(|e| Error::new(format!("cannot write to standard output: {e}"))),
        };
    }
    std::fs::write(path, text).map_err(|e| Error::new(format!("cannot write: {e}")).in_file(path.display().to_string()))
}

fn simulate(a: SimulateArgs) -> Result<()> {
    let (model, truth) = match &a.truth {
        Some(p) => {
            let m = Model::load(p)?;
            let t = m.nominal();
            (m, t)
        }
        None => (Model::index_finger(), Model::index_finger_truth()),
    };
    let curl = CurlOptions {
        poses: a.poses as usize,
        cycles: a.cycles,
        coupled_dip: a.coupled_dip,
        rate_hz: a.rate,
        abduction: a.abduction,
        ..CurlOptions::default()
    };
    let inputs = if a.random {
        sim::random_poses(&model, curl.poses, a.seed ^ 0x7261_6e64)
    } else {
        sim::curl_inputs(&model, &curl)
    };
    let noise = Noise { angle_rad: a.noise_angle, position_mm: a.noise_pos };
    let mut trial = sim::simulate(&model, &truth, &inputs, curl.rate_hz, noise, a.seed);
    let moved = sim::add_outliers(&mut trial, a.outliers, sim::OUTLIER_RANGE_MM, a.seed);
    let truth_text: Vec<String> =
        model.parameters().iter().zip(&truth).map(|(p, v)| format!("{}={}", p.name, v)).collect();
    let comment = format!(
        "fingercal simulate: {} {} poses at {} Hz, seed {}\nnoise: glove {} rad, tracker {} mm, {} outliers of 20-60 mm\ntruth: {}",
        trial.len(),
        match (a.random, a.abduction > 0.0) {
            (true, _) => "random".to_string(),
            (false, true) => format!("curl/uncurl with {} rad abduction", a.abduction),
            (false, false) => "curl/uncurl".to_string(),
        },
        curl.rate_hz,
        a.seed,
        a.noise_angle,
        a.noise_pos,
        moved.len(),
        truth_text.join(" ")
    );
    write_output(&a.output, &trial.to_csv(&comment))?;
    if a.output != Path::new("-") {
        eprintln!("wrote {} poses to {}", trial.len(), a.output.display());
    }
    Ok(())
}

fn calibrate(a: CalibrateArgs) -> Result<()> {
    let model = load_model(a.model.as_deref())?;
    let trial = Trial::load(&a.trial, &model)?;
    let options = a.solver.options();
    let source = a.trial.display().to_string();
    let mut cal = Calibration::new(model.clone(), trial.clone(), options).map_err(|e| e.in_file(&source))?;
    if a.json && a.residuals.as_deref() == Some(Path::new("-")) {
        return Err(Error::new("--json and --residuals - both write to standard output: give --residuals a file"));
    }
    let holdout = a.holdout.map(|f| Holdout::new(f, a.seed)).transpose()?;
    cal.set_holdout(holdout).map_err(|e| e.in_file(&source))?;
    let selection = a.poses_from.as_deref().map(|p| read_selection(p, trial.len())).transpose()?;
    if let Some(poses) = &selection {
        cal.set_selection(Some(poses)).map_err(|e| e.in_file(&source))?;
    }
    // Every --validate file parses before the solve: a typo costs nothing.
    let others = a.validate.iter().map(|p| Trial::load(p, &model).map(|t| (p, t))).collect::<Result<Vec<_>>>()?;
    cal.solve();
    let mut report = Report::new(&cal);
    for (path, other) in &others {
        let fit = cal.validate_on(other)?;
        report.add_other_trial(&cal, &path.display().to_string(), fit);
    }
    if let Some(path) = &a.residuals {
        write_output(path, &residuals_csv(&cal))?;
    }
    if let Some(n) = a.repeat {
        let mut times = Vec::with_capacity(n as usize);
        for _ in 0..n {
            let start = Instant::now();
            let mut c = Calibration::new(model.clone(), trial.clone(), options)?;
            c.set_holdout(holdout)?;
            c.set_selection(selection.as_deref())?;
            c.solve();
            std::hint::black_box(c.parameters());
            times.push(start.elapsed().as_secs_f64());
        }
        report.timing = Timing::of(times);
    }
    if let Some(path) = &a.save_model {
        let calibrated = cal.model().with_nominal(cal.parameters());
        write_output(path, &(calibrated.to_json() + "\n"))?;
    }
    if a.json {
        out!("{}", report.to_json());
    } else if a.residuals.as_deref() != Some(Path::new("-")) {
        print_report(&report, &trial);
    }
    Ok(())
}

fn select_cmd(a: SelectArgs) -> Result<()> {
    let model = load_model(a.model.as_deref())?;
    let trial = Trial::load(&a.trial, &model)?;
    let identified = model.identified();
    let criterion = match a.criterion {
        CriterionArg::O1 => Criterion::O1,
        CriterionArg::O2 => Criterion::O2,
        CriterionArg::O3 => Criterion::O3,
        CriterionArg::O4 => Criterion::O4,
        CriterionArg::O5 => Criterion::O5,
    };
    let scaling = match a.scaling {
        ScalingArg::None => Scaling::None,
        ScalingArg::Column => Scaling::Column,
        ScalingArg::Extremal => Scaling::Extremal,
    };
    let start = Instant::now();
    let s = select_for_trial(&model, &model.nominal(), &trial, &identified, scaling, a.poses, criterion, a.seed)?;
    let elapsed = start.elapsed().as_secs_f64();
    let names: Vec<&str> = identified.iter().map(|&j| model.parameters()[j].name.as_str()).collect();
    let json = serde_json::json!({
        "trial": a.trial.display().to_string(),
        "criterion": criterion,
        "k": s.k,
        "scaling": scaling.name(),
        "parameters": names,
        "poses": s.poses,
        "value": s.value,
        "value_all_poses": s.value_all_poses,
        "random_median": s.random_median,
        "random_subsets": RANDOM_SUBSETS,
        "seed": a.seed,
        "swaps": s.swaps,
    });
    let text = serde_json::to_string_pretty(&json).unwrap_or_default();
    if let Some(path) = &a.output {
        write_output(path, &(text.clone() + "\n"))?;
    }
    if a.json {
        out!("{text}");
        return Ok(());
    }
    let v = |x: Option<f64>| x.map_or("-".into(), |x| format!("{x:.4e}"));
    out!(
        "selected {} of {} poses of {} by {} ({} scaling, {} parameters, at least {} poses), in {:.1} ms",
        s.k,
        trial.len(),
        trial.name,
        criterion.label(),
        scaling.name(),
        names.len(),
        min_poses(names.len()),
        elapsed * 1e3
    );
    out!("  selection       {}", v(s.value));
    out!("  all poses       {}", v(s.value_all_poses));
    out!("  random median   {}  ({RANDOM_SUBSETS} seeded random {}-subsets)", v(s.random_median), s.k);
    out!("  swaps after the greedy start: {}", s.swaps);
    out!("poses: {}", s.poses.iter().map(|p| p.to_string()).collect::<Vec<_>>().join(" "));
    Ok(())
}

fn compare_cmd(a: CompareArgs) -> Result<()> {
    let model = load_model(a.model.as_deref())?;
    let options = a.solver.options();
    let solved = |path: &Path| -> Result<Calibration> {
        let trial = Trial::load(path, &model)?;
        let mut cal =
            Calibration::new(model.clone(), trial, options).map_err(|e| e.in_file(path.display().to_string()))?;
        cal.solve();
        Ok(cal)
    };
    let (ca, cb) = (solved(&a.a)?, solved(&a.b)?);
    let c = compare(&ca, &cb)?;
    if a.json {
        out!("{}", serde_json::to_string_pretty(&c).unwrap_or_default());
        return Ok(());
    }
    print_comparison(&c);
    Ok(())
}

fn print_comparison(c: &Comparison) {
    out!("A: {} ({} poses)\nB: {} ({} poses)\n", c.a.trial, c.a.poses, c.b.trial, c.b.poses);
    out!(
        "{:<10} {:<5} {:>14} {:>14} {:>12} {:>12}  |B - A| > 2 se",
        "parameter",
        "unit",
        "A",
        "B",
        "B - A",
        "std error"
    );
    for p in &c.parameters {
        out!(
            "{:<10} {:<5} {:>14.6} {:>14.6} {:>12.6} {} {}",
            p.name,
            p.unit,
            p.a,
            p.b,
            p.difference,
            cell(p.std_error, 12, 6),
            match p.significant {
                Some(true) => "  yes",
                Some(false) => "  no",
                None => "  -",
            }
        );
    }
    out!();
    for (label, s) in [("A", &c.a), ("B", &c.b)] {
        out!(
            "{label}: RMS {} mm at its own parameters, {} mm at the other's  (stopped: {})",
            cell(s.rms_mm, 8, 4),
            cell(s.rms_at_other_mm, 8, 4),
            s.stop_reason.as_deref().unwrap_or("-")
        );
    }
    out!("{} of {} parameters differ by more than 2 standard errors", c.significant, c.parameters.len());
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.4}"))
}

/// A number for a table, or "-" where the report has none.
fn cell(v: Option<f64>, width: usize, decimals: usize) -> String {
    v.map_or(format!("{:>width$}", "-"), |x| format!("{x:>width$.decimals$}"))
}

fn print_report(r: &Report, trial: &Trial) {
    out!("trial {} ({} poses), scaling {}, method {}", trial.name, r.poses, r.scaling.name(), r.method);
    out!();
    out!(
        "{:<10} {:<5} {:>8} {:>14} {:>14} {:>12} {:>12}",
        "parameter",
        "unit",
        "identify",
        "initial",
        "value",
        "change",
        "std error"
    );
    for (name, p) in &r.parameters {
        let change = p.value.zip(p.initial).map(|(v, i)| v - i);
        out!(
            "{:<10} {:<5} {:>8} {} {} {} {:>12}",
            name,
            p.unit,
            if p.identified { "yes" } else { "no" },
            cell(p.initial, 14, 6),
            cell(p.value, 14, 6),
            cell(change, 12, 6),
            fmt_opt(p.std_error)
        );
    }
    out!();
    out!("RMS error   {} mm  (initial {} mm)", cell(r.rms_mm, 10, 4), fmt_opt(r.initial_rms_mm));
    out!("VAF         {} %   (initial {} %)", cell(r.vaf_percent, 10, 3), fmt_opt(r.initial_vaf_percent));
    out!(
        "inliers     {} mm, VAF {} %  ({} outlier{} above {} mm; loss {}{})",
        cell(r.inlier_rms_mm, 10, 4),
        fmt_opt(r.inlier_vaf_percent),
        r.outliers.len(),
        if r.outliers.len() == 1 { "" } else { "s" },
        fmt_opt(r.outlier_threshold_mm),
        r.loss.name(),
        r.loss_scale_mm.map_or(String::new(), |k| format!(", scale {k:.4} mm"))
    );
    if let Some(v) = &r.validation {
        if !v.test_poses.is_empty() {
            out!(
                "hold-out    train {} mm ({} poses), test {} mm ({} poses), test VAF {} %",
                cell(v.train_rms_mm, 8, 4),
                v.train_poses.len(),
                cell(v.test_rms_mm, 8, 4),
                v.test_poses.len(),
                fmt_opt(v.test_vaf_percent)
            );
        }
        for o in &v.other {
            out!(
                "validate    {}: {} mm, VAF {} % ({} poses)",
                o.file,
                cell(o.rms_mm, 8, 4),
                fmt_opt(o.vaf_percent),
                o.poses
            );
        }
    }
    out!("iterations  {:>10}     stopped: {}", r.iterations, r.stop_message.as_deref().unwrap_or("not stopped"));
    out!(
        "condition   {:>10}     (scaled D, {} scaling)",
        r.condition_number.map_or("rank deficient".into(), |k| format!("{k:.4}")),
        r.scaling.name()
    );
    out!("O1          {:>10}", r.observability_index.map_or("-".into(), |o| format!("{o:.4e}")));
    if let Some(t) = r.timing {
        out!(
            "solve time  best {:.1} us, median {:.1} us over {} runs",
            t.best_solve_s * 1e6,
            t.median_solve_s * 1e6,
            t.runs
        );
    }
    for w in &r.warnings {
        out!("warning: {w}");
    }
}

fn analyze_cmd(a: AnalyzeArgs) -> Result<()> {
    let model = load_model(a.model.as_deref())?;
    let trial = Trial::load(&a.trial, &model)?;
    let planar = model.planar_parameters();
    fingercal::calibration::check_problem(&model, &trial, &planar)?;
    let rule = match a.reduction {
        RuleArg::Subset => ReductionRule::Subset,
        RuleArg::NullVector => ReductionRule::NullVector,
    };
    let analysis = analyze(&model, &model.nominal(), &trial, rule);
    let names: Vec<String> = model.parameters().iter().map(|p| p.name.clone()).collect();
    let r = AnalyzeReport::new(&analysis, &names);
    if a.json {
        out!("{}", r.to_json());
        return Ok(());
    }
    let sci = |v: Option<f64>| v.map_or("rank deficient".into(), |k| format!("{k:.3e}"));
    out!("trial {} ({} poses)", trial.name, trial.len());
    out!(
        "\nSingular values of the unscaled D, {} parameters (Table 2): rank {} of {}",
        r.full.parameters.len(),
        r.full.rank,
        r.full.parameters.len()
    );
    for (k, s) in r.full.singular_values.iter().enumerate() {
        out!("  {:>2}  {:.4e}", k + 1, s);
    }
    out!("\nModel reduction (Table 3), rule: {} ({})", rule.name(), rule.describe());
    out!("  {:>10}  {:<26} {:>16} {:>6}", "parameters", "eliminated", "kappa (unscaled)", "rank");
    out!(
        "  {:>10}  {:<26} {:>16} {:>6}",
        r.full.parameters.len(),
        "",
        sci(analysis.full.condition_number),
        r.full.rank
    );
    for s in &r.reduction {
        out!("  {:>10}  {:<26} {:>16} {:>6}", s.parameters_left, s.removed, sci(s.condition_number), s.rank);
    }
    out!(
        "  {:>10}  {:<26} {:>16}",
        r.reduced.parameters.len(),
        "extremal parameter scaling",
        sci(analysis.reduction.scaled_condition_number)
    );
    for s in &r.reduction {
        out!("  - {}: {}", s.removed, s.why);
    }
    for n in &r.reduction_notes {
        out!("  note: {n}");
    }
    out!("\nOptimized model: {}", r.reduced.parameters.join(", "));
    out!("  {:>2}  {:>12}  {:>12}", "k", "unscaled", "scaled");
    for (k, (u, s)) in r.reduced.singular_values_unscaled.iter().zip(&r.reduced.singular_values_scaled).enumerate() {
        out!("  {:>2}  {:>12.4e}  {:>12.4}", k + 1, u, s);
    }
    let o = &r.reduced.observability;
    out!(
        "  kappa unscaled {}, scaled (extremal) {}",
        sci(r.reduced.condition_number_unscaled),
        sci(r.reduced.condition_number_scaled)
    );
    let ob = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.4e}"));
    out!("  O1 {}  O2 {}  O3 {}  O4 {}  O5 {}", ob(o.o1), ob(o.o2), ob(o.o3), ob(o.o4), ob(o.o5));
    out!("\nConditioning against the number of poses (Fig. 7), extremal scaling");
    out!("  {:>6}  {:>16}  {:>12}", "poses", "kappa", "O1");
    for p in &r.by_pose_count {
        out!("  {:>6}  {:>16}  {:>12}", p.poses, sci(p.condition_number), ob(p.observability_index));
    }
    Ok(())
}

fn montecarlo(a: MonteCarloArgs) -> Result<()> {
    let (model, truth) = match &a.model {
        Some(p) => {
            let m = Model::load(p)?;
            let t = m.nominal();
            (m, t)
        }
        None => (Model::index_finger(), Model::index_finger_truth()),
    };
    let opts = MonteCarloOptions {
        trials: a.trials as usize,
        init_error: a.init_error,
        noise: Noise { angle_rad: a.noise_angle, position_mm: a.noise_pos },
        poses: a.poses as usize,
        seed: a.seed,
        solver: a.solver.options(),
    };
    opts.check(&model)?;
    let bar = (!a.json && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(opts.trials as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} trials  {elapsed_precise} (eta {eta})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let start = Instant::now();
    let tick = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let mut mc = sim::montecarlo(&model, &truth, &opts, &tick);
    if !a.raw {
        mc.raw = None;
    }
    let elapsed = start.elapsed().as_secs_f64();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if a.json {
        out!("{}", serde_json::to_string_pretty(&mc).unwrap_or_default());
        return Ok(());
    }
    out!(
        "{} trials, {} poses, initial error up to {:.0} %, noise {} rad / {} mm",
        mc.trials,
        opts.poses,
        100.0 * opts.init_error,
        opts.noise.angle_rad,
        opts.noise.position_mm
    );
    out!("converged   {} of {} ({:.1} %)", mc.converged, mc.trials, 100.0 * mc.convergence_rate);
    for (reason, n) in &mc.not_converged {
        out!("            {n} stopped: {}", reason.replace('_', " "));
    }
    out!("iterations  {} on average", mc.mean_iterations.map_or("-".into(), |m| format!("{m:.2}")));
    out!("time        {:.3} s", elapsed);
    let iters: Vec<String> = mc.iterations_histogram.iter().map(|(k, n)| format!("{k}: {n}")).collect();
    out!("iteration counts  {}", iters.join(", "));
    out!(
        "\n{:<10} {:>14} {:>14} {:>14} {:>16}",
        "parameter",
        "mean error",
        "mean |error|",
        "std of error",
        "mean reported se"
    );
    for name in &mc.order {
        let p = &mc.parameters[name];
        out!(
            "{:<10} {} {} {} {}",
            name,
            cell(p.mean_error, 14, 6),
            cell(p.mean_abs_error, 14, 6),
            cell(p.std_error, 14, 6),
            cell(p.mean_reported_std_error, 16, 6)
        );
    }
    for w in &mc.warnings {
        out!("warning: {w}");
    }
    Ok(())
}

#[cfg(feature = "app")]
fn render(a: RenderArgs) -> Result<()> {
    let file = match &a.trial {
        Some(path) => {
            let name = path.display().to_string();
            let bytes = fingercal::error::read_file(path, fingercal::limits::MAX_TRIAL_BYTES, "MAX_TRIAL_BYTES")?;
            // Parse first so that a bad file fails before any rendering starts.
            Trial::from_bytes(&bytes, &name, &Model::index_finger())?;
            Some((bytes, name))
        }
        None => None,
    };
    let steps = if a.converged {
        Some(fingercal::app::Steps::Converged)
    } else {
        a.iterations.map(fingercal::app::Steps::Iterations)
    };
    let image = match (&a.state, &file) {
        (Some(state), file) => {
            if file.is_some() && state.split('&').any(|p| p.trim_start_matches(['#', '?']).starts_with("trial=")) {
                return Err(Error::new("give either a trial file or trial= in --state, not both"));
            }
            let file = file.as_ref().map(|(b, n)| (&b[..], n.as_str()));
            fingercal::app::render_state_screenshot(file, state, a.size, steps, !a.light)?
        }
        (None, Some((bytes, name))) => fingercal::app::render_screenshot(
            bytes,
            name,
            a.size,
            steps.unwrap_or(fingercal::app::Steps::Iterations(0)),
            !a.light,
        )?,
        (None, None) => return Err(Error::new("render needs a trial file or --state")),
    };
    image
        .save(&a.out)
        .map_err(|e| Error::new(format!("cannot write PNG: {e}")).in_file(a.out.display().to_string()))?;
    eprintln!("wrote {}x{} screenshot to {}", a.size.0, a.size.1, a.out.display());
    Ok(())
}
