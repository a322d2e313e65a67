//! The CLI end to end: simulate -> calibrate -> analyze -> montecarlo, JSON schemas.

use std::process::Command;

fn run(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal")).args(args).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn every_subcommand_has_help() {
    for cmd in ["simulate", "calibrate", "analyze", "montecarlo"] {
        let text = run(&[cmd, "--help"]);
        assert!(text.contains("Usage:"), "{cmd}");
    }
    assert!(run(&["--help"]).contains("calibrate"));
}

#[test]
fn simulate_then_calibrate_json() {
    let d = tempfile::tempdir().unwrap();
    let trial = d.path().join("t.csv");
    run(&["simulate", "--poses", "300", "--seed", "9", "-o", trial.to_str().unwrap()]);
    let model_out = d.path().join("calibrated.json");
    let v: serde_json::Value = serde_json::from_str(&run(&[
        "calibrate",
        trial.to_str().unwrap(),
        "--json",
        "--repeat",
        "3",
        "--save-model",
        model_out.to_str().unwrap(),
    ]))
    .unwrap();
    assert_eq!(v["converged"], true);
    assert_eq!(v["poses"], 300);
    assert!(v["vaf_percent"].as_f64().unwrap() > 99.0);
    let t = &v["timing"];
    assert!(t["best_solve_s"].as_f64().unwrap() > 0.0);
    assert!(t["median_solve_s"].as_f64().unwrap() >= t["best_solve_s"].as_f64().unwrap());
    // The saved model calibrates the same trial at once.
    let again: serde_json::Value = serde_json::from_str(&run(&[
        "calibrate",
        trial.to_str().unwrap(),
        "--json",
        "--model",
        model_out.to_str().unwrap(),
    ]))
    .unwrap();
    assert!((again["initial_rms_mm"].as_f64().unwrap() - v["rms_mm"].as_f64().unwrap()).abs() < 1e-6);
}

#[test]
fn analyze_json_schema() {
    let v: serde_json::Value = serde_json::from_str(&run(&["analyze", "assets/trial1.csv", "--json"])).unwrap();
    assert_eq!(v["full"]["rank"], 9);
    assert_eq!(v["full"]["parameters"].as_array().unwrap().len(), 12);
    let removed: Vec<&str> = v["reduction"].as_array().unwrap().iter().map(|s| s["removed"].as_str().unwrap()).collect();
    assert_eq!(removed, ["m", "a0", "alpha0"]);
    assert!(v["reduction"][0]["condition_number"].is_null());
    let r = &v["reduced"];
    assert!(r["condition_number_scaled"].as_f64().unwrap() < 100.0);
    for o in ["O1", "O2", "O3", "O4", "O5"] {
        assert!(r["observability"][o].as_f64().unwrap() > 0.0, "{o}");
    }
    let by = v["by_pose_count"].as_array().unwrap();
    assert!(by.len() > 5);
    assert!(by.iter().all(|p| p["poses"].is_u64() && p["observability_index"].is_f64()));
}

#[test]
fn montecarlo_json_schema() {
    let v: serde_json::Value =
        serde_json::from_str(&run(&["montecarlo", "--trials", "8", "--poses", "200", "--json"])).unwrap();
    assert_eq!(v["trials"], 8);
    assert_eq!(v["converged"], 8);
    assert_eq!(v["convergence_rate"], 1.0);
    assert!(v["mean_iterations"].as_f64().unwrap() > 0.0);
    assert!(v["parameters"]["d2"]["mean_abs_error"].is_f64());
    assert!(v["parameters"]["d2"]["std_error"].is_f64());
}

#[test]
fn human_readable_tables() {
    let text = run(&["calibrate", "assets/trial2.csv"]);
    assert!(text.contains("RMS error") && text.contains("stopped: converged") && text.contains("d2"));
    let text = run(&["analyze", "assets/trial1.csv"]);
    assert!(text.contains("rank 9 of 12") && text.contains("alpha0"));
}
