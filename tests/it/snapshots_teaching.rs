//! Screenshots of exercise mode and of the portrait layout, and the keys
//! that drive the lesson and the exercises.

use super::snapshots::{app_at, click_named, converge};
use fingercal::app::{ExerciseSet, FingercalApp};

fn open_exercise(app: &mut FingercalApp, k: usize) -> Result<(), String> {
    app.teaching.open_exercise_at(&mut app.state, k)
}

#[test]
fn snapshot_an_exercise_before_and_after_its_reveal() {
    let mut h = app_at((1280, 800), true);
    click_named(&mut h, "exercises_open");
    assert_eq!(h.state().teaching.exercises.open, Some(0), "the menu opens the first exercise not yet right");
    let k = ExerciseSet::builtin().position("arrow-d2").unwrap();
    open_exercise(h.state_mut(), k).unwrap();
    h.run_steps(3);
    assert!(h.state().state.jacobian.parameter.is_none(), "the arrow is hidden until the answer");
    h.snapshot("30_exercise_question");
    // The engine says which option is right; the student clicks it and presses Enter.
    let app = h.state_mut();
    let right: usize = app.teaching.solve_exercise(&mut app.state, "arrow-d2").unwrap().parse().unwrap();
    h.run_steps(2);
    click_named(&mut h, "exercise_hint");
    click_named(&mut h, &format!("exercise_option_{right}"));
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    let (s, t) = (&h.state().state, &h.state().teaching);
    assert!(t.exercises.revealed && t.exercises.outcome.as_ref().and_then(|o| o.correct) == Some(true));
    assert_eq!(s.jacobian.parameter, s.model().parameter_index("d2"), "the reveal draws d2's arrow");
    let r = &t.exercises.records["arrow-d2"];
    assert!(r.correct && r.hinted && r.tries == 1, "{r:?}");
    h.snapshot("31_exercise_revealed");
    // Right goes on to the next exercise, Escape closes.
    h.key_press(egui::Key::ArrowRight);
    h.run_steps(2);
    assert_eq!(h.state().teaching.exercises.open, Some(k + 1));
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    assert_eq!(h.state().teaching.exercises.open, None);
}

#[test]
fn the_keys_walk_the_lesson() {
    let mut h = app_at((1280, 800), true);
    click_named(&mut h, "lesson_open");
    // The right arrow waits for the step's question.
    h.key_press(egui::Key::ArrowRight);
    h.run_steps(2);
    assert_eq!(h.state().teaching.step, Some(0));
    for k in 1..=3 {
        super::snapshots::skip_questions(&mut h);
        h.key_press(egui::Key::ArrowRight);
        h.run_steps(2);
        assert_eq!(h.state().teaching.step, Some(k));
    }
    h.key_press(egui::Key::ArrowLeft);
    h.run_steps(2);
    assert_eq!(h.state().teaching.step, Some(2));
    assert_eq!(fingercal::app::Lesson::builtin().steps[2].title, "The data");
    // Enter is the step's Try it (The data plays the trial).
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
    assert!(h.state().state.playback.playing);
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    assert_eq!(h.state().teaching.step, None);
}

#[test]
fn snapshot_portrait_768x1024() {
    let mut h = app_at((768, 1024), true);
    converge(&mut h);
    super::snapshots::views_on_screen(&h, (768.0, 1024.0));
    let l = &h.state().state.layout;
    let view = l.get("finger_view").unwrap();
    assert!(view.w > 300.0 && view.h > 250.0, "the finger view keeps a usable size: {view:?}");
    h.snapshot("32_portrait_768x1024");
}

/// Every standard error of the parameter table is whole in the side panel,
/// at each of the four screen sizes (issue 27: at 768x1024 the column was
/// cut to "3.58" of 3.58e-3).
#[test]
fn the_standard_errors_are_whole_on_screen_at_every_size() {
    for size in [(768, 1024), (1024, 600), (1280, 800), (1920, 1080)] {
        let mut h = app_at(size, true);
        converge(&mut h);
        let l = &h.state().state.layout;
        let side = l.get("side_panel").unwrap();
        // The side panel's scroll bar takes the last points of its width.
        let right = side.x + side.w - 8.0;
        for name in ["std_err_header", "std_err_cells"] {
            let r = l.get(name).unwrap();
            assert!(r.w > 20.0 && r.x + r.w <= right, "{size:?}: {name} is cut: {r:?}, the panel ends at {right}");
        }
    }
}

