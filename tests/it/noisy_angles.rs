//! Noisy glove angles (issue: errors in both variables): the EIV fit is
//! unbiased and its standard errors match its spread; least squares with
//! sandwich standard errors; the noise-model outlier rule on clean and
//! spoiled trials; a wrong or missing noise model.

use fingercal::calibration::{Calibration, Estimator, NoiseModel, Options, OutlierRule, StdErrors};
use fingercal::kinematics::Model;
use fingercal::sim::{self, curl_inputs, montecarlo, simulate, CurlOptions, MonteCarlo, MonteCarloOptions, Noise};

/// (parameter, bias / spread, reported / spread) of a Monte Carlo run.
fn ratios(mc: &MonteCarlo) -> Vec<(String, f64, f64)> {
    mc.order
        .iter()
        .map(|name| {
            let p = &mc.parameters[name];
            let spread = p.std_error.unwrap();
            (name.clone(), p.mean_error.unwrap() / spread, p.mean_reported_std_error.unwrap() / spread)
        })
        .collect()
}

fn run(estimator: Estimator, std_errors: StdErrors, trials: usize) -> MonteCarlo {
    let opts = MonteCarloOptions {
        trials,
        init_error: 0.1,
        seed: 7,
        solver: Options { estimator, std_errors, ..Options::default() },
        ..MonteCarloOptions::default()
    };
    montecarlo(&Model::index_finger(), &Model::index_finger_truth(), &opts, &|| {})
}

fn print(label: &str, r: &[(String, f64, f64)]) {
    for (name, bias, ratio) in r {
        println!("{label} {name:>7}: bias/spread {bias:+.3}  reported/spread {ratio:.3}");
    }
}

/// The short run of the suite (60 trials of 500 poses); the long one is
/// `--ignored`. Bias within a quarter of the spread, reported standard
/// errors within 0.8-1.25 of the spread, for every identified parameter.
#[test]
fn errors_in_variables_is_unbiased_and_its_standard_errors_are_honest() {
    let mc = run(Estimator::ErrorsInVariables, StdErrors::Model, 60);
    assert_eq!(mc.converged, 60, "{:?}", mc.not_converged);
    let r = ratios(&mc);
    print("eiv", &r);
    for (name, bias, ratio) in &r {
        assert!(bias.abs() <= 0.25, "{name}: bias {bias:+.3} of the spread");
        assert!((0.8..=1.25).contains(ratio), "{name}: reported / spread {ratio:.3}");
    }
    // Least squares on the same trials is biased in d2 and s1 (the table).
    let ls = ratios(&run(Estimator::LeastSquares, StdErrors::Model, 60));
    print("ls", &ls);
    let bias = |name: &str| ls.iter().find(|r| r.0 == name).unwrap().1;
    assert!(bias("d2") < -0.5 && bias("s1") < -0.5, "least squares' bias: d2 {} s1 {}", bias("d2"), bias("s1"));
}

#[test]
#[ignore = "long: 300 trials per estimator; numbers in the closing note"]
fn the_long_monte_carlo_of_both_estimators() {
    for (label, estimator, se) in [
        ("eiv", Estimator::ErrorsInVariables, StdErrors::Model),
        ("ls-model", Estimator::LeastSquares, StdErrors::Model),
        ("ls-sandwich", Estimator::LeastSquares, StdErrors::Sandwich),
    ] {
        let mc = run(estimator, se, 300);
        for name in &mc.order {
            let p = &mc.parameters[name];
            println!(
                "{label} {name:>7}: mean error {:+.5}  spread {:.5}  reported {:.5}",
                p.mean_error.unwrap(),
                p.std_error.unwrap(),
                p.mean_reported_std_error.unwrap()
            );
        }
    }
}

