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
