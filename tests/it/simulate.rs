//! The simulator's motions and corruptions (issue 10 §3): an abduction motion
//! makes m identifiable (and with it a0 and alpha0: rank 12 of the 12 planar
//! parameters, against 9 for the planar curl), and tracker outliers are
//! displaced by what they claim.

use crate::common;

use fingercal::calibration::{analyze, ReductionRule};
use fingercal::kinematics::Model;
use fingercal::sim::{add_outliers, curl_inputs, simulate, CurlOptions, Noise, OUTLIER_RANGE_MM};

#[test]
fn abduction_makes_m_identifiable_full_rank() {
    let model = Model::index_finger();
    for (abduction, rank) in [(0.0, 9), (0.15, 12)] {
        let inputs = curl_inputs(&model, &CurlOptions { abduction, ..CurlOptions::default() });
        let trial = simulate(&model, &Model::index_finger_truth(), &inputs, 25.0, Noise::PAPER, 1);
        let base: Vec<f64> = (0..trial.len()).map(|p| trial.pose(p)[0]).collect();
        let swing = base.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        assert!((swing - abduction).abs() < 0.01, "base swings to {swing}");
        let a = analyze(&model, &model.nominal(), &trial, ReductionRule::Subset);
        assert_eq!(a.full.rank, rank, "abduction {abduction}: {:?}", a.full.singular_values);
        let removed: Vec<&str> = a.reduction.steps.iter().map(|s| s.removed.as_str()).collect();
        if abduction > 0.0 {
            // Nothing to eliminate; the smallest singular value is clearly above round-off.
            assert!(removed.is_empty(), "{removed:?}");
            let s = &a.full.singular_values;
            assert!(s[11] > 1e-6 * s[0], "{s:?}");
        } else {
            assert_eq!(removed, ["m", "a0", "alpha0"]);
        }
    }
}

#[test]
fn outliers_are_displaced_by_20_to_60_mm() {
    let clean = common::curl_trial(Noise::NONE, 3);
    let mut dirty = clean.clone();
    let moved = add_outliers(&mut dirty, 0.06, OUTLIER_RANGE_MM, 3);
    assert_eq!(moved.len(), 30);
    for p in 0..clean.len() {
        let d = (dirty.measured[p] - clean.measured[p]).norm();
        if moved.contains(&p) {
            assert!((20.0..60.0).contains(&d), "pose {p}: {d} mm");
        } else {
            assert_eq!(d, 0.0);
        }
    }
    assert_eq!(add_outliers(&mut clean.clone(), 0.0, OUTLIER_RANGE_MM, 3), Vec::<usize>::new());
}

#[test]
fn cli_simulate_has_every_motion_and_corruption() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("abd.csv");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_fingercal"))
        .args(["simulate", "--poses", "300", "--abduction", "0.15", "--rate", "50", "--outliers", "0.1", "--seed", "4"])
        .args(["--noise-angle", "0.01", "--noise-pos", "0.3", "-o", out.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(status.success());
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("with 0.15 rad abduction") && text.contains("30 outliers of 20-60 mm"), "{}", &text[..300]);
    let trial = fingercal::Trial::load(&out, &Model::index_finger()).unwrap();
    assert_eq!(trial.len(), 300);
    assert!((trial.time[1] - 0.02).abs() < 1e-12, "50 Hz");
    let a = analyze(&Model::index_finger(), &Model::index_finger().nominal(), &trial, ReductionRule::Subset);
    assert_eq!(a.full.rank, 12);
}