/// Least squares' sandwich standard errors track its spread where the
/// model-based ones are several times too large (alpha1, b, s0).
#[test]
fn sandwich_standard_errors_track_the_spread_of_least_squares() {
    let sandwich = ratios(&run(Estimator::LeastSquares, StdErrors::Sandwich, 60));
    let model = ratios(&run(Estimator::LeastSquares, StdErrors::Model, 60));
    print("ls-sandwich", &sandwich);
    for ((name, _, s), (_, _, m)) in sandwich.iter().zip(&model) {
        assert!((0.75..=1.3).contains(s), "{name}: sandwich reported / spread {s:.3}");
        if ["alpha1", "b", "s0"].contains(&name.as_str()) {
            assert!(*m > 2.0, "{name}: the model-based ratio {m:.3} was expected far above 1");
        }
    }
}

fn clean_trial(poses: usize, seed: u64) -> fingercal::Trial {
    let model = Model::index_finger();
    let curl = CurlOptions { poses, ..CurlOptions::default() };
    simulate(&model, &Model::index_finger_truth(), &curl_inputs(&model, &curl), curl.rate_hz, Noise::PAPER, seed)
}

/// The noise-model rule flags almost nothing on a clean trial of any size,
/// where the 4 x median rule flags hundreds, and still finds 20-60 mm
/// outliers.
#[test]
fn the_noise_model_rule_flags_almost_no_clean_pose_and_every_gross_one() {
    let model = Model::index_finger();
    let mut trial = clean_trial(100_000, 5);
    let options = Options { estimator: Estimator::LeastSquares, ..Options::default() };
    let mut cal = Calibration::new(model.clone(), trial.clone(), options).unwrap();
    cal.set_noise_model(Some(NoiseModel::paper(&model))).unwrap();
    cal.solve();
    assert_eq!(cal.outlier_rule(), OutlierRule::NoiseModel);
    let clean = cal.residuals().outliers().len();
    let median_rule = {
        let mut c = Calibration::new(model.clone(), trial.clone(), Options::default()).unwrap();
        c.solve();
        c.residuals().outliers().len()
    };
    println!("clean 100 000 poses: {clean} flagged by the noise model, {median_rule} by 4 x median");
    assert!(clean <= 5, "{clean} clean poses flagged");
    assert!(median_rule > 100, "the median rule was expected to flag hundreds, flagged {median_rule}");
    let moved = sim::add_outliers(&mut trial, 0.001, sim::OUTLIER_RANGE_MM, 9);
    let mut cal = Calibration::new(model.clone(), trial, options).unwrap();
    cal.set_noise_model(Some(NoiseModel::paper(&model))).unwrap();
    cal.solve();
    let found = cal.residuals().outliers();
    assert!(moved.iter().all(|p| found.contains(p)), "{} of {} injected outliers found", found.len(), moved.len());
    assert!(found.len() <= moved.len() + 5);
    // EIV uses the same rule by default.
    let eiv = Options { estimator: Estimator::ErrorsInVariables, ..Options::default() };
    let mut cal = Calibration::new(model, clean_trial(20_000, 6), eiv).unwrap();
    cal.solve();
    assert_eq!(cal.outlier_rule(), OutlierRule::NoiseModel);
    assert!(cal.residuals().outliers().len() <= 5, "{:?}", cal.residuals().outliers());
}

/// χ²/dof tells a wrong noise model: about 1 when right, far from it when
/// the glove noise is taken 3 times too small or 6 times too large, or when the
/// trial's angles carry no noise.
#[test]
fn chi_square_per_dof_tells_a_wrong_noise_model() {
    let model = Model::index_finger();
    let trial = clean_trial(500, 2);
    let eiv = Options { estimator: Estimator::ErrorsInVariables, ..Options::default() };
    let chi2 = |trial: fingercal::Trial, rad: f64| {
        let mut cal = Calibration::new(model.clone(), trial, eiv).unwrap();
        cal.set_noise_model(Some(NoiseModel::uniform(&model, rad, 0.5))).unwrap();
        cal.solve();
        (cal.chi2_per_dof().unwrap(), cal.noise_model_warning())
    };
    let (right, none) = chi2(trial.clone(), 0.035);
    assert!((0.85..1.15).contains(&right) && none.is_none(), "{right} {none:?}");
    let (small, warn) = chi2(trial.clone(), 0.035 / 3.0);
    assert!(small > 2.0 && warn.as_deref().is_some_and(|w| w.contains("too small")), "{small} {warn:?}");
    let (large, warn) = chi2(trial, 0.2);
    assert!(large < 0.5 && warn.as_deref().is_some_and(|w| w.contains("too large")), "{large} {warn:?}");
    let curl = CurlOptions::default();
    let exact = Noise { angle_rad: 0.0, position_mm: 0.5 };
    let noise_free = simulate(&model, &Model::index_finger_truth(), &curl_inputs(&model, &curl), 25.0, exact, 3);
    // Planar: the out-of-plane direction still carries the tracker's noise,
    // so χ²/dof falls to about 1/3, not to 0.
    let (c, warn) = chi2(noise_free, 0.035);
    assert!(c < 0.6 && warn.is_some(), "angles without noise: χ²/dof {c}, {warn:?}");
}

