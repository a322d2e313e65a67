//! The teaching wing runs on a session of its own (issue 25): a user's own
//! trial, options, exclusions, run and ghost survive a walk through the whole
//! lesson and three exercises, and the banner says which session is shown.

use super::snapshots::{app_at, click_named, skip_questions};
use fingercal::app::{AppState, FingercalApp, Lesson, Teaching};
use fingercal::kinematics::Model;
use fingercal::sim::{curl_inputs, simulate, CurlOptions, Noise};

/// A trial of the user's own: not a sample (300 poses, seed 41, a slower curl).
fn own_trial_csv() -> String {
    let model = Model::index_finger();
    let curl = CurlOptions { poses: 300, cycles: 3.0, ..CurlOptions::default() };
    let trial = simulate(&model, &Model::index_finger_truth(), &curl_inputs(&model, &curl), 25.0, Noise::PAPER, 41);
    trial.to_csv("my own recording")
}

/// The user's work: their trial, errors in variables, pose 7 excluded, run to the end, kept as a ghost.
fn make_work(s: &mut AppState) {
    s.load_trial(own_trial_csv().as_bytes(), "mine.csv").unwrap();
    s.set_options_json(r#"{"estimator": "eiv"}"#).unwrap();
    s.set_excluded(7, true);
    s.run_to_end();
    s.keep_as_ghost();
}

/// What must come back: the link, the report and the ghost.
fn fingerprint(app: &FingercalApp) -> (String, String, String, String) {
    let s = &app.state;
    (app.teaching.url_state(s).to_hash(), s.report_json(), s.ghost_json(), s.loaded.label.clone())
}

#[test]
fn the_lesson_and_three_exercises_leave_the_users_work_as_it_was() {
    let mut h = app_at((1280, 800), true);
    make_work(&mut h.state_mut().state);
    h.run_steps(3);
    h.state_mut().view.show_frames = true;
    let before = fingerprint(h.state());
    let camera = h.state().view.camera;
    assert!(before.2 != "null" && before.1.contains("\"estimator\": \"eiv\""), "the work is made");
    // The whole lesson, in order, each step's Try it pressed.
    click_named(&mut h, "lesson_open");
    let steps = Lesson::builtin().steps.len();
    for k in 0..steps {
        assert_eq!(h.state().teaching.step, Some(k));
        assert!(h.state().state.layout.get("teaching_banner").is_some(), "step {}: the banner shows", k + 1);
        skip_questions(&mut h);
        if k + 1 < steps {
            // A slider step's Try it is its slider.
            let slider = h.state().state.layout.get("lesson_slider").is_some();
            click_named(&mut h, if slider { "lesson_slider" } else { "lesson_try" });
        }
        h.run_steps(2);
        if k + 1 < steps {
            click_named(&mut h, "lesson_next");
        }
    }
    // Three exercises, by the menu and Next.
    click_named(&mut h, "exercises_open");
    let first = h.state().teaching.exercises.open.unwrap();
    for k in 1..3 {
        click_named(&mut h, "exercise_next");
        assert_eq!(h.state().teaching.exercises.open, Some(first + k));
    }
    assert_ne!(fingerprint(h.state()).0, before.0, "the teaching session is on screen");
    // Closed by the menu: the user's session is back, whole.
    click_named(&mut h, "exercises_open");
    h.run_steps(3);
    assert!(!h.state().teaching.is_open());
    assert_eq!(fingerprint(h.state()), before);
    assert!(h.state().view.show_frames, "the user's view switches come back");
    assert_eq!(h.state().view.camera, camera, "and the camera");
    assert!(h.state().state.layout.get("teaching_banner").is_none(), "no banner once closed");
}

#[test]
fn the_banner_switches_between_the_two_sessions() {
    let mut h = app_at((1280, 800), true);
    // A fresh app has no work of the user's to offer: no banner.
    click_named(&mut h, "lesson_open");
    assert!(h.state().state.layout.get("teaching_banner").is_none());
    click_named(&mut h, "lesson_open");
    make_work(&mut h.state_mut().state);
    h.run_steps(2);
    let mine = fingerprint(h.state());
    click_named(&mut h, "lesson_open");
    skip_questions(&mut h);
    click_named(&mut h, "lesson_next");
    let lesson = fingerprint(h.state());
    assert!(h.state().teaching.is_shown() && lesson.0.contains("lesson=2"));
    h.snapshot("34_teaching_banner");
    click_named(&mut h, "teaching_switch");
    assert!(!h.state().teaching.is_shown(), "one click shows the user's work");
    assert_eq!(fingerprint(h.state()), mine);
    assert!(h.state().state.layout.get("lesson").is_none(), "the lesson panel steps aside");
    click_named(&mut h, "teaching_switch");
    assert!(h.state().teaching.is_shown());
    assert_eq!(fingerprint(h.state()), lesson, "and back to the lesson, where it was");
}

#[test]
fn the_wing_keeps_the_users_session_without_the_app() {
    let (mut s, mut t) = (AppState::new(), Teaching::default());
    make_work(&mut s);
    let before = (t.url_state(&s).to_hash(), s.report_json(), s.ghost_json());
    for k in 0..Lesson::builtin().steps.len() {
        t.open_lesson_step(&mut s, k);
    }
    for id in ["never-moves", "planar-zero-sv", "arrow-d2"] {
        t.open_exercise(&mut s, id).unwrap();
    }
    assert!(t.users_session().is_some_and(|u| u.loaded.label == "mine.csv"));
    // A link opening the lesson, then one without it (the page's hash edited).
    t.apply_url_state_complete(&mut s, "lesson=3");
    t.apply_url_state_complete(&mut s, "trial=trial2&iter=4");
    assert_eq!((t.url_state(&s).to_hash(), s.report_json(), s.ghost_json()), before);
}

/// A trial dropped while the lesson is on screen is the user's own work: it
/// goes to the user's session, brought on screen, and the lesson waits
/// parked, so closing the lesson cannot drop it.
#[test]
fn a_file_dropped_during_the_lesson_goes_to_the_users_session() {
    let mut h = app_at((1280, 800), true);
    click_named(&mut h, "lesson_open");
    skip_questions(&mut h);
    click_named(&mut h, "lesson_next");
    let tx = h.state().driver.tx.clone();
    tx.send((fingercal::app::PickFor::Trial, "dropped.csv".into(), Ok(own_trial_csv().into_bytes()))).unwrap();
    h.run_steps(3);
    let app = h.state();
    assert!(!app.teaching.is_shown() && app.teaching.is_open(), "the user's session came on screen, the lesson waits");
    assert_eq!(app.state.loaded.label, "dropped.csv");
    assert!(app.state.layout.get("teaching_banner").is_some(), "the banner offers the lesson back");
    click_named(&mut h, "teaching_switch");
    assert_eq!(h.state().teaching.step, Some(1), "the lesson is where it was");
    click_named(&mut h, "lesson_open");
    assert_eq!(h.state().state.loaded.label, "dropped.csv", "closed, the dropped trial stays");
}

/// Escape with a menu open closes the menu; the lesson, and what the
/// student did in it, stays. A second Escape closes the lesson.
#[test]
fn escape_closes_an_open_menu_before_the_lesson() {
    let mut h = app_at((1280, 800), true);
    click_named(&mut h, "lesson_open");
    click_named(&mut h, "view_menu");
    assert!(h.state().state.layout.get("jacobian_toggle").is_some(), "the View menu is open");
    h.key_press(egui::Key::Escape);
    h.run_steps(3);
    assert_eq!(h.state().teaching.step, Some(0), "Escape closed the menu, not the lesson");
    assert!(h.state().state.layout.get("jacobian_toggle").is_none(), "the menu is closed");
    h.key_press(egui::Key::Escape);
    h.run_steps(3);
    assert_eq!(h.state().teaching.step, None, "a second Escape closes the lesson");
}
