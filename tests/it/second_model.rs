//! Any model (issue 10 §4): the shipped 3-link planar robot arm loads,
//! calibrates to the truth it was simulated from, has its own Table 3 start
//! set, and a trial that lacks its columns is refused by name.

use fingercal::calibration::{analyze, Calibration, Options, ReductionRule, StopReason};
use fingercal::kinematics::Model;
use fingercal::sim::{curl_inputs, simulate, CurlOptions, Noise};
use fingercal::Trial;

fn arm() -> Model {
    Model::load(std::path::Path::new("assets/planar_arm.json")).unwrap()
}

/// The `# truth:` line of a simulated trial: name=value pairs.
fn truth_of(text: &str, model: &Model) -> Vec<f64> {
    let line = text.lines().find(|l| l.starts_with("# truth:")).expect("a truth line");
    let mut v = model.nominal();
    for pair in line.trim_start_matches("# truth:").split_whitespace() {
        let (name, value) = pair.split_once('=').unwrap();
        v[model.parameter_index(name).unwrap()] = value.parse().unwrap();
    }
    v
}

#[test]
fn the_arm_sample_calibrates_to_its_simulation_truth() {
    let model = arm();
    assert_eq!(model.identified().len(), 8);
    let text = std::fs::read_to_string("assets/planar_arm_trial.csv").unwrap();
    let truth = truth_of(&text, &model);
    let trial = Trial::from_bytes(text.as_bytes(), "planar_arm_trial.csv", &model).unwrap();
    let mut cal = Calibration::new(model.clone(), trial, Options::default()).unwrap();
    assert_eq!(cal.solve(), StopReason::Converged);
    let stats = cal.statistics();
    for &j in model.identified().iter() {
        let (got, want, se) = (cal.parameters()[j], truth[j], stats.std_errors[j].unwrap());
        let name = &model.parameters()[j].name;
        // Glove noise makes the reported errors optimistic (README): within 5 of them.
        assert!((got - want).abs() < 5.0 * se, "{name}: {got} vs {want} (se {se})");
    }
    assert!(cal.fit().rms_mm < 2.0, "{}", cal.fit().rms_mm);
}

#[test]
fn a_fresh_arm_simulation_is_recovered_from_its_nominal_values() {
    let model = arm();
    let mut truth = model.nominal();
    for (name, v) in [("s0", 97.0), ("a0", 53.0), ("o2", -0.04), ("a2", 252.0), ("a3", 98.5)] {
        truth[model.parameter_index(name).unwrap()] = v;
    }
    let inputs = curl_inputs(&model, &CurlOptions { poses: 300, ..CurlOptions::default() });
    let trial = simulate(&model, &truth, &inputs, 25.0, Noise { angle_rad: 0.0, position_mm: 0.05 }, 2);
    let mut cal = Calibration::new(model.clone(), trial, Options::default()).unwrap();
    assert_eq!(cal.solve(), StopReason::Converged);
    for &j in &model.identified() {
        let tol = if model.parameters()[j].unit == "rad" { 1e-3 } else { 0.1 };
        assert!((cal.parameters()[j] - truth[j]).abs() < tol, "{}", model.parameters()[j].name);
    }
}

#[test]
fn the_arm_declares_its_own_table_3_start_set() {
    let model = arm();
    let planar = model.parameter_names(&model.planar_parameters());
    assert_eq!(planar.len(), 12);
    assert!(planar.iter().any(|n| n == "o1") && !planar.iter().any(|n| n == "k1"));
    let trial = Trial::load(std::path::Path::new("assets/planar_arm_trial.csv"), &model).unwrap();
    let a = analyze(&model, &model.nominal(), &trial, ReductionRule::Subset);
    assert_eq!(a.full_parameters.len(), 12);
    assert!(a.reduction.scaled_condition_number.unwrap() < 100.0);
    // Without a declared set, every parameter starts the reduction.
    let mut file: fingercal::kinematics::ModelFile = serde_json::from_str(&model.to_json()).unwrap();
    file.planar = None;
    assert_eq!(Model::new(file.clone()).unwrap().planar_parameters().len(), 19);
    file.planar = Some(vec!["nope".into()]);
    assert!(Model::new(file).unwrap_err().to_string().contains("`planar` names unknown parameter `nope`"));
}

#[test]
fn a_finger_trial_does_not_fit_the_arm_and_says_which_columns_are_missing() {
    let e = Trial::load(std::path::Path::new("assets/trial1.csv"), &arm()).unwrap_err().to_string();
    assert!(e.contains("trial1.csv") && e.contains("q1") && e.contains("q2") && e.contains("q3"), "{e}");
}

#[test]
fn cli_calibrates_analyzes_and_runs_monte_carlo_on_the_arm() {
    let run = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_fingercal")).args(args).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let r = run(&["calibrate", "assets/planar_arm_trial.csv", "--model", "assets/planar_arm.json", "--json"]);
    assert_eq!(r["converged"], true);
    assert!(r["parameters"]["a1"]["value"].as_f64().unwrap() > 300.0);
    let mc = run(&["montecarlo", "--model", "assets/planar_arm.json", "--trials", "6", "--poses", "200", "--json"]);
    assert_eq!(mc["trials"], 6);
    assert!(mc["parameters"]["a2"]["std_error"].is_f64());
    let s =
        run(&["select", "assets/planar_arm_trial.csv", "--model", "assets/planar_arm.json", "--poses", "12", "--json"]);
    assert_eq!(s["poses"].as_array().unwrap().len(), 12);
}
