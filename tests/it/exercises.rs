//! Every shipped exercise, answered right (with the engine's own answer,
//! `solve_exercise`) and wrong, the way the JS API and the panel do.

use fingercal::app::{AppState, ExerciseSet, Teaching};

fn json(s: &str) -> serde_json::Value {
    serde_json::from_str(s).unwrap_or_else(|e| panic!("{e}: {s}"))
}

/// An answer of the exercise's kind that is not `right`.
fn wrong_answer(kind: &str, right: &serde_json::Value, options: usize) -> String {
    match kind {
        "parameters" => {
            let mut names: Vec<String> = serde_json::from_value(right.clone()).unwrap();
            if names.iter().any(|n| n == "theta0") {
                names.retain(|n| n != "theta0");
            } else {
                names.push("theta0".into());
            }
            serde_json::json!(names).to_string()
        }
        "option" => ((right.as_u64().unwrap() as usize + 1) % options).to_string(),
        "number" => (right.as_f64().unwrap() * 3.0 + 10.0).to_string(),
        // Five neighbouring poses see the finger in one shape.
        "poses" => "[0, 1, 2, 3, 4]".into(),
        // A control exercise opens in a state that fails.
        "control" => "null".into(),
        k => panic!("kind {k}"),
    }
}

/// What the views show besides the link state.
fn scene(s: &AppState) -> String {
    format!(
        "{:?} {} {:?} {:?} {} {} {} {} {:?} {:?} {:?} {:?}",
        s.jacobian.parameter,
        s.jacobian.all,
        s.pose_selection().map(|p| p.poses.clone()),
        s.explorer.selected,
        s.cal.identified().len(),
        s.cal.iterations(),
        s.montecarlo.open,
        s.loaded.label,
        s.compare.as_ref().map(|c| c.open),
        s.reduction_walk().map(|w| w.1),
        s.cal.options().scaling,
        s.cal.initial_parameters()
    )
}

#[test]
fn every_exercise_accepts_the_engines_answer_and_refuses_another() {
    let (mut s, mut t) = (AppState::new(), Teaching::default());
    let list = json(&Teaching::exercises_json());
    let list = list.as_array().unwrap();
    assert!(list.len() >= 12, "{} exercises", list.len());
    let mut table = Vec::new();
    for e in list {
        let id = e["id"].as_str().unwrap();
        let kind = e["kind"].as_str().unwrap();
        let options = e["options"].as_array().map_or(0, |o| o.len());
        let right = json(&t.solve_exercise(&mut s, id).unwrap_or_else(|err| panic!("{id}: {err}")));
        assert!(!right.is_null(), "{id}: the engine has no answer");
        let before = (json(&t.exercise_json(&s))["now"].clone(), scene(&s));
        let got = json(&t.answer_exercise(&mut s, id, &right.to_string()).unwrap());
        assert_eq!(got["correct"], true, "{id}: the engine's answer {right} was refused: {got}");
        let reveal = got["reveal"].as_str().unwrap().to_string();
        assert!(
            !["{answer}", "{detail}", "{student}"].iter().any(|p| reveal.contains(p)) && reveal.len() > 80,
            "{id}: {reveal}"
        );
        assert!(reveal.contains("section") || reveal.contains("Table") || reveal.contains("Fig."), "{id}: no citation");
        let after = json(&t.exercise_json(&s));
        assert_eq!(after["revealed"], true, "{id}");
        let ex = &ExerciseSet::builtin().exercises[ExerciseSet::builtin().position(id).unwrap()];
        let now = (after["now"].clone(), scene(&s));
        if ex.reveal_state.is_some() {
            assert_ne!(before, now, "{id}: the reveal changed nothing");
        } else {
            assert!(s.montecarlo.result.is_some(), "{id}: no reveal_state and no Monte Carlo run to show");
        }
        t.open_exercise(&mut s, id).unwrap();
        let wrong = wrong_answer(kind, &right, options);
        let got = json(&t.answer_exercise(&mut s, id, &wrong).unwrap());
        assert_eq!(got["correct"], false, "{id}: the wrong answer {wrong} was accepted (right: {right})");
        assert_eq!(json(&t.exercise_json(&s))["revealed"], false, "{id}: a wrong answer revealed");
        table.push(format!("{id:<22} {kind:<10} right {right} wrong {wrong}: {}\n    {reveal}", got["answer"]));
    }
    println!("{}", table.join("\n"));
    let summary = json(&t.exercise_summary_json());
    assert_eq!(summary["correct"].as_u64(), Some(list.len() as u64), "{summary}");
    assert!(summary["records"].as_array().unwrap().iter().all(|r| r["tries"] == 2 && r["tries_to_correct"] == 1));
    let text = t.exercise_summary_text();
    assert!(text.starts_with(&format!("fingercal exercises: {0} of {0} answered right", list.len())), "{text}");
}