#[test]
fn snapshot_small_screen_explorer_and_table() {
    let mut h = app_at((1024, 600), true);
    converge(&mut h);
    click_named(&mut h, "sv_planar_10");
    super::snapshots::hold_at_peak(&mut h);
    h.snapshot("33_small_screen_explorer");
}

#[test]
fn every_exercise_opens_with_its_views_drawn_and_outlined() {
    let mut h = app_at((1280, 800), true);
    for (k, e) in ExerciseSet::builtin().exercises.iter().enumerate() {
        open_exercise(h.state_mut(), k).unwrap_or_else(|err| panic!("{}: {err}", e.id));
        h.run_steps(3);
        let s = &h.state().state;
        assert_eq!(s.error, None, "{}", e.id);
        assert!(s.layout.get("exercise").is_some(), "{}: the question panel is drawn", e.id);
        // A prediction's views wait, veiled, for its first answer (a wrong one here).
        let veiled = s.layout.get("veil_plots").is_some() && s.layout.get("veil_side").is_some();
        assert_eq!(veiled, e.predicts_first(), "{}: veiled before the first answer", e.id);
        if veiled {
            let app = h.state_mut();
            let right = app.teaching.solve_exercise(&mut app.state, &e.id).unwrap();
            let wrong = match e.kind {
                fingercal::app::AnswerKind::Number => format!("{}", right.parse::<f64>().unwrap() * 3.0 + 7.0),
                _ => format!("{}", (right.parse::<usize>().unwrap() + 1) % e.options.len()),
            };
            let out = app.teaching.answer_exercise(&mut app.state, &e.id, &wrong).unwrap();
            assert!(out.contains("\"correct\":false"), "{}: {wrong} is wrong: {out}", e.id);
            h.run_steps(3);
            assert!(h.state().state.layout.get("veil_plots").is_none(), "{}: still veiled after an answer", e.id);
        }
        let s = &h.state().state;
        for v in &e.views {
            assert!(s.layout.get(v).is_some(), "{}: its view `{v}` is not drawn", e.id);
        }
    }
}

#[test]
fn clicks_in_a_plot_pick_the_poses_of_a_poses_exercise() {
    use super::snapshots::click;
    let mut h = app_at((1280, 800), true);
    let k = ExerciseSet::builtin().position("select-click").unwrap();
    open_exercise(h.state_mut(), k).unwrap();
    h.run_steps(3);
    let r = h.state().state.layout.get("joint_angles").unwrap();
    let at = |f: f32| egui::pos2(r.x + f * r.w, r.y + r.h / 2.0);
    for f in [0.25, 0.5, 0.75] {
        click(&mut h, at(f));
    }
    let picked = h.state().teaching.exercises.draft.poses.clone();
    assert_eq!(picked.len(), 3, "{picked:?}");
    assert!(picked.windows(2).all(|w| w[0] < w[1]), "poses later in time: {picked:?}");
    click(&mut h, at(0.5));
    assert_eq!(h.state().teaching.exercises.draft.poses, vec![picked[0], picked[2]], "a second click takes one out");
    // Outside exercise mode a click only selects the pose.
    let app = h.state_mut();
    app.teaching.close(&mut app.state);
    h.run_steps(2);
    click(&mut h, at(0.6));
    assert_eq!(h.state().teaching.exercises.draft.poses.len(), 2);
}