/// A structural error the model does not identify (a true alpha2 of
/// 0.2 rad): held-out blocks of whole curl cycles show it as a test RMS
/// above the training RMS; randomly held-out poses, each with near-copies in
/// training, do not. Means over ten seeds.
#[test]
fn block_holdout_shows_a_model_error_that_a_random_one_hides() {
    use fingercal::calibration::{Holdout, HoldoutBy};
    let model = Model::index_finger();
    let mut truth = Model::index_finger_truth();
    truth[model.parameter_index("alpha2").unwrap()] = 0.2;
    let curl = CurlOptions { abduction: 0.15, ..CurlOptions::default() };
    let inputs = curl_inputs(&model, &curl);
    let noise = Noise { angle_rad: 0.0, position_mm: 0.5 };
    let mean_ratio = |by: HoldoutBy| {
        let ratios: Vec<f64> = (1..=10)
            .map(|seed| {
                let trial = simulate(&model, &truth, &inputs, curl.rate_hz, noise, seed);
                let mut cal = Calibration::new(model.clone(), trial, Options::default()).unwrap();
                cal.set_holdout(Some(Holdout::new(0.3, seed).unwrap().by(by))).unwrap();
                cal.solve();
                let r = cal.residuals();
                r.test.unwrap().rms_mm.unwrap() / r.train.rms_mm.unwrap()
            })
            .collect();
        ratios.iter().sum::<f64>() / ratios.len() as f64
    };
    let (block, random) = (mean_ratio(HoldoutBy::Block), mean_ratio(HoldoutBy::Random));
    println!("test / train RMS with a true alpha2 of 0.2 rad: block {block:.3}, random {random:.3}");
    assert!(block > 1.05 && block > random + 0.05, "block {block:.3} random {random:.3}");
}

/// simulate's glove non-linearity: what no estimator removes. Its readings
/// are off by a smooth function of the angle, within ±A, and the fit's RMS
/// rises with it whichever estimator runs.
#[test]
fn glove_nonlinearity_is_bounded_smooth_and_not_removed_by_either_estimator() {
    let model = Model::index_finger();
    let truth = Model::index_finger_truth();
    let curl = CurlOptions::default();
    let inputs = curl_inputs(&model, &curl);
    let exact = Noise { angle_rad: 0.0, position_mm: 0.5 };
    let clean = simulate(&model, &truth, &inputs, curl.rate_hz, exact, 4);
    let mut bent = clean.clone();
    sim::add_glove_nonlinearity(&mut bent, &model, &inputs, 0.035);
    let offsets: Vec<f64> = bent.inputs.iter().zip(&clean.inputs).map(|(a, b)| a - b).collect();
    assert!(offsets.iter().all(|d| d.abs() <= 0.035 + 1e-12));
    assert!(offsets.iter().step_by(4).all(|&d| d == 0.0), "the base sensor is left alone");
    assert!(offsets.iter().any(|d| d.abs() > 0.03));
    for estimator in [Estimator::LeastSquares, Estimator::ErrorsInVariables] {
        let rms = |trial: &fingercal::Trial| {
            let mut cal =
                Calibration::new(model.clone(), trial.clone(), Options { estimator, ..Options::default() }).unwrap();
            cal.solve();
            cal.fit().rms_mm
        };
        let (a, b) = (rms(&clean), rms(&bent));
        println!("{estimator:?}: RMS {a:.3} mm clean, {b:.3} mm with ±2° non-linearity");
        assert!(b > 1.2 * a, "{estimator:?}: {a} -> {b}");
    }
}

