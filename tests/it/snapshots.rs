//! Headless screenshots of the whole app (egui_kittest + wgpu on lavapipe),
//! compared with the references in tests/snapshots/. `UPDATE_SNAPSHOTS=1`
//! rewrites them; a failure writes a .diff.png next to the reference.

use egui_kittest::kittest::Queryable;
use fingercal::app::{harness, FingercalApp};

const SIZE: (u32, u32) = (1280, 800);

/// The app at `size` in the dark or light theme, three frames in.
pub(crate) fn app_at(size: (u32, u32), dark: bool) -> egui_kittest::Harness<'static, FingercalApp> {
    // A runtime directory for the GPU stack when the test run has none; set
    // once, since setting the environment races with every thread reading it.
    static RUNTIME_DIR: std::sync::Once = std::sync::Once::new();
    RUNTIME_DIR.call_once(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
        }
    });
    let mut h = harness(size, dark).unwrap_or_else(|e| panic!("{e}"));
    h.run_steps(3);
    h
}

fn app() -> egui_kittest::Harness<'static, FingercalApp> {
    app_at(SIZE, true)
}

fn plots_region(img: &image::RgbaImage) -> Vec<u8> {
    // The plot grid sits below y = 500 to the right of the side panel.
    let mut out = Vec::new();
    for y in 520..img.height() {
        for x in 440..img.width() {
            out.extend_from_slice(&img.get_pixel(x, y).0);
        }
    }
    out
}

#[test]
fn snapshot_before_any_step() {
    let mut h = app();
    assert_eq!(h.state().state.cal.iterations(), 0);
    h.snapshot("01_initial");
}

#[test]
fn snapshot_after_one_step_and_plots_change() {
    let mut h = app();
    let before = h.render().expect("render");
    h.key_press(egui::Key::Space);
    h.run_steps(3);
    assert_eq!(h.state().state.cal.iterations(), 1, "Space takes one step");
    let after = h.render().expect("render");
    assert_ne!(plots_region(&before), plots_region(&after), "the plots must change with a step");
    h.snapshot("02_one_step");
}

#[test]
fn snapshot_converged_after_run() {
    let mut h = app();
    h.get_by_label("Run").click();
    // Run animates one step per frame.
    for _ in 0..60 {
        h.step();
        if !h.state().state.running {
            break;
        }
    }
    let cal = &h.state().state.cal;
    assert!(cal.converged(), "{:?}", cal.stop_reason());
    assert!(cal.fit().vaf_percent.unwrap() > 99.0);
    h.run_steps(3);
    h.snapshot("03_converged");
}

#[test]
fn snapshot_reduced_model_with_singular_values() {
    let mut h = app();
    h.get_by_label("Reduce model").click();
    h.run_steps(3);
    assert_eq!(h.state().state.cal.identified().len(), 11, "one row per click");
    h.get_by_label("All").click();
    h.run_steps(3);
    let s = &h.state().state;
    let r = s.reduction().expect("reduction log");
    let removed: Vec<&str> = r.steps.iter().map(|s| s.removed.as_str()).collect();
    assert_eq!(removed, ["m", "a0", "alpha0"]);
    assert_eq!(s.cal.identified().len(), 9);
    h.snapshot("04_reduced_singular_values");
}

#[test]
fn snapshot_error_after_bad_file() {
    let mut h = app();
    h.state_mut().state.step();
    let before = h.state().state.cal.parameters().to_vec();
    let err = h.state_mut().load_trial(b"t,theta2,theta3,theta4,x,y,z\n0,0.1,abc,0.1,1,2,3\n", "bad.csv");
    assert!(err.unwrap_err().contains("bad.csv:2:"));
    h.run_steps(3);
    assert_eq!(h.state().state.cal.parameters(), &before[..], "the calibration is kept");
    assert_eq!(h.state().state.cal.iterations(), 1);
    h.snapshot("05_bad_file_error");
}