/// Opens the lesson step titled `title` and commits `answer` (the engine's
/// when `None`) through the panel's field and Commit; returns the step's index.
fn open_worked_example(
    h: &mut egui_kittest::Harness<'static, FingercalApp>,
    title: &str,
    answer: Option<&str>,
) -> usize {
    let k = fingercal::app::Lesson::builtin().steps.iter().position(|s| s.title == title).unwrap();
    let app = h.state_mut();
    app.teaching.open_lesson_step(&mut app.state, k);
    h.run_steps(2);
    let mut given = answer.map(str::to_string);
    // Each of the step's questions, the engine's answer put in its widget as a student would.
    while h.state().teaching.lesson_question().is_some() {
        let answer = given.take().unwrap_or_else(|| h.state().teaching.solve_lesson_json().unwrap());
        use fingercal::app::AnswerKind as K;
        let kind = h.state().teaching.lesson_question().map(|e| e.kind);
        let v: serde_json::Value = serde_json::from_str(&answer).unwrap_or_default();
        let draft = &mut h.state_mut().teaching.exercises.draft;
        match kind {
            Some(K::Parameters) => {
                draft.parameters = v.as_array().unwrap().iter().map(|n| n.as_str().unwrap().to_string()).collect()
            }
            Some(K::Option) => draft.option = v.as_u64().map(|k| k as usize),
            _ => draft.number = answer,
        }
        click_named(h, "lesson_commit");
    }
    assert!(h.state().teaching.explanation_shown(), "{title}: answered");
    k
}

/// Presses the step's Try it (Run to convergence) and lets the animated run end.
fn run_try_it(h: &mut egui_kittest::Harness<'static, FingercalApp>) {
    click_named(h, "lesson_try");
    for _ in 0..300 {
        if !h.state().state.running {
            break;
        }
        h.run_steps(1);
    }
    h.run_steps(2);
}

/// The worked example of VAF (issue 27): its live numbers are the engine's,
/// before and after its manipulation (Try it: Run to convergence), shot
/// both times; Table 4's spreads are `spread_from_vaf` of the paper's columns.
#[test]
fn the_vaf_worked_example_before_and_after_its_run() {
    use fingercal::app::{lesson_live, Lesson};
    use fingercal::calibration::{endpoint_spread_mm, spread_from_vaf};
    use fingercal::paper::{TABLE_4_FIT_AFTER as A, TABLE_4_FIT_BEFORE as B};
    let lesson = Lesson::builtin();
    let mut h = app_at((1280, 800), true);
    let k = open_worked_example(&mut h, "Worked example: VAF", None);
    let table = lesson_live(&h.state().state, &lesson.steps[k].paragraphs[0]);
    for (rms, vaf) in [B, A] {
        let spread = format!("{:.2} mm", spread_from_vaf(rms, vaf).unwrap());
        assert!(table.contains(&spread), "Table 4's spread {spread} is not in: {table}");
    }
    let live = |h: &egui_kittest::Harness<'static, FingercalApp>| {
        let s = &h.state().state;
        let text = lesson_live(s, &lesson.steps[k].paragraphs[1]);
        let spread = endpoint_spread_mm(&s.trial().measured).unwrap();
        let (i, n) = (s.cal.initial_fit(), s.cal.fit());
        for want in [
            format!("spread {spread:.2} mm"),
            format!("{:.2} mm RMS, leave a VAF of {:.2} %", i.rms_mm, i.vaf_percent.unwrap()),
            format!("the fit now, {:.2} mm, {:.2} %", n.rms_mm, n.vaf_percent.unwrap()),
        ] {
            assert!(text.contains(&want), "`{want}` is not in: {text}");
        }
        n.vaf_percent.unwrap()
    };
    let before = live(&h);
    h.snapshot("37_worked_vaf_before");
    run_try_it(&mut h);
    assert!(h.state().state.cal.converged(), "{:?}", h.state().state.cal.stop_reason());
    let after = live(&h);
    assert!(after > before + 1.0, "the run raised the VAF: {before} -> {after}");
    h.snapshot("38_worked_vaf_after");
}