/// The CLI's names, exactly as scripts use them.
mod cli {
    use std::process::Command;

    fn fingercal(args: &[&str]) -> std::process::Output {
        Command::new(env!("CARGO_BIN_EXE_fingercal")).args(args).output().unwrap()
    }

    fn json(args: &[&str]) -> serde_json::Value {
        let out = fingercal(args);
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    }

    /// One-line error on stderr naming `needle`, no panic, nothing on stdout.
    fn fails(args: &[&str], needle: &str) {
        let out = fingercal(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(!stderr.contains("panicked") && stderr.contains(needle), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?} printed {}", String::from_utf8_lossy(&out.stdout));
    }

    #[test]
    fn calibrate_estimator_eiv_reports_its_noise_model_and_chi_square() {
        let v = json(&["calibrate", "assets/trial1.csv", "--estimator", "eiv", "--json"]);
        assert_eq!(v["estimator"], "eiv");
        assert_eq!(v["input_noise_rad"]["theta2"], 0.035);
        assert_eq!(v["input_noise_rad"]["base"], 0.0);
        assert_eq!(v["position_noise_mm"], 0.5);
        let chi2 = v["chi2_per_dof"].as_f64().unwrap();
        assert!((0.9..1.1).contains(&chi2), "{chi2}");
        assert_eq!(v["outlier_rule"], "noise_model");
        assert!(v["outlier_distance_threshold"].as_f64().unwrap() > 3.0);
        let ls = json(&["calibrate", "assets/trial1.csv", "--json"]);
        assert_eq!(ls["estimator"], "ls");
        // The trial's `# noise:` line is least squares' noise model: its
        // outlier test and χ², not weights.
        assert_eq!(ls["input_noise_rad"]["theta2"], 0.035);
        assert!(ls["chi2_per_dof"].as_f64().is_some());
        assert_eq!(ls["outlier_rule"], "noise_model");
        // The bias the estimator removes: d2 moves by more than a standard error.
        let d2 = |r: &serde_json::Value| r["parameters"]["d2"]["value"].as_f64().unwrap();
        assert!((d2(&v) - d2(&ls)).abs() > ls["parameters"]["d2"]["std_error"].as_f64().unwrap());
        // A list, and least squares given a noise model: its outlier rule and χ².
        let v = json(&[
            "calibrate",
            "assets/trial1.csv",
            "--input-noise",
            "theta2=0.035,theta3=0.035,theta4=0.02",
            "--position-noise",
            "0.5",
            "--std-errors",
            "sandwich",
            "--json",
        ]);
        assert_eq!(v["estimator"], "ls");
        assert_eq!(v["input_noise_rad"]["theta4"], 0.02);
        assert_eq!(v["std_errors"], "sandwich");
        assert_eq!(v["outlier_rule"], "noise_model");
        assert!(v["chi2_per_dof"].as_f64().is_some());
        let v = json(&["calibrate", "assets/trial1.csv", "--estimator", "eiv", "--outlier-rule", "median", "--json"]);
        assert_eq!(v["outlier_rule"], "median");
        let v = json(&["calibrate", "assets/trial1.csv", "--holdout", "0.3", "--json"]);
        assert_eq!(v["validation"]["holdout_by"], "block");
    }

    #[test]
    fn residuals_carry_the_input_corrections() {
        let out = fingercal(&["calibrate", "assets/trial1.csv", "--estimator", "eiv", "--residuals", "-"]);
        assert!(out.status.success());
        let text = String::from_utf8(out.stdout).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next().unwrap(),
            "pose,t,ex,ey,ez,norm,weight,outlier,set,dq_base,dq_theta2,dq_theta3,dq_theta4"
        );
        let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').skip(9).map(|x| x.parse().unwrap()).collect()).collect();
        assert_eq!(rows.len(), 500);
        assert!(rows.iter().all(|r| r[0] == 0.0), "the base sensor is exact");
        let rms = (rows.iter().map(|r| r[1] * r[1]).sum::<f64>() / 500.0).sqrt();
        assert!(rms > 0.005 && rms < 0.035, "theta2 corrections RMS {rms} rad");
    }