/// A 500-pose trial with 6 % of its tracker points displaced by 20-60 mm
/// (glove noise 0.01 rad), as CSV.
fn trial_with_outliers() -> (String, Vec<usize>) {
    use fingercal::kinematics::Model;
    let model = Model::index_finger();
    let inputs = fingercal::sim::curl_inputs(&model, &fingercal::sim::CurlOptions::default());
    let noise = fingercal::sim::Noise { angle_rad: 0.01, position_mm: 0.5 };
    let mut trial = fingercal::sim::simulate(&model, &Model::index_finger_truth(), &inputs, 25.0, noise, 7);
    // Every 17th pose, pushed alternately along +-x, +-y and +-z by 20-60 mm.
    let moved: Vec<usize> = (0..trial.len()).filter(|p| p % 17 == 5).collect();
    for (k, &p) in moved.iter().enumerate() {
        let mut d = nalgebra::Vector3::zeros();
        d[k % 3] = if k % 2 == 0 { 1.0 } else { -1.0 };
        trial.measured[p] += d * (20.0 + (k * 13 % 41) as f64);
    }
    (trial.to_csv("tracker points displaced for the outlier snapshot"), moved)
}

pub(crate) fn click(h: &mut egui_kittest::Harness<'static, FingercalApp>, at: egui::Pos2) {
    h.hover_at(at);
    h.run_steps(1);
    h.drag_at(at);
    h.run_steps(1);
    h.drop_at(at);
    h.run_steps(3);
}

/// Opens the collapsed "Is the fit good?" section by clicking its header.
fn open_fit_check(h: &mut egui_kittest::Harness<'static, FingercalApp>) {
    let r = h.state().state.layout.get("fit_check_header").expect("the header is drawn");
    click(h, egui::pos2(r.x + 30.0, r.y + r.h / 2.0));
    assert!(h.state().state.layout.get("worst_pose_0").is_some(), "the section opened");
}

pub(crate) fn converge(h: &mut egui_kittest::Harness<'static, FingercalApp>) {
    h.state_mut().state.run_to_end();
    assert!(h.state().state.cal.converged(), "{:?}", h.state().state.cal.stop_reason());
    h.run_steps(3);
}

