//! The app's derived data follows the calibration: it is recomputed whenever
//! its inputs change and never shows a stale spectrum or reduction log.

use fingercal::app::AppState;
use fingercal::calibration::{Options, Scaling};
use fingercal::kinematics::Model;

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

#[test]
fn options_json_sets_loss_and_holdout_and_refuses_bad_values_whole() {
    use fingercal::calibration::{Loss, PoseSet};
    let mut s = AppState::new();
    s.set_options_json(r#"{"loss":"huber","holdout":0.3,"seed":5}"#).unwrap();
    assert_eq!(s.cal.options().loss, Loss::Huber);
    assert_eq!(s.cal.holdout().unwrap().seed, 5);
    assert_eq!(s.cal.poses_in(PoseSet::Test).len(), 150);
    s.run_to_end();
    assert!(s.cal.converged());
    let r = s.cal.residuals();
    assert!(r.test.unwrap().rms_mm.unwrap() > 3.0 && r.train.rms_mm.unwrap() > 3.0);
    let report: serde_json::Value = serde_json::from_str(&s.report_json()).unwrap();
    assert_eq!(report["loss"], "huber");
    assert_eq!(report["validation"]["test_poses"].as_array().unwrap().len(), 150);
    let before = (*s.cal.options(), s.cal.holdout(), s.cal.parameters().to_vec());
    for (bad, says) in [
        (r#"{"loss":"tukey"}"#, "`loss` must be linear, huber or cauchy, not `tukey`"),
        (r#"{"holdout":0.95}"#, "(0, 0.9]"),
        (r#"{"loss":"cauchy","loss_scale":-1}"#, "loss_scale"),
        (r#"{"colour":"red"}"#, "unknown key `colour`"),
        ("[1]", "expected an object"),
        ("{", "options JSON"),
    ] {
        let e = s.set_options_json(bad).unwrap_err();
        assert!(e.contains(says), "{bad}: {e}");
        assert_eq!((*s.cal.options(), s.cal.holdout(), s.cal.parameters().to_vec()), before, "{bad} changed the state");
    }
    s.set_options_json(r#"{"holdout":null,"loss":"linear"}"#).unwrap();
    assert_eq!(s.cal.holdout(), None);
    assert_eq!(s.cal.fit_poses(), 500);
}

#[test]
fn excluding_a_pose_refits_at_once_and_compare_follows_the_options() {
    let mut s = AppState::new();
    s.run_to_end();
    let worst = s.cal.residuals().worst(1)[0];
    let rms = s.cal.fit().rms_mm;
    s.set_excluded(worst, true);
    assert!(s.cal.converged(), "refitted at once");
    assert!(s.cal.fit().rms_mm < rms, "without its worst pose the fit is closer");
    assert_eq!(s.cal.fit_poses(), 499);
    s.compare_with_sample(1).unwrap();
    let c = s.comparison().unwrap();
    assert_eq!(c.b.trial, "trial2.csv");
    assert_eq!(c.parameters.len(), 9);
    assert!(s.compare.as_ref().unwrap().cal.converged());
    // Another scaling: the compared trial is solved again with it.
    s.set_options(fingercal::calibration::Options { scaling: Scaling::Column, ..*s.cal.options() });
    s.refresh_compare();
    assert_eq!(s.compare.as_ref().unwrap().cal.options().scaling, Scaling::Column);
    assert!(s.compare.as_ref().unwrap().cal.converged());
    // A bad second trial keeps the comparison and shows the error.
    let e = s.compare_with(b"t,theta2\n0,1\n", "bad.csv", "bad").unwrap_err();
    assert!(e.contains("bad.csv"), "{e}");
    assert_eq!(s.comparison().unwrap().b.trial, "trial2.csv");
    // The residuals export is the engine's file.
    assert_eq!(s.residuals_csv().lines().count(), 501);
}

#[test]
fn select_poses_then_calibrate_on_the_selection() {
    use fingercal::calibration::PoseSet;
    let mut s = AppState::new();
    s.select.k = 30;
    s.select_poses();
    let sel = s.pose_selection().expect("a selection").clone();
    assert_eq!(sel.poses.len(), 30);
    assert!(sel.value.unwrap() > sel.random_median.unwrap());
    // Fig. 7's curve of selected sets: from K = 3 up, each at least the first-K-poses value.
    let by_k = &s.pose_selection_state().unwrap().by_k;
    assert_eq!(by_k[0].0, 3);
    assert!(by_k.len() >= 5 && by_k.iter().all(|(_, v)| v.is_some()), "{by_k:?}");
    s.calibrate_on_selection();
    assert!(s.cal.converged());
    assert_eq!(s.cal.poses_in(PoseSet::Train), sel.poses);
    let json: serde_json::Value = serde_json::from_str(&s.selection_json()).unwrap();
    assert_eq!(json["poses"].as_array().unwrap().len(), 30);
    assert_eq!(fingercal::io::parse_selection(&s.selection_json(), "sel.json", 500).unwrap(), sel.poses);
    // A new problem makes the selection stale: it is no longer shown.
    let ident = s.cal.identified().to_vec();
    s.set_problem(s.cal.initial_parameters().to_vec(), ident[..8].to_vec());
    assert!(s.pose_selection().is_none());
    // K below 3K >= L is refused with a message.
    s.select.k = 1;
    s.select_poses();
    assert!(s.error.as_deref().unwrap_or("").contains("cannot select 1 poses"), "{:?}", s.error);
}

#[test]
fn simulate_has_the_cli_options_and_keeps_the_edited_initial_values() {
    use fingercal::app::SimulatedMotion;
    let mut s = AppState::new();
    // Edit one initial value, then simulate with abduction, outliers and another truth.
    let mut initial = s.cal.initial_parameters().to_vec();
    let d3 = s.model().parameter_index("d3").unwrap();
    initial[d3] = 41.0;
    s.set_problem(initial.clone(), s.cal.identified().to_vec());
    s.simulate.motion = SimulatedMotion::CurlWithAbduction;
    s.simulate.poses = 300;
    s.simulate.rate_hz = 50.0;
    s.simulate.outliers = 0.1;
    s.simulate.noise = fingercal::sim::Noise { angle_rad: 0.005, position_mm: 0.3 };
    s.simulate.truth[d3] = 45.5;
    s.simulate();
    assert_eq!(s.error, None);
    assert_eq!(s.trial().len(), 300);
    assert!((s.trial().time[1] - 0.02).abs() < 1e-12);
    assert_eq!(s.cal.initial_parameters()[d3], 41.0, "the edited initial value stays");
    assert!(s.trial().inputs.chunks(4).any(|q| q[0].abs() > 0.1), "the base sensor swings");
    assert!(s.loaded.label.contains("30 outliers"), "{}", s.loaded.label);
    s.set_options_json(r#"{"loss":"huber"}"#).unwrap();
    s.run_to_end();
    assert!(s.cal.converged());
    // The fit finds the edited truth, and flags the 30 displaced poses.
    assert!((s.cal.parameters()[d3] - 45.5).abs() < 0.5, "d3 = {}", s.cal.parameters()[d3]);
    assert!(s.cal.residuals().outliers().len() >= 30);
}

#[test]
fn monte_carlo_in_the_app_runs_cancels_and_reports_distributions() {
    let mut s = AppState::new();
    s.start_montecarlo_json(r#"{"trials": 24, "poses": 200, "seed": 3}"#).unwrap();
    assert!(s.montecarlo.running());
    s.montecarlo.run_blocking();
    let v: serde_json::Value = serde_json::from_str(&s.montecarlo_json()).unwrap();
    assert_eq!(v["running"], false);
    assert_eq!(v["cancelled"], false);
    let r = &v["result"];
    assert_eq!(r["trials"], 24);
    assert_eq!(r["converged"], 24);
    let counts: u64 =
        r["parameters"]["d3"]["histogram"]["counts"].as_array().unwrap().iter().map(|c| c.as_u64().unwrap()).sum();
    assert_eq!(counts, 24);
    // A big run, cancelled at once, keeps what it did.
    s.start_montecarlo_json(r#"{"trials": 5000, "poses": 500}"#).unwrap();
    s.montecarlo.cancel();
    assert!(!s.montecarlo.running());
    let (mc, _, cancelled) = s.montecarlo.result.as_ref().unwrap();
    assert!(*cancelled && mc.trials < 5000);
    // Bad settings: a clear message, nothing started.
    for (bad, says) in [
        (r#"{"trials": 0}"#, "`trials` must be a whole number from 1"),
        (r#"{"poses": 2}"#, "too few"),
        (r#"{"trials": 100000, "poses": 100000}"#, "MAX_MONTECARLO_POSES"),
        (r#"{"colour": 1}"#, "unknown key"),
    ] {
        let e = s.start_montecarlo_json(bad).unwrap_err();
        assert!(e.contains(says), "{bad}: {e}");
        assert!(!s.montecarlo.running());
    }
}

#[test]
fn another_model_loads_in_the_app_and_a_bad_one_changes_nothing() {
    let mut s = AppState::new();
    let arm = fingercal::samples::SAMPLES.iter().position(|x| x.file == "planar_arm_trial.csv").unwrap();
    s.load_sample(arm);
    assert_eq!(s.error, None);
    assert_eq!(s.model().name(), "3-link planar robot arm");
    assert_eq!(s.trial().input_names, ["q1", "q2", "q3"]);
    assert_eq!(s.derived().planar_parameters.len(), 12);
    s.run_to_end();
    assert!(s.cal.converged());
    assert_eq!(s.simulate.truth, s.model().nominal(), "the simulate panel follows the model");
    // A finger trial does not fit the arm: refused by its missing columns, the arm stays.
    let e = s.load_trial(fingercal::samples::SAMPLES[0].text.as_bytes(), "trial1.csv").unwrap_err();
    assert!(e.contains("q1"), "{e}");
    assert_eq!(s.model().name(), "3-link planar robot arm");
    // A broken model file: the message names it; nothing changes.
    let e = s.load_model(b"{\"name\": \"x\", \"links\": [}", "broken.json").unwrap_err();
    assert!(e.contains("broken.json:1:"), "{e}");
    assert!(s.cal.converged());
    // Back to the finger sample: the index finger model returns.
    s.load_sample(1);
    assert_eq!(s.model().name(), Model::index_finger().name());
    assert_eq!(s.trial().len(), 500);
    // A model dropped on the app (load_file sees `links`) with no fitting trial: one is simulated.
    s.load_file(fingercal::samples::PLANAR_ARM_MODEL.as_bytes(), "planar_arm.json").unwrap();
    assert_eq!(s.model().name(), "3-link planar robot arm");
    assert!(s.loaded.label.contains("simulated for"), "{}", s.loaded.label);
    s.run_to_end();
    assert!(s.cal.converged());
}

/// The app and `fingercal select` write the same selection file (one writer,
/// `io::SelectionFile`): the same poses, values, scaling and seed.
#[test]
fn the_app_writes_the_selection_file_the_cli_writes() {
    let mut s = AppState::new();
    s.select.k = 30;
    s.select_poses();
    let app: serde_json::Value = serde_json::from_str(&s.selection_json()).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_fingercal"))
        .args(["select", "assets/trial1.csv", "--poses", "30", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cli: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (mut app, mut cli) = (app.as_object().unwrap().clone(), cli.as_object().unwrap().clone());
    assert_eq!(app.remove("seed"), Some(serde_json::json!(1)));
    // The trial is named as each was given it: the sample's file, the path.
    assert!(cli.remove("trial").unwrap().as_str().unwrap().ends_with(app.remove("trial").unwrap().as_str().unwrap()));
    cli.remove("seed");
    assert_eq!(app, cli);
}

/// The noise model and the estimator through the JS API: every key checked,
/// a bad one changes nothing; the noise model set survives loading another
/// trial; the lesson's live numbers come from both estimators' fits.
#[test]
fn errors_in_variables_through_the_api_and_across_loads() {
    let mut s = AppState::new();
    s.set_options_json(r#"{"estimator": "eiv", "input_noise": {"theta2": 0.03, "theta3": 0.03, "theta4": 0.02}}"#)
        .unwrap();
    assert_eq!(s.cal.options().estimator, fingercal::calibration::Estimator::ErrorsInVariables);
    let noise = s.cal.given_noise_model().cloned().unwrap();
    assert_eq!(noise.input_rad, vec![0.0, 0.03, 0.03, 0.02]);
    for bad in [
        r#"{"input_noise": -1}"#,
        r#"{"input_noise": {"theta9": 0.1}}"#,
        r#"{"input_noise": "x"}"#,
        r#"{"position_noise": 0}"#,
        r#"{"estimator": "ml"}"#,
        r#"{"holdout": 0.3, "holdout_by": "sideways"}"#,
        r#"{"std_errors": "bootstrap"}"#,
    ] {
        let e = s.set_options_json(bad).unwrap_err();
        assert!(e.starts_with("options JSON:"), "{bad}: {e}");
        assert_eq!(s.cal.given_noise_model(), Some(&noise), "{bad} changed the noise model");
        assert_eq!(s.cal.options().estimator, fingercal::calibration::Estimator::ErrorsInVariables);
    }
    s.load_sample(1);
    assert_eq!(s.cal.given_noise_model(), Some(&noise), "the noise model survives a new trial");
    s.run_to_end();
    assert!(s.cal.converged() && s.cal.corrected_inputs().is_some());
    let text = fingercal::app::lesson_live(&s, "Live: {estimators}");
    assert!(text.contains("least squares") && text.contains("errors in variables") && !text.contains('{'), "{text}");
    assert_eq!(fingercal::app::lesson_live(&s, "no placeholder"), "no placeholder");
    s.set_options_json(r#"{"noise_model": null, "estimator": "ls", "std_errors": "sandwich"}"#).unwrap();
    assert!(s.cal.given_noise_model().is_none() && s.cal.noise_model().is_none());
    assert_eq!(s.cal.statistics().std_errors_kind, fingercal::calibration::StdErrors::Sandwich);
}

/// *Glove sensors as parameters* (File menu): the trial stays, the six
/// sensor parameters join the table identified, a simulated truth gains
/// gain 1 and offset 0, and off restores the model as it was.
#[test]
fn glove_sensors_as_parameters_turn_on_and_off_and_keep_the_trial() {
    let mut s = AppState::new();
    let trial = s.trial().clone();
    let names = s.model().all_parameter_names();
    assert!(!s.sensor_parameters_on());
    s.set_sensor_parameters(true).unwrap();
    assert!(s.sensor_parameters_on());
    assert_eq!(s.trial().inputs, trial.inputs);
    assert_eq!(s.model().n_parameters(), names.len() + 6);
    let gain = s.model().parameter_index("gain_theta3").unwrap();
    assert!(s.cal.identified().contains(&gain));
    if let Some(t) = s.truth() {
        assert_eq!(t[gain], 1.0);
    }
    // A planar curl leaves offset_theta2 rank deficient with theta0.
    s.cal.run(50);
    assert!(s.cal.statistics().rank < s.cal.identified().len());
    s.set_sensor_parameters(false).unwrap();
    assert!(!s.sensor_parameters_on());
    assert_eq!(s.model().all_parameter_names(), names);
    assert_eq!(s.trial().inputs, trial.inputs);
}

/// The lesson's `{glove_noise_rms}` is the engine's noise floor of the
/// trial on screen under the paper's noise, and follows the trial.
#[test]
fn the_lessons_noise_placeholder_is_the_engines_floor() {
    use fingercal::calibration::{noise_floor_mm, NoiseModel};
    let mut s = AppState::new();
    for sample in [0, 1] {
        s.load_sample(sample);
        s.run_to_end();
        let floor = noise_floor_mm(&s.cal, &NoiseModel::paper(s.model())).unwrap();
        let text = fingercal::app::lesson_live(&s, "allows an RMS of {glove_noise_rms} mm");
        assert_eq!(text, format!("allows an RMS of {floor:.2} mm"));
        // The fit reaches about that floor, which is what the lesson says.
        assert!((s.cal.fit().rms_mm / floor - 1.0).abs() < 0.2, "{} vs {floor}", s.cal.fit().rms_mm);
    }
}
