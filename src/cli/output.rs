//! Standard output: the `out!` macro and the text tables of the reports.

use fingercal::calibration::{min_poses, Analysis, Comparison, ReductionRule};
use fingercal::io::{AnalyzeReport, Report, SelectionFile, Validation};
use fingercal::sim::{MonteCarlo, MonteCarloOptions};
use fingercal::Trial;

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
pub(crate) use out;

pub fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.4}"))
}

/// A number for a table, or "-" where the report has none.
pub fn cell(v: Option<f64>, width: usize, decimals: usize) -> String {
    v.map_or(format!("{:>width$}", "-"), |x| format!("{x:>width$.decimals$}"))
}

/// The first lines of `calibrate`'s report: the trial, the options and the noise model.
fn print_report_header(r: &Report, trial: &Trial) {
    out!(
        "trial {} ({} poses), scaling {}, method {}, estimator {}, std errors {}",
        trial.name,
        r.poses,
        r.scaling.name(),
        r.method,
        r.estimator,
        r.std_errors
    );
    if let (Some(inputs), Some(pos)) = (&r.input_noise_rad, r.position_noise_mm) {
        let sigma: Vec<String> = inputs.iter().map(|(n, s)| format!("{n} {s}")).collect();
        out!("noise model: inputs (rad) {}; tracker {pos} mm", sigma.join(", "));
    }
}

/// The noise floor's line: the RMS against what the noise allows.
fn print_fit_quality(r: &Report) {
    let Some(q) = &r.fit_quality else { return };
    let verdict = match (q.too_large, q.rough) {
        (true, _) => ": the fit is WRONG (see the warning)",
        (false, true) => ": rougher than the noise allows (see the warning)",
        _ => "",
    };
    out!(
        "noise floor {:>10.4} mm  (the RMS is {:.2}x what the {} noise allows{verdict})",
        q.floor_mm,
        q.ratio,
        q.noise
    );
}

/// `calibrate`'s report as text.
pub fn print_report(r: &Report, trial: &Trial) {
    print_report_header(r, trial);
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
    print_fit_quality(r);
    let above = match r.outlier_distance_threshold {
        Some(d) => format!("Mahalanobis distance above {d:.3} σ"),
        None => format!("above {} mm", fmt_opt(r.outlier_threshold_mm)),
    };
    out!(
        "inliers     {} mm, VAF {} %  ({} outlier{} {above}; loss {}{})",
        cell(r.inlier_rms_mm, 10, 4),
        fmt_opt(r.inlier_vaf_percent),
        r.outliers.len(),
        if r.outliers.len() == 1 { "" } else { "s" },
        r.loss.name(),
        r.loss_scale_mm.map_or(String::new(), |k| {
            if r.estimator == "eiv" {
                format!(", scale {k:.4} σ")
            } else {
                format!(", scale {k:.4} mm")
            }
        })
    );
    if let Some(c) = r.chi2_per_dof {
        out!("χ²/dof      {c:>10.4}     (about 1 when the noise model is right)");
    }
    if let Some(v) = &r.validation {
        print_validation(v);
    }
    let wrong = match &r.fit_quality {
        Some(q) if q.too_large => ", to a fit that is wrong",
        Some(q) if q.rough => ", to a fit rougher than the noise allows",
        _ => "",
    };
    let stopped = r.stop_message.as_deref().unwrap_or("not stopped");
    out!("iterations  {:>10}     stopped: {stopped}{wrong}", r.iterations);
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

/// The hold-out and `--validate` lines of `calibrate`'s report.
fn print_validation(v: &Validation) {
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

/// `compare`'s table of the two trials' parameters.
pub fn print_comparison(c: &Comparison) {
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
    for w in &c.warnings {
        out!("warning: {w}");
    }
}

/// `analyze`'s tables: the spectrum, the model reduction, the optimized model
/// and the conditioning against the number of poses.
pub fn print_analysis(r: &AnalyzeReport, analysis: &Analysis, rule: ReductionRule, trial: &Trial) {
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
}

/// `montecarlo`'s summary and its table of the parameters' errors.
pub fn print_montecarlo(mc: &MonteCarlo, opts: &MonteCarloOptions, elapsed_s: f64) {
    out!(
        "{} trials, {} poses, initial error up to {:.0} %, noise {} rad / {} mm, estimator {}",
        mc.trials,
        opts.poses,
        100.0 * opts.init_error,
        opts.noise.angle_rad,
        opts.noise.position_mm,
        opts.solver.estimator.name()
    );
    if let Some(n) = opts.fit_noise {
        out!("fits' noise model: {} rad / {} mm (not the simulated noise)", n.angle_rad, n.position_mm);
    }
    out!("converged   {} of {} ({:.1} %)", mc.converged, mc.trials, 100.0 * mc.convergence_rate);
    for (reason, n) in &mc.not_converged {
        out!("            {n} stopped: {}", reason.replace('_', " "));
    }
    out!("iterations  {} on average", mc.mean_iterations.map_or("-".into(), |m| format!("{m:.2}")));
    out!("time        {:.3} s", elapsed_s);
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
}

/// `select`'s summary: the selection's index against all poses and random subsets.
pub fn print_selection(s: &SelectionFile, trial: &Trial, elapsed_s: f64) {
    let v = |x: Option<f64>| x.map_or("-".into(), |x| format!("{x:.4e}"));
    out!(
        "selected {} of {} poses of {} by {} ({} scaling, {} parameters, at least {} poses), in {:.1} ms",
        s.k,
        trial.len(),
        trial.name,
        s.criterion.label(),
        s.scaling.name(),
        s.parameters.len(),
        min_poses(s.parameters.len()),
        elapsed_s * 1e3
    );
    out!("  selection       {}", v(s.value));
    out!("  all poses       {}", v(s.value_all_poses));
    out!("  random median   {}  ({} seeded random {}-subsets)", v(s.random_median), s.random_subsets, s.k);
    out!("  swaps after the greedy start: {}", s.swaps);
    out!("poses: {}", s.poses.iter().map(|p| p.to_string()).collect::<Vec<_>>().join(" "));
}