#[test]
fn snapshot_outliers_drawn_under_a_huber_fit() {
    let mut h = app();
    let (csv, moved) = trial_with_outliers();
    h.state_mut().load_trial(csv.as_bytes(), "outliers.csv").unwrap();
    h.state_mut().state.set_options_json(r#"{"loss":"huber"}"#).unwrap();
    converge(&mut h);
    open_fit_check(&mut h);
    let s = &h.state().state;
    let outliers = s.cal.residuals().outliers();
    assert!(moved.iter().all(|p| outliers.contains(p)), "every displaced pose is flagged: {outliers:?}");
    // Clicking the worst pose in the list moves the timeline to it.
    let worst = s.cal.residuals().worst(1)[0];
    let r = s.layout.get("worst_pose_0").expect("the worst-poses list is drawn");
    click(&mut h, egui::pos2(r.x + 20.0, r.y + r.h / 2.0));
    assert_eq!(h.state().state.playback.pose, worst);
    // A click on the 3D trace selects the pose drawn there.
    let view = h.state().state.layout.get("finger_view").unwrap();
    let rect = egui::Rect::from_min_size(egui::pos2(view.x, view.y), egui::vec2(view.w, view.h));
    let target = moved[3];
    let at = h.state().view.screen_position(&h.state().state, rect, target).unwrap();
    click(&mut h, at);
    let picked = h.state().state.playback.pose;
    let d = h.state().view.screen_position(&h.state().state, rect, picked).unwrap().distance(at);
    assert!(picked != worst && d < 1.0, "picked pose {picked} drawn {d} px from the click");
    // A click in Fig. 10 selects the pose nearest in time.
    let errors_plot = h.state().state.layout.get("errors").expect("Fig. 10 is drawn");
    let (x0, w) = (errors_plot.x, errors_plot.w);
    click(&mut h, egui::pos2(x0 + 0.5 * w, errors_plot.y + 0.5 * errors_plot.h));
    let t = h.state().state.trial().time[h.state().state.playback.pose];
    assert!(t > 5.0 && t < 15.0, "a click mid-plot selects a pose mid-trial: t = {t}");
    click(&mut h, egui::pos2(r.x + 20.0, r.y + r.h / 2.0));
    h.snapshot("06_outliers_huber");
}

#[test]
fn snapshot_compare_with_trial_two() {
    let mut h = app();
    converge(&mut h);
    h.state_mut().state.compare_with_sample(1).unwrap();
    h.run_steps(3);
    let s = &h.state().state;
    assert!(s.layout.get("compare_window").is_some(), "the comparison window is open");
    let c = s.comparison().unwrap();
    assert_eq!(c.parameters.len(), 9);
    h.snapshot("07_compare_trials");
}

#[test]
fn snapshot_holdout_colours() {
    let mut h = app();
    h.state_mut().state.set_options_json(r#"{"holdout":0.3,"seed":2}"#).unwrap();
    converge(&mut h);
    open_fit_check(&mut h);
    let r = h.state().state.cal.residuals();
    assert_eq!(r.test.unwrap().poses, 150);
    h.snapshot("08_holdout");
}

#[test]
fn snapshot_pose_selection_highlighted() {
    let mut h = app();
    let r = h.state().state.layout.get("select_header").expect("the select header is drawn");
    click(&mut h, egui::pos2(r.x + 30.0, r.y + r.h / 2.0));
    let b = h.state().state.layout.get("select_poses").expect("the Select poses button");
    click(&mut h, egui::pos2(b.x + b.w / 2.0, b.y + b.h / 2.0));
    let s = &h.state().state;
    let sel = s.pose_selection().expect("the button selects");
    assert_eq!(sel.poses.len(), 30);
    h.snapshot("09_pose_selection");
}

#[test]
fn snapshot_monte_carlo_after_a_small_seeded_run() {
    let mut h = app();
    let r = h.state().state.layout.get("mc_open").expect("the Monte Carlo button");
    click(&mut h, egui::pos2(r.x + r.w / 2.0, r.y + r.h / 2.0));
    assert!(h.state().state.montecarlo.open);
    {
        let s = &mut h.state_mut().state;
        s.start_montecarlo_json(r#"{"trials": 40, "poses": 200, "seed": 5}"#).unwrap();
        s.montecarlo.run_blocking();
        // The wall time differs from run to run: fix it for the picture.
        s.montecarlo.result.as_mut().unwrap().1 = 0.25;
    }
    h.run_steps(4);
    let (mc, _, _) = h.state().state.montecarlo.result.as_ref().unwrap();
    assert_eq!(mc.trials, 40);
    assert!(h.state().state.layout.get("montecarlo_window").is_some());
    h.snapshot("10_monte_carlo");
}

#[test]
fn snapshot_second_model_in_the_finger_view() {
    let mut h = app();
    let arm = fingercal::samples::SAMPLES.iter().position(|x| x.file == "planar_arm_trial.csv").unwrap();
    h.state_mut().state.load_sample(arm);
    converge(&mut h);
    let s = &h.state().state;
    assert_eq!(s.model().name(), "3-link planar robot arm");
    assert!(s.cal.fit().rms_mm < 2.0);
    h.snapshot("11_planar_arm");
}

#[test]
fn snapshot_plot_readout_and_pan_leave_the_layout_alone() {
    let mut h = app();
    converge(&mut h);
    let before = h.state().state.layout.clone();
    let pose = h.state().state.playback.pose;
    // Drag inside Fig. 10: the plot pans; no pose is selected, no panel moves.
    let e = before.get("errors").expect("Fig. 10");
    let (a, b) = (egui::pos2(e.x + 0.5 * e.w, e.y + 0.5 * e.h), egui::pos2(e.x + 0.3 * e.w, e.y + 0.6 * e.h));
    h.hover_at(a);
    h.run_steps(1);
    h.drag_at(a);
    for k in 1..=6 {
        h.hover_at(a + (b - a) * (k as f32 / 6.0));
        h.run_steps(1);
    }
    h.drop_at(b);
    h.run_steps(3);
    assert_eq!(h.state().state.playback.pose, pose, "a drag pans, it does not select");
    for name in ["errors", "finger_view", "endpoint"] {
        assert_eq!(h.state().state.layout.get(name), before.get(name), "{name} moved");
    }
    // The readout under the cursor in Fig. 10 (the panned view).
    let c = h.state().state.layout.get("errors").unwrap();
    h.hover_at(egui::pos2(c.x + 0.7 * c.w, c.y + 0.4 * c.h));
    h.run_steps(3);
    h.snapshot("12_plot_readout");
}

pub(crate) fn click_named(h: &mut egui_kittest::Harness<'static, FingercalApp>, name: &str) {
    let r = h.state().state.layout.get(name).unwrap_or_else(|| panic!("{name} is not drawn"));
    click(h, egui::pos2(r.x + r.w / 2.0, r.y + r.h / 2.0));
}

/// Skips the open lesson step's questions with the panel's Skip button,
/// as a student who reads on does: the step's text and *Try it* follow.
pub(crate) fn skip_questions(h: &mut egui_kittest::Harness<'static, FingercalApp>) {
    while h.state().teaching.lesson_question().is_some() {
        click_named(h, "lesson_skip");
    }
}

/// Holds the explorer's swing at its peak, so that the shot is the same on every run.
pub(crate) fn hold_at_peak(h: &mut egui_kittest::Harness<'static, FingercalApp>) {
    let e = &mut h.state_mut().state.explorer;
    e.paused = true;
    e.phase = std::f64::consts::FRAC_PI_2;
    h.run_steps(3);
}

#[test]
fn snapshot_explorer_on_a_null_vector_opened_from_table_2() {
    use fingercal::app::SvSet;
    let mut h = app();
    // A click on sigma_10 in the Table 2 plot opens the explorer on it.
    click_named(&mut h, "sv_planar_10");
    assert_eq!(h.state().state.explorer.selected, Some((SvSet::Planar, 9)));
    let e: serde_json::Value = serde_json::from_str(&h.state().state.explorer_json()).unwrap();
    assert_eq!(e["selected"]["numerically_zero"], true);
    assert!(e["selected"]["joints_max_mm"].as_f64().unwrap() > 5.0);
    assert!(e["selected"]["trace_rms_mm"].as_f64().unwrap() < 1e-6);
    // The explorer sits beside the finger view; the view keeps a usable size.
    let view = h.state().state.layout.get("finger_view").unwrap();
    let panel = h.state().state.layout.get("explorer").unwrap();
    assert!(panel.x >= view.x + view.w - 1.0 && view.w > 400.0 && view.h > 300.0, "{view:?} {panel:?}");
    // Its pause button stops the animation.
    click_named(&mut h, "sv_pause");
    assert!(h.state().state.explorer.paused);
    hold_at_peak(&mut h);
    h.snapshot("13_explorer_null_vector");
}

#[test]
fn snapshot_lesson_step_four_after_try_it() {
    let mut h = app();
    click_named(&mut h, "lesson_open");
    assert_eq!(h.state().teaching.step, Some(0));
    let svd = fingercal::app::Lesson::builtin().steps.iter().position(|s| s.title == "SVD and rank").unwrap();
    for _ in 0..svd {
        skip_questions(&mut h);
        click_named(&mut h, "lesson_next");
    }
    assert_eq!(h.state().teaching.step, Some(svd), "SVD and rank");
    // The question first, its text and Try it hidden; Next and Try it locked.
    assert!(h.state().state.layout.get("lesson_try").is_none());
    h.snapshot("36_lesson_question");
    click_named(&mut h, "lesson_next");
    assert_eq!(h.state().teaching.step, Some(svd), "Next waits for the answer");
    // The right answer, typed and committed with the mouse.
    let right = h.state().teaching.solve_lesson_json().unwrap();
    click_named(&mut h, "exercise_number");
    h.state_mut().teaching.exercises.draft.number = right;
    h.run_steps(2);
    click_named(&mut h, "lesson_commit");
    assert!(h.state().teaching.explanation_shown());
    assert_eq!(h.state().teaching.exercises.records["planar-zero-sv"].tries, 1);
    click_named(&mut h, "lesson_try");
    assert_eq!(h.state().state.explorer.selected, Some((fingercal::app::SvSet::Planar, 9)));
    // The step's views are outlined where they are drawn; Back goes back.
    hold_at_peak(&mut h);
    h.snapshot("14_lesson_step");
    click_named(&mut h, "lesson_back");
    assert_eq!(h.state().teaching.step, Some(svd - 1));
}

#[test]
fn snapshot_light_theme_converged() {
    let mut h = app_at(SIZE, false);
    converge(&mut h);
    assert!(!h.state().ctx.global_style().visuals.dark_mode);
    h.snapshot("15_light_theme");
}

/// Nothing is cut off: the finger view and all six plots are on a screen
/// of `(w, h)` points, and none is too small to read.
pub(crate) fn views_on_screen(h: &egui_kittest::Harness<'static, FingercalApp>, (w, ht): (f32, f32)) {
    let l = &h.state().state.layout;
    for name in ["finger_view", "joint_angles", "endpoint", "errors", "singular_values", "conditioning", "convergence"]
    {
        let r = l.get(name).unwrap_or_else(|| panic!("{name}"));
        assert!(r.x >= 0.0 && r.y >= 0.0 && r.x + r.w <= w + 0.5 && r.y + r.h <= ht + 0.5, "{name}: {r:?}");
        assert!(r.w > 100.0 && r.h > 60.0, "{name} is too small: {r:?}");
    }
}

#[test]
fn snapshot_small_screen_1024x600() {
    let mut h = app_at((1024, 600), true);
    converge(&mut h);
    views_on_screen(&h, (1024.0, 600.0));
    h.snapshot("16_small_screen");
}

#[test]
fn snapshot_reduction_walkthrough_first_row() {
    let mut h = app();
    click_named(&mut h, "reduce_model");
    let (r, shown) = h.state().state.reduction_walk().map(|(r, s)| (r.clone(), s)).unwrap();
    assert_eq!((shown, r.steps[0].removed.as_str()), (1, "m"));
    assert_eq!(h.state().state.cal.identified().len(), 11);
    assert!(h.state().state.layout.get("reduction_step").is_some(), "the row is explained");
    h.snapshot("17_reduction_step");
    click_named(&mut h, "reduce_back");
    assert_eq!(h.state().state.reduction_walk().unwrap().1, 0);
    assert_eq!(h.state().state.cal.identified().len(), 12);
}

#[test]
fn snapshot_ghost_comparison_of_two_methods() {
    use fingercal::calibration::{Method, Options, Scaling};
    let mut h = app();
    converge(&mut h);
    click_named(&mut h, "keep_ghost");
    assert!(h.state().state.ghost().is_some());
    {
        let s = &mut h.state_mut().state;
        s.set_options(Options { method: Method::GaussNewton, scaling: Scaling::Column, ..*s.cal.options() });
    }
    converge(&mut h);
    let s = &h.state().state;
    assert_eq!(s.ghost().unwrap().label, "Levenberg-Marquardt, extremal scaling");
    h.snapshot("18_ghost_comparison");
}

#[test]
fn snapshot_jacobian_arrows_scalings_and_trajectories() {
    let mut h = app();
    converge(&mut h);
    let d3 = h.state().state.model().parameters().iter().position(|p| p.name == "d3").unwrap();
    h.state_mut().state.jacobian.parameter = Some(d3);
    h.state_mut().state.playback.pose = 200;
    h.get_by_label("under each scaling").click();
    h.get_by_label("parameters").click();
    h.run_steps(3);
    assert!(h.state().state.layout.get("jacobian_legend").is_some(), "the arrow's legend is drawn");
    assert!(h.state().state.layout.get("singular_values_by_scaling").is_some());
    h.snapshot("19_jacobian_scalings_trajectories");
}

#[test]
fn dragging_an_initial_value_restarts_the_solver_once_on_release() {
    let mut h = app();
    converge(&mut h);
    let revision = h.state().state.cal.problem_revision();
    let before = h.state().state.cal.initial_parameters().to_vec();
    // theta0: the first row, in view at 1280 x 800 without scrolling.
    let d2 = h.state().state.model().parameters().iter().position(|p| p.name == "theta0").unwrap();
    let r = h.state().state.layout.get("initial_theta0").expect("the theta0 field is drawn");
    let a = egui::pos2(r.x + r.w / 2.0, r.y + r.h / 2.0);
    h.hover_at(a);
    h.run_steps(1);
    h.drag_at(a);
    for k in 1..=8 {
        h.hover_at(a + egui::vec2(6.0 * k as f32, 0.0));
        h.run_steps(1);
        // While dragging nothing restarts: the converged run stays.
        assert_eq!(h.state().state.cal.problem_revision(), revision, "restarted while dragging");
        assert!(h.state().state.cal.converged());
    }
    h.drop_at(a + egui::vec2(48.0, 0.0));
    h.run_steps(3);
    let s = &h.state().state;
    assert_ne!(s.cal.problem_revision(), revision, "the release applies the new value");
    assert!(s.cal.initial_parameters()[d2] > before[d2], "{} -> {}", before[d2], s.cal.initial_parameters()[d2]);
    assert_eq!(s.cal.iterations(), 0, "one restart, from the new initial value");
}

/// Errors in variables in the app: the estimator switch's fit, least
/// squares beside it in the parameter table, χ²/dof in the summary, and the
/// selected pose's corrected angles (the thin linkage and their values).
#[test]
fn snapshot_errors_in_variables_beside_least_squares() {
    // Tall enough for the whole side panel: the table and the fit check.
    let mut h = app_at((1280, 1800), true);
    h.state_mut().state.set_options_json(r#"{"estimator": "eiv"}"#).unwrap();
    converge(&mut h);
    h.state_mut().perform(fingercal::app::LessonAction::CompareEstimators);
    h.state_mut().state.montecarlo.open = false;
    h.state_mut().state.playback.pose = 120;
    open_fit_check(&mut h);
    h.run_steps(3);
    let s = &h.state().state;
    assert!(s.cal.chi2_per_dof().is_some_and(|c| (0.9..1.1).contains(&c)));
    assert!(s.layout.get("corrected_angles").is_some(), "the selected pose's corrected angles are shown");
    assert!(s.layout.get("noise_theta4").is_some(), "the noise model's fields are drawn");
    let other = s.other_estimator();
    assert_eq!(other.estimator, fingercal::calibration::Estimator::LeastSquares);
    let d2 = s.model().parameter_index("d2").unwrap();
    assert!((other.parameters[d2] - s.cal.parameters()[d2]).abs() > 0.5, "the two estimators differ in d2");
    drop(other);
    h.snapshot("21_errors_in_variables");
}

/// The Monte Carlo window after one run of each estimator on the same
/// trials: bias, spread and se / sd side by side.
#[test]
fn snapshot_monte_carlo_of_both_estimators() {
    let mut h = app();
    for estimator in ["ls", "eiv"] {
        let s = &mut h.state_mut().state;
        s.montecarlo.open = true;
        let json =
            format!(r#"{{"trials": 30, "poses": 300, "seed": 5, "init_error": 0.1, "estimator": "{estimator}"}}"#);
        s.start_montecarlo_json(&json).unwrap();
        s.montecarlo.run_blocking();
        s.montecarlo.result.as_mut().unwrap().1 = 0.25;
    }
    h.run_steps(4);
    let runs = &h.state().state.montecarlo.by_estimator;
    assert_eq!(runs.len(), 2);
    let bias = |k: usize| runs[k].1.parameters["d2"].mean_error.unwrap();
    let (ls, eiv) =
        if runs[0].0.estimator == fingercal::calibration::Estimator::LeastSquares { (0, 1) } else { (1, 0) };
    assert!(bias(ls) < -0.3 && bias(eiv).abs() < 0.3, "d2 bias: ls {} eiv {}", bias(ls), bias(eiv));
    h.snapshot("22_monte_carlo_both_estimators");
}

/// The alignment view after a TRC file and a glove log 0.37 s late were
/// dropped: both speeds before and after the offset, the cost curve with
/// its minimum at the offset, and the kept and dropped frames.
#[test]
fn snapshot_lab_alignment_view() {
    let mut h = app_at((1280, 1000), true);
    let sess = crate::lab_import::session(24.0, 7);
    let s = &mut h.state_mut().state;
    s.add_lab_file(fingercal::io::lab::LabFile::Markers, "trial.trc", crate::lab_import::trc_text(&sess).into_bytes());
    s.add_lab_file(
        fingercal::io::lab::LabFile::Glove,
        "glove.csv",
        crate::lab_import::glove_text(&sess, false).into_bytes(),
    );
    while s.advance_lab_cost() {}
    h.run_steps(4);
    let layout = &h.state().state.layout;
    for name in ["lab_window", "lab_speed_before", "lab_speed_after", "lab_cost_plot", "lab_frames", "lab_report"] {
        assert!(layout.get(name).is_some(), "{name} is drawn");
    }
    h.snapshot("23_lab_alignment");
}

/// A moving hand's recording dropped as a Qualisys TSV with its glove log:
/// the fingertip and the three hand markers proposed from the labels, the
/// hand frame's rows and residual plot, and (behind the window) the hand's
/// shape and frame drawn in the 3D view; the fit runs in the hand's frame.
#[test]
fn snapshot_lab_alignment_view_with_a_moving_hand() {
    let mut h = app_at((1280, 1200), true);
    let sess = crate::moving_hand::session(24.0, 1);
    let s = &mut h.state_mut().state;
    s.add_lab_file(fingercal::io::lab::LabFile::Markers, "hand.tsv", sess.qualisys_tsv().into_bytes());
    s.add_lab_file(fingercal::io::lab::LabFile::Glove, "glove.csv", sess.glove_csv(false).into_bytes());
    assert_eq!(s.lab.marker, "FINGERTIP");
    assert_eq!(s.lab.hand_markers, ["HAND_TOP", "HAND_LEFT", "HAND_RIGHT"]);
    assert!(s.lab.proposed);
    let r = &s.lab.imported.as_ref().expect("imported").report;
    assert!((r.offset_s - 0.43).abs() < 0.005, "{}", r.offset_s);
    assert!(r.hand.is_some());
    while s.advance_lab_cost() {}
    s.run_to_end();
    assert!(s.cal.fit().rms_mm < 2.0, "{}", s.cal.fit().rms_mm);
    h.run_steps(4);
    let layout = &h.state().state.layout;
    for name in ["lab_window", "lab_hand_markers", "lab_hand_residual", "lab_report"] {
        assert!(layout.get(name).is_some(), "{name} is drawn");
    }
    h.snapshot("35_lab_moving_hand");
}

/// The same recording with the hand markers unticked: the fit converges to
/// a wrong answer, and the status says so rather than "converged".
#[test]
fn a_fit_far_above_its_noise_floor_is_called_wrong_in_the_app() {
    let mut h = app_at((1280, 1000), true);
    let sess = crate::moving_hand::session(24.0, 1);
    let s = &mut h.state_mut().state;
    s.lab.hand_markers.clear();
    s.add_lab_file(fingercal::io::lab::LabFile::Markers, "hand.tsv", sess.qualisys_tsv().into_bytes());
    s.lab.hand_markers.clear();
    s.add_lab_file(fingercal::io::lab::LabFile::Glove, "glove.csv", sess.glove_csv(false).into_bytes());
    assert!(s.lab.imported.as_ref().unwrap().report.hand.is_none());
    s.run_to_end();
    h.run_steps(3);
    assert!(h.query_by_label_contains("but the fit is wrong: RMS").is_some(), "the status says the fit is wrong");
    // In the hand's frame the same recording fits, and the status is plain again.
    let s = &mut h.state_mut().state;
    s.lab.hand_markers = fingercal::sim::HAND_LABELS.iter().map(|l| l.to_string()).collect();
    s.import_lab().unwrap();
    s.run_to_end();
    h.run_steps(3);
    assert!(h.query_by_label_contains("but the fit is wrong").is_none());
    assert!(h.query_by_label_contains("stopped: converged").is_some());
}

/// A 100 000-pose trial: the plots drawn through each pixel column's min and
/// max, the 3D traces through 1 pose in 25, and at most 150 of its outliers
/// marked, the legend saying how many.
#[test]
fn snapshot_a_hundred_thousand_poses() {
    let mut h = app();
    let s = &mut h.state_mut().state;
    s.simulate_json(r#"{"poses": 100000, "cycles": 200, "outliers": 0.006, "seed": 3}"#).unwrap();
    s.step();
    s.step();
    h.run_steps(4);
    let s = &h.state().state;
    assert_eq!(s.trial().len(), 100_000);
    let outliers = s.cal.residuals().outlier.iter().filter(|&&o| o).count();
    assert!(outliers > 150, "{outliers} outliers, more than the marker budget");
    h.snapshot("24_hundred_thousand_poses");
}
