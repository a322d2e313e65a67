//! The app's derived data follows the calibration: it is recomputed whenever
//! its inputs change and never shows a stale spectrum or reduction log.
#![cfg(feature = "app")]

use fingercal::app::AppState;
use fingercal::calibration::{Options, Scaling};

#[test]
fn derived_views_follow_steps_scaling_and_problem_changes() {
    let mut s = AppState::new();
    let before = s.derived().by_pose_count.clone();
    let sigma_before = s.derived().current_unscaled.singular_values.clone();
    assert!(s.step());
    // A step changes the parameters: Fig. 7 and the spectrum are recomputed.
    assert_ne!(s.derived().by_pose_count, before);
    assert_ne!(s.derived().current_unscaled.singular_values, sigma_before);
    // Fig. 7 follows the selected scaling.
    assert_eq!(s.derived().scaling, Scaling::Extremal);
    s.set_options(Options { scaling: Scaling::None, ..*s.cal.options() });
    assert_eq!(s.derived().scaling, Scaling::None);
    let unscaled = s.derived().by_pose_count.last().unwrap().condition_number.unwrap();
    s.set_options(Options { scaling: Scaling::Column, ..*s.cal.options() });
    let column = s.derived().by_pose_count.last().unwrap().condition_number.unwrap();
    assert!(column < unscaled, "column scaling improves kappa: {column} vs {unscaled}");
    // The planar spectrum belongs to the initial estimate: a step leaves it.
    let planar = s.derived().planar.singular_values.clone();
    s.step();
    assert_eq!(s.derived().planar.singular_values, planar);
}

#[test]
fn reduction_log_is_dropped_when_the_problem_changes() {
    let mut s = AppState::new();
    s.reduce_model();
    let r = s.reduction().expect("a log after Reduce model");
    assert_eq!(r.steps.iter().map(|x| x.removed.as_str()).collect::<Vec<_>>(), ["m", "a0", "alpha0"]);
    assert!(r.scaled_condition_number.unwrap() < 100.0);
    // Steps do not change the problem: the log stays.
    s.step();
    assert!(s.reduction().is_some());
    // Changing an identify flag does: the log no longer describes it.
    let mut ids = s.cal.identified().to_vec();
    ids.retain(|&j| j != s.model().parameter_index("b").unwrap());
    s.set_problem(s.cal.initial_parameters().to_vec(), ids);
    assert!(s.reduction().is_none());
    // So does a new trial.
    s.reduce_model();
    assert!(s.reduction().is_some());
    s.load_sample(1);
    assert!(s.reduction().is_none());
}

#[test]
fn analysis_json_has_the_planar_null_space_and_unit_vectors() {
    let mut s = AppState::new();
    s.step();
    let v: serde_json::Value = serde_json::from_str(&s.analysis_json()).unwrap();
    let planar = &v["planar"];
    assert_eq!(planar["parameters"].as_array().unwrap().len(), 12);
    let sv: Vec<f64> = planar["singular_values"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(sv.len(), 12);
    assert!(sv.windows(2).all(|w| w[0] >= w[1]), "descending: {sv:?}");
    let zero = sv.iter().filter(|&&x| x <= 1e-12 * sv[0]).count();
    assert_eq!(zero, 3, "three numerically zero singular values (Table 2): {sv:?}");
    assert_eq!(planar["rank"], 9);
    assert!(planar["condition_number"].is_null());
    for section in ["planar", "identified"] {
        let vs = v[section]["right_singular_vectors"].as_array().unwrap();
        let n = v[section]["parameters"].as_array().unwrap().len();
        assert_eq!(vs.len(), n, "{section}");
        for vk in vs {
            let norm: f64 = vk.as_array().unwrap().iter().map(|x| x.as_f64().unwrap().powi(2)).sum::<f64>().sqrt();
            assert!((norm - 1.0).abs() < 1e-12, "{section}: |v| = {norm}");
        }
    }
    // m's column is exactly zero (base = 0), so m lies in the null space
    // spanned by v10..v12 (any basis of it): its projection there has norm 1.
    let m = v["planar"]["parameters"].as_array().unwrap().iter().position(|p| p == "m").unwrap();
    let in_null: f64 = (9..12).map(|k| v["planar"]["right_singular_vectors"][k][m].as_f64().unwrap().powi(2)).sum();
    assert!((in_null.sqrt() - 1.0).abs() < 1e-9, "|P_null e_m| = {}", in_null.sqrt());
    assert_eq!(v["identified"]["parameters"].as_array().unwrap().len(), 9);
    assert_eq!(v["identified"]["scaling"], "extremal");
}