/// The worked example of section 3.6's code check: its live sentence is the
/// engine's fit of the noise-free trial before and after Run, which ends at
/// an RMS and parameter errors of rounding size; shot before and after.
#[test]
fn the_code_check_worked_example_before_and_after_its_run() {
    use fingercal::app::{lesson_live, Lesson};
    let lesson = Lesson::builtin();
    let mut h = app_at((1280, 800), true);
    let k = open_worked_example(&mut h, "Worked example: the code check", Some("0"));
    assert_eq!(h.state().teaching.step_replies()[0].1.correct, Some(true), "0 mm is right");
    let live = |h: &egui_kittest::Harness<'static, FingercalApp>| {
        let s = &h.state().state;
        let text = lesson_live(s, &lesson.steps[k].paragraphs[1]);
        let rms = format!("the RMS is {:.1e} mm", s.cal.fit().rms_mm);
        assert!(text.contains(&rms) && text.contains(&format!("after {} iterations", s.cal.iterations())), "{text}");
        let truth = s.truth().unwrap();
        let worst = s.cal.identified().iter().map(|&j| (s.cal.parameters()[j] - truth[j]).abs()).fold(0.0, f64::max);
        (s.cal.fit().rms_mm, worst)
    };
    let (rms0, worst0) = live(&h);
    assert!(rms0 > 10.0 && worst0 > 1.0, "the initial estimate is off: {rms0} mm, {worst0}");
    h.snapshot("39_worked_code_check_before");
    run_try_it(&mut h);
    let (rms, worst) = live(&h);
    assert!(rms < 1e-6 && worst < 1e-6, "noise-free data fit to rounding: {rms} mm, worst error {worst}");
    h.snapshot("40_worked_code_check_after");
}

/// The worked example of extremal scaling by hand (issue 27): s1's and
/// theta0's factors and Table 2's κ in the text are the engine's, before
/// and after Try it (extremal scaling on), shot both times.
#[test]
fn the_scale_factor_worked_example_before_and_after_scaling() {
    use fingercal::app::{lesson_live, Lesson};
    use fingercal::calibration::largest_tip_motion;
    use fingercal::paper::TABLE_2_SCALED as T2;
    let lesson = Lesson::builtin();
    let mut h = app_at((1280, 800), true);
    let k = open_worked_example(&mut h, "Worked example: a scale factor by hand", None);
    let live = |h: &egui_kittest::Harness<'static, FingercalApp>| {
        let s = &h.state().state;
        let text = lesson_live(s, &lesson.steps[k].paragraphs[0]);
        let model = s.model();
        let most = largest_tip_motion(model, &model.nominal());
        let (s1, t0) = (model.parameter_index("s1").unwrap(), model.parameter_index("theta0").unwrap());
        let kappa = s.cal.statistics().condition_number.unwrap();
        for want in [
            format!("t_s1 = {:.3} mm", 1.0 / most[s1]),
            format!("t_theta0 = {:.4} rad", 1.0 / most[t0]),
            format!("κ = {:.3} / {:.3} = {:.2}", T2[0], T2[8], T2[0] / T2[8]),
            format!("has κ {kappa:.1} now"),
        ] {
            assert!(text.contains(&want), "`{want}` is not in: {text}");
        }
        assert!((1.0 / most[s1] - 1.0).abs() < 1e-9, "s1's column is a unit vector: t_s1 = {}", 1.0 / most[s1]);
        kappa
    };
    let right = h.state().teaching.exercises.records["extremal-s1"].correct;
    assert!(right, "the engine's own t_s1 is right");
    let before = live(&h);
    h.snapshot("43_worked_scaling_before");
    click_named(&mut h, "lesson_try");
    h.run_steps(3);
    let after = live(&h);
    assert!(after < before / 10.0, "extremal scaling lowers κ: {before} -> {after}");
    h.snapshot("44_worked_scaling_after");
}

