//! Class mode (issue 27, part 4): a class link, students whose trials come
//! from the class code and their name, their exported records with a
//! checksum, and the teacher view over many of them.

use fingercal::app::class::{class_seed, class_setup, ClassLink, ClassRecord};
use fingercal::app::teacher::{is_class_record, TeacherView};
use fingercal::app::{apply_setup, AppState, ExerciseSet, Teaching};

fn json(s: &str) -> serde_json::Value {
    serde_json::from_str(s).unwrap_or_else(|e| panic!("{e}: {s}"))
}

fn link(set: &[&str], first: bool) -> ClassLink {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    ClassLink::new("ROB-101", &set, Some("2027-01-15"), first).unwrap()
}

/// A student who joins `link` as `name` on a fresh app state.
fn student(link: &ClassLink, name: &str) -> (AppState, Teaching) {
    let (mut s, mut t) = (AppState::new(), Teaching::default());
    t.join_class(&mut s, link.clone(), name, None).unwrap();
    (s, t)
}

#[test]
fn a_class_link_reads_back_and_bad_ones_are_refused() {
    let l = link(&["glove-noise-rms", "never-moves"], true);
    let hash = l.to_hash();
    assert_eq!(hash, "class=ROB-101&set=glove-noise-rms,never-moves&due=2027-01-15&first=1");
    assert_eq!(ClassLink::parse(&format!("#trial=trial1&{hash}")), Some(Ok(l.clone())));
    assert_eq!(l.order().len(), 2);
    assert_eq!(ClassLink::parse("trial=trial1"), None, "no class in the link");
    for (bad, says) in [
        ("class=&set=never-moves", "needs a code"),
        ("class=a b&set=never-moves", "letters, digits"),
        ("class=X&set=", "at least one exercise"),
        ("class=X&set=never-moves,nope", "no exercise `nope`"),
        ("class=X&set=never-moves,never-moves", "twice"),
        ("class=X&set=never-moves&due=15.01.2027", "YYYY-MM-DD"),
        ("class=X&set=never-moves&due=2027-13-01", "YYYY-MM-DD"),
        ("class=X&set=never-moves&first=yes", "1 or 0"),
    ] {
        let e = ClassLink::parse(bad).unwrap().unwrap_err();
        assert!(e.contains(says), "{bad}: {e}");
    }
    // A link the app opens with a bad class says so, and the rest applies.
    let (mut s, mut t) = (AppState::new(), Teaching::default());
    let bad = t.apply_url_state_complete(&mut s, "method=gn&class=X&set=nope");
    assert!(bad.iter().any(|b| b.contains("no exercise `nope`")), "{bad:?}");
    assert!(t.class_invite.is_none());
    t.apply_url_state_complete(&mut s, &format!("method=gn&{hash}"));
    assert_eq!(t.class_invite.as_ref(), Some(&l), "a good link invites");
    assert!(t.url_state(&s).to_hash().ends_with(&hash), "the hash keeps the class: {}", t.url_state(&s).to_hash());
}

#[test]
fn the_seed_comes_from_the_code_and_the_name() {
    assert_eq!(class_seed("ROB-101", "Ada Lovelace"), class_seed("ROB-101", "  ada   LOVELACE "));
    assert_ne!(class_seed("ROB-101", "Ada Lovelace"), class_seed("ROB-101", "Alan Turing"));
    assert_ne!(class_seed("ROB-101", "Ada Lovelace"), class_seed("ROB-102", "Ada Lovelace"));
    let seed = class_seed("ROB-101", "Ada");
    let a = class_setup("trial=trial1&iter=0&pose=120", seed);
    let b = class_setup("sim=curl&seed=1&poses=500", seed);
    let a_seed = a.split('&').find(|p| p.starts_with("seed=")).unwrap();
    assert!(a.starts_with("sim=curl&seed=") && a.ends_with("&iter=0&pose=120"), "{a}");
    assert!(b.contains(a_seed), "trial A and seed 1 stay one trial: {a} / {b}");
    let c = class_setup("trial=trial1&compare=trial2&iter=100", seed);
    assert!(c.contains("compare=seed:") && !c.contains(&format!("compare={}", &a_seed[5..])), "{c}");
    let m = class_setup("trial=trial1&mc_trials=100", seed);
    assert!(m.contains("mc_seed="), "the Monte Carlo window takes the class seed too: {m}");
    assert_eq!(class_setup("trial=noise_free&iter=0", seed), "trial=noise_free&iter=0");
}

