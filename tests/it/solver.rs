//! The steppable solver: records, reset, stop reasons, statistics.

use crate::common;

use fingercal::calibration::{Calibration, Method, Options, StopReason};
use fingercal::io::Report;
use fingercal::kinematics::Model;
use fingercal::sim::{montecarlo, MonteCarloOptions, Noise};

fn cal(method: Method) -> Calibration {
    Calibration::new(
        Model::index_finger(),
        common::curl_trial(Noise::PAPER, 1),
        Options { method, ..Options::default() },
    )
    .unwrap()
}

#[test]
fn step_records_every_quantity_and_rms_falls() {
    let mut c = cal(Method::GaussNewton);
    let r0 = c.fit().rms_mm;
    let rec = c.step().expect("first step").clone();
    assert_eq!(rec.iteration, 1);
    assert_eq!(rec.parameters.len(), 18);
    assert_eq!(rec.singular_values.len(), 9);
    assert!(rec.condition_number.unwrap() < 100.0);
    assert!(rec.rms_mm < r0 && rec.step_norm > 0.0);
    assert_eq!(c.parameters(), &rec.parameters[..]);
    // Not identified parameters keep their nominal value.
    let alpha0 = c.model().parameter_index("alpha0").unwrap();
    assert_eq!(c.parameters()[alpha0], 1.57);
}

#[test]
fn reset_starts_over_and_is_repeatable() {
    let mut c = cal(Method::LevenbergMarquardt);
    c.run(3);
    assert_eq!(c.iterations(), 3);
    let after3 = c.parameters().to_vec();
    c.reset();
    assert_eq!(c.iterations(), 0);
    assert_eq!(c.parameters(), c.initial_parameters());
    assert!(c.stop_reason().is_none());
    c.run(3);
    assert_eq!(c.parameters(), &after3[..]);
    assert_eq!(c.solve(), StopReason::Converged);
    let n = c.iterations();
    assert!(c.step().is_none(), "a stopped solver takes no more steps");
    assert_eq!(c.iterations(), n);
}

#[test]
fn iteration_cap_is_reported() {
    let mut c = Calibration::new(
        Model::index_finger(),
        common::curl_trial(Noise::PAPER, 1),
        Options { max_iterations: 2, ..Options::default() },
    )
    .unwrap();
    assert_eq!(c.solve(), StopReason::IterationCap);
    assert_eq!(c.iterations(), 2);
}

#[test]
fn rank_deficient_model_stops_with_that_reason() {
    let mut model = Model::index_finger();
    let planar = model.planar_parameters();
    model.set_identified(&planar);
    let mut c = Calibration::new(model, common::curl_trial(Noise::PAPER, 1), Options::default()).unwrap();
    assert_eq!(c.solve(), StopReason::RankDeficient);
    assert_eq!(c.iterations(), 0);
    let stats = c.statistics();
    assert_eq!(stats.rank, 9);
    assert!(stats.condition_number.is_none());
    // Never numbers from a truncated pseudo-inverse: null, with the reason.
    assert!(stats.std_errors.iter().all(|e| e.is_none()));
    assert!(stats.correlation.is_none());
    let report = Report::new(&c);
    assert!(report.condition_number.is_none());
    assert!(report.correlation.is_none());
    assert!(report.warnings.iter().any(|w| w.contains("rank deficient")), "{:?}", report.warnings);
    let json = report.to_json();
    assert!(json.contains("\"stop_reason\": \"rank_deficient\""));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(v["parameters"]["d2"]["std_error"].is_null());
    assert!(v["correlation"].is_null());
}

#[test]
fn std_errors_and_correlation_are_sane() {
    let mut c = cal(Method::LevenbergMarquardt);
    c.solve();
    let s = c.statistics();
    for (j, e) in s.std_errors.iter().enumerate() {
        assert_eq!(e.is_some(), c.identified().contains(&j));
        if let Some(e) = e {
            assert!(e.is_finite() && *e > 0.0);
        }
    }
    let n = c.identified().len();
    let corr = s.correlation.as_ref().expect("full rank: correlations exist");
    for i in 0..n {
        assert!((corr[(i, i)] - 1.0).abs() < 1e-9);
        for k in 0..n {
            assert!(corr[(i, k)].abs() <= 1.0);
            assert!((corr[(i, k)] - corr[(k, i)]).abs() < 1e-12);
        }
    }
}