    #[test]
    fn bad_noise_models_are_refused_clearly() {
        let t = "assets/trial1.csv";
        fails(
            &["calibrate", t, "--estimator", "eiv", "--input-noise=-0.1"],
            "`input_noise` must be a number >= 0 (rad)",
        );
        fails(
            &["calibrate", t, "--estimator", "eiv", "--input-noise", "NaN"],
            "`input_noise` must be a number >= 0 (rad)",
        );
        fails(&["calibrate", t, "--estimator", "eiv", "--input-noise", "theta9=0.01"], "theta9");
        fails(&["calibrate", t, "--estimator", "eiv", "--input-noise", "theta2"], "must be a number >= 0");
        fails(&["calibrate", t, "--estimator", "eiv", "--input-noise", "theta2=x"], "theta2");
        fails(
            &["calibrate", t, "--estimator", "eiv", "--position-noise", "0"],
            "`position_noise` must be a number > 0 (mm)",
        );
        fails(&["calibrate", t, "--estimator", "bogus"], "bogus");
        fails(&["montecarlo", "--trials", "2", "--estimator", "eiv", "--input-noise", "theta2=0.01"], "one number");
        fails(&["montecarlo", "--trials", "2", "--estimator", "eiv", "--noise-pos", "0"], "noise model");
    }

    #[test]
    fn a_badly_wrong_noise_model_warns_and_still_fits() {
        let v = json(&["calibrate", "assets/trial1.csv", "--estimator", "eiv", "--input-noise", "0.005", "--json"]);
        assert!(v["converged"].as_bool().unwrap());
        let warnings = v["warnings"].as_array().unwrap();
        assert!(warnings.iter().any(|w| w.as_str().unwrap().contains("far from 1")), "{warnings:?}");
        // A trial whose angles carry no noise at all: the warning says so.
        let v = json(&["calibrate", "assets/noise_free.csv", "--estimator", "eiv", "--json"]);
        let warnings = v["warnings"].as_array().unwrap();
        assert!(warnings.iter().any(|w| w.as_str().unwrap().contains("noise-free")), "{warnings:?}");
    }

    #[test]
    fn montecarlo_runs_either_estimator_and_a_wrong_noise_model() {
        let args = ["montecarlo", "--trials", "8", "--poses", "300", "--init-error", "0.1", "--json"];
        let eiv = json(&[&args[..], &["--estimator", "eiv"]].concat());
        assert_eq!(eiv["converged"], 8);
        let wrong = json(&[&args[..], &["--estimator", "eiv", "--input-noise", "0.01"]].concat());
        let se = |v: &serde_json::Value| v["parameters"]["d2"]["mean_reported_std_error"].as_f64().unwrap();
        assert!(se(&wrong) < 0.8 * se(&eiv), "a smaller noise model claims smaller errors");
        let out = fingercal(&[&args[..7], &["--estimator", "eiv"]].concat());
        assert!(String::from_utf8_lossy(&out.stdout).contains("estimator eiv"));
    }

    #[test]
    fn simulate_records_the_glove_nonlinearity() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bent.csv");
        let p = path.to_str().unwrap();
        let out = fingercal(&["simulate", "--poses", "50", "--glove-nonlinearity", "0.035", "-o", p]);
        assert!(out.status.success());
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.lines().any(|l| l.starts_with("# truth:") && l.contains("glove_nonlinearity_rad=0.035")));
        // The truth still parses: the app reads it for its truth markers.
        let model = fingercal::kinematics::Model::index_finger();
        assert!(fingercal::Trial::truth_of(&text, &model).is_some());
    }
}
