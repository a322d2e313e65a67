//! `fingercal`: the batch CLI over the engine; with no subcommand it opens the app.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};

use fingercal::calibration::{analyze, Calibration, Method, Options, Scaling};
use fingercal::io::{AnalyzeReport, Report, Timing, Trial};
use fingercal::kinematics::Model;
use fingercal::sim::{self, CurlOptions, MonteCarloOptions, Noise};
use fingercal::{Error, Result};

#[derive(Parser)]
#[command(
    name = "fingercal",
    version,
    about = "Open-loop kinematic calibration of the human index finger.",
    long_about = "Open-loop kinematic calibration of the human index finger.\n\nWith no subcommand, opens the visualiser with a sample trial loaded."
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
    #[arg(long)]
    random: bool,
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
enum ScalingArg {
    None,
    Column,
    Extremal,
}

#[derive(Args)]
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
}

#[derive(Args)]
struct MonteCarloArgs {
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
}

#[cfg(feature = "app")]
#[derive(Args)]
struct RenderArgs {
    /// Trial file (CSV or JSON).
    trial: PathBuf,
    /// Output PNG.
    #[arg(long, value_name = "SHOT.png")]
    out: PathBuf,
    /// Image size in pixels.
    #[arg(long, default_value = "1280x800", value_parser = parse_size)]
    size: (u32, u32),
    /// Take N calibration steps before the shot.
    #[arg(long, conflicts_with = "converged")]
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
        print!("{text}");
        return Ok(());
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
    let curl =
        CurlOptions { poses: a.poses as usize, cycles: a.cycles, coupled_dip: a.coupled_dip, ..CurlOptions::default() };
    let inputs =
        if a.random { sim::random_poses(&model, curl.poses, a.seed ^ 0x7261_6e64) } else { model.curl_inputs(&curl) };
    let noise = Noise { angle_rad: a.noise_angle, position_mm: a.noise_pos };
    let trial = sim::simulate(&model, &truth, &inputs, curl.rate_hz, noise, a.seed);
    let truth_text: Vec<String> =
        model.parameters().iter().zip(&truth).map(|(p, v)| format!("{}={}", p.name, v)).collect();
    let comment = format!(
        "fingercal simulate: {} {} poses at {} Hz, seed {}\nnoise: glove {} rad, tracker {} mm\ntruth: {}",
        trial.len(),
        if a.random { "random" } else { "curl/uncurl" },
        curl.rate_hz,
        a.seed,
        a.noise_angle,
        a.noise_pos,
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
    cal.solve();
    let mut report = Report::new(&cal);
    if let Some(n) = a.repeat {
        let mut times = Vec::with_capacity(n as usize);
        for _ in 0..n {
            let start = Instant::now();
            let mut c = Calibration::new(model.clone(), trial.clone(), options)?;
            c.solve();
            std::hint::black_box(c.parameters());
            times.push(start.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        report.timing = Some(Timing { best_solve_s: times[0], median_solve_s: times[times.len() / 2] });
    }
    if let Some(path) = &a.save_model {
        let calibrated = cal.model().with_nominal(cal.parameters());
        write_output(path, &(calibrated.to_json() + "\n"))?;
    }
    if a.json {
        println!("{}", report.to_json());
    } else {
        print_report(&report, &trial);
    }
    Ok(())
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.4}"))
}

fn print_report(r: &Report, trial: &Trial) {
    println!("trial {} ({} poses), scaling {}, method {}", trial.name, r.poses, r.scaling.name(), r.method);
    println!();
    println!(
        "{:<10} {:<5} {:>8} {:>14} {:>14} {:>12} {:>12}",
        "parameter", "unit", "identify", "initial", "value", "change", "std error"
    );
    for (name, p) in &r.parameters {
        println!(
            "{:<10} {:<5} {:>8} {:>14.6} {:>14.6} {:>12.6} {:>12}",
            name,
            p.unit,
            if p.identified { "yes" } else { "no" },
            p.initial,
            p.value,
            p.value - p.initial,
            fmt_opt(p.std_error)
        );
    }
    println!();
    println!("RMS error   {:>10.4} mm  (initial {:.4} mm)", r.rms_mm, r.initial_rms_mm);
    println!("VAF         {:>10.3} %   (initial {:.3} %)", r.vaf_percent, r.initial_vaf_percent);
    println!(
        "iterations  {:>10}     stopped: {}",
        r.iterations,
        r.stop_reason.as_deref().unwrap_or("not stopped").replace('_', " ")
    );
    println!(
        "condition   {:>10}     (scaled D)",
        r.condition_number.map_or("none (rank deficient)".into(), |k| format!("{k:.4}"))
    );
    println!("O1          {:>10.4e}", r.observability_index);
    if let Some(t) = r.timing {
        println!("solve time  best {:.1} us, median {:.1} us", t.best_solve_s * 1e6, t.median_solve_s * 1e6);
    }
}

fn analyze_cmd(a: AnalyzeArgs) -> Result<()> {
    let model = load_model(a.model.as_deref())?;
    let trial = Trial::load(&a.trial, &model)?;
    let planar = model.planar_parameters();
    fingercal::calibration::check_problem(&model, &trial, &planar)?;
    let analysis = analyze(&model, &model.nominal(), &trial);
    let names: Vec<String> = model.parameters().iter().map(|p| p.name.clone()).collect();
    let r = AnalyzeReport::new(&analysis, &names);
    if a.json {
        println!("{}", r.to_json());
        return Ok(());
    }
    let sci = |v: Option<f64>| v.map_or("inf".into(), |k| format!("{k:.3e}"));
    println!("trial {} ({} poses)", trial.name, trial.len());
    println!(
        "\nSingular values of the unscaled D, {} parameters (Table 2): rank {} of {}",
        r.full.parameters.len(),
        r.full.rank,
        r.full.parameters.len()
    );
    for (k, s) in r.full.singular_values.iter().enumerate() {
        println!("  {:>2}  {:.4e}", k + 1, s);
    }
    println!("\nModel reduction (Table 3)");
    println!("  {:>10}  {:<18} {:>12} {:>6}", "parameters", "eliminated", "kappa", "rank");
    println!(
        "  {:>10}  {:<18} {:>12} {:>6}",
        r.full.parameters.len(),
        "",
        sci(analysis.full.condition_number),
        r.full.rank
    );
    for s in &r.reduction {
        println!("  {:>10}  {:<18} {:>12} {:>6}", s.parameters_left, s.removed, sci(s.condition_number), s.rank);
    }
    println!(
        "  {:>10}  {:<18} {:>12}",
        r.reduced.parameters.len(),
        "parameter scaling",
        sci(r.reduced.condition_number_scaled)
    );
    println!("\nOptimized model: {}", r.reduced.parameters.join(", "));
    println!("  {:>2}  {:>12}  {:>12}", "k", "unscaled", "scaled");
    for (k, (u, s)) in r.reduced.singular_values_unscaled.iter().zip(&r.reduced.singular_values_scaled).enumerate() {
        println!("  {:>2}  {:>12.4e}  {:>12.4}", k + 1, u, s);
    }
    let o = &r.reduced.observability;
    println!(
        "  kappa unscaled {}, scaled {}",
        sci(r.reduced.condition_number_unscaled),
        sci(r.reduced.condition_number_scaled)
    );
    println!("  O1 {:.4e}  O2 {:.4e}  O3 {:.4e}  O4 {:.4e}  O5 {:.4e}", o.o1, o.o2, o.o3, o.o4, o.o5);
    println!("\nConditioning against the number of poses (Fig. 7), scaled");
    println!("  {:>6}  {:>12}  {:>12}", "poses", "kappa", "O1");
    for p in &r.by_pose_count {
        println!("  {:>6}  {:>12}  {:>12.4e}", p.poses, sci(p.condition_number), p.observability_index);
    }
    Ok(())
}

fn montecarlo(a: MonteCarloArgs) -> Result<()> {
    let model = Model::index_finger();
    let truth = Model::index_finger_truth();
    let opts = MonteCarloOptions {
        trials: a.trials as usize,
        init_error: a.init_error,
        noise: Noise { angle_rad: a.noise_angle, position_mm: a.noise_pos },
        poses: a.poses as usize,
        seed: a.seed,
        solver: a.solver.options(),
    };
    if opts.poses < model.identified().len() {
        return Err(Error::new(format!(
            "--poses {} is fewer than the {} identified parameters",
            opts.poses,
            model.identified().len()
        )));
    }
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
    let mc = sim::montecarlo(&model, &truth, &opts, &tick);
    let elapsed = start.elapsed().as_secs_f64();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&mc).unwrap_or_default());
        return Ok(());
    }
    println!(
        "{} trials, {} poses, initial error up to {:.0} %, noise {} rad / {} mm",
        mc.trials,
        opts.poses,
        100.0 * opts.init_error,
        opts.noise.angle_rad,
        opts.noise.position_mm
    );
    println!("converged   {} of {} ({:.1} %)", mc.converged, mc.trials, 100.0 * mc.convergence_rate);
    println!("iterations  {:.2} on average", mc.mean_iterations);
    println!("time        {:.3} s", elapsed);
    println!("\n{:<10} {:>16} {:>16}", "parameter", "mean |error|", "std of error");
    for name in &mc.order {
        let p = &mc.parameters[name];
        println!("{:<10} {:>16.6} {:>16.6}", name, p.mean_abs_error, p.std_error);
    }
    Ok(())
}

#[cfg(feature = "app")]
fn render(a: RenderArgs) -> Result<()> {
    let name = a.trial.display().to_string();
    let bytes = fingercal::error::read_file(&a.trial, fingercal::io::MAX_TRIAL_BYTES)?;
    // Parse first so that a bad file fails before any rendering starts.
    Trial::from_bytes(&bytes, &name, &Model::index_finger())?;
    let steps = if a.converged {
        fingercal::app::Steps::Converged
    } else {
        fingercal::app::Steps::Iterations(a.iterations.unwrap_or(0))
    };
    let image = fingercal::app::render_screenshot(&bytes, &name, a.size, steps, !a.light)?;
    image
        .save(&a.out)
        .map_err(|e| Error::new(format!("cannot write PNG: {e}")).in_file(a.out.display().to_string()))?;
    eprintln!("wrote {}x{} screenshot to {}", a.size.0, a.size.1, a.out.display());
    Ok(())
}