/// The premise of `class_setup`: sample trial A is the simulation at seed 1.
#[test]
fn sample_trial_a_is_the_simulation_at_seed_1() {
    let mut a = AppState::new();
    apply_setup(&mut a, "trial=trial1").unwrap();
    let mut b = AppState::new();
    apply_setup(&mut b, "sim=curl&seed=1").unwrap();
    let (ta, tb) = (a.trial(), b.trial());
    assert_eq!(ta.len(), tb.len());
    let worst = (0..ta.len()).map(|i| (ta.measured[i] - tb.measured[i]).amax()).fold(0.0, f64::max);
    let worst_input = ta.inputs.iter().zip(&tb.inputs).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9 && worst_input < 1e-12, "positions differ by {worst} mm, inputs by {worst_input} rad");
    assert_eq!(a.cal.initial_parameters(), b.cal.initial_parameters());
}

#[test]
fn every_exercise_works_in_a_class_and_neighbours_get_their_own_numbers() {
    let all: Vec<&str> = ExerciseSet::builtin().exercises.iter().map(|e| e.id.as_str()).collect();
    let l = link(&all, false);
    let (mut s, mut t) = student(&l, "Ada");
    for id in &all {
        let right = t.solve_exercise(&mut s, id).unwrap_or_else(|e| panic!("{id}: {e}"));
        let got = json(&t.answer_exercise(&mut s, id, &right).unwrap());
        assert_eq!(got["correct"], true, "{id} in a class: {right} refused: {got}");
    }
    // Two students, one numeric exercise: different numbers, each right on their own.
    let l = link(&["glove-noise-rms"], true);
    let (mut s1, mut t1) = student(&l, "Ada");
    let (mut s2, mut t2) = student(&l, "Alan");
    let n1 = json(&t1.solve_exercise(&mut s1, "glove-noise-rms").unwrap()).as_f64().unwrap();
    let n2 = json(&t2.solve_exercise(&mut s2, "glove-noise-rms").unwrap()).as_f64().unwrap();
    println!("glove-noise-rms: Ada {n1:.4} mm, Alan {n2:.4} mm ({})", s1.loaded.label);
    assert!((n1 - n2).abs() > 1e-6, "the same number {n1} for both");
    assert_ne!(s1.loaded.label, s2.loaded.label);
    assert_eq!(json(&t1.answer_exercise(&mut s1, "glove-noise-rms", &n1.to_string()).unwrap())["correct"], true);
    assert_eq!(json(&t2.answer_exercise(&mut s2, "glove-noise-rms", &n2.to_string()).unwrap())["correct"], true);
    // The set is the class's, in its order: Back and Next stay inside it.
    let l = link(&["rank-abduction", "never-moves"], false);
    let (_, t) = student(&l, "Ada");
    let pos = |id: &str| ExerciseSet::builtin().position(id).unwrap();
    assert_eq!(t.exercise_order(), vec![pos("rank-abduction"), pos("never-moves")]);
    assert_eq!(t.neighbour(pos("rank-abduction"), 1), Some(pos("never-moves")));
    assert_eq!(t.neighbour(pos("never-moves"), 1), None);
}

/// One student's record after answering `answers` (id, answer JSON) in order.
fn record(l: &ClassLink, name: &str, answers: &[(&str, &str)], hint: &[&str], now: &str) -> String {
    let (mut s, mut t) = student(l, name);
    for (id, a) in answers {
        let a = if *a == "right" { t.solve_exercise(&mut s, id).unwrap() } else { a.to_string() };
        t.answer_exercise(&mut s, id, &a).unwrap();
        if hint.contains(id) {
            t.show_hint();
        }
    }
    t.class_record_json(now).unwrap()
}