/// The worked example of a glove offset (issue 27): the spectrum and the
/// sensor check in the text are the engine's, before and after Try it
/// (fix what the trial cannot identify), shot both times.
#[test]
fn the_glove_offset_worked_example_before_and_after_the_fix() {
    use fingercal::app::{lesson_live, Lesson};
    use fingercal::calibration::fix_unidentifiable_sensors;
    let lesson = Lesson::builtin();
    let mut h = app_at((1280, 800), true);
    let k = open_worked_example(&mut h, "Worked example: a glove offset", None);
    let live = |h: &egui_kittest::Harness<'static, FingercalApp>| {
        let s = &h.state().state;
        let text = lesson_live(s, &lesson.steps[k].paragraphs[0]);
        let st = s.cal.statistics();
        let n = s.cal.identified().len();
        let (_, notes) = fix_unidentifiable_sensors(s.model(), &s.trial().inputs);
        let want = format!("rank {} of {n}", st.rank);
        assert!(text.contains(&want), "`{want}` is not in: {text}");
        for note in &notes {
            assert!(text.contains(note.as_str()), "`{note}` is not in: {text}");
        }
        (st.rank, n, notes.len())
    };
    let (rank, n, notes) = live(&h);
    println!("glove offset: rank {rank} of {n} with every sensor parameter, {notes} fixed by the check");
    assert!(rank < n && notes > 0, "with every sensor parameter the trial is rank deficient: {rank} of {n}");
    assert!(s_names(&h).contains(&"offset_theta2".to_string()));
    h.snapshot("45_worked_sensor_offset_before");
    click_named(&mut h, "lesson_try");
    h.run_steps(3);
    let (rank, n, notes) = live(&h);
    assert!(rank == n && notes == 0, "after the fix: rank {rank} of {n}, {notes} notes");
    assert!(!s_names(&h).contains(&"offset_theta2".to_string()), "theta2's offset is fixed: {:?}", s_names(&h));
    h.snapshot("46_worked_sensor_offset_after");
}

fn s_names(h: &egui_kittest::Harness<'static, FingercalApp>) -> Vec<String> {
    let s = &h.state().state;
    s.model().parameter_names(s.cal.identified())
}

/// The worked example of section 4.3's error budget (issue 27): the two
/// RMS in the text are those of the same simulated finger fitted with each
/// glove error, set up as any user would (a simulated trial, Run); Try it
/// fits the smooth-error trial on screen to the second of them.
#[test]
fn the_error_budget_worked_example_before_and_after_its_run() {
    use fingercal::app::{apply_setup, lesson_live, AppState, Lesson};
    let lesson = Lesson::builtin();
    let fitted = |setup: &str| {
        let mut s = AppState::new();
        apply_setup(&mut s, setup).unwrap();
        s.cal.solve();
        s.cal.fit().rms_mm
    };
    let white = fitted("sim=curl&noise_angle=0.035&seed=1");
    let smooth = fitted("sim=curl&noise_angle=0&glove_nonlinearity=0.035&seed=1");
    println!("error budget: white {white:.3} mm, smooth {smooth:.3} mm");
    assert!(smooth < white / 1.1, "a smooth error of the same size fits closer: {smooth} against {white}");
    let mut h = app_at((1280, 800), true);
    let k = open_worked_example(&mut h, "Worked example: the error budget", None);
    let text = |h: &egui_kittest::Harness<'static, FingercalApp>| {
        lesson_live(&h.state().state, &lesson.steps[k].paragraphs[0])
    };
    for want in [format!("leaves {white:.2} mm RMS"), format!("±0.035 rad {smooth:.2} mm")] {
        assert!(text(&h).contains(&want), "`{want}` is not in: {}", text(&h));
    }
    h.snapshot("47_worked_error_budget_before");
    run_try_it(&mut h);
    let now = h.state().state.cal.fit().rms_mm;
    assert!((now - smooth).abs() < 1e-6, "the trial on screen is the smooth one: {now} against {smooth}");
    assert!(text(&h).contains(&format!("at {now:.2} mm now")), "{}", text(&h));
    h.snapshot("48_worked_error_budget_after");
}

