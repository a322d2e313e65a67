//! Fits that say when they are wrong (DESIGN §4.5, §5.3): the noise a
//! trial's header declares is the noise model when none is given, so a
//! clean trial has no false outliers by default and least squares on a
//! noisy glove says its standard errors cannot be trusted.

use std::process::Command;

use fingercal::calibration::{Calibration, NoiseModel, Options};
use fingercal::io::Report;
use fingercal::kinematics::Model;
use fingercal::Trial;

fn run(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal")).args(args).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr))
}

fn asset(name: &str) -> String {
    format!("{}/assets/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn a_trial_header_declares_its_noise() {
    let text = std::fs::read_to_string(asset("trial1.csv")).unwrap();
    let n = Trial::declared_noise(&text).unwrap();
    assert_eq!((n.angle_rad, n.position_mm), (0.035, 0.5));
    assert!(Trial::declared_noise("# noise: glove x rad\nt,x\n").is_none());
    assert!(Trial::declared_noise("t,x\n# noise: glove 0.1 rad, tracker 1 mm\n").is_none(), "only leading comments");
    assert!(Trial::declared_noise("# noise: glove 0.1 rad, tracker 0 mm\n").is_none(), "a tracker σ of 0 is no model");
}

/// Trial 1 has no outliers. The median rule flags 4 (poses 197, 328, 332
/// and 415: long lever arms under glove noise); its header's noise gives
/// the noise model's test, which flags none.
#[test]
fn the_clean_sample_has_no_false_outlier_by_default() {
    let (ok, out) = run(&["calibrate", &asset("trial1.csv"), "--json"]);
    assert!(ok, "{out}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["outlier_rule"], "noise_model");
    assert_eq!(v["outliers"].as_array().unwrap().len(), 0, "{}", v["outliers"]);
    assert_eq!(v["position_noise_mm"], 0.5);
    // Without the header's noise the median rule is rough, and says so.
    let model = Model::index_finger();
    let trial = Trial::load(std::path::Path::new(&asset("trial1.csv")), &model).unwrap();
    let mut cal = Calibration::new(model.clone(), trial, Options::default()).unwrap();
    cal.solve();
    let r = Report::new(&cal);
    assert_eq!(r.outliers, [197, 328, 332, 415]);
    assert!(r.warnings.iter().any(|w| w.contains("median rule") && w.contains("rough")), "{:?}", r.warnings);
    cal.set_noise_model(Some(NoiseModel::paper(&model))).unwrap();
    cal.solve();
    assert!(Report::new(&cal).outliers.is_empty());
}

#[test]
fn compare_says_least_squares_cannot_be_trusted_on_a_noisy_glove() {
    let (a, b) = (asset("trial1.csv"), asset("trial2.csv"));
    let (ok, ls) = run(&["compare", &a, &b]);
    assert!(ok, "{ls}");
    let flagged: Vec<&str> = ls.lines().filter(|l| l.trim_end().ends_with("yes")).map(|l| &l[..3]).collect();
    assert_eq!(flagged, ["d2 ", "d3 "], "{ls}");
    assert!(ls.contains("warning: the noise model says the glove is noisy") && ls.contains("--estimator eiv"), "{ls}");
    let (ok, eiv) = run(&["compare", &a, &b, "--estimator", "eiv"]);
    assert!(ok, "{eiv}");
    assert!(eiv.contains("0 of 9 parameters differ") && !eiv.contains("warning:"), "{eiv}");
    // The calibrate report says it too.
    let (_, report) = run(&["calibrate", &a]);
    assert!(report.contains("least squares takes the glove's angles as exact"), "{report}");
}