#[test]
fn the_teacher_view_sums_the_records_and_flags_an_edited_one() {
    let l = link(&["planar-zero-sv", "never-moves"], true);
    let now = "2027-01-10T09:00:00Z";
    let ada = record(&l, "Ada", &[("planar-zero-sv", "right"), ("never-moves", "right")], &[], now);
    let alan = record(&l, "Alan", &[("planar-zero-sv", "2"), ("planar-zero-sv", "right")], &["planar-zero-sv"], now);
    let eve =
        record(&l, "Eve", &[("planar-zero-sv", "2"), ("never-moves", "[\"theta0\"]")], &[], "2027-01-16T08:00:00Z");
    assert!(is_class_record(ada.as_bytes()) && !is_class_record(b"t,base,theta2\n"));
    let r: ClassRecord = serde_json::from_str(&ada).unwrap();
    assert_eq!((r.score, r.out_of, r.late), (2, 2, false));
    // An edit by hand: Eve's wrong first answer to never-moves (the first record, by id) made right.
    let edited = eve.replacen("\"tries_to_correct\": null", "\"tries_to_correct\": 1", 1);
    assert_ne!(edited, eve);
    let mut v = TeacherView::default();
    v.add("ada.json", ada.as_bytes()).unwrap();
    v.add("alan.json", alan.as_bytes()).unwrap();
    v.add("eve.json", edited.as_bytes()).unwrap();
    let e = v.add("notes.json", b"{\"fingercal_class_record\": 1,\n \"class\": 3}").unwrap_err();
    assert!(e.starts_with("notes.json:2:"), "{e}");
    let students = v.student_rows();
    let by = |n: &str| students.iter().find(|s| s.student == n).unwrap();
    assert_eq!((by("Ada").score, by("Alan").score), (2, 0), "first answer counts: Alan was wrong first");
    assert!(by("Ada").flags.is_empty() && by("Alan").flags.is_empty(), "{students:?}");
    assert!(by("Eve").flags.iter().any(|f| f.starts_with("edited")), "{:?}", by("Eve").flags);
    assert!(by("Eve").flags.iter().any(|f| f.starts_with("late")), "{:?}", by("Eve").flags);
    let rows = v.exercise_rows();
    assert_eq!(rows[0].id, "planar-zero-sv");
    assert_eq!((rows[0].answered, rows[0].hinted), (3, 1));
    assert_eq!(rows[0].first_try_right, 1);
    assert_eq!(rows[0].wrong_answers, vec![("2".to_string(), 2)]);
    // Eve's edit counts her as right at first try: the table shows the file, the flag says to doubt it.
    assert_eq!((rows[1].answered, rows[1].first_try_right), (2, 2));
    assert_eq!(rows[1].wrong_answers, vec![("theta0".to_string(), 1)]);
    let csv = v.to_csv();
    assert_eq!(csv.lines().count(), 1 + 3 * 2, "{csv}");
    assert!(csv.lines().any(|l| l.starts_with("Alan,alan.json,0,2,,planar-zero-sv,2,2,0,1,1,0,2")), "{csv}");
    // The same file again replaces itself; the unedited Eve carries no edit flag.
    v.add("eve.json", eve.as_bytes()).unwrap();
    assert_eq!(v.loaded.len(), 3);
    assert!(!v.student_rows().iter().any(|s| s.flags.iter().any(|f| f.starts_with("edited"))));
}

#[test]
fn joining_and_leaving_a_class_keeps_the_students_own_records() {
    let (mut s, mut t) = (AppState::new(), Teaching::default());
    let right = t.solve_exercise(&mut s, "planar-zero-sv").unwrap();
    t.answer_exercise(&mut s, "planar-zero-sv", &right).unwrap();
    t.join_class(&mut s, link(&["never-moves"], false), "Ada", None).unwrap();
    assert!(t.exercises.records.is_empty(), "a class starts with its own records");
    let r = t.solve_exercise(&mut s, "never-moves").unwrap();
    t.answer_exercise(&mut s, "never-moves", &r).unwrap();
    assert_eq!(json(&t.class_json())["score"], 1);
    t.leave_class(&mut s);
    assert_eq!(t.exercises.records.keys().collect::<Vec<_>>(), vec!["planar-zero-sv"]);
    assert!(t.join_class(&mut s, link(&["never-moves"], false), "   ", None).unwrap_err().contains("name"));
}

#[test]
fn snapshot_the_join_window_and_the_teacher_view() {
    let mut h = super::snapshots::app_at((1280, 800), true);
    let l = link(&["planar-zero-sv", "never-moves"], true);
    let app = h.state_mut();
    app.teaching.apply_url_state_complete(&mut app.state, &l.to_hash());
    h.run_steps(3);
    assert!(h.state().state.layout.get("class_name").is_some(), "the link asks for a name");
    h.snapshot("41_class_join");
    h.state_mut().join_class("Ada").unwrap();
    h.run_steps(3);
    let t = &h.state().teaching;
    assert_eq!(t.exercises.open, ExerciseSet::builtin().position("planar-zero-sv"), "the class's first exercise opens");
    assert!(t.class_invite.is_none() && h.state().state.layout.get("class_name").is_none());
    let now = "2027-01-10T09:00:00Z";
    let ada = record(&l, "Ada", &[("planar-zero-sv", "right"), ("never-moves", "right")], &[], now);
    let alan = record(&l, "Alan", &[("planar-zero-sv", "2"), ("planar-zero-sv", "right")], &["planar-zero-sv"], now);
    let app = h.state_mut();
    app.teaching.close(&mut app.state);
    app.teaching.teacher.add("ada.json", ada.as_bytes()).unwrap();
    app.teaching.teacher.add("alan.json", alan.replace("\"score\": 0", "\"score\": 2").as_bytes()).unwrap();
    h.run_steps(3);
    assert!(h.state().state.layout.get("teacher_window").is_some());
    h.snapshot("42_teacher_view");
}