/// The worked example of a shorter curl (issue 27): the slider simulates
/// the step's trial again at a share of full flexion, and κ in the text is
/// what `fingercal analyze` finds on the same trial written by `fingercal
/// simulate --joint-range`; shot at full flexion and at 0.6 of it.
#[test]
fn the_joint_range_worked_example_moves_kappa_as_analyze_does() {
    use fingercal::app::{lesson_live, Lesson};
    let lesson = Lesson::builtin();
    let analyze = |share: f64| -> f64 {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("t.csv");
        let bin = env!("CARGO_BIN_EXE_fingercal");
        let share = share.to_string();
        let sim = std::process::Command::new(bin)
            .args(["simulate", "--seed", "1", "--joint-range", &share, "-o", csv.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(sim.status.success(), "{}", String::from_utf8_lossy(&sim.stderr));
        let out = std::process::Command::new(bin).args(["analyze", csv.to_str().unwrap(), "--json"]).output().unwrap();
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["reduced"]["condition_number_scaled"].as_f64().unwrap()
    };
    let mut h = app_at((1280, 800), true);
    let k = open_worked_example(&mut h, "Worked example: a shorter curl", None);
    assert!(h.state().state.layout.get("lesson_slider").is_some(), "the step's Try it is a slider");
    let kappa = |h: &egui_kittest::Harness<'static, FingercalApp>| {
        let s = &h.state().state;
        let text = lesson_live(s, &lesson.steps[k].paragraphs[0]);
        let kappa = s.cal.statistics().condition_number.unwrap();
        assert!(text.contains(&format!("κ of the scaled D is {kappa:.1}")), "{text}");
        kappa
    };
    let (full, cli_full) = (kappa(&h), analyze(1.0));
    h.snapshot("49_worked_joint_range_full");
    h.state_mut().slide(0.6);
    h.run_steps(3);
    let (short, cli_short) = (kappa(&h), analyze(0.6));
    println!(
        "joint range: κ {full:.2} at full flexion (analyze {cli_full:.2}), {short:.2} at 0.6 (analyze {cli_short:.2})"
    );
    assert!((full - cli_full).abs() < 1e-6 * full && (short - cli_short).abs() < 1e-6 * short);
    assert!(short > 1.5 * full, "a shorter curl raises κ: {full} -> {short}");
    assert!(h.state().state.loaded.label.contains("60 % of full flexion"), "{}", h.state().state.loaded.label);
    h.snapshot("50_worked_joint_range_short");
}

/// The worked example of DH against Hayati (issue 27): the slider tilts
/// the PIP axis by beta2, and DH's offset in the text is where the two
/// coplanar axes cross, d / tan(beta2) from frame 1 along z1, jumping sides
/// as the tilt changes sign; shot at zero and at a hundredth of a radian.
#[test]
fn the_dh_tilt_worked_example_moves_the_common_normal_across() {
    use fingercal::app::{lesson_live, Lesson};
    let lesson = Lesson::builtin();
    let mut h = app_at((1280, 800), true);
    let k = open_worked_example(&mut h, "Worked example: DH against Hayati", None);
    assert!(h.state().state.layout.get("lesson_slider").is_some(), "the step's Try it is a slider");
    let text = |h: &egui_kittest::Harness<'static, FingercalApp>| {
        lesson_live(&h.state().state, &lesson.steps[k].paragraphs[0])
    };
    assert!(text(&h).contains("the axes are parallel: any common normal will do"), "{}", text(&h));
    h.snapshot("51_worked_dh_tilt_parallel");
    let mut offsets = Vec::new();
    for beta in [0.01, -0.01] {
        h.state_mut().slide(beta);
        h.run_steps(3);
        let s = &h.state().state;
        let j = s.model().parameter_index("beta2").unwrap();
        assert!((s.cal.parameters()[j] - beta).abs() < 1e-12, "the slider sets beta2: {}", s.cal.parameters()[j]);
        let f = s.model().frames(s.cal.parameters(), &s.trial().inputs[..s.trial().n_inputs()]);
        let link = (f[3].origin - f[2].origin).norm();
        let t = text(&h);
        let along: f64 = t.split(" mm along z1").next().and_then(|a| a.rsplit(' ').next()).unwrap().parse().unwrap();
        let want = link / beta.tan();
        assert!(
            (along.abs() - want.abs()).abs() < 0.1,
            "{beta}: the crossing is {along} mm along z1, d / tan(beta2) = {want}"
        );
        offsets.push(along);
        if beta > 0.0 {
            h.snapshot("52_worked_dh_tilt_tilted");
        }
    }
    println!("DH offset along z1: {:.0} mm at +0.01 rad, {:.0} mm at -0.01 rad", offsets[0], offsets[1]);
    assert!(offsets[0].signum() != offsets[1].signum() && offsets[0].abs() > 1000.0, "{offsets:?}");
}