#[test]
fn bad_answers_and_ids_are_refused_with_a_reason() {
    let (mut s, mut t) = (AppState::new(), Teaching::default());
    assert!(t.open_exercise(&mut s, "nope").unwrap_err().contains("no exercise `nope`"));
    let e = t.answer_exercise(&mut s, "planar-zero-sv", "\"three\"").unwrap_err();
    assert!(e.contains("wants a number"), "{e}");
    let e = t.answer_exercise(&mut s, "planar-zero-sv", "{").unwrap_err();
    assert!(e.contains("answer JSON"), "{e}");
    let e = t.answer_exercise(&mut s, "scaling-fit", "7").unwrap_err();
    assert!(e.contains("option index from 0 to"), "{e}");
    assert_eq!(json(&t.exercise_summary_json())["records"][0]["tries"], 0);
}

#[test]
fn an_exercise_opens_in_its_state_by_link_and_keeps_the_records() {
    let (mut s, mut t) = (AppState::new(), Teaching::default());
    let k = ExerciseSet::builtin().position("kappa-bar").unwrap();
    t.apply_url_state_complete(&mut s, "scaling=column&iter=4");
    t.apply_url_state_complete(&mut s, &format!("exercise={}", k + 1));
    assert_eq!(s.cal.options().scaling.name(), "none", "the exercise's own state");
    assert_eq!(s.cal.iterations(), 0);
    let got = json(&t.answer_exercise(&mut s, "kappa-bar", "\"scaling=extremal\"").unwrap());
    assert_eq!(got["correct"], true, "{got}");
    t.open_lesson(&mut s, 3).unwrap();
    assert!(t.exercises.open.is_none() && t.exercises.records["kappa-bar"].correct);
    let hash = t.url_state(&s).to_hash();
    assert!(hash.contains("lesson=3") && !hash.contains("exercise"), "{hash}");
    // Closed, the user's own session is back: the link's column scaling, 4 iterations.
    t.open_lesson(&mut s, 0).unwrap();
    assert_eq!((s.cal.options().scaling.name(), s.cal.iterations()), ("column", 4));
}

/// Random clicks rarely win "Five poses that beat chance" (issue 27: the
/// old bar, the median of random sets, fell to them half the time): of 60
/// random five-pose sets drawn apart from the check's own, few pass the
/// 90th percentile, while the engine's selection does.
#[test]
fn random_poses_seldom_beat_chance_but_the_selection_does() {
    use rand::{seq::index::sample, SeedableRng};
    let (mut t, mut s) = (Teaching::default(), AppState::new());
    let right = t.solve_exercise(&mut s, "select-click").unwrap();
    assert_eq!(json(&t.answer_exercise(&mut s, "select-click", &right).unwrap())["correct"], true);
    let m = s.trial().len();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(20261222);
    let wins = (0..60)
        .filter(|_| {
            t.open_exercise(&mut s, "select-click").unwrap();
            let poses = sample(&mut rng, m, 5).into_vec();
            let out = json(&t.answer_exercise(&mut s, "select-click", &serde_json::json!(poses).to_string()).unwrap());
            out["correct"] == true
        })
        .count();
    assert!(wins <= 15, "{wins} of 60 random five-pose sets beat chance's 90th percentile");
    println!("random five-pose sets that win: {wins} of 60");
}