#[test]
fn report_json_has_the_design_schema_and_no_nan() {
    let mut c = cal(Method::LevenbergMarquardt);
    c.solve();
    let json = Report::new(&c).to_json();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    for key in [
        "parameters",
        "rms_mm",
        "vaf_percent",
        "initial_rms_mm",
        "initial_vaf_percent",
        "iterations",
        "converged",
        "condition_number",
        "observability_index",
        "singular_values",
        "scaling",
        "history",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["scaling"], "extremal");
    assert_eq!(v["converged"], true);
    let p = &v["parameters"]["d2"];
    assert!(p["value"].is_f64() && p["initial"].is_f64() && p["identified"] == true && p["std_error"].is_f64());
    assert!(v["parameters"]["alpha0"]["std_error"].is_null());
    let h = &v["history"][0];
    for key in ["iteration", "rms_mm", "vaf_percent", "step_norm", "condition_number"] {
        assert!(h.get(key).is_some(), "history lacks {key}");
    }
    assert!(!json.contains("NaN") && !json.contains("inf"));
    let corr = &v["correlation"];
    assert_eq!(corr["parameters"].as_array().unwrap().len(), 9);
    assert!((corr["matrix"][0][0].as_f64().unwrap() - 1.0).abs() < 1e-12);
}

#[test]
fn montecarlo_from_80_percent_error_converges_every_time() {
    let opts = MonteCarloOptions { trials: 200, init_error: 0.8, ..MonteCarloOptions::default() };
    let mc = montecarlo(&Model::index_finger(), &Model::index_finger_truth(), &opts, &|| {});
    assert_eq!(mc.trials, 200);
    assert_eq!(mc.converged, 200, "converged {} of 200", mc.converged);
    let it = mc.mean_iterations.unwrap();
    assert!(it > 1.0 && it <= 20.0);
    // Section 3.6: errors of less than 0.036 rad for angles, about 0.5 mm for lengths.
    assert!(mc.parameters["theta0"].mean_abs_error.unwrap() < 0.036);
    assert!(mc.parameters["d3"].mean_abs_error.unwrap() < 1.0);
    assert!(mc.not_converged.is_empty(), "{:?}", mc.not_converged);
    // The distributions: each histogram holds every converged trial, the
    // iteration counts every trial.
    for name in &mc.order {
        let h = mc.parameters[name].histogram.as_ref().unwrap();
        assert_eq!(h.counts.len(), fingercal::sim::HISTOGRAM_BINS);
        assert_eq!(h.counts.iter().sum::<usize>(), mc.converged, "{name}");
        assert!(h.lo < h.hi);
    }
    assert_eq!(mc.iterations_histogram.values().sum::<usize>(), 200);
    let mean_from_histogram = mc.iterations_histogram.iter().map(|(k, n)| (*k * *n) as f64).sum::<f64>() / 200.0;
    assert!((mean_from_histogram - it).abs() < 1e-12);
    assert_eq!(mc.raw.as_ref().unwrap().len(), 200);
}

#[test]
fn a_chunked_monte_carlo_run_is_the_one_shot_run() {
    use fingercal::sim::MonteCarloRun;
    let opts = MonteCarloOptions { trials: 37, poses: 200, ..MonteCarloOptions::default() };
    let (model, truth) = (Model::index_finger(), Model::index_finger_truth());
    let whole = montecarlo(&model, &truth, &opts, &|| {});
    let mut run = MonteCarloRun::new(&model, &truth, opts).unwrap();
    let mut chunks = 0;
    while !run.run_chunk(5) {
        chunks += 1;
        assert_eq!(run.done(), 5 * chunks);
    }
    assert_eq!(chunks, 7);
    let mut summary = run.summary();
    assert_eq!(summary.trials, 37);
    summary.raw = whole.raw.clone();
    assert_eq!(summary, whole);
    // The calibrations' own standard errors, beside the spread they really have:
    // with the paper's glove noise they do not match (README, issue 9).
    for name in &whole.order {
        let p = &whole.parameters[name];
        assert!(p.mean_reported_std_error.unwrap() > 0.0 && p.std_error.unwrap() > 0.0, "{name}");
    }
    assert!(MonteCarloRun::new(&model, &truth, MonteCarloOptions { trials: 0, ..opts }).is_err());
}

#[test]
fn gauss_newton_from_a_wild_start_never_yields_nan() {
    let model = Model::index_finger();
    let trial = common::curl_trial(Noise::PAPER, 1);
    let mut init = model.nominal();
    init[model.parameter_index("s1").unwrap()] = 1e9;
    init[model.parameter_index("alpha1").unwrap()] = 40.0;
    let mut c =
        Calibration::with_initial(model, trial, Options { method: Method::GaussNewton, ..Options::default() }, init)
            .unwrap();
    let reason = c.solve();
    assert!(c.parameters().iter().all(|v| v.is_finite()), "{reason:?}");
    assert!(c.fit().rms_mm.is_finite());
    assert!(!Report::new(&c).to_json().contains("NaN"));
}
